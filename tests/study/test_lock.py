"""One study at a time per directory: a second refuses, a dead holder's lock is taken over."""

import json
import os
import signal
import socket
import subprocess
import sys

import pytest

import adaptsamp
from adaptsamp.config.errors import OutputError, StudyWarning
from adaptsamp.study import lock as lock_module
from adaptsamp.study.lock import LOCK, StudyLock
from tests.study.conftest import (
    cli,
    in_mount,
    long_config,
    needs_mount,
    reference_config,
    start_cli,
    wait_for,
    write_yaml,
)

HOLD = """
import sys, time
from pathlib import Path
from adaptsamp.study.lock import StudyLock
with StudyLock(Path(sys.argv[1])):
    print("held", flush=True)
    time.sleep(120)
"""


def holder(out):
    """Another process that holds ``out``'s lock until it is killed."""
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "held"
    return proc


def small():
    cfg = reference_config()
    cfg["sweep"].update(scenarios=["HT"], variants=["baseline"], sources=[[4, 7]])
    return cfg


def test_a_second_study_on_a_held_directory_refuses_and_touches_nothing(tmp_path):
    out = tmp_path / "out"
    proc = holder(out)
    try:
        (out / "runs").mkdir()
        leftover = out / "runs" / ".abc.parquet.x1.tmp"  # the holder's write in flight
        leftover.write_bytes(b"PAR1")
        with pytest.raises(OutputError) as err:
            adaptsamp.run_study(small(), out, executor="serial", progress=False)
        message = str(err.value)
        assert message.startswith(f"--out {out}: another study is running there (pid {proc.pid} ")
        assert socket.gethostname() in message and "use another --out" in message
        assert leftover.exists() and not (out / "manifest.json").exists()
    finally:
        proc.kill()
        proc.wait()


def test_the_lock_of_a_killed_study_is_stale_and_taken_over(tmp_path):
    out = tmp_path / "out"
    proc = holder(out)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert json.loads((out / LOCK).read_text())["pid"] == proc.pid  # left behind
    stale = f"taking over the lock of a study that is no longer running \\(pid {proc.pid} "
    with pytest.warns(StudyWarning, match=stale):
        results = adaptsamp.run_study(small(), out, executor="serial", progress=False)
    assert results.ok
    assert (out / LOCK).read_text() == ""  # released


@pytest.mark.slow
def test_a_second_adaptsamp_run_on_a_running_studys_directory_refuses(tmp_path):
    out, path = tmp_path / "out", write_yaml(tmp_path / "long.yaml", long_config())
    first = start_cli(path, out, "--grace", "0")
    try:
        held = wait_for(lambda: (out / LOCK).is_file() and (out / LOCK).read_text(), first)
        assert json.loads(held)["pid"] == first.pid
        second = cli("run", str(path), "--out", str(out))  # the same study, started again
        assert second.returncode == 2
        (line,) = second.stderr.strip().splitlines()
        assert line.startswith(f"adaptsamp: error: --out {out}: another study is running there")
        assert f"(pid {first.pid} on {socket.gethostname()}, since " in line
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=60)
    assert first.returncode == 130


class TestWithoutFlock:
    """Where flock is missing (Windows, some network filesystems) the file is the lock."""

    @pytest.fixture(autouse=True)
    def no_flock(self, monkeypatch):
        monkeypatch.setattr(lock_module, "fcntl", None)

    def test_held_by_a_live_process_refuses(self, tmp_path):
        out = tmp_path / "out"
        out.mkdir()
        (out / LOCK).write_text(json.dumps({"pid": os.getppid(), "host": socket.gethostname()}))
        with pytest.raises(OutputError, match=f"pid {os.getppid()} on "):
            StudyLock(out).__enter__()

    def test_left_by_a_dead_process_is_taken_over_and_removed_on_release(self, tmp_path):
        out = tmp_path / "out"
        out.mkdir()
        dead = subprocess.run(
            [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
        ).stdout.strip()
        (out / LOCK).write_text(json.dumps({"pid": int(dead), "host": socket.gethostname()}))
        with StudyLock(out):
            assert json.loads((out / LOCK).read_text())["pid"] == os.getpid()
        assert not (out / LOCK).exists()

    def test_held_on_another_host_is_never_taken_over(self, tmp_path):
        out = tmp_path / "out"
        out.mkdir()
        (out / LOCK).write_text(json.dumps({"pid": 1, "host": "elsewhere"}))
        with pytest.raises(OutputError, match="pid 1 on elsewhere"):
            StudyLock(out).__enter__()


@pytest.mark.slow
@needs_mount
def test_a_read_only_out_is_one_clear_error(tmp_path):
    study = tmp_path / "study.yaml"
    study.write_text(json.dumps(small()))
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    run = f"{sys.executable} -m adaptsamp run {study} --quiet --out"
    script = f"""mkdir {mnt}/existing
# then
{run} {mnt}/existing 2> {tmp_path}/a.err || echo "rc=$?" > {tmp_path}/a.rc
{run} {mnt}/new/study 2> {tmp_path}/b.err || echo "rc=$?" > {tmp_path}/b.rc
ls -A {mnt}/existing > {tmp_path}/a.ls
"""
    res = in_mount(mnt, script, read_only=True)
    assert res.returncode == 0, res.stderr
    for name, want in [("a", "cannot write there"), ("b", "cannot create it")]:
        assert (tmp_path / f"{name}.rc").read_text().strip() == "rc=2"
        (line,) = (tmp_path / f"{name}.err").read_text().strip().splitlines()
        assert line.startswith("adaptsamp: error: --out ") and want in line, line
        assert line.endswith("(Read-only file system)"), line
    assert (tmp_path / "a.ls").read_text() == ""  # nothing written


def test_release_empties_the_file(tmp_path):
    with StudyLock(tmp_path / "out") as held:
        assert json.loads(held.path.read_text())["pid"] == os.getpid()
    assert held.path.read_text() == ""


def test_a_symlinked_lock_is_refused_and_its_target_left_intact(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim"
    victim.write_bytes(b"x" * 150)
    (out / LOCK).symlink_to(victim)
    with pytest.raises(OutputError, match="symbolic link or not a regular file"), StudyLock(out):
        pass
    assert victim.read_bytes() == b"x" * 150


def test_a_symlinked_lock_is_refused_without_flock_too(tmp_path, monkeypatch):
    monkeypatch.setattr(lock_module, "fcntl", None)
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim"
    victim.write_text('{"pid": 1}')
    (out / LOCK).symlink_to(victim)
    with pytest.raises(OutputError, match="symbolic link"), StudyLock(out):
        pass
    assert victim.read_text() == '{"pid": 1}'


def test_a_fifo_in_the_locks_place_is_refused_without_blocking(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    os.mkfifo(out / LOCK)
    with pytest.raises(OutputError, match="not a regular file"), StudyLock(out):
        pass


def test_adaptsamp_run_through_a_symlinked_lock_exits_2_and_truncates_nothing(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim"
    victim.write_bytes(b"v" * 150)
    (out / LOCK).symlink_to(victim)
    res = cli("run", str(write_yaml(tmp_path / "s.yaml", small())), "--out", str(out), "--quiet")
    assert res.returncode == 2, res.stderr
    assert "symbolic link" in res.stderr and "Traceback" not in res.stderr
    assert victim.read_bytes() == b"v" * 150
