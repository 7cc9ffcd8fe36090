"""The posterior over the fixed candidates, kept by a map and read by its BoTorch model.

An acquisition over the candidates asks the model for the posterior at (a
subset of) the very points whose posterior the map keeps up to date after
every sample. :class:`CandidateIndex` finds query points among the candidates
exactly and vectorised, so the model answers those queries by a lookup, O(c),
instead of recomputing an O(c m^2) posterior that the map already holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

#: A lookup table may have at most this many cells per candidate (a regular grid has 1).
MAX_TABLE_CELLS_PER_CANDIDATE = 4


class CandidateIndex:
    """Exact lookup of points among a fixed `c x d` candidate set.

    Each axis's distinct coordinates are sorted once; a point's cell is found
    by binary search per axis, and a table over the cells (the full lattice
    of the axes' values, kept where it has at most
    :data:`MAX_TABLE_CELLS_PER_CANDIDATE` cells per candidate, as any
    rectangular grid does) gives its index. Candidates off such a lattice are
    found through a dictionary instead.

    Args:
        candidates: `c x d` Tensor of candidate points.
    """

    def __init__(self, candidates: Tensor) -> None:
        self.candidates = candidates
        c, d = candidates.shape
        self.axes = [torch.unique(candidates[:, k]) for k in range(d)]
        cells = math.prod(len(a) for a in self.axes)
        self.table: Tensor | None = None
        self.lookup: dict[tuple[float, ...], int] | None = None
        if cells <= MAX_TABLE_CELLS_PER_CANDIDATE * max(c, 1):
            codes, ok = self._codes(candidates)
            table = torch.full((cells,), -1, dtype=torch.long)
            table[codes] = torch.arange(c)
            self.table = table
        else:
            self.lookup = {}
            for i, p in enumerate(candidates.tolist()):
                self.lookup.setdefault(tuple(p), i)

    def _codes(self, X: Tensor) -> tuple[Tensor, Tensor]:
        code = torch.zeros(X.shape[0], dtype=torch.long)
        ok = torch.ones(X.shape[0], dtype=torch.bool)
        for k, axis in enumerate(self.axes):
            pos = torch.searchsorted(axis, X[:, k].contiguous()).clamp_(max=len(axis) - 1)
            ok &= axis[pos] == X[:, k]
            code = code * len(axis) + pos
        return code, ok

    def find(self, X: Tensor) -> Tensor | None:
        """Indices of the `n x d` points ``X`` among the candidates, or None if any is not one.

        Args:
            X: `n x d` Tensor of points (compared exactly).

        Returns:
            An `n` long Tensor, or None.
        """
        if X.shape[-1] != self.candidates.shape[-1]:
            return None
        if self.lookup is not None:
            found = [self.lookup.get(tuple(p), -1) for p in X.tolist()]
            return None if -1 in found else torch.tensor(found, dtype=torch.long)
        assert self.table is not None
        code, ok = self._codes(X.to(self.candidates.dtype))
        if not bool(ok.all()):
            return None
        index = self.table[code]
        return None if bool((index < 0).any()) else index


@dataclass(frozen=True)
class CandidatePosterior:
    """The map's posterior of ``f`` on its candidates at one moment (raw units).

    Args:
        index: Where query points sit among the candidates.
        mean: `c` Tensor of posterior means.
        variance: `c` Tensor of latent posterior variances.
    """

    index: CandidateIndex
    mean: Tensor
    variance: Tensor

    def at(self, X: Tensor) -> tuple[Tensor, Tensor] | None:
        """Mean and variance at `batch x d` points ``X`` (any batch shape), or None if any
        point is not a candidate."""
        flat = X.reshape(-1, X.shape[-1])
        index = self.index.find(flat)
        if index is None:
            return None
        batch = X.shape[:-1]
        return self.mean[index].reshape(batch), self.variance[index].reshape(batch)
