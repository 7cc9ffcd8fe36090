"""CSV and Parquet files: the columns read, and every bad file with its message."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from adaptsamp.recorded import RecordingError, read_recording


def test_csv_reads_columns_in_file_order(tmp_path, walk):
    path = tmp_path / "walk.csv"
    walk.frame().assign(robot=1, note="ok").to_csv(path, index=False)
    rec = read_recording(path)
    assert rec.format == "csv"
    np.testing.assert_array_equal(rec.points, walk.points)  # repr round-trips float64
    np.testing.assert_array_equal(rec.values, walk.values)
    np.testing.assert_array_equal(rec.times, walk.times)
    assert rec.robots.tolist() == [1] * len(walk.values)
    assert rec.records == len(walk.values)


def test_parquet_reads_the_same_as_csv(tmp_path, walk):
    walk.frame().to_csv(tmp_path / "walk.csv", index=False)
    walk.frame().to_parquet(tmp_path / "walk.parquet", index=False)
    a, b = read_recording(tmp_path / "walk.csv"), read_recording(tmp_path / "walk.parquet")
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.times, b.times)
    assert b.format == "parquet"


def test_time_and_robot_are_optional_and_time_s_is_read(tmp_path):
    path = tmp_path / "a.csv"
    path.write_text("x,y,value\n1,2,-50\n3,4,-60\n")
    rec = read_recording(path)
    assert rec.times is None and rec.robots.tolist() == [0, 0]
    run = tmp_path / "run.parquet"
    pd.DataFrame({"x": [1.0], "y": [2.0], "value": [-3.0], "time_s": [7.5]}).to_parquet(run)
    assert read_recording(run).times.tolist() == [7.5]


def test_missing_cells_nan_and_inf_are_read_as_non_finite(tmp_path):
    path = tmp_path / "a.csv"
    path.write_text("x,y,value\n1,2,\n3,4,NaN\n5,6,inf\n7,,1\n\n8,9,-1e1\n")
    rec = read_recording(path)
    assert np.isnan(rec.values[:2]).all() and np.isinf(rec.values[2])
    assert np.isnan(rec.points[3, 1])
    assert rec.values[-1] == -10.0  # the blank line is skipped


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("empty.csv", b"", "empty.csv: the file is empty"),
        ("blank.csv", b"\n\n", "blank.csv: the file is empty"),
        ("header.csv", b"x,y,value\n", "header.csv: no measurements (only a header line)"),
        (
            "cols.csv",
            b"x,y,rssi\n1,2,3\n",
            "cols.csv: missing column value (needs x, y, value; optional time, robot); "
            "its columns: x, y, rssi",
        ),
        (
            "two.csv",
            b"lat,lon\n1,2\n",
            "two.csv: missing columns x, y, value",
        ),
        (
            "text.csv",
            b"x,y,value\n1,2,3\n4,5,-40 dBm\n",
            "text.csv, line 3, column 'value': '-40 dBm' is not a number",
        ),
        (
            "comma.csv",
            b"x;y;value\n1;2;3\n",
            "comma.csv: missing columns x, y, value",
        ),
        (
            "fields.csv",
            b"x,y,value\n1,2,3\n1,2\n",
            "fields.csv, line 3: 2 fields, the header names 3",
        ),
        (
            "robot.csv",
            b"x,y,value,robot\n1,2,3,0\n1,2,3,r2\n",
            "robot.csv, line 3, column 'robot': 'r2' is not a robot index",
        ),
        (
            "frac.csv",
            b"x,y,value,robot\n1,2,3,1.5\n",
            "frac.csv, line 2, column 'robot': '1.5' is not a robot index",
        ),
        ("twice.csv", b"x,y,value,x\n1,2,3,4\n", "twice.csv: column x appears more than once"),
        ("binary.csv", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "not a CSV file (it holds binary"),
        ("latin.csv", "x,y,value\n1,2,caf\xe9\n".encode("latin-1"), "not a CSV file (not UTF-8"),
        ("notes.txt", b"x,y,value\n1,2,3\n", "notes.txt: cannot tell the format from the name"),
    ],
)
def test_bad_csv_files_say_what_and_where(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(RecordingError) as err:
        read_recording(path)
    assert message in str(err.value)


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(RecordingError, match="nope.csv: no such file or directory"):
        read_recording(tmp_path / "nope.csv")


def test_bad_parquet_files(tmp_path, walk):
    empty = tmp_path / "empty.parquet"
    empty.write_bytes(b"")
    with pytest.raises(RecordingError, match="empty.parquet: the file is empty"):
        read_recording(empty)
    foreign = tmp_path / "csv.parquet"
    foreign.write_text("x,y,value\n1,2,3\n")
    with pytest.raises(RecordingError, match="csv.parquet: not a Parquet file, or a corrupt one"):
        read_recording(foreign)
    whole = tmp_path / "whole.parquet"
    walk.frame().to_parquet(whole)
    cut = tmp_path / "cut.parquet"
    cut.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    with pytest.raises(RecordingError, match="cut.parquet: not a Parquet file, or a corrupt one"):
        read_recording(cut)
    rows = tmp_path / "rows.parquet"
    walk.frame().iloc[:0].to_parquet(rows)
    with pytest.raises(RecordingError, match="rows.parquet: no measurements"):
        read_recording(rows)


def test_parquet_text_and_types_name_row_and_column(tmp_path):
    text = tmp_path / "text.parquet"
    pd.DataFrame({"x": [1.0, 2.0], "y": ["3", "four"], "value": [1.0, 2.0]}).to_parquet(text)
    with pytest.raises(RecordingError, match=r"text.parquet, row 2, column 'y': 'four' is not"):
        read_recording(text)
    flags = tmp_path / "flags.parquet"
    pd.DataFrame({"x": [1.0], "y": [3.0], "value": [True]}).to_parquet(flags)
    with pytest.raises(RecordingError, match="flags.parquet, column 'value': bool values"):
        read_recording(flags)
    robots = tmp_path / "robots.parquet"
    pd.DataFrame({"x": [1.0, 2], "y": [3.0, 3], "value": [1.0, 2], "robot": [0, -1]}).to_parquet(
        robots
    )
    with pytest.raises(RecordingError, match="robots.parquet, row 2, column 'robot'"):
        read_recording(robots)
    ok = tmp_path / "ok.parquet"
    pd.DataFrame({"x": ["1", None], "y": [3.0, 4.0], "value": [1.0, 2.0]}).to_parquet(ok)
    rec = read_recording(ok)
    assert rec.points[0, 0] == 1.0 and np.isnan(rec.points[1, 0])
