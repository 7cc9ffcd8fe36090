"""A study killed at any moment loses at most its runs in flight; a rerun finishes it
to the very run files of an uninterrupted study."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

import adaptsamp
from adaptsamp.study.storage import is_complete
from tests.study.conftest import assert_same_runs, cli, reference_config, run_files, write_yaml


def wait_for_files(runs_dir, at_least, proc, timeout=120.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, "the study ended before it could be interrupted"
        if runs_dir.is_dir() and len(list(runs_dir.glob("*.parquet"))) >= at_least:
            return
        time.sleep(0.02)
    raise AssertionError("no run files appeared")


def wait_for_group_to_exit(pgid, timeout=15.0):
    """True once no process of the study's group is left (the pool workers included)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    os.killpg(pgid, signal.SIGKILL)  # leave nothing behind, then fail
    return False


@pytest.mark.parametrize("how", ["SIGKILL to the parent", "Ctrl-C to the group"])
def test_killed_study_resumes_to_the_uninterrupted_run_files(how, reference, tmp_path):
    path = write_yaml(tmp_path / "study.yaml", reference_config())
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "adaptsamp", "run", str(path), "--out", str(out), "--jobs", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: the test can find its workers
    )
    wait_for_files(out / "runs", 3, proc)
    if how.startswith("SIGKILL"):
        proc.send_signal(signal.SIGKILL)
    else:
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal sends on Ctrl-C
    _, err = proc.communicate(timeout=60)
    # Pool workers outlive a SIGKILLed parent only until they notice it is gone.
    assert wait_for_group_to_exit(proc.pid), "pool workers outlived the study"

    files = list((out / "runs").glob("*.parquet"))
    assert 3 <= len(files) < 24, "interrupted too late to test anything"
    assert all(is_complete(f) for f in files)  # whatever is under a final name is whole
    expected = run_files(reference.out)
    assert_same_runs(run_files(out), {p.stem: expected[p.stem] for p in files})
    manifest = json.loads((out / "manifest.json").read_text())
    if how.startswith("SIGKILL"):
        assert proc.returncode == -signal.SIGKILL
    else:
        # A clean stop: runs in flight finished and recorded, the rest left pending.
        assert proc.returncode == 130 and "interrupted" in err, err
        assert manifest["counts"]["done"] == len(files)
        assert manifest["counts"]["pending"] == 24 - len(files)

    results = adaptsamp.run_study(path, out=out, jobs=2, progress=False)
    assert results.ok
    assert not list((out / "runs").glob(".*"))
    assert_same_runs(run_files(out), expected)


def test_a_worker_crash_loses_only_runs_in_flight_and_a_rerun_finishes(
    reference, tmp_path, plugin_env
):
    cfg = reference_config()
    cfg["sweep"].update(scenarios=["HT", "RW"], sources=[[4, 7]])
    # RW's field kills the worker process at its first measurement, once.
    marker = tmp_path / "crashed"
    cfg["scenarios"]["RW"]["field"] = {"name": "crashing_wifi", "marker": str(marker)}
    path = write_yaml(tmp_path / "study.yaml", cfg)
    out = tmp_path / "out"

    first = cli("run", str(path), "--out", str(out), "--jobs", "2", "--quiet", env=plugin_env)
    assert marker.exists()
    assert first.returncode == 1, first.stderr
    assert "runs pending, not run: the executor broke down (BrokenProcessPool)" in first.stderr
    assert "Traceback" not in first.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["counts"]["pending"] >= 1 and manifest["counts"]["failed"] == 0
    done = {r["run_id"] for r in manifest["runs"] if r["status"] == "done"}
    assert done == {p.stem for p in (out / "runs").glob("*.parquet")}

    second = cli("run", str(path), "--out", str(out), "--jobs", "2", "--quiet", env=plugin_env)
    assert second.returncode == 0, second.stderr
    files = run_files(out)
    assert len(files) == 6
    # The crashing field is Wi-Fi once its crash is spent: the runs equal the reference's.
    expected = {
        (df["scenario"].iloc[0], df["variant"].iloc[0], df["source_y"].iloc[0]): df
        for df in run_files(reference.out).values()
    }
    for df in files.values():
        ref = expected[(df["scenario"].iloc[0], df["variant"].iloc[0], df["source_y"].iloc[0])]
        cols = [c for c in df.columns if c != "run_id"]
        assert df[cols].equals(ref[cols]), df["scenario"].iloc[0]
