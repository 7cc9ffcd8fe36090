"""The map of a survey: the project's GPMap fed every measurement, and the binned route."""

from __future__ import annotations

import pytest
import torch

from adaptsamp.engine.threads import one_thread
from adaptsamp.models import GPMap
from adaptsamp.recorded import OptionError, map_survey, read_recording, survey
from tests.recorded.recordings import wifi_walk


@pytest.fixture
def walk_survey(tmp_path, walk):
    path = tmp_path / "walk.csv"
    walk.frame().to_csv(path, index=False)
    return survey(read_recording(path), x=(0.0, 9.0), y=(0.0, 14.0))


def test_the_map_is_gpmap_fed_every_measurement(walk_survey, walk):
    result = map_survey(walk_survey)
    ws = walk_survey.workspace
    with one_thread():  # as the map is computed, so the bits agree
        direct = GPMap(ws.bounds, ws.candidates())
        for p, v in zip(walk.points, walk.values, strict=True):
            direct.add(torch.from_numpy(p), float(v))
        assert direct.refit()
        expected = direct.predict()
    assert torch.equal(result.mean, expected.mean)
    assert torch.equal(result.variance, expected.variance)
    assert result.hyperparameters == direct.hyperparameters()
    assert result.fit_ok and result.binned.cell is None
    frame = result.frame()
    assert list(frame.columns) == ["x", "y", "mean", "variance"] and len(frame) == 150
    summary = result.summary()
    assert summary["positions"] == {"distinct": 40, "fitted": 40, "binned_cell_m": None}
    assert summary["hyperparameters"]["lengthscale_m"] == direct.hyperparameters().lengthscale


def test_binning_costs_little_against_the_exact_map(tmp_path):
    # 600 distinct positions, fit exactly and binned into at most 200.
    big = wifi_walk(n=600, seed=3)
    path = tmp_path / "big.csv"
    big.frame().to_csv(path, index=False)
    s = survey(read_recording(path), x=(0.0, 9.0), y=(0.0, 14.0))
    exact, binned = map_survey(s, max_points=600), map_survey(s, max_points=200)
    assert exact.binned.cell is None and binned.binned.locations <= 200
    rmse = float(((exact.mean - binned.mean) ** 2).mean().sqrt())
    spread = float(exact.mean.std())
    assert rmse < 0.05 * spread, (rmse, spread)
    # The variance errs on the high side: cell-internal variation reads as noise.
    assert float(binned.variance.mean()) >= float(exact.variance.mean())


def test_max_points_is_checked(walk_survey):
    with pytest.raises(OptionError, match="must be > 0") as err:
        map_survey(walk_survey, max_points=0)
    assert err.value.option == "max_points"
    with pytest.raises(OptionError, match="must be a whole number"):
        map_survey(walk_survey, max_points=10.5)
