"""The engine benchmark script runs end to end on a tiny setting (figures not asserted)."""

import json
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import pytest
import yaml

from tests.conftest import small_study

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_engine.py"


@pytest.mark.slow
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
        "paths vs the botorch loop",
        "== Targets (single-robot runs",
        "== Study wall time:",
    ]:
        assert header in out, out
    figures = json.loads(out_json.read_text())
    assert set(figures["results"]) == {"RW-MaxVar", "DVP-Alpha0.25"}
    assert figures["quick"]["runs"] == 2
    assert len(figures["results"]["RW-MaxVar"]["paths"]) == 1


def load_bench():
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_engine", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_engine"] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_path_check_finds_where_two_runs_part():
    from adaptsamp.models import GPMap
    from adaptsamp.study import execute

    bench = load_bench()
    spec = bench.kind_runs("RW-MaxVar", 1, 40.0)[0]
    fast = execute(spec, GPMap)
    assert bench.path_check(spec, fast, fast.copy()).diverged_at is None
    # Move one target of a copy: the paths part there, and the fits compared
    # are those both runs had on the shared samples (here the same one).
    other = fast.copy()
    k = len(fast) - 3
    other.loc[k, "x"] += 1.0
    check = bench.path_check(spec, fast, other)
    assert check.diverged_at == k
    assert check.adaptsamp_loss == check.botorch_loss
    # A worse fit on the other side shows as a higher loss.
    other.loc[k - 1, "noise"] *= 10
    worse = bench.path_check(spec, fast, other)
    assert worse.botorch_loss > check.adaptsamp_loss
    # Parted paths reach the targets table and the --json figures.
    summary = bench.summarise([bench.RunResult(spec.seed, 2, [1.0], [1.0], 1.0, 1.0, 0, 1.0)])
    impls = {"adaptsamp": summary, "sklearn": summary, "botorch": summary}
    checks = bench.check_targets({"RW-MaxVar": bench.KindResult(impls, [], [check, worse])})
    diagnostic = [c for c in checks if c["target"].startswith("(diagnostic)")]
    assert diagnostic[0]["value"] == "2/2 parted seeds" and diagnostic[0]["met"] is True
    json.dumps({"targets": checks, "paths": [asdict(worse)]})


@pytest.mark.slow
def test_benchmark_script_rejects_unknown_kinds():
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--kinds", "HT-MaxMean", "--skip-quick"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "unknown kind" in proc.stderr and "RW-MaxVar" in proc.stderr


def test_whole_run_target_divides_the_sklearn_median_by_the_whole_run_per_sample():
    bench = load_bench()
    # RunResult(seed, samples, sample_ms, sample_cpu_ms, rmse, variance, failed, wall_s)
    sklearn = bench.summarise([bench.RunResult(0, 10, [10.0] * 10, [10.0] * 10, 1, 1, 0, 0.2)])

    def whole(wall_s):
        # Its median per sample is 1 ms whatever the whole run: the median is not what counts.
        adaptsamp = bench.summarise(
            [bench.RunResult(0, 10, [1.0] * 10, [1.0] * 10, 1, 1, 0, wall_s)]
        )
        impls = {"adaptsamp": adaptsamp, "sklearn": sklearn, "botorch": sklearn}
        checks = bench.check_targets({"RW-MaxVar": bench.KindResult(impls, [])})
        (check,) = [c for c in checks if "whole run" in c["target"]]
        return check

    # 10 ms median against 4 ms a sample over the whole run (0.04 s / 10): 2.5x, short of 5x.
    assert whole(0.04)["value"].endswith("= 2.5x") and whole(0.04)["met"] is False
    assert whole(0.025)["value"].endswith("= 4.0x") and whole(0.025)["met"] is False
    assert whole(0.01)["value"].endswith("= 10.0x") and whole(0.01)["met"] is True
