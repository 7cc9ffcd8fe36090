"""The terrain field: the grid's heights at its cells, bilinear between them, windows checked."""

import re
import subprocess
import sys
import unittest

import numpy as np
import pytest
import torch
from matplotlib import cbook

from adaptsamp.fields import FIELDS, Terrain
from adaptsamp.fields.terrain import heights
from adaptsamp.testing import FieldTestCase
from adaptsamp.testing.cases import WORKSPACE
from adaptsamp.workspace import Workspace

D = torch.float64
SQUARE = Workspace(x=(0.0, 30.0), y=(0.0, 30.0), spacing=1.0)


class TestTerrainField(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return Terrain(WORKSPACE.bounds, row=105, col=165, rows=43, cols=28, noise_variance=4.0)


class TestTopobathyField(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return Terrain(WORKSPACE.bounds, dataset="topobathy", vertical_scale=0.01)


def test_the_grids_are_matplotlibs_sample_data_row_0_north():
    with np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)) as d:
        assert np.array_equal(heights("jacksboro"), d["elevation"])
    with np.load(cbook.get_sample_data("topobathy.npz", asfileobj=False)) as d:
        assert np.diff(d["latitude"]).min() > 0  # stored south first
        assert np.array_equal(heights("topobathy"), d["topo"][::-1])
    assert heights("jacksboro").shape == (344, 403) and heights("topobathy").shape == (91, 120)


@pytest.mark.parametrize("origin", ["upper", "lower"])
@pytest.mark.parametrize(
    "dataset,window",
    [
        ("jacksboro", (105, 165, 91, 91)),
        ("jacksboro", (0, 380, 7, 23)),
        ("topobathy", (0, 50, 61, 61)),
    ],
)
def test_values_at_the_grid_nodes_are_the_grids(dataset, window, origin):
    row, col, rows, cols = window
    field = Terrain(
        SQUARE.bounds, dataset=dataset, row=row, col=col, rows=rows, cols=cols, origin=origin
    )
    x = np.linspace(0.0, 30.0, cols)
    y = np.linspace(30.0, 0.0, rows) if origin == "upper" else np.linspace(0.0, 30.0, rows)
    yy, xx = np.meshgrid(y, x, indexing="ij")  # row i of the window at y[i]
    points = torch.tensor(np.stack([xx, yy], axis=-1), dtype=D)
    expected = heights(dataset)[row : row + rows, col : col + cols]
    np.testing.assert_allclose(field.evaluate_true(points).numpy(), expected, rtol=0, atol=1e-9)


def test_between_nodes_it_is_bilinear_and_outside_the_nearest_edge():
    field = Terrain(SQUARE.bounds, row=200, col=100, rows=4, cols=3)  # cells 15 m x 10 m
    h = heights("jacksboro")[200:204, 100:103]
    # (x, y) = (7.5, 25): half way from column 0 to 1; row 0 is y = 30, row 1 y = 20.
    u, v = 0.5, 0.5
    expected = (1 - u) * (1 - v) * h[0, 0] + u * (1 - v) * h[0, 1] + (1 - u) * v * h[1, 0]
    expected += u * v * h[1, 1]
    at = torch.tensor([[7.5, 25.0], [-5.0, 40.0], [31.0, 0.0]], dtype=D)
    got = field.evaluate_true(at)
    assert got[0].item() == pytest.approx(expected, abs=1e-9)
    assert got[1].item() == pytest.approx(h[0, 0]) and got[2].item() == pytest.approx(h[3, 2])


def test_the_source_is_the_windows_highest_cell_and_the_defaults_the_whole_grid():
    field = Terrain(SQUARE.bounds, row=105, col=165, rows=91, cols=91)
    window = heights("jacksboro")[105:196, 165:256]
    i, j = np.unravel_index(np.argmax(window), window.shape)
    assert field.sources.tolist() == [[pytest.approx(j * 30 / 90), pytest.approx(30 - i * 30 / 90)]]
    assert field.evaluate_true(field.sources)[0].item() == pytest.approx(window.max())
    whole = FIELDS.build({"name": "terrain", "dataset": "topobathy"}, bounds=SQUARE.bounds)
    assert whole.window == (0, 0, 91, 120) and whole.unit == "m" and whole.noise_variance == 0


def test_noise_free_by_default_and_the_scale_names_the_unit():
    field = Terrain(SQUARE.bounds, vertical_scale=0.01)
    X = SQUARE.candidates()
    assert torch.equal(field(X, generator=torch.Generator().manual_seed(0)), field.evaluate_true(X))
    assert field.unit == "100 m"


@pytest.mark.parametrize(
    "options,message",
    [
        (
            {"row": 300, "rows": 50},
            "row 300 + rows 50 leaves the jacksboro grid, which has 344 rows",
        ),
        ({"col": 402}, "cols: the window needs at least 2 cols, got 1"),
        ({"dataset": "topobathy", "col": 100, "cols": 30}, "which has 120 cols"),
        ({"rows": 1}, "rows: the window needs at least 2 rows, got 1"),
    ],
)
def test_a_window_outside_the_grid_is_refused_naming_the_key(options, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        Terrain(SQUARE.bounds, **options)


def run_cli(tmp_path, field: str) -> subprocess.CompletedProcess:
    config = tmp_path / "c.yaml"
    config.write_text(f"field: {field}\nsweep: {{scenarios: [HT], variants: [MaxVar]}}\n")
    cmd = [sys.executable, "-m", "adaptsamp", "validate", str(config)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
@pytest.mark.parametrize(
    "field,line",
    [
        ("{name: terrain, row: 340, rows: 10}", "field (terrain): row 340 + rows 10 leaves"),
        ("{name: terrain, noise_variance: .nan}", "field.noise_variance:"),
        ("{name: terrain, dataset: everest}", "field.dataset:"),
        ("{name: terrain, vertical_scale: -1}", "field.vertical_scale:"),
    ],
)
def test_the_command_line_refuses_bad_options_at_their_key(tmp_path, field, line):
    proc = run_cli(tmp_path, field)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert line in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
