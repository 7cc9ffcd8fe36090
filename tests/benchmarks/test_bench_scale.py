"""The scale benchmark script runs end to end on a tiny setting (figures not asserted)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_scale.py"


@pytest.mark.slow
def test_benchmark_script_runs_on_a_tiny_setting(tmp_path):
    png, out_json = tmp_path / "scale.png", tmp_path / "scale.json"
    cmd = [
        sys.executable,
        str(SCRIPT),
        "--sides", "12",
        "--checkpoints", "30", "60",
        "--exact-max", "30",
        "--window", "10",
        "--refit-every", "10",
        "--inducing", "16",
        "--large-battery", "150",
        "--png", str(png),
        "--json", str(out_json),
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    for header in [
        "== ms per sample against n (samples) and c (candidates) ==",
        "ratios (mean ms per sample, exact refit over each)",
        "== configs/large.yaml, MaxVar:",
        "whole run (s)",
        "peak memory above start (GiB)",
        "final map RMSE / exact re-learned",
    ]:
        assert header in out, out
    figures = json.loads(out_json.read_text())
    curves = {(p["method"], p["samples"]) for p in figures["curves"]}
    assert curves == {
        ("exact refit", 30),
        ("exact incremental", 30),
        ("exact incremental", 60),
        ("sparse", 30),
        ("sparse", 60),
    }
    by = {(p["method"], p["samples"]): p for p in figures["curves"]}
    assert by[("sparse", 30)]["rmse_ratio"] > 0 and by[("sparse", 60)]["rmse_ratio"] is None
    large = figures["large"]
    assert large["candidates"] == 10_201 and large["samples"] == len(large["sample_ms"])
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
