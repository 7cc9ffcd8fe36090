"""Where a robot measures along its path: at its waypoints, or every so many metres with
the distance since the last measurement carried from leg to leg."""

from __future__ import annotations

import pytest
import torch

from adaptsamp.graphs import EdgeGraph, Sensing

D = torch.float64


def _t(points) -> torch.Tensor:
    return torch.tensor(points, dtype=D)


def _walk(sensing: Sensing, legs, carried: float = 0.0):
    """Every measurement along ``legs`` in turn, and the distance carried after them."""
    taken = []
    for leg in legs:
        points, carried = sensing.points(_t(leg), carried)
        taken.append(points)
    return torch.cat(taken), carried


def test_at_waypoints_measures_each_waypoint_once():
    sensing = Sensing()
    assert sensing.at_waypoints
    points, carried = sensing.points(_t([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]]), carried=1.7)
    assert points.tolist() == [[3.0, 4.0]] and carried == 0.0
    # A leg that goes nowhere still measures where the robot is.
    points, _ = sensing.points(_t([[2.0, 2.0]]))
    assert points.tolist() == [[2.0, 2.0]] and points.dtype == D


def test_every_metre_along_a_hand_made_path_carries_the_residual_across_legs():
    # Legs of 2.5 m, 1.2 m (a corner inside it) and 0.4 m; one measurement per metre.
    legs = [
        [[0.0, 0.0], [2.5, 0.0]],
        [[2.5, 0.0], [3.0, 0.0], [3.0, 0.7]],
        [[3.0, 0.7], [3.0, 1.1]],
    ]
    sensing = Sensing(every_m=1.0)
    first, carried = sensing.points(_t(legs[0]))
    torch.testing.assert_close(first, _t([[1.0, 0.0], [2.0, 0.0]]))
    assert carried == pytest.approx(0.5)
    # 0.5 m carried: the next is 0.5 m into the second leg, at its corner; the rest of it
    # (0.7 m) holds none.
    second, carried = sensing.points(_t(legs[1]), carried)
    torch.testing.assert_close(second, _t([[3.0, 0.0]]))
    assert carried == pytest.approx(0.7)
    # 0.7 m carried: 0.3 m into the third leg.
    third, carried = sensing.points(_t(legs[2]), carried)
    torch.testing.assert_close(third, _t([[3.0, 1.0]]))
    assert carried == pytest.approx(0.1)
    # Walked in one go, the path gives the same points: the spacing holds across legs.
    whole, _ = _walk(sensing, legs)
    torch.testing.assert_close(whole, torch.cat([first, second, third]))
    # They lie at 1, 2, 3 and 4 m of path (of 4.1 m), as one spacing over the whole path.
    torch.testing.assert_close(whole, _t([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [3.0, 1.0]]))


def test_a_measurement_that_lands_on_a_vertex_is_taken_once():
    sensing = Sensing(every_m=0.5)
    points, carried = sensing.points(_t([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]))
    torch.testing.assert_close(points, _t([[0.5, 0.0], [1.0, 0.0], [1.0, 0.5], [1.0, 1.0]]))
    assert carried == pytest.approx(0.0, abs=1e-12)
    # The next leg's first measurement is a whole step on, not at its start.
    points, _ = sensing.points(_t([[1.0, 1.0], [1.0, 2.0]]), carried)
    torch.testing.assert_close(points, _t([[1.0, 1.5], [1.0, 2.0]]))


def test_a_tenth_of_a_metre_is_not_lost_to_rounding():
    points, carried = Sensing(every_m=0.1).points(_t([[0.0, 0.0], [0.7, 0.0]]))
    assert points.shape == (7, 2) and float(points[-1, 0]) == 0.7
    assert carried == pytest.approx(0.0, abs=1e-12)


def test_zero_length_segments_are_skipped_and_keep_the_residual():
    sensing = Sensing(every_m=1.0)
    repeated = [[0.0, 0.0], [0.0, 0.0], [0.6, 0.0], [0.6, 0.0], [0.6, 0.8], [0.6, 0.8]]
    points, carried = sensing.points(_t(repeated), carried=0.2)
    # 0.2 carried: 0.8 m on is 0.6 along x and 0.2 up.
    torch.testing.assert_close(points, _t([[0.6, 0.2]]))
    assert carried == pytest.approx(0.6)
    # A leg of one vertex, or of one place repeated, measures nothing and carries on.
    for still in ([[0.6, 0.8]], [[0.6, 0.8], [0.6, 0.8]]):
        points, after = sensing.points(_t(still), carried)
        assert points.shape == (0, 2) and after == carried


def test_a_leg_shorter_than_the_step_carries_its_length():
    points, carried = Sensing(every_m=2.0).points(_t([[0.0, 0.0], [0.3, 0.4]]), carried=0.5)
    assert points.shape == (0, 2) and carried == pytest.approx(1.0)


def test_an_overdue_measurement_is_taken_where_the_leg_starts():
    # More than a step since the last measurement: at once, then every step on -- never
    # behind the robot.
    points, carried = Sensing(every_m=0.5).points(_t([[0.0, 0.0], [1.2, 0.0]]), carried=0.7)
    torch.testing.assert_close(points, _t([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]))
    assert carried == pytest.approx(0.2)


def test_a_bad_carried_distance_is_refused():
    for bad in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="carried must be a finite distance >= 0"):
            Sensing(every_m=1.0).points(_t([[0.0, 0.0], [1.0, 0.0]]), carried=bad)


def test_along_a_graphs_route():
    # A route of three edges around a corner: 1 m, 1 m, then 1 m back along x.
    graph = EdgeGraph(
        _t([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
        torch.tensor([[0, 1], [1, 2], [2, 3]]),
    )
    leg = graph.polyline([0, 3])
    assert leg.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]
    points, carried = Sensing(every_m=0.75).points(leg)
    torch.testing.assert_close(points, _t([[0.75, 0.0], [1.0, 0.5], [0.75, 1.0], [0.0, 1.0]]))
    assert carried == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_a_spacing_that_is_not_a_positive_distance_is_refused(bad):
    with pytest.raises(ValueError, match="every_m must be a finite number > 0"):
        Sensing(every_m=bad)
