"""The fast path's posterior as a full BoTorch ``Model``, for any acquisition function."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import torch
from botorch.posteriors.posterior import Posterior
from botorch.sampling.base import MCSampler
from torch import Tensor

from adaptsamp.models.candidates import CandidatePosterior
from adaptsamp.models.exact.likelihood import MIN_VARIANCE, PosteriorState
from adaptsamp.models.map_model import MapModel, with_observation_noise
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.single_task import ReplicatedSingleTaskGP, replicated_gp
from adaptsamp.workspace import DTYPE


@dataclass(frozen=True)
class Replicates:
    """A snapshot of replicated data for the exact model.

    Args:
        points: `m x d` distinct points in metres.
        counts: `m` measurements at each point.
        means: `m` mean measurement at each point (raw units).
        bounds: `2 x d` Tensor of workspace bounds.
    """

    points: np.ndarray
    counts: np.ndarray
    means: np.ndarray
    bounds: Tensor


class ReplicatedGP(MapModel):
    """The map's GP posterior at fixed hyperparameters, from the distinct points only.

    It is the posterior of the :func:`~adaptsamp.models.build_gp` model
    trained on every replicated measurement (held to it in the tests), and
    the whole BoTorch ``Model`` API works on it:

    - ``posterior`` at `batch_shape x 1 x d` points (what analytic acquisitions
      ask for, at every sample of a run) is closed form on the fast path's
      cached Cholesky factor: one kernel block and one triangular solve;
    - everything else -- joint posteriors (q > 1), ``fantasize``,
      ``condition_on_observations`` -- goes to :attr:`exact`, built on first
      use: a :class:`~adaptsamp.models.single_task.ReplicatedSingleTaskGP` on the
      distinct points with fixed noise ``s^2 / n_i`` per point mean, which has
      the same posterior.

    Observation noise means one new measurement's (:class:`~adaptsamp.models.map_model.MapModel`):
    ``observation_noise=True`` and the fantasies of ``fantasize`` add the map's
    noise variance ``s^2`` (so do the fantasy models' own posteriors); a Tensor
    is added as given (raw units^2, there is no outcome transform).

    Args:
        state: Cholesky factor, weights and standardisation of the posterior.
        points: `m x d` Tensor of the distinct points, normalised.
        lower: `d` Tensor, lower corner of the normalising cube.
        extent: Side of the normalising cube.
        replicates: The distinct points in metres, their counts and mean
            measurements, and the workspace bounds (for :attr:`exact`).
        candidates: The map's posterior on its candidates, if it keeps one
            that answers q = 1 queries there by lookup; None: computed here.
    """

    train_points: Tensor
    chol: Tensor
    alpha: Tensor
    lower: Tensor

    def __init__(
        self,
        state: PosteriorState,
        points: Tensor,
        lower: Tensor,
        extent: float,
        replicates: Replicates,
        candidates: CandidatePosterior | None = None,
    ) -> None:
        super().__init__()
        self.register_buffer("train_points", points.to(DTYPE))
        self.register_buffer("chol", torch.as_tensor(state.chol, dtype=DTYPE))
        self.register_buffer("alpha", torch.as_tensor(state.alpha, dtype=DTYPE))
        self.register_buffer("lower", lower.to(DTYPE))
        # Few attributes: the engine builds one of these models per sample, and
        # each attribute of a torch Module costs microseconds to set.
        self.state = state
        self.extent = float(extent)
        self.replicates = replicates
        self.candidates = candidates

    @property
    def hp(self) -> Hyperparameters:
        """The hyperparameters (GP units)."""
        return self.state.hp

    @property
    def y_mean(self) -> float:
        """The standardisation mean (raw units)."""
        return self.state.y_mean

    @property
    def y_std(self) -> float:
        """The standardisation std (raw units)."""
        return self.state.y_std

    @property
    def train_inputs(self) -> tuple[Tensor]:
        """The distinct points, normalised, as a BoTorch model with input transform keeps them."""
        return (self.train_points,)

    @property
    def train_targets(self) -> Tensor:
        """`m` mean measurement at each distinct point (raw units)."""
        return torch.from_numpy(self.replicates.means)

    @cached_property
    def exact(self) -> ReplicatedSingleTaskGP:
        """The ``SingleTaskGP`` with the same posterior (fixed noise ``s^2 / n_i``), built once.

        A cache, not a submodule: it is derived from this model's state.
        """
        r = self.replicates
        return replicated_gp(
            torch.from_numpy(r.points),
            torch.from_numpy(r.means).unsqueeze(-1),
            torch.from_numpy(r.counts).unsqueeze(-1),
            r.bounds,
            self.hp,
            self.y_mean,
            self.y_std,
            self.state.kernel,
        )

    # Posterior ----------------------------------------------------------------
    def _kernel(self, A: Tensor, B: Tensor) -> Tensor:
        kernel = self.state.kernel
        return kernel.covariance_between(self.hp, kernel.squared_distances(A, B), A, B)

    def _joint(self, X: Tensor, observation_noise: bool | Tensor) -> Posterior:
        """q > 1: the ``SingleTaskGP`` of :attr:`exact`."""
        return self.exact.posterior(X, observation_noise=observation_noise)

    def marginal(
        self, X: Tensor, observation_noise: bool | Tensor = False
    ) -> tuple[Tensor, Tensor]:
        """The q = 1 mean and variance: at the map's candidates by lookup, elsewhere
        from the cached factor (only the variances, no q x q blocks)."""
        kept = None if self.candidates is None else self.candidates.at(X.squeeze(-2))
        if kept is not None:
            mean, variance = kept[0].unsqueeze(-1), kept[1].unsqueeze(-1)
            return mean, with_observation_noise(variance, observation_noise, self.noise)
        batch, d = X.shape[:-2], X.shape[-1]
        flat = ((X - self.lower) / self.extent).reshape(-1, d)
        # One triangular solve for every point of every batch: broadcasting the
        # factor over the batch would copy it once per candidate.
        Kx = self._kernel(flat, self.train_points)  # (batch * q) x m
        mean = (Kx @ self.alpha).reshape(*batch, 1)
        V = torch.linalg.solve_triangular(self.chol, Kx.T, upper=False)  # m x (batch * q)
        noise = self.hp.noise if observation_noise is True else 0.0
        prior = self.state.kernel.prior_variance(self.hp)
        var = (prior + noise - V.pow(2).sum(0)).clamp_min(MIN_VARIANCE)
        variance = self.y_std**2 * var.reshape(*batch, 1)
        if isinstance(observation_noise, Tensor):
            variance = variance + observation_noise.squeeze(-1)
        return self.y_mean + self.y_std * mean, variance

    # New observations ---------------------------------------------------------
    def condition_on_observations(
        self, X: Tensor, Y: Tensor, noise: Tensor | None = None, **kwargs: object
    ) -> ReplicatedSingleTaskGP:
        """The posterior after also observing ``Y`` at ``X`` (as in BoTorch).

        Args:
            X: `batch_shape x n' x d` Tensor of locations (metres).
            Y: `batch_shape' x n' x 1` Tensor of measurements (raw units).
            noise: Their noise variances, shaped as ``Y``; by default one
                measurement's ``s^2`` each.
            kwargs: Passed on to BoTorch's ``condition_on_observations``.

        Returns:
            The conditioned model (batched as ``X`` and ``Y`` are).
        """
        return self.exact.condition_on_observations(X, Y, noise=noise, **kwargs)

    def fantasize(
        self,
        X: Tensor,
        sampler: MCSampler,
        observation_noise: Tensor | None = None,
        **kwargs: object,
    ) -> ReplicatedSingleTaskGP:
        """The model conditioned on sampled measurements at ``X`` (as in BoTorch).

        Args:
            X: `batch_shape x n' x d` Tensor of locations (metres).
            sampler: Draws the fantasised measurements from the posterior at ``X``.
            observation_noise: `1 x 1` or `n' x 1` Tensor of their noise
                variances; by default one measurement's ``s^2``.
            kwargs: Passed on to BoTorch's ``fantasize``.

        Returns:
            A model with batch shape `sampler.sample_shape x batch_shape`.
        """
        return self.exact.fantasize(X, sampler, observation_noise=observation_noise, **kwargs)
