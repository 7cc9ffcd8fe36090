"""Source localisation: is the map's peak where a source is, for one source or many.

With one source the study's metric says the source is localised when the
candidate of highest posterior mean lies within 1 m of it. With several, each
source is judged on its own share of the candidates: the candidates nearer to
it than to any other source (its Voronoi cell among the sources). Source ``j``
is *found* when the candidate of highest posterior mean among the candidates
nearest to source ``j`` lies within the radius of it, and *all found* when
every source is. With one source every candidate is nearest to it, so
"found" is exactly the study's metric.
"""

from __future__ import annotations

import torch
from torch import Tensor

#: Distances are compared with this slack, so a candidate exactly 1 m away counts.
_TOLERANCE = 1e-9


def localized(
    mean: Tensor,
    candidates: Tensor,
    sources: Tensor,
    radius: float = 1.0,
    estimate: Tensor | None = None,
) -> bool:
    """Whether the candidate of highest posterior mean lies within ``radius`` of a source.

    This is the study's metric: with one source, ``sources_found(...)[0]``.

    Args:
        mean: `c` posterior means.
        candidates: `c x d` candidate points.
        sources: `k x d` true source positions (False if `k` is 0).
        radius: Localisation radius in metres (1 m in the study).
        estimate: `d` Tensor, a map's own source estimate (its mean function's) to
            judge instead of the peak of ``mean`` (None: the peak, the study's metric).
    """
    if sources.numel() == 0:
        return False
    best = candidates[int(torch.argmax(mean))] if estimate is None else estimate
    return bool(((sources - best).norm(dim=-1) <= radius + _TOLERANCE).any())


def nearest_source(candidates: Tensor, sources: Tensor) -> Tensor:
    """`c` long Tensor: the index of the source nearest to each candidate.

    Ties go to the lower source index.

    Args:
        candidates: `c x d` candidate points.
        sources: `k x d` source positions, `k >= 1`.
    """
    return torch.cdist(candidates, sources).argmin(dim=-1)


def sources_found(mean: Tensor, candidates: Tensor, sources: Tensor, radius: float = 1.0) -> Tensor:
    """`k` bool Tensor: whether each source is found by the map (see the module's definition).

    Source ``j`` is found when the candidate of highest posterior mean among
    the candidates nearest to it (:func:`nearest_source`; ties of the mean go
    to the lowest candidate index, as in :func:`localized`) lies within
    ``radius`` of it. A source no candidate is nearest to (it shares its
    position with a lower-indexed one) is not found.

    Args:
        mean: `c` posterior means.
        candidates: `c x d` candidate points.
        sources: `k x d` true source positions (an empty result if `k` is 0).
        radius: Localisation radius in metres (1 m in the study).
    """
    k = sources.shape[0]
    if k == 0:
        return torch.zeros(0, dtype=torch.bool)
    cells = nearest_source(candidates, sources)
    found = torch.zeros(k, dtype=torch.bool)
    for j in range(k):
        mine = cells == j
        if not bool(mine.any()):
            continue
        best = candidates[int(torch.where(mine, mean, -torch.inf).argmax())]
        found[j] = bool((best - sources[j]).norm() <= radius + _TOLERANCE)
    return found


def source_error(estimate: Tensor, sources: Tensor) -> float:
    """The distance from a source estimate to the nearest true source (metres).

    Args:
        estimate: `d` Tensor, the estimate (a map's ``source_estimate()``).
        sources: `k x d` true source positions, `k >= 1`.

    Raises:
        ValueError: If there is no source to compare with.
    """
    if sources.shape[0] == 0:
        raise ValueError("a source estimate needs a field with a source to compare with")
    return float((sources - estimate).norm(dim=-1).min())
