"""Voronoi partitions of the workspace: cells, membership and the FVP/DVP schemes; the
power diagram's cells (Voronoi cells with weights) for partitions of unequal robots."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
import torch
from shapely.errors import ShapelyError
from torch import Tensor

from adaptsamp.options import Switch
from adaptsamp.partition.partition import Generators, Partition, validate_bounds
from adaptsamp.registry import Registry


def _as_xy(tensor: Tensor, name: str) -> Tensor:
    """Return `tensor` as float64 with shape `k x 2`, or raise ValueError."""
    tensor = torch.as_tensor(tensor, dtype=torch.float64)
    if tensor.ndim != 2 or tensor.shape[1] != 2:
        raise ValueError(f"{name} must have shape k x 2, got {tuple(tensor.shape)}")
    return tensor


def _fmt(point: Tensor) -> str:
    """Format a `2` tensor as `(x, y)` for error messages."""
    return f"({point[0].item():g}, {point[1].item():g})"


def validate_sites(sites: Tensor, bounds: Tensor) -> None:
    """Check that sites define a proper partition of the workspace.

    Args:
        sites: `r x 2` generator sites (robot positions).
        bounds: `2 x 2` workspace rectangle `[[x_lo, y_lo], [x_hi, y_hi]]`.

    Raises:
        ValueError: If there are no sites, a site is not finite or lies outside
            the (closed) workspace, or two sites coincide.
    """
    sites = _as_xy(sites, "sites")
    bounds = validate_bounds(bounds).to(sites.device)
    if sites.shape[0] == 0:
        raise ValueError("a partition needs at least one robot, got 0 positions")
    for i, site in enumerate(sites):
        if not torch.isfinite(site).all():
            raise ValueError(f"robot {i} has a non-finite position {_fmt(site)}")
        if (site < bounds[0]).any() or (site > bounds[1]).any():
            raise ValueError(
                f"robot {i} at {_fmt(site)} lies outside the workspace "
                f"[{bounds[0, 0]:g}, {bounds[1, 0]:g}] x "
                f"[{bounds[0, 1]:g}, {bounds[1, 1]:g}]"
            )
    same = (sites[:, None, :] == sites[None, :, :]).all(dim=-1).triu(diagonal=1)
    if same.any():
        i, j = (int(k) for k in same.nonzero()[0])
        raise ValueError(
            f"robots {i} and {j} are both at {_fmt(sites[i])}; "
            "coincident robots make the Voronoi partition degenerate"
        )


def nearest_site(sites: Tensor, points: Tensor, weights: Tensor | None = None) -> Tensor:
    """Index of the nearest site for each point, ties going to the lowest index.

    With ``weights``, "nearest" is in the power distance ``|q - p_i|^2 - w_i``
    (the power diagram's cells, :func:`power_cells`).

    Args:
        sites: `r x 2` generator sites, `r >= 1`.
        points: `n x 2` query points.
        weights: `r` power weights in m^2 (None: all zero, the Voronoi cells).

    Returns:
        LongTensor of shape `n` on the device of `points`.

    Raises:
        ValueError: If a shape is wrong or there are no sites.
    """
    points = _as_xy(points, "points")
    sites = _as_xy(sites, "sites").to(points.device)
    if sites.shape[0] == 0:
        raise ValueError("nearest_site needs at least one site")
    w = None if weights is None else torch.as_tensor(weights, dtype=torch.float64)
    if w is not None and w.shape != (sites.shape[0],):
        raise ValueError(f"weights must have shape {sites.shape[0]}, got {tuple(w.shape)}")
    best = torch.zeros(points.shape[0], dtype=torch.long, device=points.device)
    # A running champion, replaced only on a strict win, is the argmin with
    # ties to the lowest index and always yields exactly one label per point.
    for j in range(1, sites.shape[0]):
        champion = sites[best]
        # |q-p_c|^2 - |q-p_j|^2 = (p_j-p_c).(2q-p_c-p_j): unlike subtracting
        # squared distances, its sign stays right for nearly coincident sites,
        # keeping labels consistent with the cell polygons; it is also exact
        # (so ties are exact) for grid points and grid-aligned sites.
        gap = ((sites[j] - champion) * (2 * points - champion - sites[j])).sum(dim=1)
        if w is not None:  # |q-p_c|^2 - w_c - (|q-p_j|^2 - w_j)
            gap = gap + (w[j] - w[best])
        best = torch.where(gap > 0, j, best)
    return best


def _halfplanes(sites: np.ndarray, i: int, centre: np.ndarray, radius: float) -> np.ndarray:
    """Rectangles standing in for `{q : |q - p_i| <= |q - p_j|}`, one per `j != i`.

    Each rectangle has one side on the bisector of `p_i, p_j` and extends
    `radius` from the bisector's point nearest `centre`, which must exceed the
    distance from that point to any workspace point.

    Args:
        sites: `r x 2` float64 sites.
        i: Index of the site whose cell is built.
        centre: `2` centre of the workspace.
        radius: Half-width and depth of each rectangle.

    Returns:
        Object array of `r - 1` shapely polygons.
    """
    others = np.delete(sites, i, axis=0)
    normal = others - sites[i]
    # Rescale before normalising so subnormal offsets do not underflow to 0/0.
    normal = normal / np.abs(normal).max(axis=1, keepdims=True)
    normal = normal / np.hypot(normal[:, 0], normal[:, 1])[:, None]
    midpoint = (others + sites[i]) / 2.0
    return _rectangles(normal, midpoint, centre, radius)


def _rectangles(
    normal: np.ndarray, through: np.ndarray, centre: np.ndarray, radius: float
) -> np.ndarray:
    """Rectangles standing in for the half-planes `{q : n_k . (q - t_k) <= 0}`: one side on
    the line, `radius` from its point nearest `centre` along and across it.

    Args:
        normal: `k x 2` unit normals `n_k`, pointing out of the half-planes.
        through: `k x 2` points `t_k` of the lines.
        centre: `2` centre of the workspace.
        radius: Half-width and depth of each rectangle.
    """
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    foot = through + ((centre - through) * tangent).sum(axis=1, keepdims=True) * tangent
    along, away = radius * tangent, radius * normal
    corners = np.stack(
        [foot + along, foot - along, foot - along - away, foot + along - away], axis=1
    )
    return shapely.polygons(corners)


def _power_halfplanes(
    sites: np.ndarray,
    i: int,
    box: np.ndarray,
    centre: np.ndarray,
    radius: float,
    weights: np.ndarray,
) -> np.ndarray | None:
    """Rectangles standing in for `{q : |q - p_i|^2 - w_i <= |q - p_j|^2 - w_j}` for the
    `j != i` whose power bisector cuts the workspace; None if one excludes all of it.

    The power bisector is the ordinary one moved by `(w_i - w_j) / (2 |p_j - p_i|)`
    towards `p_j`; it may miss the workspace (then its half-plane holds all of
    it, or none). One that cuts it passes within half a diagonal of `centre`.

    Args:
        sites: `r x 2` float64 sites.
        i: Index of the site whose cell is built.
        box: `4 x 2` corners of the workspace.
        centre: `2` centre of the workspace.
        radius: Half-width and depth of each rectangle.
        weights: `r` float64 power weights.
    """
    others = np.delete(sites, i, axis=0)
    offset = others - sites[i]
    scale = np.abs(offset).max(axis=1)
    normal = offset / scale[:, None]
    length = np.hypot(normal[:, 0], normal[:, 1])
    normal = normal / length[:, None]
    midpoint = (others + sites[i]) / 2.0
    # The half-plane is n . q <= level (an infinite level for sites closer than
    # float resolution, whose bisector then lies outside).
    with np.errstate(divide="ignore", over="ignore"):
        shift = (weights[i] - np.delete(weights, i)) / (2.0 * scale * length)
    level = (normal * midpoint).sum(axis=1) + shift
    reach = box @ normal.T  # n . corner, 4 x (r - 1)
    if (reach.min(axis=0) > level).any():
        return None
    cuts = reach.max(axis=0) > level
    through = midpoint[cuts] + normal[cuts] * shift[cuts, None]
    return _rectangles(normal[cuts], through, centre, radius)


def _largest_polygon(geometry: shapely.Geometry) -> shapely.Polygon:
    """Return `geometry` if it is a polygon, else its largest polygonal part."""
    if isinstance(geometry, shapely.Polygon):
        return geometry
    # Only reachable for numerically degenerate cells (sites closer than float
    # resolution), where overlay may emit lines/points next to the sliver.
    parts = [g for g in shapely.get_parts(geometry) if isinstance(g, shapely.Polygon)]
    return max(parts, key=lambda g: g.area, default=shapely.Polygon())


def _halfplane_cells(
    xy: np.ndarray, lo: np.ndarray, hi: np.ndarray, weights: np.ndarray | None = None
) -> list[shapely.Polygon]:
    """Cells as the box cut by the half-planes `{q : |q - p_i| <= |q - p_j|}` (or, with
    power weights, `{q : |q - p_i|^2 - w_i <= |q - p_j|^2 - w_j}`).

    Args:
        xy: `r x 2` float64 sites inside the box.
        lo: `2` lower corner of the workspace.
        hi: `2` upper corner of the workspace.
        weights: `r` float64 power weights, or None.

    Returns:
        `r` polygons (empty for a cell narrower than the rounding grid).
    """
    workspace = shapely.box(lo[0], lo[1], hi[0], hi[1])
    diagonal = float(np.hypot(*(hi - lo)))
    # Bisectors pass through a midpoint inside the box, so their point nearest
    # the centre is within half a diagonal of it: twice the diagonal is ample.
    radius, centre = 2.0 * diagonal, (lo + hi) / 2.0
    # Cells built one by one disagree in the last bits on shared vertices,
    # enough for GEOS overlays of neighbours (`a & b`, unions) to return wrong
    # areas. Rounding to a power-of-two grid ~1e-12 of the workspace makes the
    # copies identical while moving the cells far less than any tolerance.
    grid = 2.0 ** (np.floor(np.log2(diagonal)) - 40)
    box = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    cells = []
    # GEOS trips floating-point flags (numpy warns) while collapsing slivers
    # thinner than the grid; their empty result is the intended outcome.
    with np.errstate(all="ignore"):
        for i in range(len(xy)):
            planes = (
                _halfplanes(xy, i, centre, radius)
                if weights is None
                else _power_halfplanes(xy, i, box, centre, radius, weights)
            )
            if planes is None:
                cells.append(shapely.Polygon())
                continue
            cut = shapely.intersection_all([workspace, *planes])
            cells.append(_largest_polygon(shapely.set_precision(cut, grid)))
    return cells


def _geos_cells(xy: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> list[shapely.Polygon] | None:
    """Cells from `shapely.voronoi_polygons`, or None if GEOS cannot deliver them.

    Args:
        xy: `r x 2` float64 distinct sites inside the box.
        lo: `2` lower corner of the workspace.
        hi: `2` upper corner of the workspace.

    Returns:
        `r` clipped polygons in site order, or None.
    """
    margin = float(np.hypot(*(hi - lo)))
    envelope = shapely.box(*(lo - margin), *(hi + margin))
    workspace = shapely.box(lo[0], lo[1], hi[0], hi[1])
    try:
        regions = shapely.get_parts(
            shapely.voronoi_polygons(shapely.multipoints(xy), extend_to=envelope, ordered=True)
        )
        if not _regions_match_sites(regions, xy):
            return None
        cells = [_largest_polygon(r.intersection(workspace)) for r in regions]
    except ShapelyError:
        # TopologyException for sites ~1e-11 apart (raised by the diagram or
        # the clip); UnsupportedGEOSVersionError for `ordered` on GEOS < 3.12.
        return None
    # Gaps or overlaps would mean GEOS mishandled a near-degenerate layout.
    if abs(sum(c.area for c in cells) - workspace.area) > 1e-12 * workspace.area:
        return None
    return cells


def _regions_match_sites(regions: np.ndarray, xy: np.ndarray) -> bool:
    """Whether `regions` holds one valid region per site, in site order."""
    # One site yields the bare envelope, contrary to the docs ("empty"); these
    # checks keep the mapping safe whichever way GEOS behaves.
    return (
        len(regions) == len(xy)
        and bool(shapely.is_valid(regions).all())
        and bool(shapely.covers(regions, shapely.points(xy)).all())
    )


def voronoi_cells(sites: Tensor, bounds: Tensor) -> list[shapely.Polygon]:
    """Voronoi cells of `sites`, clipped to the workspace rectangle.

    The cells come from `shapely.voronoi_polygons(ordered=True)`, which
    computes each Voronoi vertex once, so neighbouring cells share bit-identical
    vertices and later overlays (unions, intersections) behave. Building each
    cell independently from half-planes gives 1-ulp vertex mismatches that
    make GEOS 3.14 overlays wrong for ~2% of random layouts (e.g. `a & b`
    returns all of `a` while `b & a` is empty). Half-planes, rounded to a fine
    grid so that shared vertices agree, are therefore only the fallback for
    inputs GEOS rejects, such as sites ~1e-11 apart; 1, 2 and collinear sites
    take the GEOS path.

    Args:
        sites: `r x 2` generator sites inside the workspace.
        bounds: `2 x 2` workspace rectangle `[[x_lo, y_lo], [x_hi, y_hi]]`.

    Returns:
        `r` polygons; entry `i` is the closed cell of site `i`.

    Raises:
        ValueError: If `validate_sites` rejects the sites.
    """
    validate_sites(sites, bounds)
    xy = _as_xy(sites, "sites").cpu().numpy()
    lo, hi = validate_bounds(bounds).cpu().numpy()
    cells = _geos_cells(xy, lo, hi)
    return cells if cells is not None else _halfplane_cells(xy, lo, hi)


def power_cells(sites: Tensor, weights: Tensor, bounds: Tensor) -> list[shapely.Polygon]:
    """Cells of the power diagram of ``sites`` with ``weights``, clipped to the workspace.

    Cell ``i`` is ``{q : |q - p_i|^2 - w_i <= |q - p_j|^2 - w_j for all j}``:
    an intersection of half-planes, so convex (possibly empty, or not holding
    its own site, when a neighbour's weight is much larger). Adding one
    constant to every weight changes nothing; equal weights give exactly
    :func:`voronoi_cells`. Labels consistent with these cells are
    :func:`nearest_site` with the same weights.

    Args:
        sites: `r x 2` generator sites inside the workspace.
        weights: `r` finite power weights in m^2.
        bounds: `2 x 2` workspace rectangle `[[x_lo, y_lo], [x_hi, y_hi]]`.

    Returns:
        `r` polygons; entry `i` is the closed cell of site `i`.

    Raises:
        ValueError: If `validate_sites` rejects the sites, or a weight is not finite.
    """
    validate_sites(sites, bounds)
    w = torch.as_tensor(weights, dtype=torch.float64).cpu()
    if w.shape != (sites.shape[0],) or not torch.isfinite(w).all():
        raise ValueError(f"weights must be {sites.shape[0]} finite numbers, got {w.tolist()}")
    if bool((w == w[0]).all()):
        return voronoi_cells(sites, bounds)
    xy = _as_xy(sites, "sites").cpu().numpy()
    lo, hi = validate_bounds(bounds).cpu().numpy()
    return _halfplane_cells(xy, lo, hi, w.numpy())


def _check_count(positions: Tensor, expected: int | None) -> Tensor:
    """Return `positions` as float64 `r x 2`, checking `r` against `expected`."""
    positions = _as_xy(positions, "positions")
    if expected is not None and positions.shape[0] != expected:
        raise ValueError(f"expected positions for {expected} robots, got {positions.shape[0]}")
    return positions


class _VoronoiPartition(Partition):
    """Partition into the Voronoi cells of `sites(positions)`."""

    def labels(self, positions: Tensor, points: Tensor) -> Tensor:
        """Index of the cell (robot) of each point (nearest site, ties -> lowest index).

        Args:
            positions: `r x 2` current robot positions.
            points: `n x 2` query points.

        Returns:
            LongTensor of shape `n`.
        """
        return nearest_site(self.sites(positions), points)

    def cells(self, positions: Tensor) -> list[shapely.Polygon]:
        """One Voronoi cell per robot, clipped to the workspace.

        Args:
            positions: `r x 2` current robot positions.

        Returns:
            `r` polygons; entry `i` is robot `i`'s cell.
        """
        return voronoi_cells(self.sites(positions), self.bounds)


class DynamicVoronoi(_VoronoiPartition):
    """Dynamic Voronoi partition (DVP): cells follow the robots' current positions."""

    def __init__(self, bounds: Tensor, initial_positions: Tensor | None = None) -> None:
        """Create the partition.

        Args:
            bounds: `2 x 2` workspace rectangle `[[x_lo, y_lo], [x_hi, y_hi]]`.
            initial_positions: Optional `r x 2` starting positions; if given they
                are validated and later calls must supply `r` positions.
        """
        super().__init__(bounds)
        self._num_robots: int | None = None
        if initial_positions is not None:
            validate_sites(initial_positions, self.bounds)
            self._num_robots = int(initial_positions.shape[0])

    def sites(self, positions: Tensor) -> Tensor:
        """The current positions themselves, validated, as float64 `r x 2`."""
        positions = _check_count(positions, self._num_robots)
        validate_sites(positions, self.bounds)
        return positions


class FixedVoronoi(_VoronoiPartition):
    """Fixed Voronoi partition (FVP): the initial positions' cells, kept for the run."""

    def __init__(self, bounds: Tensor, initial_positions: Tensor) -> None:
        """Create the partition and compute its cells once.

        Args:
            bounds: `2 x 2` workspace rectangle `[[x_lo, y_lo], [x_hi, y_hi]]`.
            initial_positions: `r x 2` starting positions, used as the sites.

        Raises:
            ValueError: If `validate_sites` rejects the initial positions.
        """
        super().__init__(bounds)
        validate_sites(initial_positions, self.bounds)
        self._sites = _as_xy(initial_positions, "initial_positions").clone()
        self._cells = voronoi_cells(self._sites, self.bounds)
        # Single entry: the engine queries the same candidate set every sample.
        self._label_cache: tuple[Tensor, Tensor] | None = None

    def sites(self, positions: Tensor) -> Tensor:
        """The initial positions `r x 2`; only checks the robot count of `positions`."""
        _check_count(positions, self._sites.shape[0])
        return self._sites.clone()

    def labels(self, positions: Tensor, points: Tensor) -> Tensor:
        """Index of the cell (robot) of each point (nearest site, ties -> lowest index).

        Args:
            positions: `r x 2` current robot positions (ignored apart from `r`).
            points: `n x 2` query points.

        Returns:
            LongTensor of shape `n`.
        """
        _check_count(positions, self._sites.shape[0])
        points = _as_xy(points, "points")
        # Keyed on value, not identity: an in-place edit or a recycled id()
        # must not return stale labels, and the O(n) compare is still cheaper.
        cached = self._label_cache
        if (
            cached is not None
            and cached[0].shape == points.shape
            and torch.equal(cached[0], points)
        ):
            return cached[1].clone()
        labels = nearest_site(self._sites, points)
        self._label_cache = (points.clone(), labels)
        return labels.clone()

    def cells(self, positions: Tensor) -> list[shapely.Polygon]:
        """The initial positions' cells, one per robot, clipped to the workspace."""
        _check_count(positions, self._sites.shape[0])
        return list(self._cells)


def voronoi(bounds: Tensor, team: Sequence[Any], fixed: Switch = False) -> Partition:
    """Voronoi cells of the robots, clipped to the workspace: of their start positions for
    the whole run (``fixed``, FVP), or of their positions at every request (DVP).

    Args:
        bounds: `2 x 2` workspace rectangle.
        team: The robots (their specs' ``start`` give the initial positions).
        fixed: Keep the initial cells.
    """
    starts = torch.tensor([list(r.start) for r in team], dtype=torch.float64)
    return FixedVoronoi(bounds, starts) if fixed else DynamicVoronoi(bounds, starts)


#: Partitions: factories called with the workspace ``bounds`` and the ``team`` (robot specs);
#: every one also takes the options of :class:`~adaptsamp.partition.partition.Generators`.
PARTITIONS: Registry[Partition] = Registry(
    "partition", context=("bounds", "team"), base=Partition, shared=("generators", Generators)
)
PARTITIONS.add("voronoi", voronoi)
