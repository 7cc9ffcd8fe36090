"""The DEM field: the DEM's values at its grid points, bilinear between them, north up."""

import re
import unittest
from pathlib import Path

import numpy as np
import pytest
import torch
from adaptsamp_terrain import DEM, Gridded, elevation
from matplotlib import cbook

from adaptsamp.fields import FIELDS
from adaptsamp.testing import FieldTestCase
from adaptsamp.testing.cases import WORKSPACE
from adaptsamp.workspace import Workspace

D = torch.float64
WINDOWS = [(276, 205, 43, 28), (100, 150, 15, 10), (0, 0, 344, 403), (300, 380, 44, 23)]


class TestDEMField(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return DEM(WORKSPACE.bounds)


class TestDEMFieldScaledWindow(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return DEM(WORKSPACE.bounds, row=20, col=300, rows=30, cols=20, vertical_scale=0.01)


def node(ws: Workspace, window, i: int, j: int) -> tuple[float, float]:
    """Where cell (row + i, col + j) of ``window`` lies in ``ws``: north up, corner on corner."""
    _, _, rows, cols = window
    x = ws.x[0] + j * (ws.x[1] - ws.x[0]) / (cols - 1)
    y = ws.y[1] - i * (ws.y[1] - ws.y[0]) / (rows - 1)
    return x, y


@pytest.mark.parametrize("window", WINDOWS)
def test_values_at_the_grid_points_are_the_dem(window):
    row, col, rows, cols = window
    ws = Workspace()
    field = DEM(ws.bounds, row=row, col=col, rows=rows, cols=cols)
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    points = torch.tensor(
        [node(ws, window, a, b) for a, b in zip(i.ravel(), j.ravel(), strict=True)], dtype=D
    )
    expected = elevation()[row : row + rows, col : col + cols].ravel()
    np.testing.assert_allclose(field.evaluate_true(points).numpy(), expected, rtol=0, atol=1e-9)


def test_the_corners_are_the_window_corners_north_up():
    row, col, rows, cols = 100, 150, 15, 10
    field = DEM(WORKSPACE.bounds, row=row, col=col, rows=rows, cols=cols)
    dem = elevation()
    corners = torch.tensor([[0.0, 14.0], [9.0, 14.0], [0.0, 0.0], [9.0, 0.0]], dtype=D)
    expected = [
        dem[row, col],  # north-west
        dem[row, col + cols - 1],  # north-east
        dem[row + rows - 1, col],  # south-west
        dem[row + rows - 1, col + cols - 1],  # south-east
    ]
    assert field.evaluate_true(corners).tolist() == expected


def bilinear(window, x: float, y: float, ws: Workspace) -> float:
    """The documented interpolation, written out: f = sum of the 4 corners' bilinear weights."""
    row, col, rows, cols = window
    dem = elevation()
    gx = (x - ws.x[0]) / (ws.x[1] - ws.x[0]) * (cols - 1)  # fractional column
    gy = (ws.y[1] - y) / (ws.y[1] - ws.y[0]) * (rows - 1)  # fractional row, from the north
    j, i = min(int(gx), cols - 2), min(int(gy), rows - 2)
    u, v = gx - j, gy - i
    f = dem[row + i : row + i + 2, col + j : col + j + 2]
    return (
        (1 - u) * (1 - v) * f[0, 0]
        + u * (1 - v) * f[0, 1]
        + (1 - u) * v * f[1, 0]
        + u * v * f[1, 1]
    )


@pytest.mark.parametrize("window", WINDOWS[:2])
def test_between_grid_points_it_is_bilinear(window):
    ws = Workspace()
    row, col, rows, cols = window
    field = DEM(ws.bounds, row=row, col=col, rows=rows, cols=cols)
    gen = torch.Generator().manual_seed(3)
    points = torch.rand(500, 2, generator=gen, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)
    expected = [bilinear(window, float(x), float(y), ws) for x, y in points]
    np.testing.assert_allclose(field.evaluate_true(points).numpy(), expected, rtol=1e-12)
    # The middle of a cell is the mean of its corners; the middle of an edge of its two ends.
    (x0, y0), (x1, y1) = node(ws, window, 4, 6), node(ws, window, 5, 7)
    dem = elevation()[row + 4 : row + 6, col + 6 : col + 8]
    mid = torch.tensor([[(x0 + x1) / 2, (y0 + y1) / 2], [(x0 + x1) / 2, y0]], dtype=D)
    values = field.evaluate_true(mid).tolist()
    assert values[0] == pytest.approx(dem.mean(), rel=1e-12)
    assert values[1] == pytest.approx(dem[0].mean(), rel=1e-12)
    # Not nearest-neighbour, not cubic: a point a third of the way along an edge.
    third = torch.tensor([[x0 + (x1 - x0) / 3, y0]], dtype=D)
    assert field.evaluate_true(third).item() == pytest.approx(
        dem[0, 0] * 2 / 3 + dem[0, 1] / 3, rel=1e-12
    )


def test_outside_the_workspace_the_edge_value_holds():
    field = DEM(WORKSPACE.bounds)
    inside = torch.tensor([[0.0, 3.3], [9.0, 14.0], [4.2, 0.0]], dtype=D)
    outside = torch.tensor([[-2.0, 3.3], [9.5, 20.0], [4.2, -1e-9]], dtype=D)
    assert torch.equal(field.evaluate_true(outside), field.evaluate_true(inside))


def test_the_source_is_the_highest_point_of_the_window():
    field = DEM(WORKSPACE.bounds)
    # The default window holds the DEM's highest point, at cell (297, 219).
    dem = elevation()
    assert np.unravel_index(dem.argmax(), dem.shape) == (297, 219)
    x, y = node(Workspace(), (276, 205, 43, 28), 297 - 276, 219 - 205)
    assert field.sources.shape == (1, 2)
    assert field.sources[0].tolist() == pytest.approx([x, y], abs=1e-12)
    assert field.evaluate_true(field.sources).item() == dem.max() == 1076
    fine = Workspace(spacing=0.25).candidates()
    assert field.evaluate_true(fine).max().item() <= 1076
    other = DEM(WORKSPACE.bounds, row=100, col=150, rows=15, cols=10)
    assert other.evaluate_true(other.sources).item() == dem[100:115, 150:160].max()


def test_vertical_scale_multiplies_the_elevation():
    X = Workspace().candidates()
    base, scaled = DEM(WORKSPACE.bounds), DEM(WORKSPACE.bounds, vertical_scale=0.5)
    np.testing.assert_allclose(scaled.evaluate_true(X), 0.5 * base.evaluate_true(X), rtol=1e-15)
    assert torch.equal(scaled.sources, base.sources)


def test_another_workspace_stretches_the_same_window():
    ws = Workspace(x=(10.0, 30.0), y=(-5.0, 5.0))
    field = DEM(ws.bounds)
    window = (276, 205, 43, 28)
    x, y = node(ws, window, 10, 3)
    assert field.evaluate_true(torch.tensor([[x, y]], dtype=D)).item() == pytest.approx(
        elevation()[286, 208], abs=1e-9
    )


def test_the_dem_is_the_gridded_field_of_its_own_file():
    path = cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)
    dem = DEM(WORKSPACE.bounds, row=0, col=0, rows=344, cols=403, noise_variance=1.0)
    grid = Gridded(WORKSPACE.bounds, path=str(path), key="elevation", origin="upper")
    X = Workspace(spacing=0.1).candidates()
    assert torch.equal(dem.evaluate_true(X), grid.evaluate_true(X))
    assert torch.equal(dem.sources, grid.sources)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"row": 300, "rows": 45}, "row 300 + rows 45 leaves the DEM, which has 344 rows"),
        ({"col": 400}, "col 400 + cols 28 leaves the DEM, which has 403 cols"),
        ({"rows": 1}, "rows must be at least 2"),
        ({"cols": 1}, "cols must be at least 2"),
    ],
)
def test_a_window_off_the_dem_is_refused(options, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        DEM(WORKSPACE.bounds, **options)


def test_registered_by_name():
    assert "dem" in FIELDS and "gridded" in FIELDS
    field = FIELDS.build({"name": "dem", "rows": 20, "cols": 20}, bounds=WORKSPACE.bounds)
    assert isinstance(field, DEM) and field.window == (276, 205, 20, 20)


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("field.rows=2.5", "field.rows: must be a whole number, got 2.5"),
        ("field.row=-1", "field.row: must be >= 0, got -1"),
        ("field.row=330", "field (dem): row 330 + rows 43 leaves the DEM, which has 344 rows"),
        ("field.vertical_scale=0", "field.vertical_scale: must be > 0, got 0"),
        ("field.noise_variance=.inf", "field.noise_variance: must be a finite number, got .inf"),
        ("field.noise_variance=.nan", "field.noise_variance: must be a finite number, got .nan"),
        ("field={name: gridded}", "field.path: required, but missing"),
        ("field={name: gridded, path: 3}", "field.path: must be a string, got 3"),
        (
            "field={name: gridded, path: x.npy, origin: top}",
            "field.origin: must be 'lower' or 'upper', got 'top'",
        ),
        ("field={name: gridded, path: x.npy}", "field (gridded): x.npy: no such file"),
    ],
)
def test_bad_options_exit_2_naming_the_key_and_write_nothing(tmp_path, capsys, setting, message):
    from adaptsamp.cli import main

    config = Path(__file__).resolve().parents[3] / "configs" / "terrain.yaml"
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--quiet", "--set", setting]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"adaptsamp: error: {message}"), err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_the_dem_is_in_metres_and_a_scaled_one_in_its_scaled_unit():
    assert DEM(WORKSPACE.bounds).unit == "m"
    assert DEM(WORKSPACE.bounds, vertical_scale=0.01).unit == "100 m"
    assert DEM(WORKSPACE.bounds, vertical_scale=2.0).unit == "0.5 m"
