"""Closed-form GP marginal likelihood, gradient and posterior on replicated data.

This is the engine's fast path. It evaluates exactly what BoTorch's
``ExactMarginalLogLikelihood`` of the :func:`~adaptsamp.models.single_task.build_gp`
model evaluates on the raw (replicated) training set, priors included, but on
the distinct points only, with analytic gradients in numpy, for any
:class:`~adaptsamp.models.kernels.MapKernel` (the squared exponential by default).
Tests hold it to the BoTorch values to 1e-6 for each kernel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dpotrf, dpotri, dpotrs, dtrtrs
from scipy.special import gammaln

from adaptsamp.models import priors as P
from adaptsamp.models.exact.replicated_data import ReplicatedData
from adaptsamp.models.kernels import SE, MapKernel
from adaptsamp.models.priors import Hyperparameters

Array = NDArray[np.float64]
LOG_2PI = math.log(2 * math.pi)
MIN_VARIANCE = 1e-10  # gpytorch's floor on float64 posterior variances


@dataclass
class Standardized:
    """Replicated data in standardised units, as the GP sees it.

    Args:
        sqdist: `m x m` squared distances of the normalised distinct points (`m x m x d`
            per axis, for a kernel that takes them so).
        counts: `m` replicate counts.
        means: `m` standardised point means.
        within_ss: Total within-point sum of squares, standardised.
        num_observations: ``N``, all measurements.
        points: `m x d` normalised distinct points (what a located kernel takes besides the
            distances).
        y_mean: The standardisation mean (raw units).
        y_std: The standardisation std (raw units).
    """

    sqdist: Array
    counts: Array
    means: Array
    within_ss: float
    num_observations: int
    points: Array
    y_mean: float = 0.0
    y_std: float = 1.0
    inverse_counts: Array = field(init=False)
    log_count_sum: float = field(init=False)

    def __post_init__(self) -> None:
        # Constant over a fit's many evaluations.
        self.inverse_counts = 1.0 / self.counts
        self.log_count_sum = float(np.log(self.counts).sum())

    @classmethod
    def from_data(
        cls, data: ReplicatedData, centre: float | None = None, scale: float | None = None
    ) -> Standardized:
        """Standardise ``data`` with its own mean and std (BoTorch's Standardize), or with
        a given ``centre`` (the prior mean, raw units) and ``scale``."""
        mean, std = data.standardization()
        mean = mean if centre is None else centre
        std = std if scale is None else scale
        return cls(
            sqdist=data.sqdist,
            counts=data.counts,
            means=(data.means - mean) / std,
            within_ss=float(data.within_ss.sum()) / std**2,
            num_observations=data.num_observations,
            y_mean=mean,
            y_std=std,
            points=data.points,
        )


def _lognormal_logpdf(x: float, loc: float, scale: float) -> tuple[float, float]:
    """log density of a LogNormal at ``x`` and its derivative w.r.t. ``log x``."""
    z = (math.log(x) - loc) / scale
    logp = -math.log(x) - math.log(scale) - 0.5 * LOG_2PI - 0.5 * z * z
    return logp, -1.0 - z / scale


@lru_cache(maxsize=8)
def _gammaln(a: float) -> float:
    return float(gammaln(a))


def _gamma_logpdf(x: float, concentration: float, rate: float) -> tuple[float, float]:
    """log density of a Gamma(concentration, rate) at ``x``, derivative w.r.t. ``log x``."""
    a, b = concentration, rate
    logp = a * math.log(b) - _gammaln(a) + (a - 1) * math.log(x) - b * x
    return logp, (a - 1) - b * x


def _kernel_prior(name: str, value: float) -> tuple[float, float]:
    """A further kernel parameter's log prior and its derivative w.r.t. its log: the
    lengthscale's or the signal variance's by its kind, none for ``alpha`` (a weight's:
    :func:`_weights_prior`)."""
    prior = P.parameter_kind(name).prior
    if prior == "lengthscale":
        return _lognormal_logpdf(value, P.LENGTHSCALE_LOC, P.LENGTHSCALE_SCALE)
    if prior == "outputscale":
        return _gamma_logpdf(value, P.OUTPUTSCALE_CONCENTRATION, P.OUTPUTSCALE_RATE)
    return 0.0, 0.0


@lru_cache(maxsize=64)
def _weight_positions(names: tuple[str, ...]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Where among ``names`` the weights are (a network's: Normal prior on the log), and
    where the other parameters are (read-only index arrays, kept for each ``names``)."""
    is_weight = np.array([P.parameter_kind(n).prior == "weight" for n in names], dtype=bool)
    weights, others = np.flatnonzero(is_weight), np.flatnonzero(~is_weight)
    weights.setflags(write=False)
    others.setflags(write=False)
    return weights, others


def _weights_prior(values: Array) -> tuple[float, Array]:
    """The Normal(0, scale) log density of each weight ``w = log value`` (GPyTorch's prior on
    the raw weight, not a density of the value), summed, and its derivative w.r.t. each
    ``log value``."""
    w, scale = np.log(values), P.WEIGHT_PRIOR_SCALE
    total = float(-0.5 * np.sum((w / scale) ** 2) - len(w) * (math.log(scale) + 0.5 * LOG_2PI))
    return total, -w / scale**2


def log_prior(hp: Hyperparameters) -> tuple[float, Array]:
    """Sum of the hyperpriors' log densities and its gradient w.r.t. log-parameters
    (``log [l, sigma_f^2, s^2]``, then the kernel's further parameters)."""
    lp_l, g_l = _lognormal_logpdf(hp.lengthscale, P.LENGTHSCALE_LOC, P.LENGTHSCALE_SCALE)
    lp_s, g_s = _gamma_logpdf(hp.outputscale, P.OUTPUTSCALE_CONCENTRATION, P.OUTPUTSCALE_RATE)
    lp_n, g_n = _lognormal_logpdf(hp.noise, P.NOISE_LOC, P.NOISE_SCALE)
    if not hp.extra:
        return lp_l + lp_s + lp_n, np.array([g_l, g_s, g_n])
    weights, others = _weight_positions(hp.extra_names)
    more = [_kernel_prior(*hp.extra[j]) for j in others]
    grad = np.empty(3 + len(hp.extra))
    grad[:3] = g_l, g_s, g_n
    grad[3 + others] = [g for _, g in more]
    total = lp_l + lp_s + lp_n + sum(lp for lp, _ in more)
    if len(weights):
        lp_w, g_w = _weights_prior(np.array([hp.extra[j][1] for j in weights]))
        total, grad[3 + weights] = total + lp_w, g_w
    return total, grad


def log_marginal_likelihood(
    hp: Hyperparameters, data: Standardized, with_grad: bool = True, kernel: MapKernel = SE
) -> tuple[float, Array]:
    r"""Exact log marginal likelihood of all ``N`` standardised measurements.

    With ``A = sigma_f^2 R + diag(s^2 / n_i)`` over the distinct points,
    ``log p(y) = log N(ybar; 0, A) - (N - m)/2 log(2 pi s^2) - SS / (2 s^2)
    - 1/2 sum log n_i``: the distribution of the point means plus the
    within-point residuals, which are independent of ``f``.

    Args:
        hp: Hyperparameters.
        data: Standardised replicated data.
        with_grad: Also compute the gradient w.r.t. ``log [l, sigma_f^2, s^2]`` (and the
            kernel's further parameters, in :attr:`Hyperparameters.extra`'s order).
        kernel: The GP's kernel.

    Returns:
        The value (a float, un-normalised: not divided by ``N``) and a `3 + len(extra)`
        gradient array (zeros when ``with_grad`` is False).

    Raises:
        numpy.linalg.LinAlgError: If ``A`` is not positive definite.
    """
    s2 = hp.noise
    m, n_obs = data.means.shape[0], data.num_observations
    K, kernel_gradients = kernel.covariance_with_gradients(hp, data.sqdist, data.points)
    L, alpha = _factor_and_solve(_add_noise(K.copy(), hp, data), data.means)
    value = log_likelihood_at(hp, data, L, alpha)
    grad = np.zeros(3 + len(hp.extra))
    if with_grad:
        W = np.outer(alpha, alpha) - _inverse_from_cholesky(L)
        kernel_grad = kernel_gradients(W)
        grad[0] = 0.5 * kernel_grad[0]
        grad[1] = 0.5 * kernel_grad[1]
        grad[3:] = 0.5 * kernel_grad[2:]
        grad[2] = 0.5 * s2 * np.dot(W.diagonal(), data.inverse_counts)
        grad[2] += -0.5 * (n_obs - m) + 0.5 * data.within_ss / s2
    return float(value), grad


def log_likelihood_at(hp: Hyperparameters, data: Standardized, L: Array, alpha: Array) -> float:
    """The log marginal likelihood of :func:`log_marginal_likelihood` from a factorisation.

    Args:
        hp: Hyperparameters.
        data: Standardised replicated data.
        L: `m x m` lower Cholesky factor of ``A`` at ``hp``.
        alpha: `m` ``A^{-1} ybar``.
    """
    m, n_obs, s2 = data.means.shape[0], data.num_observations, hp.noise
    logdet = 2.0 * np.log(L.diagonal()).sum()
    value = -0.5 * data.means @ alpha - 0.5 * logdet - 0.5 * m * LOG_2PI
    value += -0.5 * (n_obs - m) * (LOG_2PI + math.log(s2)) - 0.5 * data.within_ss / s2
    value -= 0.5 * data.log_count_sum
    return float(value)


def _add_noise(K: Array, hp: Hyperparameters, data: Standardized) -> Array:
    """``A = K + diag(s^2 / n_i)`` in place: the noise of each distinct point's mean."""
    K.flat[:: K.shape[0] + 1] += hp.noise * data.inverse_counts
    return K


# LAPACK is called directly: on the map's small matrices scipy.linalg's
# argument checking costs as much as the factorisation itself.
def _factor_and_solve(A: Array, b: Array) -> tuple[Array, Array]:
    """Lower Cholesky factor ``L`` of ``A`` (overwritten) and ``A^{-1} b``.

    Raises:
        numpy.linalg.LinAlgError: If ``A`` is not positive definite.
    """
    L, info = dpotrf(A, lower=1, clean=1, overwrite_a=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"matrix is not positive definite (potrf info={info})")
    x, info = dpotrs(L, b, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"potrs failed with info={info}")
    return L, x


def _inverse_from_cholesky(L: Array) -> Array:
    """``A^{-1}`` from the lower Cholesky factor of ``A`` (LAPACK potri: a third of
    the flops of solving against the identity)."""
    inv, info = dpotri(L, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"potri failed with info={info}")
    # potri fills the lower triangle; potrf(clean=1) left zeros above it.
    full = inv + inv.T
    full.flat[:: inv.shape[0] + 1] *= 0.5
    return full


def log_posterior_density(
    hp: Hyperparameters, data: Standardized, use_priors: bool, kernel: MapKernel = SE
) -> tuple[float, Array]:
    """Marginal log likelihood plus (optionally) the log hyperprior, with gradient."""
    value, grad = log_marginal_likelihood(hp, data, kernel=kernel)
    if use_priors:
        lp, g = log_prior(hp)
        value, grad = value + lp, grad + g
    return value, grad


@dataclass
class PosteriorState:
    """What the GP posterior needs besides the test points (standardised units).

    Args:
        hp: Hyperparameters.
        chol: `m x m` lower Cholesky factor of ``A``.
        alpha: `m` ``A^{-1} ybar``.
        y_mean: Standardisation mean (raw units).
        y_std: Standardisation std (raw units).
        kernel: The GP's kernel.
    """

    hp: Hyperparameters
    chol: Array
    alpha: Array
    y_mean: float
    y_std: float
    kernel: MapKernel = SE

    @classmethod
    def build(
        cls, hp: Hyperparameters, data: Standardized, kernel: MapKernel = SE
    ) -> PosteriorState:
        """Factorise ``A`` for standardised ``data`` at ``hp``."""
        K = kernel.covariance_between(hp, data.sqdist, data.points, data.points)
        L, alpha = _factor_and_solve(_add_noise(K, hp, data), data.means)
        return cls(hp, L, alpha, data.y_mean, data.y_std, kernel)

    def predict(
        self, cross_sqdist: Array, at: Array | None = None, points: Array | None = None
    ) -> tuple[Array, Array]:
        """Posterior mean and latent variance, raw units, from `c x m` squared distances.

        Args:
            cross_sqdist: `c x m` squared distances from the `c` points to the `m` data.
            at: The `c x d` normalised points themselves (for a located kernel).
            points: The `m x d` normalised data points (for a located kernel).

        Returns:
            `c` mean and `c` variance of ``f`` (no observation noise).
        """
        hp = self.hp
        Kc = self.kernel.covariance_between(hp, cross_sqdist, at, points)
        mean = Kc @ self.alpha
        V, info = dtrtrs(self.chol, Kc.T, lower=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"trtrs failed with info={info}")
        var = np.maximum(self.kernel.prior_variance(hp) - (V * V).sum(0), MIN_VARIANCE)
        return self.y_mean + self.y_std * mean, self.y_std**2 * var
