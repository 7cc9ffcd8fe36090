"""The live-page benchmark runs end to end for a few seconds (figures not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.optional import needs_file, needs_module

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_live.py"


@pytest.mark.slow
def test_the_live_benchmark_prints_its_figures(tmp_path):
    needs_file(Path("/usr/bin/chromium"), "apt-get install chromium")
    needs_module("playwright.sync_api", "pip install playwright")
    out = tmp_path / "bench.json"
    cmd = [sys.executable, str(SCRIPT), "--seconds", "2", "--json", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "the page showed each new sample after" in proc.stdout and "memory:" in proc.stdout
    figures = json.loads(out.read_text())
    assert figures["tells"] == 20 and figures["samples_at_end"] == 21
    assert figures["latency_ms_median"] > 0 and figures["rss_mb_end"] > 0
