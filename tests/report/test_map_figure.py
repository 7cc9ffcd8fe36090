"""The map figure without a run: two equal-aspect panels, colour bars with units, the
measurements dotted."""

from __future__ import annotations

import io

import numpy as np
import torch
from matplotlib.image import imread

from adaptsamp.recorded import map_survey, read_recording, survey
from adaptsamp.report import map_figure, style
from adaptsamp.workspace import Workspace
from tests.recorded.recordings import wifi_walk


def test_the_map_figure_has_two_panels_with_colour_bars_and_units(tmp_path):
    walk = wifi_walk()
    path = tmp_path / "walk.csv"
    walk.frame().to_csv(path, index=False)
    walk_survey = survey(read_recording(path), x=(0.0, 9.0), y=(0.0, 14.0))
    result = map_survey(walk_survey)
    fig = map_figure(walk_survey.workspace, result.mean, result.variance, walk_survey.points)
    axes = fig.get_axes()
    assert len(axes) == 4  # two maps, two colour bars
    maps = [a for a in axes if a.get_title()]
    assert [a.get_title() for a in maps] == ["GP mean", "GP variance"]
    labels = [a.get_ylabel() for a in axes if a not in maps]
    assert labels == ["GP mean (dBm)", "GP variance (dBm²)"]
    for ax in maps:
        assert ax.get_aspect() == 1.0 and ax.get_xlabel() == "x (m)"
        assert len(ax.collections) == 1  # the measurements
        image = ax.get_images()[0].get_array()
        assert image.shape == (15, 10)
    np.testing.assert_array_equal(maps[0].get_images()[0].get_array()[0], result.mean[:10])
    assert imread(io.BytesIO(style.render(fig))).shape[2] in (3, 4)


def test_a_wide_area_stacks_the_panels_with_colour_bars_below():
    ws = Workspace((0.0, 40.0), (0.0, 5.0), 1.0)
    c = ws.candidates().shape[0]
    fig = map_figure(ws, torch.zeros(c), torch.ones(c), unit="°C")
    maps = [a for a in fig.get_axes() if a.get_title()]
    bars = [a for a in fig.get_axes() if not a.get_title()]
    assert [a.get_xlabel() for a in bars] == ["GP mean (°C)", "GP variance (°C²)"]
    top, bottom = (a.get_position() for a in maps)
    assert top.y0 > bottom.y1 and maps[0].get_aspect() == 1.0
    assert not any(a.collections for a in maps)  # no measurements given, none drawn
