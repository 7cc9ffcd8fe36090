"""``workspace.obstacles``: polygons cut out of the workspace, each problem refused in one
line naming its key, and a start inside one refused at the start's key."""

from __future__ import annotations

import pytest
import torch
import yaml

from adaptsamp.cli import main
from adaptsamp.study import ConfigError, parse_study
from tests.conftest import small_study

WALL = [[3.0, 5.0], [6.0, 5.0], [6.0, 6.0], [3.0, 6.0]]


def _study(obstacles, scenarios=("RW",)):
    cfg = small_study(list(scenarios), ["MaxVar"])
    cfg["workspace"] = {"obstacles": obstacles}
    return cfg


def _messages(cfg) -> list[str]:
    with pytest.raises(ConfigError) as err:
        parse_study(cfg)
    return err.value.messages


def test_obstacles_make_the_free_space_and_are_kept_in_the_dump():
    study = parse_study(_study([WALL]))
    free = study.workspace.free_space()
    assert free is not None and free.area == pytest.approx(9 * 14 - 3)
    assert study.workspace.model_dump()["obstacles"] == [[tuple(p) for p in WALL]]
    assert parse_study(study.model_dump(mode="json")).workspace == study.workspace


def test_a_workspace_without_obstacles_is_as_before():
    study = parse_study(small_study(["RW"], ["MaxVar"]))
    assert study.workspace.free_space() is None
    assert "obstacles" not in study.workspace.model_dump()


@pytest.mark.parametrize(
    "obstacles, line",
    [
        (
            [WALL, [[1, 1], [2, 2], [1, 2], [2, 1]]],
            "workspace.obstacles[1]: not a simple polygon: its edges cross at [1.5, 1.5]",
        ),
        (
            [[[1, 1], [10, 1], [1, 2]]],
            "workspace.obstacles[0][1]: [10, 1] is outside the workspace "
            "(x in [0, 9], y in [0, 14])",
        ),
        (
            [[[1, 1], [2, float("nan")], [1, 2]]],
            "workspace.obstacles[0][1][1]: must be a finite number, got .nan",
        ),
        (
            [[[1, 1], [2, 1], [1, 1]]],
            "workspace.obstacles[0]: an obstacle is a polygon: give at least 3 distinct "
            "[x, y] vertices",
        ),
        (
            [[[0, 0], [9, 0], [9, 14], [0, 14]]],
            "workspace.obstacles: the obstacles cover the whole workspace: no free space is left",
        ),
    ],
)
def test_a_bad_obstacle_is_one_line_at_its_key(obstacles, line):
    assert _messages(_study(obstacles)) == [line]


def test_a_start_inside_an_obstacle_is_refused_at_its_key():
    block = [[2.0, 1.0], [4.0, 1.0], [4.0, 3.0], [2.0, 3.0]]
    cfg = _study([WALL, block], scenarios=("RW", "FVP"))
    cfg["scenarios"]["RW"]["team"]["starts"] = [[5.0, 5.5]]
    assert _messages(cfg) == [
        "scenarios.RW.team.starts[0]: [5.0, 5.5] is inside workspace.obstacles[0]",
        "scenarios.FVP.team.starts[0]: [3.0, 2.0] is inside workspace.obstacles[1]",
    ]


def test_a_start_on_an_obstacles_edge_is_free():
    cfg = _study([WALL])
    cfg["scenarios"]["RW"]["team"]["starts"] = [[4.0, 5.0]]
    assert parse_study(cfg).workspace.point_problem((4.0, 5.0)) is None


def test_the_command_line_refuses_a_bad_obstacle_with_exit_2(tmp_path, capsys):
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(_study([[[1, 1], [2, 2], [1, 2], [2, 1]]])))
    code = main(["validate", str(path)])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert "workspace.obstacles[0]: not a simple polygon" in err


def test_a_sites_free_space_is_its_polygon_minus_its_holes_and_obstacles():
    from adaptsamp.graphs import GRAPHS
    from tests.geo.sites import config, polygon

    # Without obstacles a site moves as before; `obstacles: []` keeps graphs inside it.
    assert parse_study(config(polygon())).workspace.free_space() is None
    study = parse_study(config(polygon(), obstacles=[]))
    free = study.workspace.free_space()
    site = study.workspace.grid().site
    assert free is not None and free.area == pytest.approx(site.polygon.area)
    hole = site.polygon.interiors[0].centroid
    assert not free.contains(torch.tensor([[hole.x, hole.y]]))[0]
    # A roadmap on the site draws its nodes in it, none in the hole.
    ws = study.workspace.grid()
    graph = GRAPHS.build(
        "roadmap", bounds=ws.bounds, candidates=ws.candidates(), free=free,
        starts=torch.tensor([[-100.0, -100.0]]), end=None, seed=1,
    )  # fmt: skip
    assert bool(free.contains(graph.nodes).all())
    a, b = graph.nodes[graph.edges[:, 0]], graph.nodes[graph.edges[:, 1]]
    assert bool(free.segments_free(a, b).all())
    # Obstacles of its own are cut out too.
    x, y = (-200.0, -100.0), (100.0, 200.0)
    block = [[x[0], y[0]], [x[1], y[0]], [x[1], y[1]], [x[0], y[1]]]
    with_block = parse_study(config(polygon(), obstacles=[block])).workspace.free_space()
    assert with_block.area == pytest.approx(free.area - 100.0 * 100.0)
