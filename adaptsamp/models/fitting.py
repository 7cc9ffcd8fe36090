"""Maximum-marginal-likelihood hyperparameter fits on replicated data (warm + cold)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from adaptsamp.models import priors as P
from adaptsamp.models.exact import Standardized, log_posterior_density
from adaptsamp.models.priors import Hyperparameters

Array = NDArray[np.float64]

# Box on log [l, sigma_f^2, s^2]: the lower ends are BoTorch's constraints; the
# upper ends only keep pure-MLE fits from drifting to overflow.
LOG_BOUNDS = [
    (math.log(P.MIN_LENGTHSCALE), math.log(1e2)),
    (math.log(1e-6), math.log(1e4)),
    (math.log(P.MIN_NOISE), math.log(1e2)),
]
_LOG_LOWER, _LOG_UPPER = np.array(LOG_BOUNDS).T
FAILED_LOSS = 1e25  # returned where A is not PD, so the line search backs off


@dataclass(frozen=True)
class FitSettings:
    """How the map re-learns its hyperparameters.

    Args:
        use_priors: MAP with the hyperpriors (True) or pure maximum likelihood.
        refit_every: Re-learn after every ``k``-th sample (1: the faithful setting).
        cold_start_every: Also fit from the cold-start values every ``k``-th
            refit and keep the better optimum (0: never on a schedule).
        cold_start_first: Also cold-start each of the first ``k`` refits, while
            the data are few and the optimum still moves far between samples.
        jump_tolerance: Also cold-start when the warm fit's loss per datum
            rose by more than this since the last fit (a stuck warm start).
        max_iterations: L-BFGS-B iteration cap per fit.
    """

    use_priors: bool = True
    refit_every: int = 1
    cold_start_every: int = 25
    cold_start_first: int = 5
    jump_tolerance: float = 0.25
    max_iterations: int = 200


@dataclass(frozen=True)
class FitResult:
    """Outcome of one fit: the optimum, its loss per datum, and whether it is usable."""

    hp: Hyperparameters
    loss: float
    ok: bool
    evaluations: int
    scale: Array | None = None


def _to_theta(hp: Hyperparameters) -> Array:
    theta = np.log([hp.lengthscale, hp.outputscale, hp.noise])
    return np.clip(theta, _LOG_LOWER, _LOG_UPPER)


def _from_theta(theta: Array) -> Hyperparameters:
    ls, sf2, s2 = np.exp(theta)
    return Hyperparameters(float(ls), float(sf2), float(s2))


def fit_from(
    start: Hyperparameters,
    data: Standardized,
    settings: FitSettings,
    scale: Array | None = None,
) -> FitResult:
    """L-BFGS-B on ``-(log p(y) + log prior) / N`` from ``start`` (BoTorch's loss scale).

    Args:
        start: Where the optimiser starts.
        data: Standardised replicated data.
        settings: Fit settings.
        scale: `3` per-parameter scales of the log-parameters; the optimiser
            works on ``theta / scale``. The previous fit's curvature (the
            diagonal of L-BFGS's inverse Hessian) makes a warm start converge
            in fewer steps; it changes the path, not the objective.
    """
    n_obs = data.num_observations
    s = np.ones(3) if scale is None else scale

    def loss(z: Array) -> tuple[float, Array]:
        try:
            value, grad = log_posterior_density(_from_theta(z * s), data, settings.use_priors)
        except np.linalg.LinAlgError:
            return FAILED_LOSS, np.zeros(3)
        if not math.isfinite(value):
            return FAILED_LOSS, np.zeros(3)
        return -value / n_obs, -grad * s / n_obs

    res = minimize(
        loss,
        _to_theta(start) / s,
        jac=True,
        method="L-BFGS-B",
        bounds=list(zip(_LOG_LOWER / s, _LOG_UPPER / s, strict=True)),
        options={"maxiter": settings.max_iterations},
    )
    theta = res.x * s
    ok = bool(np.isfinite(theta).all() and math.isfinite(res.fun) and res.fun < FAILED_LOSS)
    curvature = np.diag(res.hess_inv.todense()) * s**2 if ok else None
    new_scale = None if curvature is None else np.sqrt(np.clip(curvature, 1e-4, 1e2))
    return FitResult(_from_theta(theta), float(res.fun), ok, int(res.nfev), new_scale)


def fit_hyperparameters(
    previous: Hyperparameters,
    previous_loss: float | None,
    data: Standardized,
    settings: FitSettings,
    cold_start: bool,
    scale: Array | None = None,
) -> FitResult:
    """Warm-started fit, guarded by a cold start on schedule or on a loss jump.

    Args:
        previous: Hyperparameters of the last fit (the warm start).
        previous_loss: Its loss per datum, or None before the first fit.
        data: Standardised replicated data.
        settings: Fit settings.
        cold_start: Whether the schedule asks for a cold start now.
        scale: The last fit's parameter scales for the warm start (see
            :func:`fit_from`).

    Returns:
        The better of the warm and (if run) the cold fit; ``ok`` is False if
        neither produced a finite optimum.
    """
    warm = fit_from(previous, data, settings, scale)
    jumped = previous_loss is not None and warm.loss - previous_loss > settings.jump_tolerance
    if not (cold_start or jumped or not warm.ok):
        return warm
    cold = fit_from(Hyperparameters.initial(), data, settings)
    candidates = [r for r in (warm, cold) if r.ok]
    if not candidates:
        return FitResult(previous, warm.loss, False, warm.evaluations + cold.evaluations)
    best = min(candidates, key=lambda r: r.loss)
    evaluations = warm.evaluations + cold.evaluations
    return FitResult(best.hp, best.loss, True, evaluations, best.scale)
