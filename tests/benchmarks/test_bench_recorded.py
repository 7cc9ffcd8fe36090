"""The recorded-data benchmark runs end to end on a tiny setting (figures not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_recorded.py"
TINY = ["--points", "400", "--exact-points", "200", "--threshold", "80", "--sources", "4,7"]


def run(tmp_path, *extra):
    out_json = tmp_path / "bench.json"
    cmd = [sys.executable, str(SCRIPT), *TINY, *extra, "--json", str(out_json)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "== Accuracy:" in proc.stdout and "map / exact" in proc.stdout, proc.stdout
    figures = json.loads(out_json.read_text())
    routes = figures["accuracy"]["4,7"]
    assert set(routes) == {"exact", "map (default)", "sparse, learn: subset", "subsample"}
    assert routes["exact"]["rmse_vs_exact"] == 0.0
    return proc.stdout, figures


@pytest.mark.slow
def test_the_accuracy_part_runs_on_a_tiny_setting(tmp_path):
    _, figures = run(tmp_path, "--skip-speed")
    assert "speed" not in figures


@pytest.mark.slow
def test_the_whole_benchmark_runs_on_a_tiny_setting(tmp_path):
    out, figures = run(tmp_path, "--repeats", "1", "--warmup", "0")
    for header in ["== Speed:", "start-up (--help)", "ratio map", "mapped by the"]:
        assert header in out, out
    assert figures["speed"]["big_summary"]["backend"] == "sparse"
