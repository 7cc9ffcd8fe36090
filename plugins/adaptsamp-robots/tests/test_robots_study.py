"""The robots study: every run file shows the plugin's models at work -- Manhattan legs,
trapezoidal flight times, hover energy, targets inside the weighted cells."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from adaptsamp_robots import HoverEnergy, TrapezoidalFlight, weighted_voronoi

from adaptsamp import run_study
from adaptsamp.registry import Component
from adaptsamp.robots import UGVS

CONFIG = Path(__file__).resolve().parents[3] / "configs" / "robots.yaml"
BOUNDS = torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=torch.float64)
SPEEDS = [0.5, 0.8, 1.2]
#: Short budgets, so the test runs in seconds.
SHORT = [
    "scenarios.RW.team.capacity_j=20000",
    "scenarios.DVP.team.battery_s=150",
    "sweep.variants=[MaxVar, baseline]",
]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("robots")
    return run_study(CONFIG, out=out, jobs=1, overrides=SHORT, progress=False)


def runs(study, scenario, variant):
    steps = study.steps
    return steps[(steps["scenario"] == scenario) & (steps["variant"] == variant)]


def test_the_study_writes_the_usual_tables(study):
    assert study.ok and len(study.manifest.runs) == 4
    assert set(study.summary["scenario"]) == {"RW", "DVP"}
    assert {"manifest.json", "summary.csv", "localization.csv"} <= {
        p.name for p in study.out.iterdir()
    }


def test_ground_robots_drive_manhattan_legs(study):
    for variant in ("MaxVar", "baseline"):
        frame = runs(study, "DVP", variant)
        for robot, rows in frame.groupby("robot"):
            start = UGVS[robot].start
            x = [start[0], *rows["x"]]
            y = [start[1], *rows["y"]]
            legs = [abs(x[k + 1] - x[k]) + abs(y[k + 1] - y[k]) for k in range(len(rows))]
            assert rows["robot_distance"].tolist() == pytest.approx(pd.Series(legs).cumsum())
            # Seconds between measurements: a leg at the robot's speed and 3.2 s of sampling.
            gaps = pd.Series([0.0, *rows["time_s"]]).diff().dropna().tolist()
            expected = [leg / SPEEDS[robot] + 3.2 for leg in legs]
            assert gaps == pytest.approx(expected)


def test_the_uav_flies_the_trapezoidal_profile_and_pays_for_hovering(study):
    flight, battery = TrapezoidalFlight(3.6, 1.5), HoverEnergy(capacity_j=20000)
    frame = runs(study, "RW", "MaxVar")
    x, y = [4.5, *frame["x"]], [0.0, *frame["y"]]
    legs = [((x[k + 1] - x[k]) ** 2 + (y[k + 1] - y[k]) ** 2) ** 0.5 for k in range(len(frame))]
    durations = [sum(flight.profile(length)[1:]) for length in legs]
    gaps = pd.Series([0.0, *frame["time_s"]]).diff().dropna().tolist()
    assert gaps == pytest.approx([d + 2.15 for d in durations])
    # All the time aloft at hover power: the budget used is P times the clock.
    assert frame["robot_budget_used"].tolist() == pytest.approx(
        (battery.hover_w * frame["time_s"]).tolist()
    )
    assert frame["robot_budget_used"].iloc[-1] <= 20000
    assert 20000 - frame["robot_budget_used"].iloc[-1] < battery.hover_w * (max(durations) + 2.15)


def test_adaptive_targets_lie_in_the_robot_s_weighted_cell(study):
    team = [
        replace(r, motion=Component("grid", {"speed": s}))
        for r, s in zip(UGVS, SPEEDS, strict=True)
    ]
    partition = weighted_voronoi(BOUNDS, team)
    frame = runs(study, "DVP", "MaxVar").reset_index(drop=True)
    checked = 0
    for robot, rows in frame.groupby("robot"):
        for asked, target in zip(rows.index[:-1], rows.index[1:], strict=True):
            if frame.loc[target, "phase"] != "adaptive" or frame.loc[asked, "phase"] != "adaptive":
                continue
            # The robot chose its next target when it finished the measurement at `asked`.
            row, next_row = frame.loc[asked], frame.loc[target]
            positions = torch.from_numpy(np.stack([row["team_x"], row["team_y"]], axis=1))
            point = torch.tensor([[next_row["x"], next_row["y"]]], dtype=torch.float64)
            assert int(partition.labels(positions, point)) == robot
            checked += 1
    assert checked > 20
