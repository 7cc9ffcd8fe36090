"""Budgets in their own units: the clock runs on travel and sampling time alone."""

import pytest

from adaptsamp.study import execute, expand, parse_study


def walk_run(team):
    cfg = {
        "name": "budget",
        "seed": 4,
        "scenarios": {"RW": {"team": team}},
        "sweep": {"scenarios": ["RW"], "variants": ["baseline"], "sources": [[4, 7]]},
    }
    (spec,) = expand(parse_study(cfg))
    return execute(spec)


def test_an_energy_budget_run_by_hand():
    # The UAV's random walk: 3 m legs at 3.6 m/s, then 2.15 s measuring.
    energy = {"capacity_j": 500.0, "j_per_m": 10.0, "j_per_sample": 5.0, "power_w": 20.0}
    df = walk_run({"cost": "energy", **energy})
    step_s = 3.0 / 3.6 + 2.15
    step_j = 10.0 * 3.0 + 5.0 + 20.0 * step_s
    n = int(500.0 // step_j)  # 5: a sixth leg and measurement would overdraw the battery
    assert len(df) == n == 5
    assert df["robot_distance"].tolist() == pytest.approx([3.0 * k for k in range(1, n + 1)])
    assert df["time_s"].tolist() == pytest.approx([step_s * k for k in range(1, n + 1)])
    assert df["robot_budget_used"].tolist() == pytest.approx([step_j * k for k in range(1, n + 1)])
    assert df["time_s"].iloc[-1] < 20  # the clock never read the 500 J as seconds


def test_a_distance_budget_run_by_hand():
    df = walk_run({"cost": "distance_budget", "max_m": 20.0, "m_per_sample": 0.5})
    assert len(df) == 5  # 5 x 3.5 m = 17.5 m; a sixth would need 21 m
    assert df["robot_budget_used"].tolist() == pytest.approx([3.5 * k for k in range(1, 6)])
    assert df["time_s"].tolist() == pytest.approx([(3.0 / 3.6 + 2.15) * k for k in range(1, 6)])


def test_the_time_budget_is_the_default_and_counts_seconds():
    df = walk_run({"battery_s": 30.0})
    step_s = 3.0 / 3.6 + 2.15
    assert len(df) == int(30.0 // step_s)
    assert df["robot_budget_used"].tolist() == pytest.approx(df["time_s"].tolist())
