"""Box-constrained BFGS for the map's three log-hyperparameters, warm-started in curvature.

Between two samples the optimum moves little and the curvature of the loss
even less. Started from the last optimum *and* the last fit's inverse Hessian,
dense BFGS usually needs two to four evaluations of the loss, where L-BFGS-B
(which starts each run from an identity curvature) needs eight and scipy's
set-up per call costs about as much again. This module does only that; the
callers fall back to scipy's L-BFGS-B whenever it does not converge.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
#: ``x -> (loss, gradient)``.
LossAndGrad = Callable[[Array], tuple[float, Array]]

ARMIJO = 1e-4  # sufficient decrease of the backtracking line search
MIN_STEP = 1e-10  # a line search that backs off below this has failed


@dataclass(frozen=True)
class Minimum:
    """Where :func:`minimize_bfgs` stopped.

    Args:
        x: `p` final point.
        fun: Loss there.
        grad: `p` gradient there.
        inverse_hessian: `p x p` final BFGS inverse-Hessian estimate (warm start of the next fit).
        evaluations: Loss evaluations used.
        converged: Whether the projected gradient fell below the tolerance.
    """

    x: Array
    fun: float
    grad: Array
    inverse_hessian: Array
    evaluations: int
    converged: bool


def projected_gradient(x: Array, g: Array, lower: Array, upper: Array) -> Array:
    """``g`` with the components that push out of the box at an active bound set to 0."""
    if (x > lower).all() and (x < upper).all():
        return g  # the usual case, inside the box
    blocked = ((x <= lower) & (g > 0)) | ((x >= upper) & (g < 0))
    return np.where(blocked, 0.0, g)


def _direction(H: Array, g: Array, pg: Array) -> Array:
    """Quasi-Newton step on the free coordinates; steepest descent if that is not downhill."""
    free = pg != 0
    if free.all():
        p = -(H @ g)
    else:
        p = np.zeros_like(g)
        p[free] = -H[np.ix_(free, free)] @ g[free]
    return p if g @ p < 0 else -pg


def _bfgs_update(H: Array, s: Array, y: Array) -> Array:
    """The BFGS inverse-Hessian update; skipped unless the curvature ``s.y`` is positive.

    ``(I - rho s y^T) H (I - rho y s^T) + rho s s^T``, expanded to avoid the
    `p x p` products.
    """
    sy = float(s @ y)
    if sy <= 1e-12 * math.sqrt(float(s @ s) * float(y @ y)):
        return H
    Hy = H @ y
    return (
        H
        + ((sy + float(y @ Hy)) / sy**2) * np.outer(s, s)
        - (np.outer(Hy, s) + np.outer(s, Hy)) / sy
    )


def minimize_bfgs(
    fun: LossAndGrad,
    x0: Array,
    lower: Array,
    upper: Array,
    inverse_hessian: Array,
    gtol: float = 1e-6,
    max_iterations: int = 30,
) -> Minimum:
    """Minimise ``fun`` over the box ``[lower, upper]`` from ``x0``.

    Dense BFGS with a backtracking (Armijo) line search, steps projected onto
    the box and coordinates held at an active bound while the gradient pushes
    outwards. It stops when the largest projected-gradient component is below
    ``gtol``, after ``max_iterations`` steps, or when a line search fails.

    Args:
        fun: The loss and its gradient.
        x0: `p` start (clipped into the box).
        lower: `p` lower bounds.
        upper: `p` upper bounds.
        inverse_hessian: `p x p` positive-definite initial inverse Hessian.
        gtol: Tolerance on the projected gradient's largest component.
        max_iterations: Cap on the steps.
    """
    x = np.clip(x0, lower, upper)
    f, g = fun(x)
    H, evaluations = inverse_hessian, 1
    for _ in range(max_iterations + 1):
        pg = projected_gradient(x, g, lower, upper)
        if np.abs(pg).max() < gtol:
            return Minimum(x, f, g, H, evaluations, True)
        p, t = _direction(H, g, pg), 1.0
        while True:
            x_new = np.clip(x + t * p, lower, upper)
            f_new, g_new = fun(x_new)
            evaluations += 1
            if f_new <= f + ARMIJO * float(g @ (x_new - x)):
                break
            t *= 0.5
            if t < MIN_STEP:
                return Minimum(x, f, g, H, evaluations, False)
        H = _bfgs_update(H, x_new - x, g_new - g)
        x, f, g = x_new, f_new, g_new
    return Minimum(x, f, g, H, evaluations, False)
