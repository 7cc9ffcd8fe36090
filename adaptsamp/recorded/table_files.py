"""Tables of measurements: CSV and Parquet files with columns ``x, y, value[, time, robot]``.

Other columns are ignored. ``time`` is in seconds (a study's run file names it
``time_s``, which is read too, so a simulated run can be mapped or replayed);
``robot`` is a whole number >= 0. An empty cell (or NA, NaN, inf) is a
measurement the survey counts and leaves out; text in a numeric column is an
error naming its line (CSV) or row (Parquet) and column.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from adaptsamp.recorded.readers import READERS, RecordReader
from adaptsamp.recorded.recording import Recording, RecordingError

REQUIRED = ("x", "y", "value")
#: Accepted names of the time column, in order of preference.
TIME_COLUMNS = ("time", "time_s")
ROBOT = "robot"
#: Cells that mean "no number here" (compared in lower case); the survey counts them.
MISSING = frozenset({"", "na", "n/a", "nan", "null", "none"})
_SHOWN_COLUMNS = 20


def parse_number(text: str) -> float | None:
    """The number in a cell (NaN for a missing one), or None if it is text."""
    text = text.strip()
    if text.lower() in MISSING:
        return math.nan
    try:
        return float(text)
    except ValueError:
        return None


def parse_robot(text: str) -> int | None:
    """The robot index in a cell, or None if it is not a whole number >= 0."""
    value = parse_number(text)
    if value is None or not math.isfinite(value) or value < 0 or not value.is_integer():
        return None
    return int(value)


def _columns(path: Path, header: Sequence[str]) -> dict[str, str]:
    """The name of each column the reader uses: ``x, y, value`` and maybe time, robot."""
    wanted = [*REQUIRED, *TIME_COLUMNS, ROBOT]
    twice = sorted({c for c in header if c in wanted and list(header).count(c) > 1})
    if twice:
        raise RecordingError(f"{path}: column {', '.join(twice)} appears more than once")
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        shown = ", ".join(str(c) for c in list(header)[:_SHOWN_COLUMNS])
        more = f", ... ({len(header)} in all)" if len(header) > _SHOWN_COLUMNS else ""
        plural = "s" if len(missing) > 1 else ""
        raise RecordingError(
            f"{path}: missing column{plural} {', '.join(missing)} "
            f"(needs x, y, value; optional time, robot); its columns: {shown}{more}"
        )
    names = {c: c for c in REQUIRED}
    time = next((c for c in TIME_COLUMNS if c in header), None)
    if time is not None:
        names["time"] = time
    if ROBOT in header:
        names[ROBOT] = ROBOT
    return names


def _recording(path: Path, fmt: str, columns: dict[str, np.ndarray]) -> Recording:
    n = columns["value"].shape[0]
    robots = columns.get(ROBOT, np.zeros(n, dtype=np.int64))
    return Recording(
        source=str(path),
        format=fmt,
        points=np.stack([columns["x"], columns["y"]], axis=-1),
        values=columns["value"],
        times=columns.get("time"),
        robots=robots.astype(np.int64),
    )


def _not_a_number(where: str, column: str, text: object) -> RecordingError:
    return RecordingError(f"{where}, column {column!r}: {text!r} is not a number")


def _not_a_robot(where: str, text: object) -> RecordingError:
    return RecordingError(
        f"{where}, column 'robot': {text!r} is not a robot index (a whole number >= 0)"
    )


def _text(path: Path) -> str:
    data = path.read_bytes()
    if not data.strip():
        raise RecordingError(f"{path}: the file is empty")
    if b"\0" in data[:65536]:
        raise RecordingError(f"{path}: not a CSV file (it holds binary data)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise RecordingError(
            f"{path}: not a CSV file (not UTF-8 text at byte {err.start})"
        ) from None


@READERS.register("csv", "a CSV file with a header line")
class CsvReader(RecordReader):
    """A CSV file whose first line names its columns (comma-separated)."""

    suffixes = (".csv",)

    def read(self, path: Path) -> Recording:
        """The measurements of the CSV file ``path``."""
        rows = csv.reader(io.StringIO(_text(path)))
        try:
            header = [name.strip() for name in next(rows)]
            names = _columns(path, header)
            index = {key: header.index(name) for key, name in names.items()}
            cells: dict[str, list[float]] = {key: [] for key in index}
            for row in rows:
                if not row:
                    continue  # a blank line
                where = f"{path}, line {rows.line_num}"
                if len(row) != len(header):
                    raise RecordingError(
                        f"{where}: {len(row)} fields, the header names {len(header)}"
                    )
                for key, i in index.items():
                    text = row[i]
                    value = parse_robot(text) if key == ROBOT else parse_number(text)
                    if value is None:
                        if key == ROBOT:
                            raise _not_a_robot(where, text)
                        raise _not_a_number(where, names[key], text)
                    cells[key].append(value)
        except csv.Error as err:
            raise RecordingError(f"{path}, line {rows.line_num}: not CSV ({err})") from None
        if not cells["value"]:
            raise RecordingError(f"{path}: no measurements (only a header line)")
        columns = {k: np.asarray(v, dtype=np.float64) for k, v in cells.items()}
        if ROBOT in columns:
            columns[ROBOT] = columns[ROBOT].astype(np.int64)
        return _recording(path, "csv", columns)


def _numeric(path: Path, frame: pd.DataFrame, key: str, name: str) -> np.ndarray:
    """Column ``name`` as float64 (int64 for the robot), or an error naming a bad row."""
    series = frame[name]
    dtype = series.dtype
    if pd.api.types.is_bool_dtype(dtype) or not (
        pd.api.types.is_numeric_dtype(dtype)
        or pd.api.types.is_object_dtype(dtype)
        or pd.api.types.is_string_dtype(dtype)
    ):
        raise RecordingError(f"{path}, column {name!r}: {dtype} values, not numbers")
    parse = parse_robot if key == ROBOT else parse_number
    if pd.api.types.is_numeric_dtype(dtype):
        values = series.to_numpy(dtype=np.float64, na_value=np.nan)
        if key == ROBOT:
            bad = ~np.isfinite(values) | (values < 0) | (values != np.round(values))
            if bad.any():
                row = int(np.argmax(bad))
                raise _not_a_robot(f"{path}, row {row + 1}", series.iloc[row])
            return values.astype(np.int64)
        return values
    out = []
    for row, cell in enumerate(series.tolist()):
        value = parse(str(cell)) if cell is not None else (None if key == ROBOT else math.nan)
        if value is None:
            where = f"{path}, row {row + 1}"
            raise _not_a_robot(where, cell) if key == ROBOT else _not_a_number(where, name, cell)
        out.append(value)
    return np.asarray(out, dtype=np.int64 if key == ROBOT else np.float64)


@READERS.register("parquet", "a Parquet file")
class ParquetReader(RecordReader):
    """A Parquet file (rows are numbered from 1 in messages)."""

    suffixes = (".parquet", ".pq")

    def read(self, path: Path) -> Recording:
        """The measurements of the Parquet file ``path``."""
        if path.stat().st_size == 0:
            raise RecordingError(f"{path}: the file is empty")
        try:
            frame = pq.read_table(path).to_pandas()
        except (pa.ArrowException, OSError, ValueError) as err:
            raise RecordingError(f"{path}: not a Parquet file, or a corrupt one ({err})") from None
        names = _columns(path, [str(c) for c in frame.columns])
        if frame.empty:
            raise RecordingError(f"{path}: no measurements (no rows)")
        columns = {key: _numeric(path, frame, key, name) for key, name in names.items()}
        return _recording(path, "parquet", columns)
