"""The partition benchmark runs end to end on a tiny setting (figures not asserted)."""

import subprocess
import sys
from pathlib import Path

import pytest

from tests.optional import needs_plugin

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_partitions.py"


@pytest.mark.slow
def test_the_benchmark_runs_on_a_tiny_setting():
    needs_plugin("adaptsamp-robots")  # the weighted partition
    cmd = [sys.executable, str(SCRIPT), "--layouts", "5", "--repeats", "1", "--battery-s", "40"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    for line in ("== Per request", "weighted_voronoi:", "== A DVP run", "ratio:"):
        assert line in proc.stdout, proc.stdout
