"""A workspace that is a site: its candidates are the grid points inside its polygon."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import shapely
import torch
from torch import Tensor

from adaptsamp.geo.site import Site
from adaptsamp.workspace import DTYPE, Workspace


@dataclass(frozen=True)
class GeoWorkspace(Workspace):
    """The workspace of a :class:`~adaptsamp.geo.site.Site`, in its local frame (metres).

    Its rectangle (:attr:`bounds`) is the site's extent; its candidates are the
    points of the grid over that rectangle that lie in the polygon and outside
    its holes (boundaries included), in the rectangle's order (row by row); and
    :meth:`contains` is the polygon's, so a session refuses a point in a hole.

    Args:
        x: ``(x_lo, x_hi)``: the site's extent in metres.
        y: ``(y_lo, y_hi)``.
        spacing: Grid spacing of the candidates in metres.
        site: The site.
    """

    site: Site | None = field(default=None, compare=False)

    @classmethod
    def of(cls, site: Site, spacing: float) -> GeoWorkspace:
        """The workspace of ``site`` with candidates ``spacing`` m apart."""
        return cls(site.x, site.y, spacing, site)

    @property
    def _site(self) -> Site:
        if self.site is None:
            raise ValueError("a GeoWorkspace needs its site")
        return self.site

    def candidates(self) -> Tensor:
        """`n x 2` Tensor of the grid points in the site, row-major (``y`` outer)."""
        return self._candidates

    @cached_property
    def _candidates(self) -> Tensor:
        grid = super().candidates()
        inside = self._site.covers(grid[:, 0].numpy(), grid[:, 1].numpy())
        return grid[torch.from_numpy(inside)]

    def contains(self, points: Tensor, tol: float = 1e-9) -> Tensor:
        """`n` bool Tensor: whether each of the `n x 2` ``points`` lies in the site."""
        if points is self._candidates:  # a session asks it of its candidates at every step
            return torch.ones(len(points), dtype=torch.bool)
        in_box = super().contains(points, tol)
        if not bool(in_box.any()):
            return in_box
        xy = points.detach().to(DTYPE).numpy()
        covered = self._site.covers(xy[:, 0], xy[:, 1])
        if tol > 0 and not covered.all():
            # On the boundary to rounding (a vertex projected back, a mid-leg position).
            rest = ~covered
            covered[rest] = shapely.dwithin(self._site.polygon, shapely.points(xy[rest]), tol)
        return in_box & torch.from_numpy(covered)
