"""The report benchmark script runs end to end on a tiny setting (figures not asserted)."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.conftest import small_study

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_report.py"


@pytest.mark.slow
def test_benchmark_script_runs_on_a_tiny_setting(tmp_path, study_dir):
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar", "baseline"], battery=15.0)))
    cmd = [sys.executable, str(SCRIPT), "--config", str(config), "--runs", "2"]
    cmd += ["--study", str(study_dir), "--repeats", "1"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    for line in [
        "== maps: 2 runs",
        "ratio kept / none (median of pairs):",
        "ratio with both files encoded (median):",
        "== report:",
        "(48 runs,",
        "ratio report / read:",
        "maps_DVP",
        "pages",
    ]:
        assert line in proc.stdout, proc.stdout
