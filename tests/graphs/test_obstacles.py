"""The free space: points, segments and polylines against real Shapely obstacles, and the
config's obstacles checked one problem at a time."""

from __future__ import annotations

import pytest
import shapely
import torch

from adaptsamp.graphs import FreeSpace, obstacle_polygons
from adaptsamp.located import LocatedError

BOUNDS = torch.tensor([[0.0, 0.0], [10.0, 10.0]], dtype=torch.float64)
#: A square wall in the middle and an L-shaped one.
SQUARE = [[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]]
ELL = [[1.0, 7.0], [3.0, 7.0], [3.0, 8.0], [2.0, 8.0], [2.0, 9.0], [1.0, 9.0]]


def _free() -> FreeSpace:
    return FreeSpace(BOUNDS, obstacle_polygons([SQUARE, ELL], BOUNDS))


def _t(points):
    return torch.tensor(points, dtype=torch.float64)


def test_the_free_space_is_the_rectangle_minus_the_obstacles():
    free = _free()
    assert free.area == pytest.approx(100.0 - 4.0 - 3.0)
    inside = free.contains(_t([[5.0, 5.0], [1.5, 8.5], [2.5, 8.5], [0.0, 0.0], [11.0, 5.0]]))
    assert inside.tolist() == [False, False, True, True, False]


def test_an_obstacles_boundary_is_free():
    free = _free()
    assert free.contains(_t([[4.0, 5.0], [6.0, 6.0]])).tolist() == [True, True]
    assert free.blocking([5.0, 5.0]) == 0 and free.blocking([1.5, 8.5]) == 1
    assert free.blocking([4.0, 5.0]) is None


def test_segments_through_along_and_around_an_obstacle():
    free = _free()
    a = _t([[0.0, 5.0], [4.0, 3.0], [3.0, 4.0], [4.0, 4.0], [0.0, 0.0], [5.0, 5.0], [9.0, 9.0]])
    b = _t([[10.0, 5.0], [4.0, 7.0], [7.0, 4.0], [6.0, 6.0], [10.0, 3.0], [5.0, 5.0], [9.0, 9.0]])
    # Through the square; along its wall; touching its corner; across its diagonal; in the
    # open; a zero-length one inside it; a zero-length one in the open.
    expected = [False, True, True, False, True, False, True]
    assert free.segments_free(a, b).tolist() == expected
    assert free.segment_free([0.0, 5.0], [10.0, 5.0]) is False
    assert free.segment_free(torch.tensor([0.0, 0.0]), torch.tensor([3.0, 3.0])) is True


def test_a_segment_between_two_obstacles_that_share_an_edge_is_blocked():
    left = [[2.0, 2.0], [5.0, 2.0], [5.0, 8.0], [2.0, 8.0]]
    right = [[5.0, 2.0], [8.0, 2.0], [8.0, 8.0], [5.0, 8.0]]
    free = FreeSpace(BOUNDS, obstacle_polygons([left, right], BOUNDS))
    assert not free.segment_free([5.0, 0.0], [5.0, 10.0])
    assert free.segment_free([0.0, 1.0], [10.0, 1.0])


def test_a_polyline_is_free_when_every_leg_is():
    free = _free()
    around = _t([[3.0, 3.0], [7.0, 3.0], [7.0, 7.0]])
    through = _t([[3.0, 3.0], [7.0, 7.0]])
    assert free.path_free(around) and not free.path_free(through)
    assert free.path_free(_t([[0.5, 0.5]])) and not free.path_free(_t([[5.0, 5.0]]))


def test_a_sites_polygon_with_a_hole_is_the_region():
    site = shapely.Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(1, 1), (2, 1), (2, 2)]])
    free = FreeSpace(BOUNDS, obstacle_polygons([SQUARE], BOUNDS), region=site)
    assert free.area == pytest.approx(100.0 - 0.5 - 4.0)
    assert not free.contains(_t([[1.8, 1.2]]))[0]


def test_obstacles_that_cover_everything_leave_no_free_space():
    whole = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
    with pytest.raises(ValueError, match="cover the whole workspace"):
        FreeSpace(BOUNDS, obstacle_polygons([whole], BOUNDS))


def test_a_closed_ring_is_the_same_obstacle():
    (open_,) = obstacle_polygons([SQUARE], BOUNDS)
    (closed,) = obstacle_polygons([[*SQUARE, SQUARE[0]]], BOUNDS)
    assert open_.equals(closed)


@pytest.mark.parametrize(
    "rings, path, words",
    [
        ([SQUARE, [[4.0, 4.0], [6.0, 6.0], [6.0, 4.0], [4.0, 6.0]]], (1,), "edges cross"),
        ([[[1.0, 1.0], [2.0, 1.0], [12.0, 3.0]]], (0, 2), "outside the workspace"),
        ([[[1.0, 1.0], [2.0, float("nan")], [2.0, 3.0]]], (0, 1), "not a finite point"),
        ([[[1.0, 1.0], [2.0, 2.0], [1.0, 1.0]]], (0,), "at least 3 distinct"),
        ([[[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]], (0,), "no area"),
        ([[[1.0, 1.0], [2.0], [3.0, 3.0]]], (0, 1), "[x, y] in metres"),
    ],
)
def test_a_bad_obstacle_is_refused_at_its_index(rings, path, words):
    with pytest.raises(LocatedError) as err:
        obstacle_polygons(rings, BOUNDS)
    assert err.value.path == path
    assert words in err.value.message
