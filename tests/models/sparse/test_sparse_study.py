"""A study on the sparse map end to end: a DVP team whose UCB robots see each other's targets."""

from __future__ import annotations

import pandas as pd
import pytest
import yaml

from adaptsamp.cli import main
from tests.conftest import small_study


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["sparse", "auto"])
def test_a_dvp_study_with_ucb_runs_on_the_sparse_map(tmp_path, capsys, backend):
    """UCB conditions the map's model on the team's pending points at every sample."""
    name = {"name": backend, "threshold": 5} if backend == "auto" else {"name": backend}
    cfg = small_study(["DVP"], ["UCB"], model={"refit_every": 5, "backend": name})
    config = tmp_path / "study.yaml"
    config.write_text(yaml.safe_dump(cfg))
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out)]) == 0
    _, err = capsys.readouterr()
    assert "failed" not in err and "Traceback" not in err, err
    summary = pd.read_csv(out / "summary.csv")
    assert summary[["scenario", "variant", "runs"]].values.tolist() == [["DVP", "UCB", 1]]
    (run,) = (out / "runs").glob("*.parquet")
    frame = pd.read_parquet(run)
    assert len(frame) == summary["samples_mean"].iloc[0] > 10
    assert frame["robot"].nunique() == 3 and frame["rmse"].notna().all()
