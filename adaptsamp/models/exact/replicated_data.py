"""Sufficient statistics of replicated observations on a growing set of distinct points."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class ReplicatedData:
    """Distinct sample locations with the count, mean and scatter of their measurements.

    A GP with Gaussian noise depends on replicated measurements at one point only
    through their count ``n_i``, mean ``ybar_i`` and within-point sum of squares
    ``SS_i``; the training set therefore never grows past the distinct points,
    however often a point is revisited (MaxMean does that hundreds of times).
    Squared distances between distinct points, and from the fixed evaluation
    points to them, are grown one row at a time as points arrive.

    Args:
        lower: `d` array, lower corner of the normalising cube.
        extent: Side length of the normalising cube.
        eval_points: `c x d` array of fixed evaluation points (the candidates),
            whose cross-distances are cached; may be empty.
        capacity: Initial storage for distinct points (grows by doubling).
        pairwise: Keep the distinct points' squared distances to each other (an
            exact GP's; a sparse GP needs none).
        per_axis: Keep each axis' squared difference (`... x d`) instead of their sum
            (what a kernel of per-axis lengthscales takes).
    """

    def __init__(
        self,
        lower: Array,
        extent: float,
        eval_points: Array,
        capacity: int = 256,
        pairwise: bool = True,
        per_axis: bool = False,
    ) -> None:
        self.lower = np.asarray(lower, dtype=np.float64)
        self.extent = float(extent)
        self.eval_points = self._normalise(np.asarray(eval_points, dtype=np.float64))
        d = self.lower.shape[0]
        self._index: dict[tuple[float, ...], int] = {}
        self._points = np.empty((capacity, d))
        self._raw_points = np.empty((capacity, d))
        self._counts = np.zeros(capacity)
        self._means = np.zeros(capacity)
        self._m2 = np.zeros(capacity)
        self.pairwise = pairwise
        self.per_axis = per_axis
        self._tail: tuple[int, ...] = (d,) if per_axis else ()
        self._sqdist = np.zeros(((capacity, capacity) if pairwise else (0, 0)) + self._tail)
        self._eval_sqdist = np.zeros((self.eval_points.shape[0], capacity) + self._tail)
        self.num_distinct = 0
        self.num_observations = 0

    def _normalise(self, X: Array) -> Array:
        return (X - self.lower) / self.extent

    def add(self, x: Array, y: float) -> bool:
        """Add one measurement ``y`` at location ``x`` (`d`); True if ``x`` is new."""
        key = tuple(float(v) for v in x)
        i = self._index.get(key)
        is_new = i is None
        if i is None:
            i = self._append_point(np.asarray(x, dtype=np.float64))
            self._index[key] = i
        # Welford's update keeps SS_i accurate after hundreds of replicates.
        self._counts[i] += 1
        delta = y - self._means[i]
        self._means[i] += delta / self._counts[i]
        self._m2[i] += delta * (y - self._means[i])
        self.num_observations += 1
        return is_new

    def _append_point(self, x: Array) -> int:
        i = self.num_distinct
        if i == self._points.shape[0]:
            self._grow()
        xn = self._normalise(x)
        self._points[i] = xn
        self._raw_points[i] = x
        if self.pairwise:
            row = (self._points[: i + 1] - xn) ** 2
            row = row if self.per_axis else row.sum(-1)
            self._sqdist[i, : i + 1] = row
            self._sqdist[: i + 1, i] = row
        if self.eval_points.shape[0]:
            cross = (self.eval_points - xn) ** 2
            self._eval_sqdist[:, i] = cross if self.per_axis else cross.sum(-1)
        self.num_distinct += 1
        return i

    def _grow(self) -> None:
        cap = 2 * self._points.shape[0]
        m = self.num_distinct

        def grown(a: Array, shape: tuple[int, ...]) -> Array:
            out = np.zeros(shape)
            out[tuple(slice(0, s) for s in a.shape)] = a
            return out

        self._points = grown(self._points, (cap, self._points.shape[1]))
        self._raw_points = grown(self._raw_points, (cap, self._raw_points.shape[1]))
        self._counts = grown(self._counts, (cap,))
        self._means = grown(self._means, (cap,))
        self._m2 = grown(self._m2, (cap,))
        if self.pairwise:
            self._sqdist = grown(self._sqdist[:m, :m], (cap, cap) + self._tail)
        shape = (self._eval_sqdist.shape[0], cap) + self._tail
        self._eval_sqdist = grown(self._eval_sqdist, shape)

    # Views of the filled part -------------------------------------------------
    @property
    def points(self) -> Array:
        """`m x d` normalised distinct points."""
        return self._points[: self.num_distinct]

    @property
    def raw_points(self) -> Array:
        """`m x d` distinct points as measured (not normalised)."""
        return self._raw_points[: self.num_distinct]

    @property
    def counts(self) -> Array:
        """`m` number of measurements at each distinct point."""
        return self._counts[: self.num_distinct]

    @property
    def means(self) -> Array:
        """`m` mean measurement at each distinct point (raw units)."""
        return self._means[: self.num_distinct]

    @property
    def within_ss(self) -> Array:
        """`m` within-point sum of squared deviations (raw units)."""
        return self._m2[: self.num_distinct]

    @property
    def sqdist(self) -> Array:
        """`m x m` squared distances between normalised distinct points (`m x m x d` per axis)."""
        m = self.num_distinct
        return self._sqdist[:m, :m]

    @property
    def eval_sqdist(self) -> Array:
        """`c x m` squared distances from the evaluation points to the distinct points
        (`c x m x d` per axis)."""
        return self._eval_sqdist[:, : self.num_distinct]

    def drop_distances(self) -> None:
        """Stop keeping the pairwise and evaluation-point distances (and free them)."""
        self.pairwise = False
        self._sqdist = np.zeros((0, 0) + self._tail)
        self.eval_points = self.eval_points[:0]
        self._eval_sqdist = np.zeros((0, self._points.shape[0]) + self._tail)

    def standardization(self) -> tuple[float, float]:
        """Mean and std of all raw measurements, exactly as BoTorch's ``Standardize``.

        One measurement, or a spread below 1e-8, gives a std of 1.
        """
        n_obs = self.num_observations
        if n_obs == 0:
            return 0.0, 1.0
        mean = float((self.counts * self.means).sum() / n_obs)
        if n_obs == 1:
            return mean, 1.0
        total_ss = self.within_ss.sum() + (self.counts * (self.means - mean) ** 2).sum()
        std = float(np.sqrt(total_ss / (n_obs - 1)))
        return mean, std if std >= 1e-8 else 1.0
