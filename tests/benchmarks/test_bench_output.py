"""The run-file benchmark runs end to end on a tiny setting (figures not asserted)."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_output.py"


@pytest.mark.slow
def test_the_run_file_benchmark_prints_every_operation_with_its_ratio():
    cmd = [sys.executable, str(SCRIPT), "--files", "4", "--repeats", "2"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    rows = re.findall(r"^(\S.*?)\s+([0-9.]+)\s+[0-9.]+\s+[0-9.]+\s+([0-9.]+)x$", proc.stdout, re.M)
    names = [name for name, _, _ in rows]
    assert len(rows) == 6 and names[0].startswith("maps + table, plain"), proc.stdout
    assert {float(r) for n, _, r in rows if "reference" in n} == {1.0}
    assert "checking a study of 700 done runs at resume" in proc.stdout
