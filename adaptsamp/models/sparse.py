"""The sparse GP of the scalable backend: Titsias' collapsed bound and its posterior.

With ``M`` inducing points ``Z`` (a grid over the workspace, fixed) the map's
GP is approximated as in SGPR (Titsias 2009; GPyTorch's
``InducingPointKernel``): ``Q = K_nm K_mm^{-1} K_mn`` replaces ``K_nn``, and the
hyperparameters maximise the collapsed bound

    log N(y; 0, Q + s^2 I) - tr(K_nn - Q) / (2 s^2),

which costs O(n M^2), not O(n^3). Replicated measurements enter through
their counts (each measurement is one row of ``K_nm``). In the GP's units,
with ``a = L_m^{-1} k_m(x)`` (``K_mm = L_m L_m^T``) and ``B = I + sum_j a_j
a_j^T / s^2`` over all measurements, the posterior of ``f`` is

    mu(x) = a_x^T B^{-1} sum_j a_j y_j / s^2,
    sigma^2(x) = sigma_f^2 - a_x^T a_x + a_x^T B^{-1} a_x,

so a new measurement is a rank-one update of ``B^{-1}`` (Sherman-Morrison)
and the candidates' posterior follows in O(M^2 + c M).

The term ``sigma_f^2 - a_x^T a_x = k(x, x) - Q(x, x)`` is the part of the
prior the inducing points cannot represent; through ``u`` no measurement
reduces it. Left so, a variance-seeking robot returns to the same point
forever wherever it is the largest variance left. :func:`at_measured_points`
treats it as a per-location effect (as FITC's prior does), which the
measurements at that very location inform.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from numpy.typing import NDArray
from scipy.linalg.lapack import dpotrf, dpotri

from adaptsamp.models.cholesky import solve_lower
from adaptsamp.models.exact import MIN_VARIANCE, log_prior
from adaptsamp.models.kernel import squared_exponential
from adaptsamp.models.priors import Hyperparameters

Array = NDArray[np.float64]
LOG_2PI = math.log(2 * math.pi)
#: Added to the inducing points' correlation matrix's diagonal (GPflow's default).
JITTER = 1e-6


def inducing_grid(bounds: Array, count: int) -> Array:
    """About ``count`` inducing points on a lattice over the workspace, its edges included.

    The lattice has ``nx x ny`` points in near-square cells (``nx / ny``
    follows the workspace's sides), ``nx * ny`` as close to ``count`` as that
    allows, its outer rows and columns on the workspace's boundary. There the
    part of the prior the inducing points cannot represent (``k(x, x) -
    Q(x, x)``, which no measurement reduces) would otherwise be largest: a
    lattice of cell centres leaves the boundary half a cell from the nearest
    point and, on ``configs/large.yaml``, twenty times the residual variance
    of this lattice, enough for a variance-seeking robot to come back to the
    same corner again and again.

    Args:
        bounds: `2 x 2` array ``[[x_lo, y_lo], [x_hi, y_hi]]``.
        count: The number of points asked for.

    Returns:
        `M x 2` array, row-major (``y`` outer, ``x`` inner).
    """
    width, height = bounds[1] - bounds[0]
    nx = max(1, round(math.sqrt(count * width / height)))
    ny = max(1, round(count / nx))
    xs = _lattice_axis(bounds[0, 0], bounds[1, 0], nx)
    ys = _lattice_axis(bounds[0, 1], bounds[1, 1], ny)
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()], axis=-1)


def _lattice_axis(low: float, high: float, count: int) -> Array:
    """``count`` points from ``low`` to ``high`` inclusive (the middle for one)."""
    if count == 1:
        return np.array([(low + high) / 2])
    return np.linspace(low, high, count)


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
        inducing_sqdist: `M x M` squared distances between the inducing points.
        cross_sqdist: `M x m` squared distances from the inducing to the distinct points.
        counts: `m` replicate counts.
        means: `m` standardised point means.
        within_ss: Total within-point sum of squares, standardised.
        num_observations: ``N``, all measurements.
        jitter: Added to the inducing correlation matrix's diagonal.
    """

    inducing_sqdist: Array
    cross_sqdist: Array
    counts: Array
    means: Array
    within_ss: float
    num_observations: int
    jitter: float = JITTER


def log_bound(hp: Hyperparameters, data: SparseData, use_priors: bool) -> tuple[float, Array]:
    """The collapsed bound (plus the log hyperprior) and its gradient w.r.t. log-parameters.

    Evaluated in float64 torch for the gradient (autograd): two O(m M^2)
    products (``A = L_m^{-1} K_md`` and ``A diag(n) A^T``), the rest O(M^3).

    Raises:
        numpy.linalg.LinAlgError: If ``K_mm`` or ``B`` is not positive definite.
    """
    theta = torch.tensor(
        [math.log(hp.lengthscale), math.log(hp.outputscale), math.log(hp.noise)],
        dtype=torch.float64,
        requires_grad=True,
    )
    value = _bound(theta, data)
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


def _bound(theta: torch.Tensor, data: SparseData) -> torch.Tensor:
    ls, sf2, s2 = theta[0].exp(), theta[1].exp(), theta[2].exp()
    scale = -0.5 / ls**2
    counts = torch.from_numpy(data.counts)
    means = torch.from_numpy(data.means)
    M, n_obs = data.inducing_sqdist.shape[0], data.num_observations
    eye = torch.eye(M, dtype=torch.float64)
    Kmm = sf2 * (torch.exp(scale * torch.from_numpy(data.inducing_sqdist)) + data.jitter * eye)
    Lm = _cholesky(Kmm)
    Kmd = sf2 * torch.exp(scale * torch.from_numpy(data.cross_sqdist))
    # A = L^-1 K_md, then P = A diag(n) A^T: one triangular solve more than
    # L^-1 (K_md diag(n) K_dm) L^-T, but conditioned as L, not as L squared.
    A = torch.linalg.solve_triangular(Lm, Kmd, upper=False)
    P = (A * counts) @ A.T
    LB = _cholesky(eye + P / s2)
    Ay = A @ (counts * means)
    c = torch.linalg.solve_triangular(LB, Ay.unsqueeze(-1), upper=False).squeeze(-1) / s2
    yy = (counts * means * means).sum() + data.within_ss
    value = -0.5 * n_obs * (LOG_2PI + torch.log(s2)) - torch.log(torch.diagonal(LB)).sum()
    value = value - 0.5 * yy / s2 + 0.5 * (c @ c)
    return value - 0.5 * (n_obs * sf2 - (A * A * counts).sum()) / s2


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


class SparsePosterior:
    """The SGPR posterior at fixed hyperparameters, updated one measurement at a time.

    Built by :meth:`build` after a fit; :meth:`add` returns the posterior with one
    more measurement (a new object: a posterior handed out never changes).

    Args:
        hp: Hyperparameters (GP units).
        chol: `M x M` lower factor of ``K_mm`` (jitter included).
        projections: `M x c` ``a`` of every candidate.
        prior_explained: `c` ``a^T a`` of every candidate.
        b_inverse: `M x M` ``B^{-1}``.
        weighted: `M` ``sum_j a_j y_j`` over the measurements (``y`` raw).
        total: `M` ``sum_j a_j``.
        data_explained: `c` ``a_x^T B^{-1} a_x`` of every candidate.
        num_observations: Measurements held.
        logdet: ``log det B``.
        trace: ``sum_j a_j^T a_j``, the trace of ``Q`` over the measurements.
    """

    def __init__(
        self,
        hp: Hyperparameters,
        chol: Array,
        projections: Array,
        prior_explained: Array,
        b_inverse: Array,
        weighted: Array,
        total: Array,
        data_explained: Array,
        num_observations: int,
        logdet: float,
        trace: float,
    ) -> None:
        self.hp = hp
        self.chol = chol
        self.projections = projections
        self.prior_explained = prior_explained
        self.b_inverse = b_inverse
        self.weighted = weighted
        self.total = total
        self.data_explained = data_explained
        self.num_observations = num_observations
        self.logdet = logdet
        self.trace = trace

    @classmethod
    def build(
        cls,
        hp: Hyperparameters,
        inducing_sqdist: Array,
        cross_sqdist: Array,
        counts: Array,
        means: Array,
        candidate_sqdist: Array,
        jitter: float = JITTER,
    ) -> SparsePosterior:
        """The posterior of all the data at ``hp``.

        Args:
            hp: Hyperparameters (GP units).
            inducing_sqdist: `M x M` squared distances between inducing points.
            cross_sqdist: `M x m` squared distances from them to the distinct points.
            counts: `m` replicate counts.
            means: `m` point means, raw units.
            candidate_sqdist: `M x c` squared distances from them to the candidates.
            jitter: Added to the inducing correlation matrix's diagonal.

        Raises:
            numpy.linalg.LinAlgError: If ``K_mm`` or ``B`` is not positive definite.
        """
        M = inducing_sqdist.shape[0]
        Kmm = squared_exponential(hp, inducing_sqdist)
        Kmm.flat[:: M + 1] += jitter * hp.outputscale
        L, info = dpotrf(Kmm, lower=1, clean=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"K_mm is not positive definite (potrf info={info})")
        A = solve_lower(L, squared_exponential(hp, cross_sqdist))  # M x m
        B = np.eye(M) + (A * counts) @ A.T / hp.noise
        b_inverse, logdet = _inverse(B)
        projections = solve_lower(L, squared_exponential(hp, candidate_sqdist))
        data_explained = (projections * (b_inverse @ projections)).sum(0)
        return cls(
            hp,
            L,
            projections,
            (projections * projections).sum(0),
            b_inverse,
            A @ (counts * means),
            A @ counts,
            data_explained,
            int(counts.sum()),
            logdet,
            float(((A * A).sum(0) * counts).sum()),
        )

    def project(self, sqdist: Array) -> Array:
        """``a = L_m^{-1} k_m(x)`` from `M` or `M x n` squared distances to the inducing points."""
        return solve_lower(self.chol, squared_exponential(self.hp, sqdist))

    def add(self, sqdist: Array, y: float) -> SparsePosterior:
        """The posterior with one more measurement ``y`` (raw units).

        Args:
            sqdist: `M` squared distances from its location to the inducing points.
            y: The measurement.
        """
        a = self.project(sqdist)
        u = self.b_inverse @ a
        denom = self.hp.noise + float(a @ u)
        g = u @ self.projections
        return SparsePosterior(
            self.hp,
            self.chol,
            self.projections,
            self.prior_explained,
            self.b_inverse - np.outer(u, u) / denom,
            self.weighted + a * y,
            self.total + a,
            self.data_explained - g * g / denom,
            self.num_observations + 1,
            self.logdet + math.log(denom / self.hp.noise),
            self.trace + float(a @ a),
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
        return value - 0.5 * (n * hp.outputscale - self.trace) / hp.noise

    def weights(self, y_mean: float) -> Array:
        """`M` ``v`` with ``mu(x) = y_mean + a_x^T v`` (raw units)."""
        return self.b_inverse @ (self.weighted - y_mean * self.total) / self.hp.noise

    def predict(self, y_mean: float, y_std: float) -> tuple[Array, Array]:
        """Posterior mean and latent variance of ``f`` at the candidates, raw units."""
        mean = y_mean + self.weights(y_mean) @ self.projections
        var = self.hp.outputscale - self.prior_explained + self.data_explained
        return mean, y_std**2 * np.maximum(var, MIN_VARIANCE)

    def predict_point(self, sqdist: Array, y_mean: float, y_std: float) -> tuple[float, float]:
        """Mean (raw units) and latent variance (GP units) of ``f`` at one point."""
        a = self.project(sqdist)
        mean = y_mean + float(a @ self.weights(y_mean))
        var = self.hp.outputscale - float(a @ a) + float(a @ self.b_inverse @ a)
        return mean, max(var, MIN_VARIANCE)
