"""The map of a survey: the project's GPMap fed every measurement, and the binned route."""

from __future__ import annotations

import io

import numpy as np
import pytest
import torch
from matplotlib.image import imread

from adaptsamp.models import FitSettings, GPMap
from adaptsamp.online import OptionError, map_figure, map_survey, read_recording, survey
from adaptsamp.online.threads import one_thread
from adaptsamp.workspace import Workspace
from tests.online.recordings import wifi_walk


@pytest.fixture
def walk_survey(tmp_path, walk):
    path = tmp_path / "walk.csv"
    walk.frame().to_csv(path, index=False)
    return survey(read_recording(path), x=(0.0, 9.0), y=(0.0, 14.0))


def test_the_map_is_gpmap_fed_every_measurement(walk_survey, walk):
    result = map_survey(walk_survey)
    ws = walk_survey.workspace
    with one_thread():  # as the map is computed, so the bits agree
        direct = GPMap(ws.bounds, ws.candidates(), FitSettings())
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
    with pytest.raises(OptionError, match="greater than 0") as err:
        map_survey(walk_survey, max_points=0)
    assert err.value.option == "max_points"
    with pytest.raises(OptionError, match="valid integer"):
        map_survey(walk_survey, max_points=10.5)


def test_the_map_figure_has_two_panels_with_colour_bars_and_units(walk_survey):
    result = map_survey(walk_survey)
    fig = map_figure(walk_survey.workspace, result.mean, result.variance, walk_survey.points)
    axes = fig.get_axes()
    assert len(axes) == 4  # two maps, two colour bars
    maps = [a for a in axes if a.get_title()]
    assert [a.get_title() for a in maps] == ["posterior mean", "posterior variance"]
    labels = [a.get_ylabel() for a in axes if a not in maps]
    assert labels == ["posterior mean [dBm]", "posterior variance [dBm²]"]
    for ax in maps:
        assert ax.get_aspect() == 1.0 and ax.get_xlabel() == "x [m]"
        assert len(ax.collections) == 1  # the measurements
        image = ax.get_images()[0].get_array()
        assert image.shape == (15, 10)
    np.testing.assert_array_equal(maps[0].get_images()[0].get_array()[0], result.mean[:10])
    png = io.BytesIO()
    fig.savefig(png, format="png")
    assert imread(io.BytesIO(png.getvalue())).shape[2] in (3, 4)


def test_a_wide_area_stacks_the_panels_with_colour_bars_below():
    ws = Workspace((0.0, 40.0), (0.0, 5.0), 1.0)
    c = ws.candidates().shape[0]
    fig = map_figure(ws, torch.zeros(c), torch.ones(c), unit="°C")
    maps = [a for a in fig.get_axes() if a.get_title()]
    bars = [a for a in fig.get_axes() if not a.get_title()]
    assert [a.get_xlabel() for a in bars] == ["posterior mean [°C]", "posterior variance [°C²]"]
    top, bottom = (a.get_position() for a in maps)
    assert top.y0 > bottom.y1 and maps[0].get_aspect() == 1.0
    assert not any(a.collections for a in maps)  # no measurements given, none drawn
