"""The model benchmark runs end to end on a tiny setting; its windows follow its stated rule."""

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from adaptsamp.study import load_study

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "bench_models.py"


def bench():
    spec = importlib.util.spec_from_file_location("bench_models", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_models", module)  # its dataclass looks its module up
    spec.loader.exec_module(module)
    return module


def test_the_windows_are_the_rules_choice_from_the_grids_alone():
    module = bench()
    config = load_study(ROOT / "configs" / "models.yaml").field.options
    row, col, _ = module.most_nonstationary_window("jacksboro", config["rows"])
    assert (row, col, config["rows"], config["cols"]) == (config["row"], config["col"], 91, 91)
    topobathy = module.DATASETS["topobathy"]["field"]
    row, col, _ = module.most_nonstationary_window("topobathy", topobathy["rows"])
    assert (row, col) == (topobathy["row"], topobathy["col"])


@pytest.mark.slow
def test_benchmark_script_runs_on_a_tiny_setting(tmp_path):
    cmd = [
        sys.executable,
        str(SCRIPT),
        "--out", str(tmp_path),
        "--datasets", "jacksboro", "wifi_walls",
        "--models", "SE", "Matern-5/2", "Gibbs",
        "--samples", "4", "8",
        "--spacing", "10",
        "--opening", "2",
        "--trials", "2",
        "--jobs", "1",
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    figures = json.loads((tmp_path / "models.json").read_text())
    assert figures["samples"] == [4, 8]
    by = {(o["dataset"], o["model"]): o for o in figures["outcomes"]}
    assert set(by) == {
        (d, m) for d in ("jacksboro", "wifi_walls") for m in ("SE", "Matern-5/2", "Gibbs")
    }
    for model in ("SE", "Matern-5/2"):
        outcome = by[("jacksboro", model)]
        assert outcome["unavailable"] is None and not outcome["failed"]
        assert set(outcome["runs"]) == {"MaxVar", "Alpha0.25"}
        for rows in outcome["runs"].values():
            assert rows["samples"] == [4, 8] and rows["trials"] == 2
            for k, each in enumerate(rows["rmse_trials"]):  # the mean is over the trials
                assert len(each) == 2 and rows["rmse"][k] == pytest.approx(sum(each) / 2)
            assert all(math.isfinite(v) and v > 0 for v in rows["rmse"])
            assert all(math.isfinite(v) for v in rows["nlpd"]) and rows["ms_per_sample"] > 0
    for outcome in by.values():  # a model or field the code lacks is reported, not run
        assert (outcome["unavailable"] is None) == bool(outcome["runs"]), outcome
        assert outcome["unavailable"] is None or "not available" in proc.stdout
    assert [t["dataset"] for t in figures["targets"]] == ["jacksboro"]
    assert "| SE | MaxVar | 2 |" in (tmp_path / "models.md").read_text()
    png = (tmp_path / "jacksboro.png").read_bytes()
    assert len(png) > 10_000 and png[:8] == b"\x89PNG\r\n\x1a\n"
