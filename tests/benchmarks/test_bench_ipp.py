"""The IPP benchmark runs end to end on a tiny setting: its table has one row per episode
with the task's columns, and its figures are drawn (their numbers not asserted)."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_ipp.py"


@pytest.mark.slow
def test_the_benchmark_runs_on_a_tiny_setting(tmp_path):
    cmd = [sys.executable, str(SCRIPT), "--out", str(tmp_path), "--budgets", "1.6", "2",
           "--planners", "greedy", "--instances", "2", "--seeds", "1"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(tmp_path / "ipp_results.csv")
    assert list(table.columns) == [
        "planner", "budget", "instance", "seed", "cov_trace", "rmse", "path_length",
        "reached_end", "planning_s",
    ]  # fmt: skip
    assert len(table) == 2 * 2 and set(table.instance) == {0, 1}
    assert table.reached_end.all() and (table.path_length <= table.budget + 1e-9).all()
    # The bigger budget measures more: less uncertainty over the area of interest.
    by_budget = table.groupby("budget").cov_trace.mean()
    assert by_budget[2.0] < by_budget[1.6]
    assert "greedy" in proc.stdout and "budget 1.6" in proc.stdout
    for figure in ("ipp_cov_trace.png", "ipp_map_greedy.png"):
        assert (tmp_path / figure).stat().st_size > 0


@pytest.mark.slow
def test_an_unknown_planner_is_refused(tmp_path):
    cmd = [sys.executable, str(SCRIPT), "--out", str(tmp_path), "--planners", "wander"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and "unknown planner(s) wander" in proc.stderr
