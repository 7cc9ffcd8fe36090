"""Installing this folder makes `dem` and `gridded` fields by name; uninstalling removes them."""

from pathlib import Path

import pandas as pd
import pytest

from adaptsamp import run_study
from adaptsamp.testing.environment import ThrowawayEnvironment

PLUGIN = Path(__file__).resolve().parents[1]
CONFIG = PLUGIN.parents[1] / "configs" / "terrain.yaml"


def test_install_run_uninstall(tmp_path):
    env = ThrowawayEnvironment(tmp_path / "env", hide=["adaptsamp-terrain"])
    before = env.adaptsamp("validate", str(CONFIG))
    assert before.returncode == 2
    assert "unknown field 'dem'" in before.stderr and "dem" not in before.stderr.split("known:")[1]

    env.install(PLUGIN)
    where = env.python("-c", "import adaptsamp_terrain; print(adaptsamp_terrain.__file__)")
    assert where.stdout.startswith(str(env.venv)), where
    out = tmp_path / "study"
    # The config itself, two of its runs: a real `adaptsamp run` writing the usual tables.
    run = env.adaptsamp(
        "run", str(CONFIG), "--out", str(out), "--jobs", "1", "--quiet",
        "--set", "sweep.scenarios=[RW]", "--set", "sweep.variants=[Alpha0.5, baseline]",
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "localisation accuracy" in run.stdout
    assert len(list((out / "runs").glob("*.parquet"))) == 2
    summary = pd.read_csv(out / "summary.csv")
    assert summary["variant"].tolist() == ["Alpha0.5", "baseline"]
    assert (summary["rmse_mean"] > 0).all()
    assert set(pd.read_csv(out / "localization.csv")["checkpoint"].astype(str)) >= {"10", "last"}
    survey = tmp_path / "survey.csv"
    survey.write_text("1,2\n3,4\n")
    gridded = env.adaptsamp(
        "validate", str(CONFIG), "--set", f"field={{name: gridded, path: {survey}}}"
    )
    assert gridded.returncode == 0, gridded.stderr

    env.uninstall("adaptsamp-terrain")
    after = env.adaptsamp("validate", str(CONFIG))
    assert after.returncode == 2 and "unknown field 'dem'" in after.stderr
    assert env.python("-c", "import adaptsamp_terrain").returncode == 1


@pytest.mark.slow
def test_the_whole_terrain_config_runs(tmp_path):
    results = run_study(CONFIG, out=tmp_path / "study", jobs=1, progress=False)
    assert results.ok and len(results.manifest.runs) == 10
    assert set(results.localization["scenario"]) == {"HT", "RW"}
    assert results.localization["accuracy_pct"].between(0, 100).all()
