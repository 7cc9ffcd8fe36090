"""A BoTorch ``Model`` over the fast path's posterior, for acquisition functions."""

from __future__ import annotations

from typing import Any

import torch
from botorch.models.model import Model
from botorch.posteriors.gpytorch import GPyTorchPosterior
from gpytorch.distributions import MultivariateNormal
from linear_operator.operators import DenseLinearOperator, DiagLinearOperator, LinearOperator
from torch import Tensor

from adaptsamp.models.exact import MIN_VARIANCE, PosteriorState


class ReplicatedGP(Model):
    """The posterior of the map's GP at fixed hyperparameters, as a BoTorch model.

    It is the same posterior as a :func:`~adaptsamp.models.gp.build_gp` model
    trained on every replicated measurement (held to it to 1e-6 in the tests),
    built from the distinct points only, so BoTorch acquisition functions and
    ``optimize_acqf_discrete`` run on it unchanged.

    Args:
        state: Cholesky factor, weights and standardisation of the posterior.
        train_points: `m x d` Tensor of normalised distinct training points.
        lower: `d` Tensor, lower corner of the normalising cube.
        extent: Side of the normalising cube.
    """

    _num_outputs = 1
    train_points: Tensor
    chol: Tensor
    alpha: Tensor
    lower: Tensor

    def __init__(
        self, state: PosteriorState, train_points: Tensor, lower: Tensor, extent: float
    ) -> None:
        super().__init__()
        dt = torch.float64
        self.register_buffer("train_points", train_points.to(dt))
        self.register_buffer("chol", torch.as_tensor(state.chol, dtype=dt))
        self.register_buffer("alpha", torch.as_tensor(state.alpha, dtype=dt))
        self.register_buffer("lower", lower.to(dt))
        self.extent = float(extent)
        self.hp = state.hp
        self.y_mean = state.y_mean
        self.y_std = state.y_std

    @property
    def num_outputs(self) -> int:
        """One output: the field."""
        return 1

    def _kernel(self, A: Tensor, B: Tensor) -> Tensor:
        sq = (
            torch.cdist(A, B, compute_mode="donot_use_mm_for_euclid_dist").pow(2)
            if A.dim() == 2
            else (A.unsqueeze(-2) - B.unsqueeze(-3)).pow(2).sum(-1)
        )
        return self.hp.outputscale * torch.exp(-0.5 / self.hp.lengthscale**2 * sq)

    def posterior(
        self,
        X: Tensor,
        output_indices: list[int] | None = None,
        observation_noise: bool | Tensor = False,
        posterior_transform: Any = None,
        **kwargs: Any,
    ) -> GPyTorchPosterior:
        """Joint posterior of ``f`` at `batch_shape x q x d` points ``X`` (raw units).

        Returns:
            A ``GPyTorchPosterior`` with `batch_shape x q x 1` mean.
        """
        Xn = (X - self.lower) / self.extent
        batch, (q, d) = X.shape[:-2], X.shape[-2:]
        flat = Xn.reshape(-1, d)
        # One triangular solve for every point of every batch: broadcasting the
        # factor over the batch would copy it once per candidate.
        Kx = self._kernel(flat, self.train_points)  # (batch * q) x m
        mean = (Kx @ self.alpha).reshape(*batch, q)
        V = torch.linalg.solve_triangular(self.chol, Kx.T, upper=False)  # m x (batch * q)
        noise = self.hp.noise if observation_noise is True else 0.0
        if q == 1:
            # The analytic acquisitions' case: only the variances, no q x q blocks.
            var = (self.hp.outputscale + noise - V.pow(2).sum(0)).clamp_min(MIN_VARIANCE)
            covariance: LinearOperator = DiagLinearOperator(self.y_std**2 * var.reshape(*batch, 1))
        else:
            V = V.T.reshape(*batch, q, -1)
            cov = self._kernel(Xn, Xn) - V @ V.transpose(-1, -2)
            cov = cov + (noise + 1e-12) * torch.eye(q, dtype=X.dtype)
            diag = torch.diagonal(cov, dim1=-2, dim2=-1)
            cov = cov + torch.diag_embed(diag.clamp_min(MIN_VARIANCE) - diag)
            # Lazy, so torch's MultivariateNormal does not factorise every batch now.
            covariance = DenseLinearOperator(self.y_std**2 * cov)
        mvn = MultivariateNormal(self.y_mean + self.y_std * mean, covariance)
        posterior = GPyTorchPosterior(mvn)
        if posterior_transform is not None:
            return posterior_transform(posterior)
        return posterior
