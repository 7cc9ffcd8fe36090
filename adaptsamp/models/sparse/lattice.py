"""The sparse map's inducing lattice: covariances on a product grid, as products of its axes.

A kernel that is a product over coordinates (a
:class:`~adaptsamp.models.kernels.MapKernel` that is ``separable``: the squared
exponential) factorises as ``k(p, q) = sigma_f^2 r_x(p_x, q_x) r_y(p_y, q_y)``, each
``r`` the kernel's :meth:`~adaptsamp.models.kernels.MapKernel.axis_factor`, so on a
lattice ``Z = ys x xs`` (``ny x nx`` points, ``y`` outer) the inducing points'
covariance is a Kronecker product,
``K_mm = sigma_f^2 (R_y (x) R_x)``, and so is its Cholesky factor, ``L_m =
sigma_f (L_y (x) L_x)``. The projection of a point onto the lattice, ``a =
L_m^{-1} k_m(p)``, is then ``sigma_f (q_y (x) q_x)`` with ``q_x = L_x^{-1}
r_x(xs, p_x)``: two triangular solves of the axes' sizes instead of one of
``M``. Points that share a coordinate share its ``q``; a candidate grid of
``cx x cy`` points needs ``nx x cx`` and ``ny x cy`` numbers, not ``M x c``.

What the sparse GP needs of many points' projections is computed from these
factors (:class:`Projections`): each point's ``a^T v`` for an `M` vector ``v``
(O(M cx + ny c)), ``sum_k w_k a_k`` (O(M k)), ``sum_k w_k a_k a_k^T`` (O(M^2 u_y)
with ``u_y`` distinct ``y`` among the points) and each point's ``a^T C a`` for
an `M x M` ``C`` (O(M^2 cx + ny^2 c)). Each of them falls back to the cost of
the dense products (O(M k), O(M^2 k)) when the points share no coordinates.

Jitter goes on each axis, ``(R_y + eps I) (x) (R_x + eps I)``, which keeps the
product structure (a dense ``K_mm + eps I`` would not).

Written in torch so that the sparse GP's bound differentiates through it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor

from adaptsamp.models.kernels import SE, MapKernel
from adaptsamp.workspace import DTYPE

Array = NDArray[np.float64]

#: Added to each axis' correlation matrix's diagonal.
JITTER = 1e-6
#: The most points whose ``a^T C a`` are computed in one block (memory `ny^2 x` this).
QUADRATIC_BLOCK = 2048
#: How many times the points their distinct coordinates' grid may hold for a contraction
#: over the whole grid (a candidate grid: once).
GRID_EXCESS = 4


def _lattice_axis(low: float, high: float, count: int) -> Array:
    """``count`` points from ``low`` to ``high`` inclusive (the middle for one)."""
    if count == 1:
        return np.array([(low + high) / 2])
    return np.linspace(low, high, count)


def lattice_shape(bounds: Array, count: int) -> tuple[int, int]:
    """``(nx, ny)`` of a lattice of about ``count`` points in near-square cells.

    ``nx / ny`` follows the workspace's sides, ``nx * ny`` as close to ``count``
    as that allows.

    Args:
        bounds: `2 x 2` array ``[[x_lo, y_lo], [x_hi, y_hi]]``.
        count: The number of points asked for.
    """
    width, height = bounds[1] - bounds[0]
    nx = max(1, round(math.sqrt(count * width / height)))
    return nx, max(1, round(count / nx))


def _cholesky(A: Tensor) -> Tensor:
    L, info = torch.linalg.cholesky_ex(A)
    if int(info) != 0:
        raise np.linalg.LinAlgError(f"matrix is not positive definite (info={int(info)})")
    return L


@dataclass(frozen=True)
class AxisIndex:
    """Where `k` points sit among their distinct coordinates.

    Args:
        xs: `u_x` distinct ``x`` (sorted).
        ix: `k` index of each point's ``x`` in ``xs``.
        ys: `u_y` distinct ``y``.
        iy: `k` index of each point's ``y`` in ``ys``.
    """

    xs: Tensor
    ix: Tensor
    ys: Tensor
    iy: Tensor

    @classmethod
    def of(cls, points: Array | Tensor) -> AxisIndex:
        """The index of `k x 2` ``points``."""
        p = torch.as_tensor(np.asarray(points, dtype=np.float64))
        xs, ix = torch.unique(p[:, 0], return_inverse=True)
        ys, iy = torch.unique(p[:, 1], return_inverse=True)
        return cls(xs, ix, ys, iy)

    @classmethod
    def each(cls, points: Tensor) -> AxisIndex:
        """`k x 2` ``points`` each with coordinates of its own (differentiable in them)."""
        k = torch.arange(points.shape[0])
        return cls(points[:, 0], k, points[:, 1], k)

    def __len__(self) -> int:
        return int(self.ix.shape[0])


@dataclass(frozen=True)
class Lattice:
    """An ``ny x nx`` lattice of inducing points (``y`` outer, ``x`` inner), in GP units.

    Args:
        xs: `nx` coordinates along ``x``.
        ys: `ny` coordinates along ``y``.
        kernel: The GP's kernel, a product over axes.

    Raises:
        ValueError: If the kernel is not a product over axes.
    """

    xs: Tensor
    ys: Tensor
    kernel: MapKernel = field(default=SE)

    def __post_init__(self) -> None:
        if not self.kernel.separable:
            raise ValueError(
                f"the lattice needs a kernel that is a product over axes: {self.kernel}"
            )

    def _correlation(self, a: Tensor, b: Tensor, lengthscale: Tensor | float) -> Tensor:
        """`len(a) x len(b)` correlations of two coordinate vectors along one axis."""
        return self.kernel.axis_factor(a, b, lengthscale)

    @classmethod
    def over(cls, bounds: Array, count: int, kernel: MapKernel = SE) -> Lattice:
        """About ``count`` points on a lattice over ``bounds``, its edges included.

        Its outer rows and columns lie on the boundary: there the part of the
        prior the inducing points cannot represent (``k(x, x) - Q(x, x)``,
        which no measurement reduces) would otherwise be largest. A lattice of
        cell centres leaves the boundary half a cell from the nearest point
        and, on ``configs/large.yaml``, twenty times the residual variance of
        this lattice, enough for a variance-seeking robot to come back to the
        same corner again and again.

        Args:
            bounds: `2 x 2` array ``[[x_lo, y_lo], [x_hi, y_hi]]``.
            count: The number of points asked for.
            kernel: The GP's kernel, a product over axes.
        """
        nx, ny = lattice_shape(bounds, count)
        xs = _lattice_axis(bounds[0, 0], bounds[1, 0], nx)
        ys = _lattice_axis(bounds[0, 1], bounds[1, 1], ny)
        return cls(torch.from_numpy(xs), torch.from_numpy(ys), kernel)

    @classmethod
    def spaced(cls, bounds: Array, spacing: float, most: int, kernel: MapKernel = SE) -> Lattice:
        """A lattice over ``bounds`` whose points are at most ``spacing`` apart along each axis,
        edges included, or :meth:`over` of ``most`` points where that would take more.

        Args:
            bounds: `2 x 2` array ``[[x_lo, y_lo], [x_hi, y_hi]]``.
            spacing: The largest gap between neighbours along an axis.
            most: The most points it may have.
            kernel: The GP's kernel, a product over axes.
        """
        width, height = bounds[1] - bounds[0]
        nx, ny = (max(2, math.ceil(side / spacing - 1e-9) + 1) for side in (width, height))
        if nx * ny > most:
            return cls.over(bounds, most, kernel)
        xs = _lattice_axis(bounds[0, 0], bounds[1, 0], nx)
        ys = _lattice_axis(bounds[0, 1], bounds[1, 1], ny)
        return cls(torch.from_numpy(xs), torch.from_numpy(ys), kernel)

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return int(self.ys.shape[0]), int(self.xs.shape[0])

    @property
    def size(self) -> int:
        """``M``, its points."""
        return int(self.xs.shape[0] * self.ys.shape[0])

    def points(self) -> Tensor:
        """`M x 2` Tensor of its points, row-major (``y`` outer, ``x`` inner)."""
        gy, gx = torch.meshgrid(self.ys, self.xs, indexing="ij")
        return torch.stack([gx.reshape(-1), gy.reshape(-1)], dim=-1)

    def factors(self, lengthscale: Tensor | float, jitter: float = JITTER) -> tuple[Tensor, Tensor]:
        """``(L_x, L_y)``: lower Cholesky factors of the axes' correlations, jitter included.

        Raises:
            numpy.linalg.LinAlgError: If an axis' matrix is not positive definite.
        """
        out = []
        for axis in (self.xs, self.ys):
            eye = torch.eye(axis.shape[0], dtype=DTYPE)
            out.append(_cholesky(self._correlation(axis, axis, lengthscale) + jitter * eye))
        return out[0], out[1]

    def project(
        self,
        factors: tuple[Tensor, Tensor],
        lengthscale: Tensor | float,
        scale: Tensor | float,
        index: AxisIndex,
    ) -> Projections:
        """The projections ``a = L_m^{-1} k_m(p)`` of the points of ``index``.

        Args:
            factors: ``(L_x, L_y)`` of :meth:`factors` at ``lengthscale``.
            lengthscale: The kernel's lengthscale (GP units).
            scale: ``sigma_f``, the square root of the signal variance.
            index: The points, by their distinct coordinates.
        """
        Lx, Ly = factors
        qx = torch.linalg.solve_triangular(
            Lx, self._correlation(self.xs, index.xs, lengthscale), upper=False
        )
        qy = torch.linalg.solve_triangular(
            Ly, self._correlation(self.ys, index.ys, lengthscale), upper=False
        )
        return Projections(qx, qy, scale, index)


@dataclass(frozen=True)
class Projections:
    """The projections ``a_k = sigma_f (q_y[:, iy_k] (x) q_x[:, ix_k])`` of `k` points.

    Args:
        qx: `nx x u_x` ``L_x^{-1} r_x`` of the distinct ``x``.
        qy: `ny x u_y` ``L_y^{-1} r_y`` of the distinct ``y``.
        scale: ``sigma_f``.
        index: Which distinct coordinates each point has.
    """

    qx: Tensor
    qy: Tensor
    scale: Tensor | float
    index: AxisIndex

    def dense(self) -> Tensor:
        """`M x k` Tensor of the projections (what the other methods avoid forming)."""
        qx, qy = self.qx[:, self.index.ix], self.qy[:, self.index.iy]
        M = qx.shape[0] * qy.shape[0]
        return self.scale * (qy[:, None, :] * qx[None, :, :]).reshape(M, -1)

    def sqnorms(self) -> Tensor:
        """`k` ``a_k^T a_k`` (``Q(p, p)``)."""
        nx2, ny2 = (self.qx**2).sum(0), (self.qy**2).sum(0)
        return self.scale**2 * ny2[self.index.iy] * nx2[self.index.ix]

    def contract(self, v: Tensor) -> Tensor:
        """`k` ``a_k^T v`` for an `M` Tensor ``v``.

        On the grid of the points' distinct coordinates (``u_y x u_x``, when it
        is at most :data:`GRID_EXCESS` times the points) ``q_y^T V q_x`` is
        formed and picked from; otherwise each point's ``q_y`` closes ``V q_x``.
        """
        ny, nx = self.qy.shape[0], self.qx.shape[0]
        V = v.reshape(ny, nx) @ self.qx  # ny x u_x
        ix, iy = self.index.ix, self.index.iy
        if self.qx.shape[1] * self.qy.shape[1] <= GRID_EXCESS * len(self.index):
            return self.scale * (self.qy.T @ V)[iy, ix]
        return self.scale * (self.qy[:, iy] * V[:, ix]).sum(0)

    def weighted_sum(self, w: Tensor) -> Tensor:
        """`M` ``sum_k w_k a_k`` for `k` weights ``w``."""
        qx, qy = self.qx[:, self.index.ix], self.qy[:, self.index.iy]
        return self.scale * ((qy * w) @ qx.T).reshape(-1)

    def gram(self, w: Tensor) -> Tensor:
        """`M x M` ``sum_k w_k a_k a_k^T`` for `k` weights ``w``.

        The points are grouped by their ``y``: ``sum_u (q_y,u q_y,u^T) (x) G_u``
        with ``G_u = sum_{k: y_k = u} w_k q_x,k q_x,k^T``, one `ny^2 x u_y` by
        `u_y x nx^2` product.
        """
        qx = self.qx[:, self.index.ix]  # nx x k
        nx, ny, uy = qx.shape[0], self.qy.shape[0], self.qy.shape[1]
        outer = (w * qx).T[:, :, None] * qx.T[:, None, :]  # k x nx x nx
        G = torch.zeros(uy, nx, nx, dtype=qx.dtype).index_add(0, self.index.iy, outer)
        pairs = (self.qy[:, None, :] * self.qy[None, :, :]).reshape(ny * ny, uy)
        P = (pairs @ G.reshape(uy, nx * nx)).reshape(ny, ny, nx, nx)
        M = nx * ny
        return self.scale**2 * P.permute(0, 2, 1, 3).reshape(M, M)

    def quadratic(self, C: Tensor) -> Tensor:
        """`k` ``a_k^T C a_k`` for a symmetric `M x M` Tensor ``C``.

        ``C``'s ``x`` indices are contracted with ``q_x`` (both at each distinct
        ``x``: O(M^2 u_x)), leaving an `ny x ny` matrix per distinct ``x``, which
        each point's ``q_y`` closes (O(ny^2 k), in blocks of
        :data:`QUADRATIC_BLOCK` points).
        """
        nx, ny, ux = self.qx.shape[0], self.qy.shape[0], self.qx.shape[1]
        T = (C.reshape(ny * nx * ny, nx) @ self.qx).reshape(ny, nx, ny, ux)
        T = (T * self.qx[None, :, None, :]).sum(1)  # ny x ny x u_x
        T = T.permute(2, 0, 1).reshape(ux, ny * ny)
        out = torch.empty(len(self.index), dtype=C.dtype)
        for lo in range(0, len(self.index), QUADRATIC_BLOCK):
            ix = self.index.ix[lo : lo + QUADRATIC_BLOCK]
            qy = self.qy[:, self.index.iy[lo : lo + QUADRATIC_BLOCK]]
            pairs = (qy[:, None, :] * qy[None, :, :]).reshape(ny * ny, -1)
            out[lo : lo + QUADRATIC_BLOCK] = (T[ix].T * pairs).sum(0)
        return self.scale**2 * out
