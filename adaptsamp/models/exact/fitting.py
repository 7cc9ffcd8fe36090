"""Maximum-marginal-likelihood hyperparameter fits on replicated data (warm + cold)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from adaptsamp.models import priors as P
from adaptsamp.models.exact.likelihood import Standardized, log_posterior_density
from adaptsamp.models.exact.quasi_newton import LossAndGrad, minimize_bfgs
from adaptsamp.models.priors import Hyperparameters

Array = NDArray[np.float64]

#: The box of :mod:`~adaptsamp.models.priors` on log [l, sigma_f^2, s^2].
LOG_BOUNDS = [
    (math.log(low), math.log(high))
    for low, high in (P.LENGTHSCALE_BOUNDS, P.OUTPUTSCALE_BOUNDS, P.NOISE_BOUNDS)
]
_LOG_LOWER, _LOG_UPPER = np.array(LOG_BOUNDS).T
#: Two optima whose log-parameters differ by more than this (any one) are in different basins.
BASIN_SEPARATION = 0.1
FAILED_LOSS = 1e25  # returned where A is not PD, so the line search backs off
#: Stationarity tolerance on the loss per datum's (projected) gradient, both optimisers.
GTOL = 1e-6

# The fit policy's defaults, declared as options of the fast backend's signature and
# used as they are by backends that do not offer them as options.
COLD_START_EVERY = 10
COLD_START_FIRST = 5
JUMP_TOLERANCE = 0.25
MAX_ITERATIONS = 200
RIVAL_MARGIN = 0.25


@dataclass(frozen=True)
class FitOptions:
    """What one fit needs to know; :class:`~adaptsamp.models.GPMap` builds it from its options.

    Args:
        use_priors: MAP with the hyperpriors (True) or pure maximum likelihood.
        max_iterations: L-BFGS-B iteration cap per fit.
        jump_tolerance: Also cold-start when the warm fit's loss per datum
            rose by more than this since the last fit (a stuck warm start).
        rival_margin: When a cold start finds a second local optimum (another
            basin), keep warm-starting it too while its loss per datum is
            within this of the best, and switch when it becomes the better
            one (0: track one optimum only).
        mean_at: The data as the likelihood sees them at given hyperparameters
            (a learned constant prior mean profiled out); None: as they are.
    """

    use_priors: bool
    max_iterations: int
    jump_tolerance: float
    rival_margin: float
    mean_at: Callable[[Hyperparameters, Standardized], Standardized] | None = None


@dataclass(frozen=True)
class FitResult:
    """Outcome of one fit: the optimum, its loss per datum, and whether it is usable.

    ``curvature`` is the optimiser's `p x p` inverse-Hessian estimate at the
    optimum (log-parameters, loss per datum): the next warm start's.
    ``rival`` is the best other local optimum found (in another basin), which
    the next fit warm-starts too.
    """

    hp: Hyperparameters
    loss: float
    ok: bool
    evaluations: int
    curvature: Array | None = None
    rival: FitResult | None = None


def log_bounds(extra: tuple[str, ...] = ()) -> tuple[Array, Array]:
    """The box on ``log [l, sigma_f^2, s^2, *extra]``: :data:`LOG_BOUNDS`, and each further
    kernel parameter's by its kind (:func:`~adaptsamp.models.priors.parameter_kind`)."""
    if not extra:
        return _LOG_LOWER, _LOG_UPPER
    more = np.log([P.parameter_kind(name).bounds for name in extra]).T
    return np.concatenate([_LOG_LOWER, more[0]]), np.concatenate([_LOG_UPPER, more[1]])


def _to_theta(hp: Hyperparameters) -> Array:
    if not hp.extra:  # the map's three hyperparameters (every isotropic kernel's)
        theta = np.log([hp.lengthscale, hp.outputscale, hp.noise])
        return np.clip(theta, _LOG_LOWER, _LOG_UPPER)
    lower, upper = log_bounds(hp.extra_names)
    theta = np.log([hp.lengthscale, hp.outputscale, hp.noise, *(v for _, v in hp.extra)])
    return np.clip(theta, lower, upper)


def _from_theta(theta: Array, extra: tuple[str, ...] = ()) -> Hyperparameters:
    if not extra:
        ls, sf2, s2 = np.exp(theta)
        return Hyperparameters(float(ls), float(sf2), float(s2))
    values = [float(v) for v in np.exp(theta)]
    ls, sf2, s2 = values[:3]
    return Hyperparameters(ls, sf2, s2, tuple(zip(extra, values[3:], strict=True)))


#: ``(hp, data, use_priors) -> (log p(y) [+ log prior], gradient w.r.t. log [l, sigma_f^2, s^2])``:
#: what a fit maximises; the exact GP's by default, a sparse backend's bound otherwise.
Density = Callable[[Hyperparameters, Any, bool], tuple[float, Array]]


def _loss_function(
    data: Any, options: FitOptions, density: Density, extra: tuple[str, ...] = ()
) -> LossAndGrad:
    """``theta -> -(log p(y) + log prior) / N`` and its gradient (BoTorch's loss scale)."""
    n_obs = data.num_observations

    def loss(theta: Array) -> tuple[float, Array]:
        hp = _from_theta(theta, extra)
        try:
            # A profiled constant sits at its optimum: its gradient is zero (envelope theorem).
            seen = data if options.mean_at is None else options.mean_at(hp, data)
            value, grad = density(hp, seen, options.use_priors)
        except np.linalg.LinAlgError:
            return FAILED_LOSS, np.zeros(theta.shape[0])
        if not math.isfinite(value):
            return FAILED_LOSS, np.zeros(theta.shape[0])
        return -value / n_obs, -grad / n_obs

    return loss


def _result(
    theta: Array,
    loss: float,
    evaluations: int,
    curvature: Array | None,
    extra: tuple[str, ...] = (),
) -> FitResult:
    ok = bool(np.isfinite(theta).all() and math.isfinite(loss) and loss < FAILED_LOSS)
    hp = _from_theta(theta, extra)
    return FitResult(hp, float(loss), ok, evaluations, curvature if ok else None)


def fit_from(
    start: Hyperparameters,
    data: Standardized,
    options: FitOptions,
    curvature: Array | None = None,
    density: Density = log_posterior_density,
) -> FitResult:
    """Minimise the loss per datum over ``log [l, sigma_f^2, s^2]`` (and the kernel's further
    parameters, :attr:`Hyperparameters.extra`) from ``start``.

    With the previous fit's ``curvature`` (a warm start), dense BFGS from that
    inverse Hessian (:func:`~adaptsamp.models.exact.quasi_newton.minimize_bfgs`);
    without it, or if BFGS does not converge, scipy's L-BFGS-B (from BFGS's
    best point). Both stop at a stationary point of the same objective; the
    warm curvature changes the path, not the optimum.

    Args:
        start: Where the optimiser starts.
        data: Standardised replicated data.
        options: Fit options.
        curvature: `p x p` inverse Hessian of the last fit, or None (cold).
        density: What is maximised (the exact GP's log posterior density by default).
    """
    extra = start.extra_names
    loss = _loss_function(data, options, density, extra)
    theta, evaluations = _to_theta(start), 0
    lower, upper = log_bounds(extra)
    if curvature is not None and curvature.shape[0] == theta.shape[0]:
        warm = minimize_bfgs(loss, theta, lower, upper, curvature, GTOL)
        if warm.converged:
            return _result(warm.x, warm.fun, warm.evaluations, warm.inverse_hessian, extra)
        theta, evaluations = warm.x, warm.evaluations
    res = minimize(
        loss,
        theta,
        jac=True,
        method="L-BFGS-B",
        bounds=LOG_BOUNDS if not extra else list(zip(lower, upper, strict=True)),
        options={"maxiter": options.max_iterations, "gtol": GTOL},
    )
    curvature = res.hess_inv.todense()
    return _result(res.x, res.fun, evaluations + int(res.nfev), curvature, extra)


def _distinct(a: FitResult, b: FitResult) -> bool:
    """Whether two optima lie in different basins of the loss."""
    return bool(np.abs(_to_theta(a.hp) - _to_theta(b.hp)).max() > BASIN_SEPARATION)


def fit_hyperparameters(
    previous: FitResult | None,
    data: Standardized,
    options: FitOptions,
    cold_start: bool,
    initial: Hyperparameters | None = None,
    density: Density = log_posterior_density,
) -> FitResult:
    """Warm-started fit, guarded by a cold start on schedule or on a loss jump.

    The last optimum is warm-started (with its curvature), and so is its
    rival, a second local optimum an earlier cold start found, if any: the
    loss surface of a growing data set often has two basins (a short and a
    long lengthscale) whose order changes as samples arrive, and a warm start
    alone stays in its basin.

    Args:
        previous: The last fit (its optimum, loss, curvature and rival), or
            None before the first fit.
        data: Standardised replicated data.
        options: Fit options.
        cold_start: Whether the schedule asks for a cold start now.
        initial: Where a cold start begins (None: :meth:`Hyperparameters.initial`).
        density: What is maximised (the exact GP's log posterior density by default;
            anything with the data's ``num_observations``).

    Returns:
        The best of the warm, rival and (if run) cold fits, with the best
        optimum of another basin as its rival; ``ok`` is False if none
        produced a finite optimum (then the previous hyperparameters are kept).
    """
    initial = Hyperparameters.initial() if initial is None else initial
    # The first fit is itself a cold start: from the initial values, no curvature.
    start = previous if previous is not None else FitResult(initial, 0.0, True, 0)
    warm = fit_from(start.hp, data, options, start.curvature, density)
    optima = [warm]
    if start.rival is not None:
        optima.append(fit_from(start.rival.hp, data, options, start.rival.curvature, density))
    jumped = previous is not None and warm.loss - previous.loss > options.jump_tolerance
    if previous is not None and (cold_start or jumped or not warm.ok):
        # From the cold-start values but with the current curvature: a cheap
        # probe of the other basin (L-BFGS-B takes over if BFGS does not converge).
        optima.append(fit_from(initial, data, options, start.curvature, density))
    evaluations = sum(r.evaluations for r in optima)
    usable = sorted((r for r in optima if r.ok), key=lambda r: r.loss)
    if not usable:
        return FitResult(start.hp, warm.loss, False, evaluations, start.curvature, start.rival)
    best = usable[0]
    rivals = [
        r for r in usable[1:] if _distinct(r, best) and r.loss - best.loss <= options.rival_margin
    ]
    rival = rivals[0] if rivals else None
    return FitResult(best.hp, best.loss, True, evaluations, best.curvature, rival)


class FitHistory:
    """A map's sequence of fits: which are cold-started, the last optimum and its rival.

    The first ``cold_start_first`` fits and every ``cold_start_every``-th one
    also cold-start; each fit warm-starts from the last (see
    :func:`fit_hyperparameters`).

    Args:
        options: Fit options.
        cold_start_every: Cold-start every ``k``-th fit too (0: never on a schedule).
        cold_start_first: Cold-start each of the first ``k`` fits too.
    """

    def __init__(self, options: FitOptions, cold_start_every: int, cold_start_first: int) -> None:
        self.options = options
        self.cold_start_every = cold_start_every
        self.cold_start_first = cold_start_first
        self.last: FitResult | None = None
        self.count = 0
        self.evaluations = 0

    def fit(
        self,
        data: Any,
        density: Density = log_posterior_density,
        initial: Hyperparameters | None = None,
    ) -> FitResult:
        """One more fit on ``data``; the last optimum moves only if this one is usable.

        Args:
            data: What ``density`` is evaluated on.
            density: What is maximised (the exact GP's log posterior density by default).
            initial: Where a cold start begins (None: :meth:`Hyperparameters.initial`).
        """
        every, first = self.cold_start_every, self.cold_start_first
        cold = self.count < max(first, 1) or (every > 0 and self.count % every == 0)
        result = fit_hyperparameters(
            self.last, data, self.options, cold, initial=initial, density=density
        )
        self.count += 1
        self.evaluations += result.evaluations
        if result.ok:
            self.last = result
        return result
