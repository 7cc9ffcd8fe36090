"""A moving field in the report: the truth and the source drawn at the time of the map shown."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from adaptsamp import run_study
from adaptsamp.fields import FIELDS
from adaptsamp.report import open_study
from adaptsamp.report.animation import animate_run
from adaptsamp.report.maps import Shown, run_figure, scenario_figure
from tests.conftest import small_study


@pytest.fixture(scope="module")
def moving_run(tmp_path_factory):
    field = {"name": "moving_wifi", "velocity": [0.02, 0.04], "duration_s": 60.0}
    cfg = small_study(["RW"], ["MaxVar"], battery=40.0, field=field)
    out = tmp_path_factory.mktemp("moving")
    run_study(cfg, out=out, jobs=1, executor="serial", progress=False)
    study = open_study(out)
    (entry,) = study.manifest.runs
    return study, study.run(entry.run_id)


def test_the_truth_shown_is_the_field_at_the_maps_time(moving_run):
    study, run = moving_run
    shown = Shown.of(run, 6)
    time_s = run.time_at(shown.map_sample)
    field = FIELDS.build(run.spec.field, bounds=run.spec.workspace.grid().bounds)
    candidates = torch.as_tensor(run.scene.candidates, dtype=torch.float64)
    expected = field.at(time_s).evaluate_true(candidates).numpy()
    np.testing.assert_array_equal(shown.scene.truth, expected)
    np.testing.assert_array_equal(shown.scene.sources, field.at(time_s).sources.numpy())
    assert not np.array_equal(shown.scene.truth, run.scene.truth)  # the source has moved
    # The last map's RMSE against that truth is the run's own, as recorded.
    last = Shown.of(run)
    rmse = float(np.sqrt(np.mean((last.mean - last.scene.truth) ** 2)))
    assert rmse == pytest.approx(float(run.rows["rmse"].iloc[-1]), rel=1e-4)


def test_the_figures_say_the_time_of_the_truth(moving_run, tmp_path):
    study, run = moving_run
    fig = run_figure(run)
    time_s = run.time_at(Shown.of(run).map_sample)
    assert fig.axes[0].get_title() == f"ground truth (t = {time_s:.0f} s)"
    fig = scenario_figure(study, "RW", [run])
    assert f"(t = {time_s:.0f} s)" in fig.axes[0].get_title()
    assert animate_run(run, tmp_path / "run.gif", every=5) > 1
