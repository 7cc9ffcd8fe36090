"""A field from any user's grid of values in a file (``.npy``, ``.npz`` or CSV).

A survey of one's own is one config line away::

    field: {name: gridded, path: surveys/site_a.csv, origin: upper, noise_variance: 0.5}

The grid is stretched over the workspace and interpolated bilinearly between
its points (:mod:`adaptsamp_terrain.grid`). A file that cannot be a grid is
refused with one message naming the file (and, for CSV, the line).
"""

from __future__ import annotations

import csv
import math
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
from torch import Tensor

from adaptsamp.options import Magnitude, Point, PositiveMagnitude
from adaptsamp_terrain.grid import GridField, Origin


class GridFileError(ValueError):
    """A file that holds no usable grid; the message names the file."""


def read_grid(path: str | Path, key: str | None = None) -> np.ndarray:
    """The `rows x cols` grid of finite values in ``path``.

    ``.npy``: one 2-D array. ``.npz``: the array named ``key``, or its only
    array. ``.csv``: one grid row per line, values separated by commas;
    blank lines and lines starting with ``#`` are skipped.

    Raises:
        GridFileError: The file is missing, of another type, or holds no
            2-D grid of at least 2 x 2 finite numbers.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    reader = _READERS.get(suffix)
    if reader is None:
        known = ", ".join(sorted(_READERS))
        raise GridFileError(
            f"{path}: cannot read {suffix or 'a file without a suffix'}; use {known}"
        )
    if not path.is_file():
        raise GridFileError(f"{path}: no such file")
    if key is not None and suffix != ".npz":
        raise GridFileError(f"{path}: key {key!r} is only for .npz files")
    grid = reader(path, key)
    if grid.ndim != 2 or min(grid.shape) < 2:
        raise GridFileError(f"{path}: a grid needs at least 2 x 2 values, got shape {grid.shape}")
    bad = np.argwhere(~np.isfinite(grid))
    if len(bad):
        i, j = bad[0]
        raise GridFileError(f"{path}: value at row {i}, column {j} is {grid[i, j]}; must be finite")
    return grid


def _read_npy(path: Path, key: str | None) -> np.ndarray:
    try:
        array = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as err:
        raise GridFileError(f"{path}: not a readable .npy array ({err})") from None
    return _numbers(path, array)


def _read_npz(path: Path, key: str | None) -> np.ndarray:
    try:
        with np.load(path, allow_pickle=False) as data:
            names = list(data.files)
            if key is None:
                if len(names) != 1:
                    raise GridFileError(
                        f"{path}: holds {len(names)} arrays ({', '.join(names) or 'none'}); "
                        "name one with key"
                    )
                key = names[0]
            if key not in names:
                raise GridFileError(f"{path}: no array {key!r}; it holds {', '.join(names)}")
            array = data[key]
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as err:
        if isinstance(err, GridFileError):
            raise
        raise GridFileError(f"{path}: not a readable .npz archive ({err})") from None
    return _numbers(path, array)


def _numbers(path: Path, array: np.ndarray) -> np.ndarray:
    if array.dtype.kind not in "iuf":
        raise GridFileError(f"{path}: values must be numbers, got dtype {array.dtype}")
    return np.asarray(array, dtype=np.float64)


def _read_csv(path: Path, key: str | None) -> np.ndarray:
    rows: list[list[float]] = []
    first = 0
    try:
        with path.open(newline="") as handle:
            for line, cells in enumerate(csv.reader(handle), start=1):
                if not cells or not "".join(cells).strip() or cells[0].lstrip().startswith("#"):
                    continue
                values = [_number(path, line, col, cell) for col, cell in enumerate(cells, 1)]
                if rows and len(values) != len(rows[0]):
                    raise GridFileError(
                        f"{path}: line {line} has {len(values)} values, "
                        f"line {first} has {len(rows[0])}"
                    )
                first = first or line
                rows.append(values)
    except (UnicodeDecodeError, csv.Error) as err:
        raise GridFileError(f"{path}: not a text CSV file ({err})") from None
    if not rows:
        raise GridFileError(f"{path}: holds no values")
    return np.array(rows, dtype=np.float64)


def _number(path: Path, line: int, col: int, cell: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise GridFileError(
            f"{path}: line {line}, column {col}: {cell.strip()!r} is not a number"
        ) from None
    if not math.isfinite(value):
        raise GridFileError(f"{path}: line {line}, column {col}: {cell.strip()} is not finite")
    return value


_READERS: dict[str, Callable[[Path, str | None], np.ndarray]] = {
    ".csv": _read_csv,
    ".npy": _read_npy,
    ".npz": _read_npz,
}


class Gridded(GridField):
    """A user's grid of values (a survey, a simulation) as the field to map.

    A run's id hashes the config, so the file's path, not its contents: after
    changing a file, run the study into a new ``--out`` (a rerun in the old one
    would keep the runs made from the old values).

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        path: The file holding the grid (``.npy``, ``.npz`` or ``.csv``,
            :func:`read_grid`); a relative path is taken from the working
            directory of the study.
        key: The array of an ``.npz`` file that holds several.
        origin: Where the grid's row 0 lies: ``"lower"`` (along ``y_lo``, the
            default) or ``"upper"`` (along ``y_hi``, as a map with north up
            or a CSV read top to bottom).
        scale: Factor on the values, in (0, 1e12].
        offset: Added to the scaled values, in [-1e12, 1e12].
        noise_variance: Variance of the measurement noise, in the field's
            units squared, in (0, 1e12].
        sources: The points to localise; by default the highest grid point.
        unit: The unit of the values after ``scale`` and ``offset`` (``"mg/kg"``),
            for the report's labels; empty for values without one.
    """

    def __init__(
        self,
        bounds: Tensor,
        path: str,
        key: str | None = None,
        origin: Origin = "lower",
        scale: PositiveMagnitude = 1.0,
        offset: Magnitude = 0.0,
        noise_variance: PositiveMagnitude = 0.01,
        sources: tuple[Point, ...] | None = None,
        unit: str = "",
    ) -> None:
        values = read_grid(path, key) * float(scale) + float(offset)
        super().__init__(bounds, values, noise_variance, origin=origin, sources=sources)
        self.path = str(path)
        self.unit = unit
