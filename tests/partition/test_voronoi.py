"""Tests for the Voronoi partitions: membership, cell geometry and validation."""

from __future__ import annotations

import itertools
import math

import pytest
import shapely
import torch
from hypothesis import example, given, settings
from hypothesis import strategies as st
from torch import Tensor

from adaptsamp.partition import (
    PARTITIONS,
    DynamicVoronoi,
    FixedVoronoi,
    Partition,
    nearest_site,
    power_cells,
    validate_sites,
    voronoi_cells,
)
from adaptsamp.partition.voronoi import _geos_cells, _halfplane_cells
from adaptsamp.registry import Component
from adaptsamp.robots import RobotSpec, straight_line

BOUNDS = torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=torch.float64)
AREA = 9.0 * 14.0
WORKSPACE = shapely.box(0.0, 0.0, 9.0, 14.0)
# The study's 150 candidates, row by row (y outer, x inner).
GRID = torch.stack(
    torch.meshgrid(
        torch.arange(10, dtype=torch.float64),
        torch.arange(15, dtype=torch.float64),
        indexing="xy",
    ),
    dim=-1,
).reshape(-1, 2)
TOL = 1e-9
PROPERTY = settings(max_examples=50, deadline=None)
# GEOS flags underflow when measuring cells only ~1e-280 wide (sites closer
# than that); the cells themselves are exact, so the noise is silenced.
GEOS_UNDERFLOW = pytest.mark.filterwarnings("ignore:.*encountered in:RuntimeWarning")


def _coord(hi: float) -> st.SearchStrategy[float]:
    """Coordinates in `[0, hi]`, biased to grid values and the boundary."""
    return st.one_of(
        st.integers(0, int(hi)).map(float),
        st.sampled_from([0.0, hi]),
        st.floats(0.0, hi, allow_nan=False),
    )


def _as_positions(points: list[tuple[float, float]]) -> Tensor:
    return torch.tensor(points, dtype=torch.float64)


general = st.lists(st.tuples(_coord(9.0), _coord(14.0)), min_size=2, max_size=5, unique=True)
same_x = st.tuples(_coord(9.0), st.lists(_coord(14.0), min_size=2, max_size=5, unique=True)).map(
    lambda t: [(t[0], y) for y in t[1]]
)
same_y = st.tuples(_coord(14.0), st.lists(_coord(9.0), min_size=2, max_size=5, unique=True)).map(
    lambda t: [(x, t[0]) for x in t[1]]
)
diagonal = st.lists(st.integers(0, 9), min_size=2, max_size=5, unique=True).map(
    lambda ks: [(float(k), float(k)) for k in ks]
)
collinear = st.one_of(same_x, same_y, diagonal)


def _with_near_copy(
    points: list[tuple[float, float]], offset: float, angle: float
) -> list[tuple[float, float]]:
    """Append a copy of the first point moved by `offset`, clamped to the box."""
    x, y = points[0]
    copy = (
        min(max(x + offset * math.cos(angle), 0.0), 9.0),
        min(max(y + offset * math.sin(angle), 0.0), 14.0),
    )
    return [*points, copy]


# Sites ~1e-11 apart or closer make GEOS fail, so these take the fallback.
near_coincident = st.builds(
    _with_near_copy,
    general,
    st.sampled_from([1e-10, 1e-12, 1e-14, 1e-200]),
    st.floats(0.0, 2 * math.pi),
).filter(lambda ps: len(set(ps)) == len(ps))
any_positions = st.one_of(general, collinear, near_coincident).map(_as_positions)


def team_at(positions: Tensor) -> list[RobotSpec]:
    """Robots starting at ``positions`` (`r x 2`), for the partitions' ``team`` context."""
    return [
        RobotSpec(start=(float(x), float(y)), sample_time_s=1.0, motion=straight_line(1.0))
        for x, y in positions.tolist()
    ]


@PROPERTY
@given(positions=any_positions, fixed=st.booleans())
def test_every_candidate_in_exactly_one_cell(positions: Tensor, fixed: bool) -> None:
    voronoi = Component("voronoi", {"fixed": fixed})
    partition = PARTITIONS.build(voronoi, bounds=BOUNDS, team=team_at(positions))
    labels = partition.labels(positions, GRID)
    member = torch.stack([partition.contains(positions, i, GRID) for i in range(len(positions))])
    assert labels.dtype == torch.long and labels.shape == (len(GRID),)
    assert (member.sum(dim=0) == 1).all()
    assert torch.equal(member.int().argmax(dim=0), labels)


@GEOS_UNDERFLOW
@PROPERTY
@given(positions=any_positions)
# Layouts where independently built half-plane cells break GEOS overlays,
# either always (first two) or without the fallback's grid rounding.
@example(positions=_as_positions([(0.0, 0.0), (0.0, 14.0), (4.0, 13.0)]))
@example(positions=_as_positions([(0.0, 0.0), (0.0, 1.0), (9.0, 4.0)]))
@example(
    positions=_as_positions(
        [(4.0, 10.0), (4.647148587916701, 5.000865148380317)]
        + [(0.43581140394118967, 11.664457934690647)]
        + [(3.999999999999999, 10.000000000000002)]
    )
)
@example(
    positions=_as_positions(
        [(1.0, 9.859703585938123), (4.152479835509453, 1.0)]
        + [(6.655907715856617e-25, 0.0), (0.0, 0.0), (0.0, 1.0)]
    )
)
@example(
    positions=_as_positions(
        [(9.0, 0.0), (2.078704928576302, 0.6081172226984886)]
        + [(2.0633510856786392, 10.665822598530927)]
        + [(2.853997132739632, 5.613193108751295), (9.0, 7.146377173787088e-21)]
    )
)
def test_cells_tile_the_workspace(positions: Tensor) -> None:
    cells = voronoi_cells(positions, BOUNDS)
    assert len(cells) == len(positions)
    assert all(isinstance(c, shapely.Polygon) and c.is_valid for c in cells)
    assert abs(sum(c.area for c in cells) - AREA) < TOL
    assert abs(shapely.union_all(cells).area - AREA) < TOL
    assert shapely.difference(shapely.union_all(cells), WORKSPACE).area < TOL
    for a, b in itertools.combinations(cells, 2):
        assert a.intersection(b).area < TOL


@GEOS_UNDERFLOW
@PROPERTY
@given(positions=any_positions)
def test_polygons_agree_with_labels(positions: Tensor) -> None:
    cells = voronoi_cells(positions, BOUNDS)
    labels = nearest_site(positions, GRID)
    points = shapely.points(GRID.numpy())
    for i, cell in enumerate(cells):
        inside = shapely.contains(cell, points) & (shapely.distance(cell.exterior, points) > TOL)
        assert (labels[torch.from_numpy(inside)] == i).all()
        # Converse, up to rounding; an empty cell only arises for sites closer
        # than float resolution, whose tied candidates go to the lower index.
        if not cell.is_empty:
            mine = GRID[labels == i].numpy()
            assert (shapely.distance(cell, shapely.points(mine)) <= TOL).all()


@PROPERTY
@given(
    positions=st.lists(
        st.tuples(st.integers(0, 18), st.integers(0, 28)),
        min_size=2,
        max_size=5,
        unique=True,
    ).map(lambda ps: torch.tensor(ps, dtype=torch.float64) / 2)
)
def test_halfplane_fallback_matches_geos_cells(positions: Tensor) -> None:
    xy, (lo, hi) = positions.numpy(), BOUNDS.numpy()
    geos = _geos_cells(xy, lo, hi)
    assert geos is not None
    for ours, theirs, site in zip(_halfplane_cells(xy, lo, hi), geos, xy, strict=True):
        # Hausdorff rather than an overlay: overlays of ulp-apart copies of the
        # same polygon are what GEOS gets wrong.
        assert shapely.hausdorff_distance(ours, theirs) < TOL
        assert theirs.distance(shapely.Point(site)) < TOL


def test_single_robot_owns_the_workspace() -> None:
    positions = torch.tensor([[4.0, 5.0]], dtype=torch.float64)
    (cell,) = DynamicVoronoi(BOUNDS).cells(positions)
    assert cell.symmetric_difference(WORKSPACE).area < TOL
    assert (DynamicVoronoi(BOUNDS).labels(positions, GRID) == 0).all()


def test_sites_on_corners_and_near_coincident() -> None:
    corners = torch.tensor([[0.0, 0.0], [9.0, 14.0], [9.0, 0.0], [0.0, 14.0]])
    assert abs(sum(c.area for c in voronoi_cells(corners, BOUNDS)) - AREA) < TOL
    # GEOS raises a TopologyException here, so this exercises the fallback.
    close = torch.tensor([[1.0, 1.0], [1.0, 1.0 + 1e-13], [5.0, 5.0]], dtype=torch.float64)
    cells = voronoi_cells(close, BOUNDS)
    assert abs(sum(c.area for c in cells) - AREA) < TOL
    assert abs(shapely.union_all(cells).area - AREA) < TOL


ROBOTS = torch.tensor([[3.0, 2.0], [3.0, 10.0], [7.0, 7.0]], dtype=torch.float64)


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ((0.0, 0.0), 0),  # d^2 = 13, 109, 98
        ((9.0, 0.0), 0),  # d^2 = 40, 136, 53
        ((9.0, 14.0), 1),  # d^2 = 180, 52, 53
        ((5.0, 9.0), 1),  # d^2 = 53, 5, 8
        ((7.0, 7.0), 2),  # on robot 2
        ((6.0, 6.0), 2),  # d^2 = 25, 25, 2
        ((3.0, 6.0), 0),  # d^2 = 16, 16, 17: tie between 0 and 1
        ((0.0, 6.0), 0),  # d^2 = 25, 25, 50: tie between 0 and 1
    ],
)
def test_hand_checked_labels(point: tuple[float, float], expected: int) -> None:
    query = torch.tensor([point], dtype=torch.float64)
    assert nearest_site(ROBOTS, query).item() == expected
    assert DynamicVoronoi(BOUNDS).labels(ROBOTS, query).item() == expected


def test_hand_checked_cells_for_two_and_collinear_robots() -> None:
    two = torch.tensor([[3.0, 2.0], [3.0, 10.0]], dtype=torch.float64)
    low, high = voronoi_cells(two, BOUNDS)  # bisector y = 6
    assert low.symmetric_difference(shapely.box(0, 0, 9, 6)).area < TOL
    assert high.symmetric_difference(shapely.box(0, 6, 9, 14)).area < TOL
    line = torch.tensor([[4.0, 13.0], [4.0, 1.0], [4.0, 5.0]], dtype=torch.float64)
    areas = [c.area for c in voronoi_cells(line, BOUNDS)]  # bisectors y = 3, 9
    assert areas == pytest.approx([45.0, 27.0, 54.0], abs=TOL)


def test_ties_go_to_lowest_index_not_position() -> None:
    swapped = ROBOTS[[1, 0, 2]]  # robot 0 is now at (3, 10)
    query = torch.tensor([[3.0, 6.0], [0.0, 6.0]], dtype=torch.float64)
    assert nearest_site(swapped, query).tolist() == [0, 0]
    triangle = torch.tensor([[2.0, 0.0], [0.0, 2.0], [0.0, 0.0]], dtype=torch.float64)
    centre = torch.tensor([[1.0, 1.0]], dtype=torch.float64)  # equidistant from all
    assert nearest_site(triangle, centre).item() == 0
    assert nearest_site(triangle[[2, 1, 0]], centre).item() == 0


def test_nearest_site_accepts_float32_and_empty_points() -> None:
    labels = nearest_site(ROBOTS.float(), GRID.float())
    assert torch.equal(labels, nearest_site(ROBOTS, GRID))
    assert nearest_site(ROBOTS, torch.empty(0, 2)).shape == (0,)


def test_fixed_voronoi_ignores_current_positions() -> None:
    partition = FixedVoronoi(BOUNDS, ROBOTS)
    moved = torch.tensor([[8.0, 13.0], [0.0, 0.0], [4.0, 4.0]], dtype=torch.float64)
    assert torch.equal(partition.sites(moved), ROBOTS)
    assert torch.equal(partition.labels(moved, GRID), nearest_site(ROBOTS, GRID))
    for got, want in zip(partition.cells(moved), voronoi_cells(ROBOTS, BOUNDS), strict=True):
        assert got.equals(want)
    with pytest.raises(ValueError, match="3 robots, got 2"):
        partition.labels(moved[:2], GRID)


def test_dynamic_voronoi_follows_positions() -> None:
    partition = DynamicVoronoi(BOUNDS, ROBOTS)
    moved = torch.tensor([[8.0, 13.0], [0.0, 0.0], [4.0, 4.0]], dtype=torch.float64)
    assert torch.equal(partition.sites(moved), moved)
    assert torch.equal(partition.labels(moved, GRID), nearest_site(moved, GRID))
    assert partition.contains(moved, 0, torch.tensor([[9.0, 14.0]])).item()
    for got, want in zip(partition.cells(moved), voronoi_cells(moved, BOUNDS), strict=True):
        assert got.equals(want)


def test_fixed_voronoi_label_cache_is_not_stale() -> None:
    partition = FixedVoronoi(BOUNDS, ROBOTS)
    points = GRID.clone()
    first = partition.labels(ROBOTS, points)
    first.fill_(7)  # caller mutating the result must not poison the cache
    assert torch.equal(partition.labels(ROBOTS, points), nearest_site(ROBOTS, GRID))
    points[:] = torch.tensor([9.0, 14.0])  # in-place edit of the same tensor
    assert (partition.labels(ROBOTS, points) == 1).all()


def test_registry_builds_both_schemes() -> None:
    assert "voronoi" in PARTITIONS.names()
    for fixed, cls in [(True, FixedVoronoi), (False, DynamicVoronoi)]:
        voronoi = Component("voronoi", {"fixed": fixed})
        built = PARTITIONS.build(voronoi, bounds=BOUNDS, team=team_at(ROBOTS))
        assert isinstance(built, cls) and isinstance(built, Partition)
        assert torch.equal(built.sites(ROBOTS), ROBOTS)


def test_contains_rejects_unknown_robot() -> None:
    with pytest.raises(IndexError, match="robot index 3"):
        DynamicVoronoi(BOUNDS).contains(ROBOTS, 3, GRID)


@pytest.mark.parametrize(
    ("sites", "message"),
    [
        (torch.empty(0, 2), "at least one robot"),
        (torch.tensor([[3.0, 2.0], [9.5, 4.0]]), r"robot 1 at \(9.5, 4\) lies outside"),
        (torch.tensor([[-0.1, 0.0]]), r"robot 0 at \(-0.1, 0\) lies outside"),
        (torch.tensor([[3.0, 2.0], [1.0, 1.0], [3.0, 2.0]]), "robots 0 and 2"),
        (torch.tensor([[float("nan"), 1.0]]), "robot 0 has a non-finite"),
        (torch.zeros(3), "shape"),
    ],
)
def test_validate_sites_errors(sites: Tensor, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        validate_sites(sites, BOUNDS)
    with pytest.raises(ValueError, match=message):
        FixedVoronoi(BOUNDS, sites)
    with pytest.raises(ValueError, match=message):
        DynamicVoronoi(BOUNDS).labels(sites, GRID)


def test_validate_sites_accepts_boundary_positions() -> None:
    validate_sites(torch.tensor([[0.0, 0.0], [9.0, 14.0], [9.0, 7.5]]), BOUNDS)


def test_bad_bounds_are_rejected() -> None:
    with pytest.raises(ValueError, match="lower < upper"):
        DynamicVoronoi(torch.tensor([[0.0, 0.0], [0.0, 14.0]]))


# The power diagram (Voronoi cells with weights) ---------------------------------------
weights_of = st.lists(st.floats(-30.0, 30.0, allow_nan=False), min_size=5, max_size=5)


@GEOS_UNDERFLOW
@PROPERTY
@given(positions=general.map(_as_positions), raw=weights_of)
def test_power_cells_tile_the_workspace_and_agree_with_weighted_labels(
    positions: Tensor, raw: list[float]
) -> None:
    weights = torch.tensor(raw[: len(positions)], dtype=torch.float64)
    cells = power_cells(positions, weights, BOUNDS)
    assert all(isinstance(c, shapely.Polygon) and c.is_valid for c in cells)
    assert abs(sum(c.area for c in cells) - AREA) < 1e-9 * AREA
    for a, b in itertools.combinations(cells, 2):
        assert a.intersection(b).area < TOL
    labels = nearest_site(positions, GRID, weights)
    for point, label in zip(GRID.tolist(), labels.tolist(), strict=True):
        # A cell may be empty (a much heavier neighbour); a tie on its edge goes to it.
        if not cells[label].is_empty:
            assert cells[label].distance(shapely.Point(point)) <= 1e-9
    # The cells are convex: intersections of half-planes.
    assert all(c.is_empty or abs(c.convex_hull.area - c.area) < TOL for c in cells)


def test_power_distance_decides_the_labels() -> None:
    sites = torch.tensor([[2.0, 7.0], [7.0, 7.0]], dtype=torch.float64)
    # |q - p_0|^2 - w_0 = |q - p_1|^2 - w_1 at x = 4.5 + (w_0 - w_1) / 10: here x = 6.5.
    weights = torch.tensor([20.0, 0.0], dtype=torch.float64)
    left, right = power_cells(sites, weights, BOUNDS)
    assert shapely.hausdorff_distance(left, shapely.box(0.0, 0.0, 6.5, 14.0)) < TOL
    assert abs(right.area - 2.5 * 14.0) < TOL
    points = torch.tensor([[6.4, 3.0], [6.6, 3.0], [6.5, 3.0]], dtype=torch.float64)
    assert nearest_site(sites, points, weights).tolist() == [0, 1, 0]  # a tie -> lower index


@pytest.mark.parametrize("shift", [0.0, 5.0, -1e3])
def test_equal_weights_give_the_voronoi_cells_and_labels(shift: float) -> None:
    weights = torch.full((3,), shift, dtype=torch.float64)
    cells = power_cells(ROBOTS, weights, BOUNDS)
    for got, want in zip(cells, voronoi_cells(ROBOTS, BOUNDS), strict=True):
        assert got.equals(want)
    assert torch.equal(nearest_site(ROBOTS, GRID, weights), nearest_site(ROBOTS, GRID))


def test_a_common_shift_of_the_weights_changes_nothing() -> None:
    weights = torch.tensor([3.0, -8.0, 12.0], dtype=torch.float64)
    for a, b in zip(
        power_cells(ROBOTS, weights, BOUNDS),
        power_cells(ROBOTS, weights + 40.0, BOUNDS),
        strict=True,
    ):
        assert shapely.hausdorff_distance(a, b) < 1e-9
    assert torch.equal(
        nearest_site(ROBOTS, GRID, weights), nearest_site(ROBOTS, GRID, weights + 40)
    )


@pytest.mark.parametrize(
    ("weights", "message"),
    [
        (torch.tensor([0.0, float("nan"), 1.0]), "finite"),
        (torch.tensor([0.0, 1.0]), "3 finite numbers"),
    ],
)
def test_power_cells_refuse_bad_weights(weights: Tensor, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        power_cells(ROBOTS, weights, BOUNDS)
