"""The MCAP benchmark runs end to end on a tiny setting (figures not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_mcap.py"


@pytest.mark.slow
def test_the_mcap_benchmark_prints_its_figures(tmp_path):
    out = tmp_path / "bench.json"
    cmd = [sys.executable, str(SCRIPT), "--samples", "60", "--repeats", "1", "--json", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "size ratio" in proc.stdout and "time ratio" in proc.stdout
    figures = json.loads(out.read_text())
    assert figures["samples"] > 0 and figures["mcap_bytes"] > 0 and figures["parquet_bytes"] > 0
    assert figures["size_ratio"] > 0 and figures["time_ratio"] > 0
