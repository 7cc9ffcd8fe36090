"""The sparse backend's posterior as a BoTorch ``Model``, for acquisition functions."""

from __future__ import annotations

import copy
from typing import Any

import torch
from botorch.posteriors.gpytorch import GPyTorchPosterior
from botorch.sampling.base import MCSampler
from gpytorch.distributions import MultivariateNormal
from linear_operator.operators import DenseLinearOperator, LinearOperator, MatmulLinearOperator
from torch import Tensor

from adaptsamp.models.candidates import CandidatePosterior
from adaptsamp.models.exact.likelihood import MIN_VARIANCE
from adaptsamp.models.map_model import MapModel, with_observation_noise
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.sparse.collapsed_bound import SparsePosterior
from adaptsamp.models.sparse.conditioning import Conditioning
from adaptsamp.models.sparse.lattice import AxisIndex
from adaptsamp.workspace import DTYPE


class SparseGP(MapModel):
    """The SGPR posterior of
    :class:`~adaptsamp.models.sparse.collapsed_bound.SparsePosterior` at fixed hyperparameters,
    in the field's units.

    ``posterior`` answers any `batch_shape x q x d` points: q = 1 queries at
    the map's candidates by lookup in the posterior the map keeps, other q = 1
    queries from their projections onto the inducing lattice (O(M^2) each),
    and q > 1 with the joint covariance ``K_xx - Q_xx + A_x^T B^{-1} A_x``.
    Observation noise is one measurement's ``s^2`` (``True``) or a Tensor added
    as given (:class:`~adaptsamp.models.map_model.MapModel`).

    ``condition_on_observations`` and ``fantasize`` give the posterior with
    further observations, exactly as the map would hold it had it measured
    them (:mod:`adaptsamp.models.sparse.conditioning`: a low-rank change of
    ``B^{-1}``, which stays shared): the kriging believer of the team's pending
    points, BoTorch's fantasies. A conditioned model is batched as BoTorch's
    are (`sample_shape x batch_shape` for ``fantasize``); at the map's
    candidates it changes the posterior the map keeps by the same terms.

    Args:
        posterior: The SGPR posterior (GP units), its inducing lattice included.
        lower: `d` Tensor, lower corner of the normalising cube.
        extent: Side of the normalising cube.
        y_mean: The standardisation mean (raw units).
        y_std: The standardisation std (raw units).
        candidates: The map's posterior on its candidates (None: computed here).
    """

    b_inverse: Tensor
    weights: Tensor
    lower: Tensor

    def __init__(
        self,
        posterior: SparsePosterior,
        lower: Tensor,
        extent: float,
        y_mean: float,
        y_std: float,
        candidates: CandidatePosterior | None = None,
    ) -> None:
        super().__init__()
        self.lattice, self.factors = posterior.lattice, posterior.factors
        self.register_buffer("b_inverse", torch.from_numpy(posterior.b_inverse))
        self.register_buffer("weights", torch.from_numpy(posterior.weights(y_mean)))
        self.register_buffer("lower", lower.to(DTYPE))
        self._hp = posterior.hp
        self.extent = float(extent)
        self.y_mean, self._y_std = float(y_mean), float(y_std)
        self.candidates = candidates
        #: Observations beyond the map's (None: the map's posterior itself).
        self.conditioning: Conditioning | None = None

    @property
    def hp(self) -> Hyperparameters:
        """The hyperparameters (GP units)."""
        return self._hp

    @property
    def y_std(self) -> float:
        """The standardisation std (raw units)."""
        return self._y_std

    def _projections(self, Xn: Tensor) -> Tensor:
        """`batch x M x n` ``a = L_m^{-1} k_m(x)`` of `batch x n x d` normalised points."""
        flat = Xn.reshape(-1, Xn.shape[-1])
        hp = self.hp
        A = self.lattice.project(
            self.factors, hp.lengthscale, hp.outputscale**0.5, AxisIndex.each(flat)
        ).dense()  # M x (batch n)
        return A.reshape(A.shape[0], *Xn.shape[:-1]).movedim(0, -2)

    def _latent(self, X: Tensor) -> tuple[Tensor, Tensor]:
        """The unconditioned q = 1 mean and latent variance at `batch x 1 x d` ``X``."""
        batch, d = X.shape[:-2], X.shape[-1]
        kept = None if self.candidates is None else self.candidates.at(X.squeeze(-2))
        if kept is not None:
            return kept[0].unsqueeze(-1), kept[1].unsqueeze(-1)
        flat = ((X - self.lower) / self.extent).reshape(-1, d)
        A = self._projections(flat.unsqueeze(0))[0]  # M x n
        mean = (self.y_mean + self.weights @ A).reshape(*batch, 1)
        explained = (A * (self.b_inverse @ A)).sum(0) - A.pow(2).sum(0)
        var = (self.hp.outputscale + explained).clamp_min(MIN_VARIANCE)
        return mean, self.y_std**2 * var.reshape(*batch, 1)

    def marginal(
        self, X: Tensor, observation_noise: bool | Tensor = False
    ) -> tuple[Tensor, Tensor]:
        """The q = 1 mean and variance: at the map's candidates by lookup, elsewhere
        from the points' projections onto the lattice (and the conditioning's terms)."""
        mean, variance = self._latent(X)
        if self.conditioning is not None:
            W = self.conditioning.whitened(self._cross(X))  # batch x n x 1
            mean = mean + self.conditioning.mean_shift(W)
            floor = self.y_std**2 * MIN_VARIANCE
            variance = (variance - self.y_std**2 * W.pow(2).sum(-2)).clamp_min(floor)
            shape = torch.broadcast_shapes(mean.shape, variance.shape)
            mean, variance = mean.expand(shape), variance.expand(shape)
        return mean, with_observation_noise(variance, observation_noise, self.noise)

    def _joint(self, X: Tensor, observation_noise: bool | Tensor) -> GPyTorchPosterior:
        Xn = (X - self.lower) / self.extent
        A = self._projections(Xn)  # batch x M x q
        sq = torch.cdist(Xn, Xn, compute_mode="donot_use_mm_for_euclid_dist").pow(2)
        At = A.transpose(-1, -2)
        cov = self.lattice.kernel.covariance(self.hp, sq) - At @ A + At @ (self.b_inverse @ A)
        cov = self.y_std**2 * (0.5 * (cov + cov.transpose(-1, -2)))
        q = X.shape[-2]
        eye = torch.eye(q, dtype=DTYPE)
        cov = cov + self.y_std**2 * MIN_VARIANCE * eye
        if observation_noise is True:
            cov = cov + self.noise * eye
        elif isinstance(observation_noise, Tensor):
            cov = cov + torch.diag_embed(observation_noise.squeeze(-1))
        mean = self.y_mean + (self.weights.unsqueeze(-2) @ A).squeeze(-2)
        if self.conditioning is None:
            return GPyTorchPosterior(MultivariateNormal(mean, cov))
        # The low-rank term stays lazy: a fantasy model's batch of q x q blocks would
        # otherwise be formed in full where only their diagonals are read (qNIPV).
        W = self.conditioning.whitened(self.conditioning.gain.transpose(-1, -2) @ A)
        mean = mean + self.conditioning.mean_shift(W)
        batch = torch.broadcast_shapes(mean.shape[:-1], W.shape[:-2], cov.shape[:-2])
        scaled = self.y_std * W
        low_rank = MatmulLinearOperator(-scaled.transpose(-1, -2), scaled)
        joint: LinearOperator = DenseLinearOperator(cov).expand(*batch, q, q) + low_rank.expand(
            *batch, q, q
        )
        return GPyTorchPosterior(MultivariateNormal(mean.expand(*batch, q), joint))

    # New observations ---------------------------------------------------------
    @property
    def batch_shape(self) -> torch.Size:
        """Empty, or the batch of the observations it is conditioned on."""
        if self.conditioning is None:
            return torch.Size([])
        return self.conditioning.batch_shape

    def _cross(self, X: Tensor) -> Tensor:
        """`batch x n x q` ``U^T a`` of `batch x q x d` points ``X`` (metres)."""
        assert self.conditioning is not None
        gain = self.conditioning.gain  # batch x M x n
        Xn = (X - self.lower) / self.extent
        if gain.dim() == 2:
            # One set of observed points (the pending ones): contract each of their
            # columns with the points' factored projections, O(n (M cx + ny c)).
            flat = Xn.reshape(-1, Xn.shape[-1])
            hp = self.hp
            index = AxisIndex.of(flat)
            proj = self.lattice.project(self.factors, hp.lengthscale, hp.outputscale**0.5, index)
            cols = [proj.contract(gain[:, j]) for j in range(gain.shape[-1])]
            return torch.stack(cols).reshape(gain.shape[-1], *Xn.shape[:-1]).movedim(0, -2)
        return gain.transpose(-1, -2) @ self._projections(Xn)

    def condition_on_observations(
        self, X: Tensor, Y: Tensor, noise: Tensor | None = None, **kwargs: Any
    ) -> SparseGP:
        """The posterior after also observing ``Y`` at ``X`` (as in BoTorch).

        Exactly the sparse posterior built from scratch with these observations
        among its own (at the same hyperparameters and standardisation).

        Args:
            X: `batch_shape x n' x d` Tensor of locations (metres).
            Y: `batch_shape' x n' x 1` Tensor of measurements (raw units).
            noise: Their noise variances (raw units^2), shaped as ``Y``; by default
                one measurement's ``s^2`` each.
            kwargs: Ignored (BoTorch's signature).

        Returns:
            A new model (this one is unchanged), batched as ``X``, ``Y`` and
            ``noise`` broadcast together (with the batch this model had).

        Raises:
            ValueError: If ``Y`` or ``noise`` is not `... x n' x 1`.
        """
        n = X.shape[-2]
        for name, value in (("Y", Y), ("noise", noise)):
            if value is not None and value.shape[-2:] != (n, 1):
                raise ValueError(
                    f"{name} must be a `batch_shape x {n} x 1` Tensor for {n} points, "
                    f"got shape {list(value.shape)}"
                )
        A = self._projections((X - self.lower) / self.extent)  # batch x M x n'
        gain = self.b_inverse @ A
        if noise is None:
            D = torch.full((n,), self.hp.noise, dtype=DTYPE).diag_embed()
        else:
            D = (noise.squeeze(-1) / self.y_std**2).to(DTYPE).diag_embed()
        covariance = D + A.transpose(-1, -2) @ gain
        innovation = Y.squeeze(-1).to(DTYPE) - (
            self.y_mean + (self.weights.unsqueeze(-2) @ A).squeeze(-2)
        )
        if self.conditioning is None:
            conditioning = Conditioning.first(gain, covariance, innovation)
        else:
            cross = self.conditioning.gain.transpose(-1, -2) @ A
            conditioning = self.conditioning.then(gain, cross, covariance, innovation)
        new = copy.copy(self)
        new.conditioning = conditioning
        return new

    def fantasize(
        self,
        X: Tensor,
        sampler: MCSampler,
        observation_noise: Tensor | None = None,
        **kwargs: Any,
    ) -> SparseGP:
        """The model conditioned on measurements at ``X`` drawn from its posterior (as in
        BoTorch).

        Args:
            X: `batch_shape x n' x d` Tensor of locations (metres).
            sampler: Draws the fantasised measurements from the posterior at ``X``
                (its noise included).
            observation_noise: `1 x 1` or `n' x 1` Tensor of their noise variances
                (raw units^2); by default one measurement's ``s^2``.
            kwargs: Ignored (BoTorch's signature).

        Returns:
            A model with batch shape `sampler.sample_shape x batch_shape`.
        """
        noise: bool | Tensor = True if observation_noise is None else observation_noise
        with torch.no_grad():
            Y = sampler(self.posterior(X, observation_noise=noise))
        given = None
        if observation_noise is not None:
            given = observation_noise.expand(Y.shape[1:])
        return self.condition_on_observations(X, Y, noise=given)
