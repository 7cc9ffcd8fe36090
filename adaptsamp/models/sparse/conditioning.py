"""The sparse posterior conditioned on observations it has not got: pending points, fantasies.

In the GP's units the SGPR posterior is a Bayesian linear model of the whitened
inducing values ``w`` (:mod:`adaptsamp.models.sparse.collapsed_bound`): ``f(x) ~
a_x^T w + r(x)``, ``w ~ N(m, B^{-1})``, a measurement ``y = a^T w + e``. ``n``
further observations ``Y`` at ``X`` (projections ``A``, `M x n`; noise ``D``,
diagonal) make it, exactly,

    B'^{-1} = B^{-1} - U C^{-1} U^T,   m' = m + U C^{-1} (Y - A^T m),
    U = B^{-1} A,   C = D + A^T B^{-1} A,

which is the posterior one would build from scratch with the extra rows in ``B``
(Woodbury; the map's own :meth:`SparsePosterior.add
<adaptsamp.models.sparse.collapsed_bound.SparsePosterior.add>` is its ``n = 1``
case). ``B^{-1}`` is never copied: what changes is kept as the `M x n` ``U``, the
lower Cholesky factor ``L`` of the `n x n` ``C`` and ``r = L^{-1} (Y - A^T m)``,
so a query's mean moves by ``(L^{-1} U^T a_x)^T r`` and its variance falls by
``|L^{-1} U^T a_x|^2``: O(M n) a point over the unconditioned posterior.
Conditioning again borders ``L`` with the new points' block (as the exact map's
factor is bordered by an appended point, :func:`adaptsamp.models.exact.cholesky.append`),
so it is the same as conditioning once on all the points.

Every Tensor here carries batch dimensions (a fantasy model's: the sampler's
draws, then the fantasised points' batch), broadcast as BoTorch's batched models
broadcast them.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor


@dataclass(frozen=True)
class Conditioning:
    """Observations a sparse posterior has been conditioned on (GP units but ``residual``).

    Args:
        gain: `batch x M x n` ``U = B^{-1} A`` of the observed points.
        factor: `batch x n x n` lower Cholesky factor of ``C = D + A^T B^{-1} A``.
        residual: `batch' x n` ``L^{-1} (Y - mu(X))``, raw units, ``mu`` the
            unconditioned posterior's mean (through the inducing points).
    """

    gain: Tensor
    factor: Tensor
    residual: Tensor

    @property
    def batch_shape(self) -> torch.Size:
        """The conditioned model's batch shape: the residuals' and the points'."""
        return torch.broadcast_shapes(self.residual.shape[:-1], self.gain.shape[:-2])

    @property
    def num_points(self) -> int:
        """``n``, the observations conditioned on."""
        return int(self.factor.shape[-1])

    @classmethod
    def first(cls, gain: Tensor, covariance: Tensor, innovation: Tensor) -> Conditioning:
        """The conditioning on ``n`` observations of a posterior that had none.

        Args:
            gain: `batch x M x n` ``U = B^{-1} A``.
            covariance: `batch x n x n` ``C = D + A^T B^{-1} A``.
            innovation: `batch' x n` ``Y - mu(X)`` (raw units).
        """
        factor = torch.linalg.cholesky(covariance)
        return cls(gain, factor, _solve(factor, innovation))

    def then(
        self, gain: Tensor, cross: Tensor, covariance: Tensor, innovation: Tensor
    ) -> Conditioning:
        """This conditioning with ``k`` more observations: ``L`` bordered by their block.

        Args:
            gain: `batch x M x k` ``U_2 = B^{-1} A_2`` of the new points.
            cross: `batch x n x k` ``U^T A_2`` (their ``C`` block with the points held).
            covariance: `batch x k x k` ``D_2 + A_2^T B^{-1} A_2``.
            innovation: `batch' x k` ``Y_2 - mu(X_2)``, ``mu`` unconditioned.
        """
        batch = torch.broadcast_shapes(self.factor.shape[:-2], cross.shape[:-2])
        n, k = self.num_points, covariance.shape[-1]
        L11 = self.factor.expand(*batch, n, n)
        W = torch.linalg.solve_triangular(L11, cross.expand(*batch, n, k), upper=False)
        L22 = torch.linalg.cholesky(covariance - W.transpose(-1, -2) @ W)
        L22 = L22.expand(*batch, k, k)
        top = torch.cat([L11, torch.zeros(*batch, n, k, dtype=L11.dtype)], dim=-1)
        bottom = torch.cat([W.transpose(-1, -2), L22], dim=-1)
        rbatch = torch.broadcast_shapes(self.residual.shape[:-1], innovation.shape[:-1], batch)
        r1 = self.residual.expand(*rbatch, n)
        shift = (W.transpose(-1, -2) @ r1.unsqueeze(-1)).squeeze(-1)
        r2 = _solve(L22, innovation.expand(*rbatch, k) - shift)
        gbatch = torch.broadcast_shapes(self.gain.shape[:-2], gain.shape[:-2])
        M = gain.shape[-2]
        gains = torch.cat([self.gain.expand(*gbatch, M, n), gain.expand(*gbatch, M, k)], -1)
        return Conditioning(gains, torch.cat([top, bottom], dim=-2), torch.cat([r1, r2], -1))

    def whitened(self, cross: Tensor) -> Tensor:
        """`batch x n x q` ``L^{-1} U^T a`` of `batch x n x q` ``cross = U^T a`` of q points."""
        batch = torch.broadcast_shapes(self.factor.shape[:-2], cross.shape[:-2])
        n = self.num_points
        return torch.linalg.solve_triangular(
            self.factor.expand(*batch, n, n), cross.expand(*batch, *cross.shape[-2:]), upper=False
        )

    def mean_shift(self, whitened: Tensor) -> Tensor:
        """`batch x q` change of the mean (raw units) from :meth:`whitened` cross terms."""
        return (whitened * self.residual.unsqueeze(-1)).sum(-2)


def _solve(L: Tensor, b: Tensor) -> Tensor:
    """`batch x n` ``L^{-1} b`` for `batch x n x n` ``L`` and `batch' x n` ``b``, broadcast."""
    batch = torch.broadcast_shapes(L.shape[:-2], b.shape[:-1])
    n = L.shape[-1]
    x = torch.linalg.solve_triangular(
        L.expand(*batch, n, n), b.expand(*batch, n).unsqueeze(-1), upper=False
    )
    return x.squeeze(-1)
