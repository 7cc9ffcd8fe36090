"""A study killed at any moment loses at most its runs in flight; a rerun finishes it
to the very run files of an uninterrupted study. An interrupt stops it promptly."""

import json
import os
import random
import re
import signal
import subprocess
import sys
import time

import pytest

import adaptsamp
from adaptsamp.study.manifest import Manifest
from adaptsamp.study.storage import inspect_run, is_complete
from tests.study.conftest import (
    assert_same_bytes,
    assert_same_runs,
    cli,
    long_config,
    reference_config,
    run_files,
    start_cli,
    wait_for,
    write_yaml,
)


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


@pytest.mark.slow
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


@pytest.mark.slow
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

    first = cli("run", str(path), "--out", str(out), "--jobs", "2", env=plugin_env)
    assert marker.exists()
    assert first.returncode == 1, first.stderr
    assert "runs pending, not run: the executor broke down (BrokenProcessPool)" in first.stderr
    assert "Traceback" not in first.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["counts"]["pending"] >= 1 and manifest["counts"]["failed"] == 0
    # The bar counts the runs done, and says how many were not run.
    *_, (done, after) = re.findall(r"(\d+)/6 \[([^\]]*)\]", first.stderr)
    assert int(done) == manifest["counts"]["done"] < 6
    assert f", {manifest['counts']['pending']} not run" in after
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


# Interrupts while a worker spins in a long run -----------------------------------------
def group_is_gone(pgid):
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return True
    return False


def assert_stopped_promptly(proc, within_s):
    """The study exits 130 within ``within_s`` seconds, leaving no process or warning."""
    start = time.monotonic()
    _, err = proc.communicate(timeout=within_s + 60)
    took = time.monotonic() - start
    assert proc.returncode == 130, err
    assert took < within_s, f"took {took:.1f} s"
    assert wait_for_group_to_exit(proc.pid, timeout=10), "processes outlived the study"
    for leak in ("leaked", "resource_tracker", "Traceback", "semaphore"):
        assert leak not in err, err
    return err


def started(out):
    """Once the study has started its run (its manifest is written)."""
    return (out / "manifest.json").is_file()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("how", "signals"),
    [("SIGTERM to the study", [signal.SIGTERM]), ("Ctrl-C to the group", [signal.SIGINT])],
)
def test_an_interrupt_abandons_a_long_run_after_the_grace_period(how, signals, tmp_path):
    out = tmp_path / "out"
    proc = start_cli(write_yaml(tmp_path / "long.yaml", long_config()), out, "--grace", "2")
    wait_for(lambda: started(out), proc)
    time.sleep(1.0)  # the worker is deep in its run
    for sig in signals:
        if how.startswith("Ctrl-C"):
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
    err = assert_stopped_promptly(proc, within_s=2 + 15)
    assert "of the runs in flight 0 finished and were kept, 1 abandoned" in err
    (run,) = json.loads((out / "manifest.json").read_text())["runs"]
    assert run["status"] == "pending" and run["error"].startswith("abandoned: in flight")
    assert not list((out / "runs").glob("*.parquet"))


@pytest.mark.slow
def test_a_second_ctrl_c_abandons_at_once(tmp_path):
    out = tmp_path / "out"
    proc = start_cli(write_yaml(tmp_path / "long.yaml", long_config()), out, "--grace", "600")
    wait_for(lambda: started(out), proc)
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGINT)
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGINT)  # impatient: do not wait the 600 s
    assert "1 abandoned" in assert_stopped_promptly(proc, within_s=15)


def test_sigterm_stops_the_serial_executor_in_the_middle_of_a_run(tmp_path):
    out = tmp_path / "out"
    path = write_yaml(tmp_path / "long.yaml", long_config())
    proc = start_cli(path, out, "--executor", "serial")
    wait_for(lambda: started(out), proc)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    assert "1 abandoned" in assert_stopped_promptly(proc, within_s=15)
    (run,) = json.loads((out / "manifest.json").read_text())["runs"]
    assert run["error"].startswith("abandoned")


@pytest.mark.slow
def test_runs_in_flight_that_finish_within_the_grace_period_are_kept(tmp_path):
    cfg = reference_config()
    cfg["sweep"].update(scenarios=["FVP"], variants=["MaxVar"], trials=3)
    # Runs of about a second each (a 90 s battery's take 0.1 s: all six could end
    # before the signal, leaving none in flight), well within the grace period.
    cfg["scenarios"]["FVP"]["team"]["battery_s"] = 2000.0
    out = tmp_path / "out"
    proc = start_cli(write_yaml(tmp_path / "s.yaml", cfg), out, "--jobs", "2", "--grace", "60")
    wait_for(lambda: started(out), proc)
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "0 abandoned" in err, err
    manifest = json.loads((out / "manifest.json").read_text())
    files = {p.stem for p in (out / "runs").glob("*.parquet")}
    assert {r["run_id"] for r in manifest["runs"] if r["status"] == "done"} == files
    assert all(r["error"] is None for r in manifest["runs"])


# The kill test: SIGKILL at random moments, resumed each time ----------------------------
def kill_and_resume(tmp_path, reference, kills, seed):
    """Kill a study's whole process group ``kills`` times at random moments, resuming it
    each time; then finish it. Returns the directory and the kills survived."""
    rng = random.Random(seed)
    path = write_yaml(tmp_path / "study.yaml", reference_config())
    out, attempt, survived = tmp_path / "out0", 0, 0
    deadline = time.monotonic() + 900
    while survived < kills:
        assert time.monotonic() < deadline, "the kill test ran out of time"
        proc = start_cli(path, out, "--jobs", "2", "--quiet")
        try:
            proc.wait(timeout=rng.uniform(0.5, 8.0))
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # the parent, its workers, the forkserver
            proc.communicate()
            survived += 1
            assert wait_for_group_to_exit(proc.pid), "processes outlived a SIGKILL"
        else:
            proc.communicate()
            assert proc.returncode == 0
            attempt += 1  # finished before it could be killed: start another one
            out = tmp_path / f"out{attempt}"
        manifest = out / "manifest.json"
        if manifest.exists():  # always whole: it parses and validates
            Manifest.model_validate(json.loads(manifest.read_text()))
        for file in (out / "runs").glob("*.parquet") if (out / "runs").is_dir() else []:
            assert inspect_run(out, file.stem) is not None  # whatever is there is whole
    res = cli("run", str(path), "--out", str(out), "--jobs", "2", "--quiet")
    assert res.returncode == 0, res.stderr
    return out, survived


def assert_resumed_to_the_reference(out, reference):
    assert_same_runs(run_files(out), run_files(reference.out))
    assert_same_bytes(out, reference.out)
    for table in ("summary.csv", "localization.csv"):
        assert (out / table).read_text() == (reference.out / table).read_text()
    runs = json.loads((out / "manifest.json").read_text())["runs"]
    assert all(r["status"] == "done" for r in runs)
    for key in ("samples", "seconds", "worker", "max_rss_mb", "sha256"):
        assert all(r[key] is not None for r in runs), key  # nothing lost to a kill
    assert not [p for p in out.rglob(".*") if p.name != ".lock"]


@pytest.mark.slow
def test_three_sigkills_at_random_moments_each_resumed(reference, tmp_path):
    out, survived = kill_and_resume(tmp_path, reference, kills=3, seed=3)
    assert survived == 3
    assert_resumed_to_the_reference(out, reference)


@pytest.mark.slow
def test_twelve_sigkills_at_random_moments_each_resumed(reference, tmp_path):
    out, survived = kill_and_resume(tmp_path, reference, kills=12, seed=12)
    assert survived == 12
    assert_resumed_to_the_reference(out, reference)


def test_ctrl_c_stops_a_study_started_with_sigint_ignored_and_blocked(tmp_path):
    # A shell's background job, or a parent that ignores Ctrl-C, hands both on to the
    # study; Python would then leave Ctrl-C ignored for good.
    def ignore_and_block():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})

    out = tmp_path / "out"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "adaptsamp",
            "run",
            str(write_yaml(tmp_path / "long.yaml", long_config())),
        ]
        + ["--out", str(out), "--grace", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=ignore_and_block,
    )
    wait_for(lambda: started(out), proc)
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGINT)
    assert "1 abandoned" in assert_stopped_promptly(proc, within_s=2 + 15)


CONFIGS = os.path.join(os.path.dirname(__file__), "..", "..", "configs")


@pytest.mark.parametrize("inherited", ["default", "ignored"])
def test_ctrl_c_during_the_imports_exits_130_in_one_line(inherited):
    """A Ctrl-C while adaptsamp still imports (its first seconds) stops it as one later
    does: exit 130, one line, no traceback; also when SIGINT was inherited ignored."""

    def ignore() -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    proc = subprocess.Popen(
        [sys.executable, "-m", "adaptsamp", "validate", os.path.join(CONFIGS, "quick.yaml")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=ignore if inherited == "ignored" else None,
    )
    time.sleep(0.5)  # the interpreter is up; the imports take seconds more
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (proc.returncode, err)
    assert err == "adaptsamp: interrupted\n" and out == ""
