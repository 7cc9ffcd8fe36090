"""The loading benchmark runs end to end on a small config (figures not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_loading.py"


@pytest.mark.slow
def test_the_loading_benchmark_prints_its_figures(tmp_path):
    out = tmp_path / "bench.json"
    cmd = [sys.executable, str(SCRIPT), "--variants", "40", "--repeats", "1", "--json", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "before / libyaml = " in proc.stdout and "pure / libyaml" in proc.stdout
    figures = json.loads(out.read_text())
    assert figures["variants"] == 40 and figures["bytes"] > 40 * 30
    assert figures["libyaml_s_median"] > 0 and figures["before_over_libyaml"] > 0
