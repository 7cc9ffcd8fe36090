"""The exact posterior kept up to date sample by sample between two hyperparameter fits.

At fixed hyperparameters a new sample changes the map's factor by one rank-one
step (:mod:`adaptsamp.models.exact.cholesky`): a new distinct point appends a row,
a replicate changes one diagonal entry ``s^2 / n_i``. The candidates'
posterior follows without an O(c m^2) recomputation: with ``q(x) = k_x^T
A^{-1} k_x`` (the variance the data explain),

- an appended point adds ``((k_xj - k_x^T A^{-1} k_j) / d)^2`` to ``q``, ``d``
  the factor's new pivot: O(m^2 + c m);
- a diagonal change ``delta`` at point ``i`` subtracts ``delta (k_x^T u)^2 /
  (1 + delta u_i)``, ``u = A^{-1} e_i`` (Sherman-Morrison): O(m^2 + c m);

and the mean ``k_x^T A^{-1} ybar`` is one O(m^2) solve and an O(c m) product,
since the standardisation moves every point mean at each sample. All of it is
in the GP's units; the map's standardisation is applied on prediction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dtrtrs

from adaptsamp.models.exact.cholesky import append, solve_factor, update_diagonal
from adaptsamp.models.exact.likelihood import (
    MIN_VARIANCE,
    PosteriorState,
    Standardized,
    log_likelihood_at,
    log_prior,
)
from adaptsamp.models.exact.replicated_data import ReplicatedData
from adaptsamp.models.kernels import SE, MapKernel
from adaptsamp.models.priors import Hyperparameters

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ExactPosterior:
    """The exact GP posterior at fixed hyperparameters on the distinct points and candidates.

    Built by :meth:`build` (one factorisation, as after a fit) and brought up
    to date by :meth:`update`, which returns a new object: a posterior handed
    out (to a BoTorch model) never changes.

    Args:
        state: Factor, weights and standardisation.
        counts: `m` replicate counts the factor holds.
        cross: `c x m0` covariances of the candidates with the points of the
            last factorisation (GP units).
        appended: `capacity x c` buffer whose first ``num_appended`` rows are the
            candidates' covariances with the points appended since.
        num_appended: How many rows of ``appended`` are this posterior's.
        explained: `c` ``q(x) = k_x^T A^{-1} k_x`` at the candidates.
        fresh: Whether it comes straight from a factorisation.
    """

    state: PosteriorState
    counts: Array
    cross: Array
    appended: Array
    num_appended: int
    explained: Array
    fresh: bool

    @property
    def hp(self) -> Hyperparameters:
        """The hyperparameters (GP units)."""
        return self.state.hp

    @property
    def num_points(self) -> int:
        """Distinct points in the factor."""
        return self.state.chol.shape[0]

    @property
    def kernel(self) -> MapKernel:
        """The GP's kernel."""
        return self.state.kernel

    @classmethod
    def build(
        cls,
        hp: Hyperparameters,
        standardized: Standardized,
        cross_sqdist: Array,
        kernel: MapKernel = SE,
        candidates: Array | None = None,
    ) -> ExactPosterior:
        """Factorise afresh: ``A``'s Cholesky factor, the weights and the candidates' ``q``.

        Args:
            hp: Hyperparameters (GP units).
            standardized: The data in the GP's units.
            cross_sqdist: `c x m` squared distances from the candidates to the points.
            kernel: The GP's kernel.
            candidates: `c x d` normalised candidates (what a located kernel takes besides
                the distances; a stationary kernel needs none).

        Raises:
            numpy.linalg.LinAlgError: If ``A`` is not positive definite.
        """
        state = PosteriorState.build(hp, standardized, kernel)
        cross = kernel.covariance_between(hp, cross_sqdist, candidates, standardized.points)
        V, info = dtrtrs(state.chol, cross.T, lower=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"trtrs failed with info={info}")
        explained = (V * V).sum(0)
        empty = np.zeros((0, cross.shape[0]))
        return cls(state, standardized.counts.copy(), cross, empty, 0, explained, True)

    # Prediction ---------------------------------------------------------------
    def _times_cross(self, w: Array) -> Array:
        return _times_cross(self.cross, self.appended[: self.num_appended], w)

    def predict(self) -> tuple[Array, Array]:
        """Posterior mean and latent variance of ``f`` at the candidates, raw units."""
        s = self.state
        mean = self._times_cross(s.alpha)
        var = np.maximum(s.kernel.prior_variance(s.hp) - self.explained, MIN_VARIANCE)
        return s.y_mean + s.y_std * mean, s.y_std**2 * var

    def predict_point(
        self, sqdist: Array, point: Array | None = None, points: Array | None = None
    ) -> tuple[float, float]:
        """Mean and latent variance of ``f`` at one point, standardised units.

        Args:
            sqdist: `m` squared distances from the point to the distinct points (`m x d` per
                axis).
            point: The `d` normalised point (for a located kernel).
            points: The `m x d` normalised distinct points (for a located kernel).
        """
        s = self.state
        k = s.kernel.covariance_between(s.hp, sqdist, point, points)
        v, info = dtrtrs(s.chol, k, lower=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"trtrs failed with info={info}")
        return float(k @ s.alpha), max(s.kernel.prior_variance(s.hp) - float(v @ v), MIN_VARIANCE)

    def loss(self, standardized: Standardized, use_priors: bool) -> float:
        """The fit's loss per datum, ``-(log p(y) + log prior) / N``, at these hyperparameters."""
        s = self.state
        value = log_likelihood_at(s.hp, standardized, s.chol, s.alpha)
        if use_priors:
            value += log_prior(s.hp)[0]
        return -value / standardized.num_observations

    # Updates ------------------------------------------------------------------
    def update(self, data: ReplicatedData, standardized: Standardized) -> ExactPosterior:
        """This posterior with the measurements added to ``data`` since, at the same
        hyperparameters: replicates as diagonal updates, new points as appends.

        Args:
            data: The map's replicated data (a superset of what this posterior holds).
            standardized: ``data`` in the GP's units.

        Raises:
            numpy.linalg.LinAlgError: If a step loses positive definiteness (rounding
                on a near-duplicate point): factorise afresh instead.
        """
        hp, m_old, kernel = self.hp, self.num_points, self.kernel
        L, explained = self.state.chol, self.explained.copy()
        changed = np.flatnonzero(data.counts[:m_old] != self.counts)
        for i in changed:
            delta = hp.noise * (1.0 / data.counts[i] - 1.0 / self.counts[i])
            unit = np.zeros(L.shape[0])
            unit[i] = 1.0
            u = solve_factor(L, unit)
            g = self._times_cross(u)
            explained -= delta * g * g / (1.0 + delta * u[i])
            L = update_diagonal(L, int(i), delta)
        appended, num = self.appended, self.num_appended
        for j in range(m_old, data.num_distinct):
            point = data.points[j]
            column = kernel.covariance_between(hp, data.sqdist[j, :j], point, data.points[:j])
            diagonal = kernel.prior_variance(hp) + hp.noise / data.counts[j]
            old = L
            L, row = append(old, column, diagonal)
            w, info = dtrtrs(old, row, lower=1, trans=1)
            if info != 0:
                raise np.linalg.LinAlgError(f"trtrs failed with info={info}")
            kc = kernel.covariance_between(hp, data.eval_sqdist[:, j], data.eval_points, point)
            r = (kc - _times_cross(self.cross, appended[:num], w)) / L[j, j]
            explained += r * r
            appended = _with_row(appended, num, kc)
            num += 1
        alpha = solve_factor(L, standardized.means)
        state = PosteriorState(hp, L, alpha, standardized.y_mean, standardized.y_std, kernel)
        counts = data.counts.copy()
        return ExactPosterior(state, counts, self.cross, appended, num, explained, False)


def _times_cross(cross: Array, appended: Array, w: Array) -> Array:
    """`c` products ``K_cm w`` of the candidates' covariances with an `m` vector: the
    `c x m0` block of the last factorisation and the rows appended since."""
    m0 = cross.shape[1]
    out = cross @ w[:m0]
    if appended.shape[0]:
        out = out + w[m0:] @ appended
    return out


def _with_row(buffer: Array, used: int, row: Array) -> Array:
    """``buffer`` with ``row`` written at ``used``, grown by doubling when full.

    Rows past ``used`` belong to no posterior yet, so writing there changes none.
    """
    if used == buffer.shape[0]:
        grown = np.zeros((max(8, 2 * used), buffer.shape[1]))
        grown[:used] = buffer[:used]
        buffer = grown
    buffer[used] = row
    return buffer


def standardised_residual(
    posterior: ExactPosterior,
    sqdist: Array,
    y_standardized: float,
    point: Array | None = None,
    points: Array | None = None,
) -> float:
    """``(y - mu(x)) / sqrt(sigma^2(x) + s^2)`` of a new measurement, GP units.

    Args:
        posterior: The posterior before the measurement.
        sqdist: `m` squared distances from its location to the distinct points.
        y_standardized: The measurement in the posterior's standardisation.
        point: Its `d` normalised location (for a located kernel).
        points: The `m x d` normalised distinct points (for a located kernel).
    """
    mean, var = posterior.predict_point(sqdist, point, points)
    return (y_standardized - mean) / math.sqrt(var + posterior.hp.noise)
