"""The session benchmark runs end to end on a tiny setting (figures not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_session.py"


@pytest.mark.slow
def test_the_session_benchmark_prints_its_figures(tmp_path):
    out = tmp_path / "bench.json"
    cmd = [sys.executable, str(SCRIPT), "--samples", "20", "--repeats", "3", "--json", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "tell + ask: median" in proc.stdout and "tell + ask / engine" in proc.stdout
    figures = json.loads(out.read_text())
    assert figures["samples"] == 20
    assert figures["tell_ask_ms_median"] > 0 and figures["engine_ms_per_sample"] > 0
    assert figures["load_snapshot"] and figures["load_replay_ms"] > 0
