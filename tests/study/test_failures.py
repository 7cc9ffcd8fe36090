"""A run that raises is recorded as failed with its error; the others finish; exit code 1."""

import json

import pandas as pd
import pytest

from tests.study.conftest import cli, reference_config, write_yaml


@pytest.mark.slow
def test_a_run_that_raises_is_recorded_failed_and_the_others_finish(tmp_path, plugin_env):
    cfg = reference_config()
    cfg["sweep"].update(scenarios=["HT", "RW"], sources=[[4, 7]])
    # Builds (so validation passes) and raises at the third measurement of every RW run.
    cfg["scenarios"]["RW"]["field"] = {"name": "failing_wifi", "fail_at": 3}
    path = write_yaml(tmp_path / "study.yaml", cfg)
    out = tmp_path / "out"

    res = cli("run", str(path), "--out", str(out), "--jobs", "2", "--quiet", env=plugin_env)
    assert res.returncode == 1, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 3, res.stderr  # one per failed run, no traceback
    assert all("failed: RuntimeError: sensor failure at measurement 3" in line for line in lines)
    assert all("(RW " in line for line in lines)

    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["counts"] == {"total": 6, "done": 3, "failed": 3, "pending": 0}
    for run in manifest["runs"]:
        if run["scenario"] == "RW":
            assert run["status"] == "failed"
            assert run["error"] == "RuntimeError: sensor failure at measurement 3"
            assert "in forward" in run["traceback"] and run["samples"] is None
        else:
            assert run["status"] == "done" and run["error"] is None
    assert sorted(p.stem for p in (out / "runs").glob("*.parquet")) == sorted(
        r["run_id"] for r in manifest["runs"] if r["status"] == "done"
    )
    summary = pd.read_csv(out / "summary.csv")
    assert summary["scenario"].unique().tolist() == ["HT"] and (summary["runs"] == 1).all()
    assert "rmse_mean" in res.stdout

    # A rerun tries the failed runs again (they still fail) and skips the done ones.
    again = cli("run", str(path), "--out", str(out), "--jobs", "2", "--quiet", env=plugin_env)
    assert again.returncode == 1 and len(again.stderr.strip().splitlines()) == 3
    rerun = json.loads((out / "manifest.json").read_text())
    done = [r for r in rerun["runs"] if r["status"] == "done"]
    assert done == [r for r in manifest["runs"] if r["status"] == "done"]


@pytest.mark.slow
def test_a_failure_of_hundreds_of_lines_is_one_line_with_its_whole_text_kept(tmp_path, plugin_env):
    cfg = reference_config()
    cfg["sweep"].update(scenarios=["RW"], variants=["MaxVar"], sources=[[4, 7]])
    # A message that holds a tensor's values: 312 lines.
    cfg["scenarios"]["RW"]["field"] = {"name": "failing_wifi", "fail_at": 3, "lines": 312}
    path = write_yaml(tmp_path / "study.yaml", cfg)
    out = tmp_path / "out"
    res = cli("run", str(path), "--out", str(out), "--quiet", env=plugin_env)
    assert res.returncode == 1, res.stderr
    (line,) = res.stderr.strip().splitlines()
    assert "failed: RuntimeError: sensor failure at measurement 3 [0, nan, nan]" in line
    assert line.endswith(f"... (its whole text and traceback: {out / 'manifest.json'})")
    # The error at most 200 characters; the run's name and the manifest's path around it.
    assert len(line) < 200 + len(str(out / "manifest.json")) + 150
    (run,) = json.loads((out / "manifest.json").read_text())["runs"]
    assert run["error"].count("\n") == 311 and "in forward" in run["traceback"]
