"""The gridded field: a user's .npy / .npz / CSV grid, mapped like the DEM; bad files refused."""

import re
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
import yaml
from adaptsamp_terrain import Gridded, GridFileError, read_grid

from adaptsamp import run_study
from adaptsamp.testing import FieldTestCase
from adaptsamp.testing.cases import WORKSPACE
from adaptsamp.workspace import Workspace

D = torch.float64
#: A survey of 6 rows x 4 columns, row 0 first (origin "lower": along y = 0).
SURVEY = np.array(
    [
        [1.0, 2.0, 3.0, 4.0],
        [2.0, 3.0, 5.0, 4.5],
        [2.5, 4.0, 8.0, 5.0],
        [2.0, 3.5, 6.0, 4.0],
        [1.5, 2.5, 3.0, 2.0],
        [1.0, 1.5, 2.0, 1.0],
    ]
)


def write(path: Path, grid: np.ndarray = SURVEY) -> Path:
    """``grid`` in the file type ``path``'s suffix names."""
    if path.suffix == ".csv":
        path.write_text("# a survey\n" + "\n".join(",".join(map(str, r)) for r in grid) + "\n")
    elif path.suffix == ".npy":
        np.save(path, grid)
    else:
        np.savez(path, values=grid)
    return path


class TestGriddedField(FieldTestCase, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        cls.path = write(Path(cls.dir.name) / "survey.csv")

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def create_field(self):
        return Gridded(WORKSPACE.bounds, path=str(self.path), noise_variance=0.2)


def grid_points(rows: int, cols: int, ws: Workspace, origin: str) -> torch.Tensor:
    """`rows x cols x 2`: where value [i, j] lies (the module's documented mapping)."""
    xs = [ws.x[0] + j * (ws.x[1] - ws.x[0]) / (cols - 1) for j in range(cols)]
    ys = [ws.y[0] + i * (ws.y[1] - ws.y[0]) / (rows - 1) for i in range(rows)]
    if origin == "upper":
        ys = ys[::-1]
    return torch.tensor([[[x, y] for x in xs] for y in ys], dtype=D)


@pytest.mark.parametrize("suffix", [".csv", ".npy", ".npz"])
@pytest.mark.parametrize("origin", ["lower", "upper"])
def test_every_file_type_gives_the_grid_at_its_points(tmp_path, suffix, origin):
    path = write(tmp_path / f"survey{suffix}")
    ws = Workspace()
    field = Gridded(ws.bounds, path=str(path), origin=origin)
    points = grid_points(*SURVEY.shape, ws, origin)
    np.testing.assert_allclose(field.evaluate_true(points).numpy(), SURVEY, rtol=0, atol=1e-12)
    # The highest value, 8 at row 2 column 2.
    assert field.sources.tolist() == [pytest.approx(points[2, 2].tolist(), abs=1e-12)]


def test_between_points_it_is_bilinear_and_scale_and_offset_apply(tmp_path):
    path = write(tmp_path / "survey.npy")
    field = Gridded(WORKSPACE.bounds, path=str(path), scale=2.0, offset=-1.0)
    # Cell between rows 1-2 and columns 1-2; u = 1/4 of the way in x, v = 1/2 in y.
    x, y = 3.0 + 0.25 * 3.0, 2.8 + 0.5 * 2.8
    f00, f10, f01, f11 = SURVEY[1, 1], SURVEY[1, 2], SURVEY[2, 1], SURVEY[2, 2]
    u, v = 0.25, 0.5
    raw = (1 - u) * (1 - v) * f00 + u * (1 - v) * f10 + (1 - u) * v * f01 + u * v * f11
    assert field.evaluate_true(torch.tensor([x, y], dtype=D)).item() == pytest.approx(2 * raw - 1)


def test_sources_can_be_given(tmp_path):
    path = write(tmp_path / "survey.npy")
    field = Gridded(WORKSPACE.bounds, path=str(path), sources=((1.0, 2.0), (8.0, 13.0)))
    assert field.sources.tolist() == [[1.0, 2.0], [8.0, 13.0]]
    with pytest.raises(ValueError, match=re.escape("sources[1]: [8.0, 15.0] is outside")):
        Gridded(WORKSPACE.bounds, path=str(path), sources=((1.0, 2.0), (8.0, 15.0)))


def bad_files(tmp: Path) -> dict[str, tuple[Path, str | None, str]]:
    """name -> (file, key, the message it must give)."""
    cases: dict[str, tuple[Path, str | None, str]] = {}

    def case(name, path, text, key=None):
        cases[name] = (path, key, text)

    case("missing", tmp / "nope.csv", "nope.csv: no such file")
    (tmp / "notes.txt").write_text("1,2\n3,4\n")
    case("suffix", tmp / "notes.txt", "notes.txt: cannot read .txt; use .csv, .npy, .npz")
    (tmp / "ragged.csv").write_text("1,2,3\n4,5,6\n\n7,8\n")
    case("ragged", tmp / "ragged.csv", "ragged.csv: line 4 has 2 values, line 1 has 3")
    (tmp / "word.csv").write_text("# header\n1,2\n3,abc\n")
    case("word", tmp / "word.csv", "word.csv: line 3, column 2: 'abc' is not a number")
    (tmp / "nan.csv").write_text("1,2\n3,nan\n")
    case("csv nan", tmp / "nan.csv", "nan.csv: line 2, column 2: nan is not finite")
    (tmp / "inf.csv").write_text("1,-inf\n3,4\n")
    case("csv inf", tmp / "inf.csv", "inf.csv: line 1, column 2: -inf is not finite")
    (tmp / "empty.csv").write_text("# nothing\n\n")
    case("empty csv", tmp / "empty.csv", "empty.csv: holds no values")
    (tmp / "row.csv").write_text("1,2,3\n")
    case(
        "one row", tmp / "row.csv", "row.csv: a grid needs at least 2 x 2 values, got shape (1, 3)"
    )
    (tmp / "binary.csv").write_bytes(b"\xff\xfe\x00\x81\x00")
    case("binary csv", tmp / "binary.csv", "binary.csv: not a text CSV file")
    np.save(tmp / "nan.npy", np.array([[1.0, np.nan], [2.0, 3.0]]))
    case("npy nan", tmp / "nan.npy", "nan.npy: value at row 0, column 1 is nan; must be finite")
    np.save(tmp / "flat.npy", np.arange(5.0))
    case("1-d", tmp / "flat.npy", "flat.npy: a grid needs at least 2 x 2 values, got shape (5,)")
    np.save(tmp / "text.npy", np.array([["a", "b"], ["c", "d"]]))
    case("strings", tmp / "text.npy", "text.npy: values must be numbers, got dtype <U1")
    np.save(tmp / "objects.npy", np.array([[1, None], [2, 3]], dtype=object), allow_pickle=True)
    case("pickle", tmp / "objects.npy", "objects.npy: not a readable .npy array")
    (tmp / "broken.npy").write_bytes(b"\x93NUMPY garbage")
    case("corrupt npy", tmp / "broken.npy", "broken.npy: not a readable .npy array")
    np.savez(tmp / "two.npz", a=np.ones((2, 2)), b=np.ones((3, 3)))
    case("npz no key", tmp / "two.npz", "two.npz: holds 2 arrays (a, b); name one with key")
    case("npz bad key", tmp / "two.npz", "two.npz: no array 'c'; it holds a, b", key="c")
    (tmp / "broken.npz").write_bytes(b"PK not a zip")
    case("corrupt npz", tmp / "broken.npz", "broken.npz: not a readable .npz archive")
    write(tmp / "ok.csv")
    case("key on csv", tmp / "ok.csv", "ok.csv: key 'values' is only for .npz files", key="values")
    return cases


def test_each_bad_file_gets_one_message_naming_it(tmp_path):
    cases = bad_files(tmp_path)
    for name, (path, key, text) in cases.items():
        with pytest.raises(GridFileError) as err:
            read_grid(path, key)
        message = str(err.value)
        assert message.startswith(str(path)), name
        assert text in message, (name, message)
        assert "\n" not in message, name


def study(path: Path, battery: float = 40.0) -> dict:
    """A small study on the gridded field of ``path``: one UAV, two variants."""
    return {
        "name": "survey",
        "seed": 3,
        "field": {"name": "gridded", "path": str(path), "noise_variance": 0.05},
        "acquisition": {"scale": "minmax"},
        "scenarios": {
            "RW": {
                "team": {
                    "starts": [[4.5, 0.0]],
                    "speed": 3.6,
                    "battery_s": battery,
                    "sample_time_s": 2.15,
                },
                "opening": {"samples": 5},
            }
        },
        "sweep": {"scenarios": ["RW"], "variants": ["MaxMean", "MaxVar"], "trials": 1},
    }


def test_a_survey_is_one_config_line_away(tmp_path):
    path = write(tmp_path / "survey.csv")
    results = run_study(study(path), out=tmp_path / "out", jobs=1, progress=False)
    assert results.ok and len(results.manifest.runs) == 2
    for table in ("summary.csv", "localization.csv"):
        assert not pd.read_csv(tmp_path / "out" / table).empty
    steps = results.steps
    assert set(steps["variant"]) == {"MaxMean", "MaxVar"}
    # The measurements are the survey's values plus noise of the configured variance.
    field = Gridded(WORKSPACE.bounds, path=str(path))
    truth = field.evaluate_true(torch.tensor(steps[["x", "y"]].to_numpy(), dtype=D)).numpy()
    residual = steps["value"].to_numpy() - truth
    assert abs(residual.mean()) < 0.1 and 0.02 < residual.var() < 0.1


@pytest.mark.slow
def test_the_cli_refuses_a_bad_file_naming_it_and_writes_nothing(tmp_path):
    bad = tmp_path / "survey.csv"
    bad.write_text("1,2,3\n4,x,6\n")
    config = tmp_path / "study.yaml"
    config.write_text(yaml.safe_dump(study(bad)))
    out = tmp_path / "out"
    res = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "run", str(config), "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert res.returncode == 2
    assert res.stderr.strip() == (
        f"adaptsamp: error: field (gridded): {bad}: line 2, column 2: 'x' is not a number"
    )
    assert "Traceback" not in res.stderr and not out.exists()


def test_the_unit_is_the_users(tmp_path):
    path = write(tmp_path / "survey.npy")
    assert Gridded(WORKSPACE.bounds, path=str(path)).unit == ""
    assert Gridded(WORKSPACE.bounds, path=str(path), unit="mg/kg").unit == "mg/kg"
