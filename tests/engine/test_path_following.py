"""A planning run: robots follow their planners' paths on a graph, measure along them at
the sensing spacing, keep to their path budget and end where they must."""

from __future__ import annotations

import math
from typing import Any

import pytest
import torch

from adaptsamp.cli import main
from adaptsamp.config.errors import ConfigError
from adaptsamp.config.loading import parse_study
from adaptsamp.planners import PLANNERS
from adaptsamp.planners.tour import TourPlanner
from adaptsamp.runs import resolve
from adaptsamp.runs.assemble import simulate
from adaptsamp.runs.resolve import expand

#: The unit square, a 11 x 11 grid, a fixed Matern-3/2 map: the planning task's setup, small.
UNIT = {
    "name": "planning",
    "seed": 5,
    "workspace": {"x": [0, 1], "y": [0, 1], "spacing": 0.1},
    "field": {"name": "wifi", "source": [0.6, 0.4]},
    "model": {
        "kernel": {"name": "matern", "nu": 1.5},
        "backend": {
            "mean": "zero",
            "units": "raw",
            "hyperparameters": {"lengthscale": 0.45, "outputscale": 1, "noise": 1e-6},
        },
    },
    "scenarios": {"RW": {"opening": "start", "team": {"starts": [[0, 0]]}}},
    "planning": {"sensing": {"every_m": 0.25}, "budget": {"distance_m": 2.5, "end": [1, 1]}},
    "sweep": {"scenarios": ["RW"], "variants": ["MaxVar"], "trials": 1},
}


def _study(**changes: Any) -> dict[str, Any]:
    data = {**UNIT, **changes}
    return data


def test_a_planning_run_keeps_its_budget_spacing_and_end() -> None:
    record = simulate(resolve(parse_study(_study())))
    table = record.to_frame()
    # The opening's one measurement at the start, then one every 0.25 m of path.
    assert table[["x", "y"]].iloc[0].tolist() == [0.0, 0.0]
    steps = table["distance"].diff().iloc[1:]
    assert steps.to_numpy() == pytest.approx(0.25, abs=1e-9)
    planning = record.planning
    assert planning["reached_end"] is True
    assert planning["path_length"] <= 2.5 + 1e-9
    # Whatever is left after the last measurement was travelled to the end, unmeasured.
    assert planning["path_length"] >= table["distance"].iloc[-1]
    assert planning["plans"] >= 1 and planning["planning_s"] > 0
    assert table["planner"].unique().tolist() == ["greedy"]


def test_measurements_lie_on_the_path_between_waypoints_of_the_grid() -> None:
    table = simulate(resolve(parse_study(_study()))).to_frame()
    # On the complete graph of straight legs every measurement is 0.25 m of path from the
    # last, so no two are further apart than that in a straight line.
    xy = torch.tensor(table[["x", "y"]].to_numpy())
    gaps = (xy[1:] - xy[:-1]).norm(dim=-1)
    assert bool((gaps <= 0.25 + 1e-9).all())


@pytest.mark.slow
def test_a_planning_run_is_the_same_run_twice() -> None:
    spec = resolve(parse_study(_study()))
    a, b = simulate(spec).to_frame(), simulate(spec).to_frame()
    columns = ["x", "y", "value", "rmse", "variance", "distance"]
    assert a[columns].equals(b[columns])


def test_waypoint_sensing_measures_at_each_waypoint_only() -> None:
    planning = {"sensing": {}, "budget": {"distance_m": 3, "end": [1, 1]}}
    table = simulate(resolve(parse_study(_study(planning=planning)))).to_frame()
    candidates = {(round(x * 10), round(y * 10)) for x, y in table[["x", "y"]].to_numpy()}
    # Every measurement is a node of the grid: a waypoint.
    assert all(
        math.isclose(x * 10, round(x * 10), abs_tol=1e-9)
        and math.isclose(y * 10, round(y * 10), abs_tol=1e-9)
        for x, y in table[["x", "y"]].to_numpy()
    )
    assert (10, 10) in candidates  # the end, measured as the last waypoint


def test_a_sweep_of_planners_labels_its_runs_by_planner() -> None:
    planners = ["greedy", {"name": "lookahead", "depth": 2, "label": "two-step"}]
    runs = expand(parse_study(_study(sweep={**UNIT["sweep"], "planners": planners})))
    assert [r.info()["planner"] for r in runs] == ["greedy", "two-step"]
    assert [r.info()["variant"] for r in runs] == ["MaxVar · greedy", "MaxVar · two-step"]
    assert len({r.run_id for r in runs}) == 2


def test_a_planner_given_twice_in_a_sweep_is_refused() -> None:
    planners = ["greedy", {"name": "greedy", "label": "again"}]
    with pytest.raises(ConfigError, match=r"sweep.planners\[1\]: the same planner"):
        expand(parse_study(_study(sweep={**UNIT["sweep"], "planners": planners})))


def test_the_reference_studys_runs_have_no_planning() -> None:
    study = {k: v for k, v in UNIT.items() if k != "planning"}
    spec = resolve(parse_study(study))
    assert spec.planning is None
    assert "planner" not in spec.info()
    assert spec.scenario_setup().planning.reference


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("planning.budget.distance_m=1", "planning.budget.distance_m"),
        ("planning.budget.end=[2, 1]", "planning.budget.end"),
        ("planning.sensing.every_m=nan", "planning.sensing.every_m"),
        ("planning.planner=wander", "planning.planner"),
    ],
)
def test_a_bad_planning_block_exits_2_naming_its_key(
    override: str, key: str, tmp_path: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    import yaml

    config = tmp_path / "planning.yaml"
    config.write_text(yaml.safe_dump(UNIT))
    assert main(["validate", str(config), "--set", override]) == 2
    err = capsys.readouterr().err
    assert key in err
    assert "Traceback" not in err


def test_an_end_inside_an_obstacle_exits_2_at_the_budgets_end(
    tmp_path: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    import yaml

    corner = [[0.8, 0.8], [1.0, 0.8], [1.0, 1.0], [0.8, 1.0]]
    data = {**UNIT, "workspace": {**UNIT["workspace"], "obstacles": [corner]}}
    config = tmp_path / "planning.yaml"
    config.write_text(yaml.safe_dump(data))
    assert main(["run", str(config), "--out", str(tmp_path / "out")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == (
        "adaptsamp: error: planning.budget.end: [1.0, 1.0] is inside workspace.obstacles[0]"
    )
    assert not (tmp_path / "out").exists()


def test_a_roadmap_run_around_an_obstacle_measures_only_in_free_space() -> None:
    from shapely.geometry import Point, Polygon

    block = [[0.3, 0.3], [0.7, 0.3], [0.7, 0.7], [0.3, 0.7]]
    workspace = {**UNIT["workspace"], "obstacles": [block]}
    planning = {
        **UNIT["planning"],
        "graph": {"name": "roadmap", "nodes": 60, "neighbors": 8},
        "planner": {"name": "lookahead", "depth": 2},
    }
    record = simulate(resolve(parse_study(_study(workspace=workspace, planning=planning))))
    obstacle = Polygon(block)
    points = record.to_frame()[["x", "y"]].to_numpy()
    assert not any(obstacle.contains(Point(x, y)) for x, y in points)
    assert record.planning["reached_end"] is True
    assert record.planning["path_length"] <= 2.5 + 1e-9


def test_replanning_at_measurements_plans_less_on_a_roadmap_of_short_edges() -> None:
    def run(replan: str) -> Any:
        planning = {
            **UNIT["planning"],
            "graph": {"name": "roadmap", "nodes": 150, "neighbors": 8},
            "planner": {"name": "lookahead", "depth": 3},
            "replan": replan,
        }
        return simulate(resolve(parse_study(_study(planning=planning))))

    every, measured = run("waypoint"), run("measurement")
    for record in (every, measured):
        assert record.planning["reached_end"] is True
        assert record.planning["path_length"] <= 2.5 + 1e-9
        steps = record.to_frame()["distance"].diff().iloc[1:]
        assert steps.to_numpy() == pytest.approx(0.25, abs=1e-9)
    # Edges of about 0.1 m against a spacing of 0.25 m: several waypoints per measurement.
    assert measured.planning["plans"] < every.planning["plans"]


def test_an_end_cut_off_by_obstacles_exits_2_at_the_graph(
    tmp_path: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    import yaml

    # A wall around the end's corner: no route from the start reaches it.
    wall = [[0.75, 0.75], [1.0, 0.75], [1.0, 0.8], [0.8, 0.8], [0.8, 1.0], [0.75, 1.0]]
    data = {
        **UNIT,
        "workspace": {**UNIT["workspace"], "obstacles": [wall]},
        "planning": {**UNIT["planning"], "graph": {"name": "roadmap", "nodes": 50}},
    }
    config = tmp_path / "walled.yaml"
    config.write_text(yaml.safe_dump(data))
    assert main(["run", str(config), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "planning.graph" in err and "no path" in err
    assert not (tmp_path / "out").exists()


class _TeamRecordingTour(TourPlanner):
    """The tour planner, recording how many teammates each request carries."""

    teams: list[int] = []

    def plan(self, request):  # type: ignore[no-untyped-def]
        _TeamRecordingTour.teams.append(len(request.team))
        return super().plan(request)


@pytest.fixture
def recording_tour():
    PLANNERS.add("team_recording_tour", _TeamRecordingTour)
    _TeamRecordingTour.teams = []
    yield _TeamRecordingTour.teams
    PLANNERS.remove("team_recording_tour")


@pytest.mark.slow
@pytest.mark.parametrize("partitioned", [False, True])
def test_a_team_sharing_the_workspace_plans_its_tours_together(recording_tour, partitioned):
    scenario: dict[str, Any] = {
        "opening": "start",
        "team": {"starts": [[0, 0], [0, 1]], "speed": 1.0},
    }
    name = "RW"
    if partitioned:
        name = "DVP"
        scenario["partition"] = {"name": "voronoi", "generator": "position"}
    study = _study(
        scenarios={name: scenario},
        planning={
            **UNIT["planning"],
            "planner": {"name": "team_recording_tour", "nodes": 3, "solutions": 5},
        },
        sweep={**UNIT["sweep"], "scenarios": [name]},
    )
    record = simulate(resolve(parse_study(study)))
    assert record.planning["reached_end"] is True
    assert recording_tour, "the planner was never asked"
    if not partitioned:
        # Once both robots have a plan, each plans its route with the other's in one VRP.
        assert max(recording_tour) == 1 and recording_tour[0] == 0
    else:
        # Each robot's region is its own: the routes are planned one robot at a time.
        assert set(recording_tour) == {0}


def test_the_replanning_prefix_is_the_first_that_measures_as_trying_each_in_turn() -> None:
    # measurement-replanning travels the plan's waypoints up to the first whose route from
    # the robot's last measurement holds a measurement: the doubling search must find the
    # prefix that trying each prefix in turn finds, on routes that measure early, late and
    # never.
    from adaptsamp.engine.path_following import PathFollower
    from adaptsamp.graphs import Sensing
    from adaptsamp.graphs.graph import StraightGraph
    from adaptsamp.scenarios import PathPlanning

    generator = torch.Generator().manual_seed(11)
    graph = StraightGraph(torch.rand(40, 2, generator=generator, dtype=torch.float64))
    found = set()
    for case in range(300):
        every = float(torch.empty(1).uniform_(0.05, 4.0, generator=generator))
        planning = PathPlanning(sensing=Sensing(every_m=every), replan="measurement")
        follower = PathFollower(PLANNERS.build("greedy"), graph, planning, end=None)
        length = int(torch.randint(1, 25, (1,), generator=generator))
        plan = torch.randint(0, 40, (length,), generator=generator).tolist()
        follower.node = case % 40
        follower.rest = graph.nodes[follower.node].unsqueeze(0)
        expected = len(plan)
        for k in range(1, len(plan)):
            route = graph.polyline([follower.node, *plan[:k]])
            legs, _, _ = planning.sensing.split(torch.cat([follower.rest, route[1:]]))
            if legs:
                expected = k
                break
        assert follower._first_measuring_prefix(plan) == expected, (case, every, plan)
        found.add("whole" if expected == len(plan) else "first" if expected == 1 else "later")
    assert found == {"whole", "first", "later"}
