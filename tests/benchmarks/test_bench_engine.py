"""The engine benchmark script runs end to end on a tiny setting (figures not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

import yaml

from tests.conftest import small_study

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_engine.py"


def test_benchmark_script_runs_on_a_tiny_setting(tmp_path):
    quick = tmp_path / "tiny.yaml"
    quick.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar", "baseline"], battery=15.0)))
    out_json = tmp_path / "bench.json"
    cmd = [
        sys.executable,
        str(SCRIPT),
        "--seeds",
        "1",
        "--battery",
        "20",
        "--kinds",
        "RW-MaxVar,DVP-Alpha0.25",
        "--quick-config",
        str(quick),
        "--json",
        str(out_json),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    for header in [
        "== RW-MaxVar:",
        "== DVP-Alpha0.25:",
        "median ms/sample",
        "final RMSE",
        "peak RSS",
        "sklearn loop",
        "botorch loop",
        "ratios (median per sample)",
        "same data",
        "MAP loss per datum",
        "== Targets (single-robot runs",
        "== Study wall time:",
    ]:
        assert header in out, out
    figures = json.loads(out_json.read_text())
    assert set(figures["results"]) == {"RW-MaxVar", "DVP-Alpha0.25"}
    assert figures["quick"]["runs"] == 2


def test_benchmark_script_rejects_unknown_kinds():
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--kinds", "HT-MaxMean", "--skip-quick"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "unknown kind" in proc.stderr and "RW-MaxVar" in proc.stderr
