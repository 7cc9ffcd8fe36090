"""Fixtures of the study tests: a small reference study, run once, and a test plugin."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
import yaml

from adaptsamp import run_study
from adaptsamp.study import StudyResults
from tests.conftest import small_study

#: Variants of the reference study: pure exploitation, pure exploration, the baseline.
VARIANTS = ["MaxMean", "MaxVar", "baseline"]


def reference_config() -> dict[str, Any]:
    """Every scenario, three variants, two sources: 24 runs of 10 to 60 samples."""
    cfg = small_study(["HT", "RW", "FVP", "DVP"], VARIANTS, battery=90.0)
    cfg["sweep"]["sources"] = [[4, 7], [0, 14]]
    return cfg


@pytest.fixture(scope="session")
def reference(tmp_path_factory: pytest.TempPathFactory) -> StudyResults:
    """The reference study, run once on a local pool of two processes."""
    out = tmp_path_factory.mktemp("reference")
    return run_study(reference_config(), out=out, jobs=2, progress=False)


def run_files(out: Path) -> dict[str, pd.DataFrame]:
    """Every complete run file of a study directory, by run id."""
    return {p.stem: pd.read_parquet(p) for p in sorted((out / "runs").glob("*.parquet"))}


def assert_same_runs(a: dict[str, pd.DataFrame], b: dict[str, pd.DataFrame]) -> None:
    """The same run ids with bit-identical tables."""
    assert sorted(a) == sorted(b)
    for run_id in a:
        pd.testing.assert_frame_equal(a[run_id], b[run_id], check_exact=True)


def write_yaml(path: Path, cfg: dict[str, Any]) -> Path:
    path.write_text(yaml.safe_dump(cfg))
    return path


PLUGIN = '''
"""Test-only fields, registered as a plugin: they build fine and fail while a run runs."""

import os

from adaptsamp.fields import WiFiPathLoss


class FailingWiFi(WiFiPathLoss):
    """Wi-Fi whose sensor raises at measurement ``fail_at`` of a run."""

    def __init__(self, bounds, source, fail_at: int = 3, lines: int = 1):
        super().__init__(bounds, source)
        self.fail_at = fail_at
        self.lines = lines
        self.measured = 0

    def forward(self, X, generator=None):
        self.measured += 1
        if self.measured >= self.fail_at:
            dump = "".join(f"\\n  [{i}, nan, nan]" for i in range(self.lines - 1))
            raise RuntimeError(f"sensor failure at measurement {self.measured}{dump}")
        return super().forward(X, generator)


class CrashingWiFi(WiFiPathLoss):
    """Wi-Fi whose first measurement of the study kills its process (once per ``marker``)."""

    def __init__(self, bounds, source, marker: str = ""):
        super().__init__(bounds, source)
        self.marker = marker

    def forward(self, X, generator=None):
        try:
            os.close(os.open(self.marker, os.O_CREAT | os.O_EXCL))
        except FileExistsError:
            return super().forward(X, generator)
        os._exit(70)
'''


@pytest.fixture(scope="session")
def plugin_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """Environment of a subprocess that has the test fields as an installed plugin.

    A real entry point (``adaptsamp.fields``) in a real ``.dist-info``: the
    fields load the way a third-party package's would, in the CLI process and
    in every pool worker, and never in the test process.
    """
    site = tmp_path_factory.mktemp("plugin_site")
    (site / "adaptsamp_testfields.py").write_text(textwrap.dedent(PLUGIN))
    info = site / "adaptsamp_testfields-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: adaptsamp-testfields\nVersion: 0.1\n"
    )
    (info / "entry_points.txt").write_text(
        "[adaptsamp.fields]\n"
        "failing_wifi = adaptsamp_testfields:FailingWiFi\n"
        "crashing_wifi = adaptsamp_testfields:CrashingWiFi\n"
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(site), env.get("PYTHONPATH")]))
    return env


def cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """``python -m adaptsamp ARGS`` in a fresh process."""
    return subprocess.run(
        [sys.executable, "-m", "adaptsamp", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=240,
    )


def file_digests(out: Path) -> dict[str, str]:
    """SHA-256 of every run file's bytes, by run id."""
    return {
        p.stem: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted((out / "runs").glob("*.parquet"))
    }


def assert_same_bytes(a: Path, b: Path, only: set[str] | None = None) -> None:
    """Run files of study directories ``a`` and ``b`` are byte-identical (of ``only``'s ids)."""
    da, db = file_digests(a), file_digests(b)
    if only is not None:
        da, db = (
            {k: v for k, v in da.items() if k in only},
            {k: v for k, v in db.items() if k in only},
        )
    assert da == db and da


def can_mount() -> bool:
    """Whether tests may mount a filesystem of their own (a private mount namespace)."""
    if shutil.which("unshare") is None or os.geteuid() != 0:
        return False
    probe = subprocess.run(
        ["unshare", "-m", "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt"],
        capture_output=True,
    )
    return probe.returncode == 0


needs_mount = pytest.mark.skipif(
    not can_mount(), reason="needs root and unshare to mount a read-only or full filesystem"
)


def in_mount(
    mountpoint: Path, script: str, size: str = "16m", read_only: bool = False, timeout: float = 240
) -> subprocess.CompletedProcess[str]:
    """Run a shell ``script`` with a fresh tmpfs of ``size`` at ``mountpoint`` (read-only if
    asked, after ``$SETUP`` lines in ``script`` before a line ``# then``).

    The mount lives in a private mount namespace: it is gone when the script ends.
    """
    setup, _, rest = script.partition("# then\n")
    lines = [f"mount -t tmpfs -o size={size} tmpfs {mountpoint}", setup]
    if read_only:
        lines.append(f"mount -o remount,ro {mountpoint}")
    lines.append(rest)
    return subprocess.run(
        ["unshare", "-m", "sh", "-ec", "\n".join(lines)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def long_config(runs: int = 1) -> dict[str, Any]:
    """``runs`` RW runs that spin for minutes: a battery of 1e6 s (the guard's fallback
    of 100,000 samples ends them, long after any test)."""
    cfg = reference_config()
    cfg["scenarios"]["RW"]["team"]["battery_s"] = 1e6
    cfg["sweep"].update(scenarios=["RW"], variants=["MaxVar"], sources=[[4, 7]], trials=runs)
    return cfg


def start_cli(config: Path, out: Path, *extra: str, env: dict[str, str] | None = None):
    """``adaptsamp run CONFIG --out OUT`` in the background, in a process group of its own."""
    return subprocess.Popen(
        [sys.executable, "-m", "adaptsamp", "run", str(config), "--out", str(out), *extra],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env=env,
    )


def wait_for(condition: Any, proc: subprocess.Popen, timeout: float = 120.0) -> Any:
    """Poll ``condition()`` until it is truthy (returned), while ``proc`` runs."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        assert proc.poll() is None, f"the study ended first: {proc.stderr.read()}"
        time.sleep(0.05)
    raise AssertionError("timed out")
