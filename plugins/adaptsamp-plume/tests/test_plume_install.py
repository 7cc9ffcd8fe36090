"""Installing this folder makes `plume` and `radiation` fields by name; uninstalling drops them."""

from pathlib import Path

import pandas as pd
import pytest

from adaptsamp import run_study
from adaptsamp.testing.environment import ThrowawayEnvironment

PLUGIN = Path(__file__).resolve().parents[1]
CONFIG = PLUGIN.parents[1] / "configs" / "plume.yaml"


def test_install_run_uninstall(tmp_path):
    env = ThrowawayEnvironment(tmp_path / "env", hide=["adaptsamp-plume"])
    before = env.adaptsamp("validate", str(CONFIG))
    assert before.returncode == 2
    assert "unknown field 'plume'" in before.stderr
    assert "plume" not in before.stderr.split("known:")[1]

    env.install(PLUGIN)
    where = env.python("-c", "import adaptsamp_plume; print(adaptsamp_plume.__file__)")
    assert where.stdout.startswith(str(env.venv)), where
    out = tmp_path / "study"
    # The config itself, two of its runs: a real `adaptsamp run` writing the usual tables.
    run = env.adaptsamp(
        "run", str(CONFIG), "--out", str(out), "--jobs", "1", "--quiet",
        "--set", "sweep.scenarios=[RW]", "--set", "sweep.variants=[Alpha0.5, baseline]",
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "all sources found" in run.stdout
    assert len(list((out / "runs").glob("*.parquet"))) == 2
    assert pd.read_csv(out / "summary.csv")["variant"].tolist() == ["Alpha0.5", "baseline"]
    table = pd.read_csv(out / "localization.csv")
    assert {"found_0_pct", "found_1_pct", "all_found_pct"} <= set(table.columns)
    radiation = env.adaptsamp("validate", str(CONFIG), "--set", "field={name: radiation}")
    assert radiation.returncode == 0, radiation.stderr

    env.uninstall("adaptsamp-plume")
    after = env.adaptsamp("validate", str(CONFIG))
    assert after.returncode == 2 and "unknown field 'plume'" in after.stderr
    assert env.python("-c", "import adaptsamp_plume").returncode == 1


@pytest.mark.slow
def test_the_whole_plume_config_runs(tmp_path):
    results = run_study(CONFIG, out=tmp_path / "study", jobs=1, progress=False)
    assert results.ok and len(results.manifest.runs) == 8
    assert {"found_0_pct", "found_1_pct", "all_found_pct"} <= set(results.localization.columns)
