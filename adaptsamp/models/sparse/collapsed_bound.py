"""The sparse GP of the scalable backend: Titsias' collapsed bound and its posterior.

With ``M`` inducing points ``Z`` (a lattice over the workspace, fixed) the map's
GP is approximated as in SGPR (Titsias 2009; GPyTorch's
``InducingPointKernel``): ``Q = K_nm K_mm^{-1} K_mn`` replaces ``K_nn``, and the
hyperparameters maximise the collapsed bound

    log N(y; 0, Q + s^2 I) - tr(K_nn - Q) / (2 s^2).

Replicated measurements enter through their counts (each measurement is one
row of ``K_nm``). In the GP's units, with ``a = L_m^{-1} k_m(x)`` (``K_mm =
L_m L_m^T``) and ``B = I + sum_j a_j a_j^T / s^2`` over all measurements, the
posterior of ``f`` is

    mu(x) = a_x^T B^{-1} sum_j a_j y_j / s^2,
    sigma^2(x) = sigma_f^2 - a_x^T a_x + a_x^T B^{-1} a_x,

so a new measurement is a rank-one update of ``B^{-1}`` (Sherman-Morrison).
On the lattice, ``K_mm`` and every ``a`` are Kronecker products of the axes'
(:mod:`adaptsamp.models.sparse.lattice`): no `M x c` array is formed, a measurement
costs O(M^2 + M cx + ny c) (``cx`` distinct candidate ``x``), a refit's
``B`` O(M^2 u_y) (``u_y`` distinct sampled ``y``) and its inverse O(M^3).

The term ``sigma_f^2 - a_x^T a_x = k(x, x) - Q(x, x)`` is the part of the
prior the inducing points cannot represent; through ``u`` no measurement
reduces it. Left so, a variance-seeking robot returns to the same point
forever wherever it is the largest variance left. :func:`at_measured_points`
treats it as a per-location effect (as FITC's prior does), which the
measurements at that very location inform.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from scipy.linalg.blas import dger
from scipy.linalg.lapack import dpotrf, dpotri

from adaptsamp.models.exact.likelihood import MIN_VARIANCE, log_prior
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.sparse.lattice import JITTER, AxisIndex, Lattice, Projections

Array = NDArray[np.float64]
LOG_2PI = math.log(2 * math.pi)


def inducing_grid(bounds: Array, count: int) -> Array:
    """About ``count`` inducing points on a lattice over the workspace, its edges included.

    The points of :meth:`Lattice.over <adaptsamp.models.sparse.lattice.Lattice.over>`:
    ``nx x ny`` of them in near-square cells, ``nx * ny`` as close to
    ``count`` as that allows.

    Args:
        bounds: `2 x 2` array ``[[x_lo, y_lo], [x_hi, y_hi]]``.
        count: The number of points asked for.

    Returns:
        `M x 2` array, row-major (``y`` outer, ``x`` inner).
    """
    return Lattice.over(bounds, count).points().numpy()


def at_measured_points(
    mean: Array,
    variance: Array,
    residual: Array,
    counts: Array,
    point_means: Array,
    noise: float,
) -> tuple[Array, Array]:
    """The posterior of ``f`` at measured points, their residual informed by their data.

    With ``f(x) = g(x) + r(x)``, ``g`` the process through the inducing points
    and ``r`` independent per location with variance ``d = k(x, x) - Q(x, x)``,
    ``n`` measurements of mean ``ybar`` at ``x`` give ``r(x)`` the weight
    ``w = d / (d + s^2 / n)`` and

        mu = (1 - w) mu_g + w ybar,   sigma^2 = (1 - w)^2 (sigma_g^2 - d) + (1 - w) d,

    where ``mu_g`` and ``sigma_g^2`` (which includes ``d``) are the sparse
    posterior's. As ``d -> 0`` (inducing points dense enough) nothing changes.

    Args:
        mean: `k` sparse posterior means at the measured points (raw units).
        variance: `k` sparse posterior latent variances there (raw units^2).
        residual: `k` ``d`` there (raw units^2).
        counts: `k` measurements at each point.
        point_means: `k` mean measurement at each point (raw units).
        noise: One measurement's noise variance ``s^2`` (raw units^2).

    Returns:
        The `k` means and latent variances.
    """
    w = residual / (residual + noise / counts)
    reducible = np.maximum(variance - residual, 0.0)
    out_var = (1 - w) ** 2 * reducible + (1 - w) * residual
    return (1 - w) * mean + w * point_means, np.maximum(out_var, MIN_VARIANCE)


@dataclass(frozen=True)
class SparseData:
    """Replicated data as the collapsed bound sees it (GP units).

    Args:
        lattice: The inducing points.
        index: The `m` distinct points, by their coordinates.
        counts: `m` replicate counts.
        means: `m` standardised point means.
        within_ss: Total within-point sum of squares, standardised.
        num_observations: ``N``, all measurements.
        jitter: Added to each lattice axis' correlation matrix's diagonal.
    """

    lattice: Lattice
    index: AxisIndex
    counts: Array
    means: Array
    within_ss: float
    num_observations: int
    jitter: float = JITTER


def log_bound(hp: Hyperparameters, data: SparseData, use_priors: bool) -> tuple[float, Array]:
    """The collapsed bound (plus the log hyperprior) and its gradient w.r.t. log-parameters.

    Evaluated in float64 torch for the gradient (autograd): ``A diag(n) A^T``
    from the lattice's factors (O(M^2 u_y)), its Cholesky factor O(M^3).

    Raises:
        numpy.linalg.LinAlgError: If ``K_mm`` or ``B`` is not positive definite.
    """
    logs = [math.log(hp.lengthscale), math.log(hp.outputscale), math.log(hp.noise)]
    logs += [math.log(v) for _, v in hp.extra]
    theta = torch.tensor(logs, dtype=torch.float64, requires_grad=True)
    value = _bound(theta, data, hp.extra_names)
    value.backward()
    grad = theta.grad
    assert grad is not None
    out, g = float(value.detach()), grad.numpy().copy()
    if use_priors:
        lp, gp = log_prior(hp)
        out, g = out + lp, g + gp
    return out, g


def _cholesky(A: torch.Tensor) -> torch.Tensor:
    L, info = torch.linalg.cholesky_ex(A)
    if int(info) != 0:
        raise np.linalg.LinAlgError(f"matrix is not positive definite (info={int(info)})")
    return L


class _LogDetQuadratic(torch.autograd.Function):
    """``-log det(B) / 2 + b^T B^{-1} b / 2`` of a symmetric positive-definite ``B``.

    Its gradient, ``-(B^{-1} + w w^T) / 2`` for ``B`` and ``w = B^{-1} b`` for
    ``b``, takes one inverse from the Cholesky factor (about twice the
    factorisation's cost), where differentiating through the factorisation
    takes about ten times it.
    """

    @staticmethod
    def forward(ctx: Any, B: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        L = _cholesky(B)
        w = torch.cholesky_solve(b.unsqueeze(-1), L).squeeze(-1)
        ctx.save_for_backward(L, w)
        return -torch.log(torch.diagonal(L)).sum() + 0.5 * (b @ w)

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        L, w = ctx.saved_tensors
        inverse = torch.cholesky_inverse(L)
        return -0.5 * grad * (inverse + torch.outer(w, w)), grad * w


def _bound(theta: torch.Tensor, data: SparseData, extra: tuple[str, ...] = ()) -> torch.Tensor:
    ls, sf2, s2 = theta[0].exp(), theta[1].exp(), theta[2].exp()
    counts = torch.from_numpy(data.counts)
    means = torch.from_numpy(data.means)
    n_obs = data.num_observations
    if extra:  # the kernel's further parameters, as Tensors for autograd
        more = tuple(zip(extra, theta[3:].exp(), strict=True))
        hp = Hyperparameters(ls, sf2, s2, more)  # type: ignore[arg-type]
        ls_or_hp: Any = hp
        sf2 = data.lattice.kernel.prior_variance(hp)
    else:
        ls_or_hp = ls
    factors = data.lattice.factors(ls_or_hp, data.jitter)
    A = data.lattice.project(factors, ls_or_hp, sf2.sqrt(), data.index)
    eye = torch.eye(data.lattice.size, dtype=torch.float64)
    B = eye + A.gram(counts) / s2
    Ay = A.weighted_sum(counts * means)
    yy = (counts * means * means).sum() + data.within_ss
    value = -0.5 * n_obs * (LOG_2PI + torch.log(s2)) - 0.5 * yy / s2
    value = value + _LogDetQuadratic.apply(B, Ay / s2)
    return value - 0.5 * (n_obs * sf2 - (A.sqnorms() * counts).sum()) / s2


def _inverse(A: Array) -> tuple[Array, float]:
    """``A^{-1}`` and ``log det A`` of a symmetric positive-definite ``A`` (potrf + potri)."""
    L, info = dpotrf(A, lower=1, clean=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"matrix is not positive definite (potrf info={info})")
    logdet = 2.0 * float(np.log(L.diagonal()).sum())
    inv, info = dpotri(L, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"potri failed with info={info}")
    full = inv + inv.T
    full.flat[:: inv.shape[0] + 1] *= 0.5
    return full, logdet


def _rank_one(A: Array, alpha: float, u: Array) -> Array:
    """A new ``A + alpha u u^T`` (BLAS ger on a copy: two passes over ``A``, not four)."""
    out = np.array(A, order="F")
    return dger(alpha, u, u, a=out, overwrite_a=True)


@dataclass(frozen=True)
class SparsePosterior:
    """The SGPR posterior at fixed hyperparameters, updated one measurement at a time.

    Built by :meth:`build` after a fit; :meth:`add` returns the posterior with one
    more measurement (a new object: a posterior handed out never changes).
    Memory: a few `M x M` arrays (``B^{-1}``, and its update's copy) and
    vectors of the candidates; the candidates' projections stay factored.

    Args:
        hp: Hyperparameters (GP units).
        lattice: The inducing points.
        factors: ``(L_x, L_y)``, the lattice axes' Cholesky factors at ``hp``.
        candidates: The candidates' projections ``a``.
        prior_explained: `c` ``a^T a`` of every candidate.
        b_inverse: `M x M` ``B^{-1}``.
        weighted: `M` ``sum_j a_j y_j`` over the measurements (``y`` raw).
        total: `M` ``sum_j a_j``.
        data_explained: `c` ``a_x^T B^{-1} a_x`` of every candidate.
        num_observations: Measurements held.
        logdet: ``log det B``.
        trace: ``sum_j a_j^T a_j``, the trace of ``Q`` over the measurements.
    """

    hp: Hyperparameters
    lattice: Lattice
    factors: tuple[torch.Tensor, torch.Tensor]
    candidates: Projections
    prior_explained: Array
    b_inverse: Array
    weighted: Array
    total: Array
    data_explained: Array
    num_observations: int
    logdet: float
    trace: float

    @property
    def prior_variance(self) -> float:
        """``k(x, x)`` at ``hp`` (the signal variance, or a product kernel's product of them)."""
        return float(self.lattice.kernel.prior_variance(self.hp))

    @classmethod
    def build(
        cls,
        hp: Hyperparameters,
        lattice: Lattice,
        points: AxisIndex,
        counts: Array,
        means: Array,
        candidates: AxisIndex,
        jitter: float = JITTER,
    ) -> SparsePosterior:
        """The posterior of all the data at ``hp``.

        Args:
            hp: Hyperparameters (GP units).
            lattice: The inducing points (GP units).
            points: The `m` distinct points (GP units).
            counts: `m` replicate counts.
            means: `m` point means, raw units.
            candidates: The `c` candidates (GP units).
            jitter: Added to each lattice axis' correlation matrix's diagonal.

        Raises:
            numpy.linalg.LinAlgError: If ``K_mm`` or ``B`` is not positive definite.
        """
        factors = lattice.factors(hp, jitter)
        scale = math.sqrt(lattice.kernel.prior_variance(hp))
        A = lattice.project(factors, hp, scale, points)
        n = torch.from_numpy(np.asarray(counts, dtype=np.float64))
        B = np.eye(lattice.size) + A.gram(n).numpy() / hp.noise
        b_inverse, logdet = _inverse(B)
        at = lattice.project(factors, hp, scale, candidates)
        return cls(
            hp,
            lattice,
            factors,
            at,
            at.sqnorms().numpy(),
            b_inverse,
            A.weighted_sum(n * torch.from_numpy(np.asarray(means, dtype=np.float64))).numpy(),
            A.weighted_sum(n).numpy(),
            at.quadratic(torch.from_numpy(b_inverse)).numpy(),
            int(n.sum()),
            logdet,
            float((A.sqnorms() * n).sum()),
        )

    def project(self, x: Array) -> Array:
        """`M` ``a = L_m^{-1} k_m(x)`` of one `d` point (GP units)."""
        index = AxisIndex.of(np.asarray(x, dtype=np.float64)[None])
        hp = self.hp
        scale = math.sqrt(self.prior_variance)
        a = self.lattice.project(self.factors, hp, scale, index)
        return a.dense()[:, 0].numpy()

    def add(self, x: Array, y: float) -> SparsePosterior:
        """The posterior with one more measurement ``y`` (raw units).

        Args:
            x: `d` location, GP units.
            y: The measurement.
        """
        a = self.project(x)
        u = self.b_inverse @ a
        denom = self.hp.noise + float(a @ u)
        g = self.candidates.contract(torch.from_numpy(u)).numpy()
        return replace(
            self,
            b_inverse=_rank_one(self.b_inverse, -1.0 / denom, u),
            weighted=self.weighted + a * y,
            total=self.total + a,
            data_explained=self.data_explained - g * g / denom,
            num_observations=self.num_observations + 1,
            logdet=self.logdet + math.log(denom / self.hp.noise),
            trace=self.trace + float(a @ a),
        )

    def log_bound(self, y_mean: float, y_std: float, sum_sq: float) -> float:
        """The collapsed bound of the measurements held, in their standardisation.

        Args:
            y_mean: The standardisation mean (raw units).
            y_std: The standardisation std (raw units).
            sum_sq: ``sum_j ((y_j - y_mean) / y_std)^2`` over the measurements.
        """
        hp, n = self.hp, self.num_observations
        Ay = (self.weighted - y_mean * self.total) / y_std
        quad = sum_sq / hp.noise - float(Ay @ self.b_inverse @ Ay) / hp.noise**2
        value = -0.5 * n * (LOG_2PI + math.log(hp.noise)) - 0.5 * self.logdet - 0.5 * quad
        return value - 0.5 * (n * self.prior_variance - self.trace) / hp.noise

    def weights(self, y_mean: float) -> Array:
        """`M` ``v`` with ``mu(x) = y_mean + a_x^T v`` (raw units)."""
        return self.b_inverse @ (self.weighted - y_mean * self.total) / self.hp.noise

    def predict(self, y_mean: float, y_std: float) -> tuple[Array, Array]:
        """Posterior mean and latent variance of ``f`` at the candidates, raw units."""
        v = torch.from_numpy(self.weights(y_mean))
        mean = y_mean + self.candidates.contract(v).numpy()
        var = self.prior_variance - self.prior_explained + self.data_explained
        return mean, y_std**2 * np.maximum(var, MIN_VARIANCE)

    def predict_point(self, x: Array, y_mean: float, y_std: float) -> tuple[float, float]:
        """Mean (raw units) and latent variance (GP units) of ``f`` at one `d` point (GP units)."""
        a = self.project(x)
        mean = y_mean + float(a @ self.weights(y_mean))
        var = self.prior_variance - float(a @ a) + float(a @ self.b_inverse @ a)
        return mean, max(var, MIN_VARIANCE)
