"""The sparse backend's posterior as a BoTorch ``Model``, for acquisition functions."""

from __future__ import annotations

import torch
from botorch.posteriors.gpytorch import GPyTorchPosterior
from gpytorch.distributions import MultivariateNormal
from torch import Tensor

from adaptsamp.models.candidates import CandidatePosterior
from adaptsamp.models.exact.likelihood import MIN_VARIANCE
from adaptsamp.models.map_model import MapModel, with_observation_noise
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.sparse.collapsed_bound import SparsePosterior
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
    as given (:class:`~adaptsamp.models.map_model.MapModel`). It does not
    condition on new observations (``fantasize``): the acquisitions that need
    it want an exact model (the ``fast`` backend).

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
        scale = self.lattice.kernel.prior_variance(hp) ** 0.5
        A = self.lattice.project(self.factors, hp, scale, AxisIndex.each(flat)).dense()  # M x n
        return A.reshape(A.shape[0], *Xn.shape[:-1]).movedim(0, -2)

    def marginal(
        self, X: Tensor, observation_noise: bool | Tensor = False
    ) -> tuple[Tensor, Tensor]:
        """The q = 1 mean and variance: at the map's candidates by lookup, elsewhere
        from the points' projections onto the lattice."""
        batch, d = X.shape[:-2], X.shape[-1]
        kept = None if self.candidates is None else self.candidates.at(X.squeeze(-2))
        if kept is not None:
            mean, variance = kept[0].unsqueeze(-1), kept[1].unsqueeze(-1)
        else:
            flat = ((X - self.lower) / self.extent).reshape(-1, d)
            A = self._projections(flat.unsqueeze(0))[0]  # M x n
            mean = (self.y_mean + self.weights @ A).reshape(*batch, 1)
            explained = (A * (self.b_inverse @ A)).sum(0) - A.pow(2).sum(0)
            var = (self.lattice.kernel.prior_variance(self.hp) + explained).clamp_min(MIN_VARIANCE)
            variance = self.y_std**2 * var.reshape(*batch, 1)
        return mean, with_observation_noise(variance, observation_noise, self.noise)

    def _joint(self, X: Tensor, observation_noise: bool | Tensor) -> GPyTorchPosterior:
        Xn = (X - self.lower) / self.extent
        A = self._projections(Xn)  # batch x M x q
        sq = self.lattice.kernel.squared_distances(Xn, Xn)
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
        return GPyTorchPosterior(MultivariateNormal(mean, cov))
