"""Rank-one changes of a lower Cholesky factor: a new point appended, one diagonal changed.

Between two hyperparameter fits the map's covariance ``A = sigma_f^2 R +
diag(s^2 / n_i)`` over its distinct points changes in two ways only:

- a new distinct point adds a row and a column: the factor gains one row,
  ``l = L^{-1} k`` and ``sqrt(a - l.l)`` (O(m^2), :func:`append`);
- one more measurement at a known point ``i`` lowers that point's noise
  ``s^2 / n_i``: ``A + delta e_i e_i^T``, whose factor differs from ``L`` only
  from row ``i`` on (:func:`update_diagonal`, O((m - i)^2)).

Both return new arrays (the old factor stays valid for whoever holds it) and
raise :class:`numpy.linalg.LinAlgError` where the result would not be positive
definite, so the caller can fall back to a fresh factorisation.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dtrtrs

Array = NDArray[np.float64]


def solve_lower(L: Array, b: Array) -> Array:
    """``L^{-1} b`` for a lower-triangular ``L`` (LAPACK trtrs).

    Args:
        L: `m x m` lower-triangular factor.
        b: `m` or `m x k` right-hand side.
    """
    x, info = dtrtrs(L, b, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"trtrs failed with info={info}")
    return x


def solve_factor(L: Array, b: Array) -> Array:
    """``A^{-1} b`` from the lower factor ``L`` of ``A`` (two triangular solves)."""
    x, info = dtrtrs(L, solve_lower(L, b), lower=1, trans=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"trtrs failed with info={info}")
    return x


def append(L: Array, column: Array, diagonal: float) -> tuple[Array, Array]:
    """The factor of ``[[A, k], [k^T, a]]`` from the factor ``L`` of ``A``.

    Args:
        L: `m x m` lower factor of ``A``.
        column: `m` covariances ``k`` of the new point with the old ones.
        diagonal: ``a``, the new point's own variance (noise included).

    Returns:
        The `(m + 1) x (m + 1)` factor and ``l = L^{-1} k`` (its new row's first `m` entries).

    Raises:
        numpy.linalg.LinAlgError: If the bordered matrix is not positive definite
            (to rounding).
    """
    m = L.shape[0]
    row = solve_lower(L, column) if m else np.zeros(0)
    pivot = diagonal - float(row @ row)
    if not pivot > 1e-12 * max(diagonal, 1e-300):
        raise np.linalg.LinAlgError(f"appended point leaves a pivot of {pivot!r}")
    out = np.zeros((m + 1, m + 1))
    out[:m, :m] = L
    out[m, :m] = row
    out[m, m] = math.sqrt(pivot)
    return out, row


def update_diagonal(L: Array, i: int, delta: float) -> Array:
    """The factor of ``A + delta e_i e_i^T`` from the factor ``L`` of ``A``.

    Rows before ``i`` are unchanged; row ``i`` is rescaled, and the trailing
    block takes the rank-one up- or downdate ``L33 L33^T + (1 - r^2) l32
    l32^T`` with ``r = L_ii / L'_ii`` (a downdate when ``delta < 0``, the case
    of a replicate), done column by column by the classic rotations.

    Args:
        L: `m x m` lower factor of ``A``.
        i: The changed diagonal entry.
        delta: Its change.

    Raises:
        numpy.linalg.LinAlgError: If the result is not positive definite.
    """
    out = L.copy()
    old = out[i, i]
    new_sq = old * old + delta
    if not new_sq > 0:
        raise np.linalg.LinAlgError(f"diagonal update leaves {new_sq!r} at row {i}")
    new = math.sqrt(new_sq)
    ratio = old / new
    out[i, i] = new
    below = out[i + 1 :, i]
    x = below.copy()  # l32 before the change
    below *= ratio
    weight = 1.0 - ratio * ratio
    if weight == 0.0 or x.size == 0:
        return out
    _rank_one(out[i + 1 :, i + 1 :], x * math.sqrt(abs(weight)), downdate=weight < 0)
    return out


def _rank_one(L: Array, x: Array, downdate: bool) -> None:
    """``L L^T +- x x^T`` in place (``x`` is overwritten): Givens or hyperbolic rotations."""
    sign = -1.0 if downdate else 1.0
    n = L.shape[0]
    for k in range(n):
        lkk = L[k, k]
        r_sq = lkk * lkk + sign * x[k] * x[k]
        if not r_sq > 0:
            raise np.linalg.LinAlgError(f"rank-one downdate is not positive definite at {k}")
        r = math.sqrt(r_sq)
        c, s = r / lkk, x[k] / lkk
        L[k, k] = r
        if k + 1 < n:
            col = L[k + 1 :, k]
            tail = x[k + 1 :]
            col += sign * s * tail
            col /= c
            tail *= c
            tail -= s * col
