"""What the maps' BoTorch models share: one output, no batch, the posterior's checks."""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Sequence
from typing import Any

import torch
from botorch.models.model import Model
from botorch.posteriors.gpytorch import GPyTorchPosterior
from botorch.posteriors.posterior import Posterior
from gpytorch.distributions import MultivariateNormal
from linear_operator.operators import DiagLinearOperator
from torch import Tensor

from adaptsamp.models.priors import Hyperparameters


def check_output_indices(idcs: Sequence[int]) -> None:
    """Refuse output indices other than ``[0]`` (a map has one output).

    Raises:
        ValueError: Naming the indices.
    """
    if list(idcs) != [0]:
        raise ValueError(f"the map has one output (index 0), got output indices {list(idcs)}")


def with_observation_noise(
    variance: Tensor, observation_noise: bool | Tensor, noise: Tensor | float
) -> Tensor:
    """`batch_shape x q` variances of ``f`` plus what ``observation_noise`` asks for: one
    measurement's ``noise`` (True), the `batch_shape x q x 1` Tensor's own values, or
    nothing (False)."""
    if observation_noise is True:
        return variance + noise
    if isinstance(observation_noise, Tensor):
        return variance + observation_noise.squeeze(-1)
    return variance


def noise_tensor_shape(observation_noise: bool | Tensor) -> None:
    """Refuse an observation-noise Tensor whose last dimension is not 1.

    Raises:
        ValueError: Naming its shape.
    """
    if isinstance(observation_noise, Tensor) and observation_noise.shape[-1:] != (1,):
        raise ValueError(
            "observation_noise must be a `batch_shape x q x 1` Tensor, got shape "
            f"{list(observation_noise.shape)}"
        )


class MapModel(Model):
    """A map's posterior at fixed hyperparameters as a BoTorch ``Model`` of the field.

    One output (the field, raw units), not batched (``batch_shape`` is empty;
    inputs may carry any batch shape). :meth:`posterior` checks the output
    indices and the observation-noise Tensor, answers q = 1 queries (what
    analytic acquisitions ask at every sample) from :meth:`marginal` and
    every other with :meth:`_joint`, and applies the posterior transform last.
    :meth:`marginal` is its side of the acquisitions' contract
    (:class:`~adaptsamp.models.marginals.Marginals`): they ask it directly,
    without the distribution objects. Observation noise means one new
    measurement's (:attr:`noise`).

    A subclass gives :attr:`hp`, :attr:`y_std`, :meth:`marginal` and :meth:`_joint`.
    """

    _num_outputs = 1

    @property
    @abstractmethod
    def hp(self) -> Hyperparameters:
        """The hyperparameters (GP units)."""

    @property
    @abstractmethod
    def y_std(self) -> float:
        """The standardisation std (raw units)."""

    @property
    def noise(self) -> float:
        """Noise variance of one measurement, raw units^2."""
        return self.y_std**2 * self.hp.noise

    @property
    def num_outputs(self) -> int:
        """One output: the field."""
        return 1

    @property
    def batch_shape(self) -> torch.Size:
        """Empty: one model (inputs may still carry batch dimensions)."""
        return torch.Size([])

    def subset_output(self, idcs: list[int]) -> MapModel:
        """The model itself for ``[0]``, its only output."""
        check_output_indices(idcs)
        return self

    def posterior(
        self,
        X: Tensor,
        output_indices: list[int] | None = None,
        observation_noise: bool | Tensor = False,
        posterior_transform: Any = None,
        **kwargs: Any,
    ) -> Posterior:
        """Posterior of ``f`` (raw units) at `batch_shape x q x d` points ``X`` (metres).

        Args:
            X: Points in metres.
            output_indices: None or ``[0]``.
            observation_noise: False (latent ``f``), True (plus one
                measurement's noise ``s^2``) or a `batch_shape x q x 1` Tensor of
                noise variances to add (raw units^2).
            posterior_transform: A BoTorch ``PosteriorTransform``, applied last.
            kwargs: Ignored (BoTorch's signature).

        Returns:
            A ``GPyTorchPosterior`` with `batch_shape x q x 1` mean (or what
            ``posterior_transform`` makes of it).

        Raises:
            ValueError: For an output index other than 0, or a noise Tensor
                whose last dimension is not 1.
        """
        if output_indices is not None:
            check_output_indices(output_indices)
        noise_tensor_shape(observation_noise)
        if X.shape[-2] == 1:
            mean, variance = self.marginal(X, observation_noise)
            mvn = MultivariateNormal(mean, DiagLinearOperator(variance))
            posterior: Posterior = GPyTorchPosterior(mvn)
        else:
            posterior = self._joint(X, observation_noise)
        if posterior_transform is not None:
            return posterior_transform(posterior=posterior, X=X)
        return posterior

    @abstractmethod
    def marginal(
        self, X: Tensor, observation_noise: bool | Tensor = False
    ) -> tuple[Tensor, Tensor]:
        """The mean and variance :meth:`posterior` holds at `batch_shape x 1 x d` points
        ``X`` (q = 1), without its distribution objects.

        Args:
            X: Points in metres.
            observation_noise: As in :meth:`posterior`.

        Returns:
            `batch_shape x 1` mean and `batch_shape x 1` variance (raw units).
        """

    @abstractmethod
    def _joint(self, X: Tensor, observation_noise: bool | Tensor) -> Posterior:
        """The joint posterior at `batch_shape x q x d` points, q > 1."""
