"""Screening: what is left out is counted by reason, the workspace, the order of a walk."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptsamp.recorded import OptionError, Recording, RecordingError, survey
from adaptsamp.recorded.survey import (
    NON_FINITE_POSITION,
    NON_FINITE_TIME,
    NON_FINITE_VALUE,
    OUTSIDE,
)


def recording(points, values, times=None, dropped=None) -> Recording:
    pts = np.asarray(points, dtype=np.float64)
    return Recording(
        source="test.csv",
        format="csv",
        points=pts,
        values=np.asarray(values, dtype=np.float64),
        times=None if times is None else np.asarray(times, dtype=np.float64),
        robots=np.zeros(len(values), dtype=np.int64),
        dropped=dropped or {},
    )


NAN, INF = math.nan, math.inf


def test_non_finite_and_outside_records_are_counted_once_and_left_out():
    rec = recording(
        points=[[0, 0], [1, 1], [NAN, 2], [INF, NAN], [2, 2], [3, 3], [20, 3], [4, -1], [5, 5]],
        values=[1.0, NAN, 3.0, NAN, INF, 6.0, 7.0, 8.0, 9.0],
        times=[0, 1, 2, 3, 4, NAN, 6, 7, 8],
        dropped={"no pose within max_dt": 2},
    )
    s = survey(rec, x=(0.0, 9.0), y=(0.0, 14.0))
    assert s.rejected == {
        "no pose within max_dt": 2,
        NON_FINITE_POSITION: 2,
        NON_FINITE_VALUE: 2,
        NON_FINITE_TIME: 1,
        OUTSIDE: 2,
    }
    assert s.values.tolist() == [1.0, 9.0]
    assert s.points.tolist() == [[0.0, 0.0], [5.0, 5.0]]
    assert s.summary()["records"] == 11 and s.summary()["used"] == 2
    assert s.describe() == (
        "11 records, 2 used, 9 left out (2 no pose within max_dt, 2 non-finite position, "
        "2 non-finite value, 1 non-finite time, 2 outside the workspace)"
    )


def test_the_workspace_defaults_to_the_bounding_box_of_usable_positions():
    rec = recording([[1.5, -2.0], [4.0, 3.0], [NAN, 100.0], [100.0, 100.0]], [1, 2, 3, NAN])
    s = survey(rec, spacing=0.5)
    assert (s.workspace.x, s.workspace.y, s.workspace.spacing) == ((1.5, 4.0), (-2.0, 3.0), 0.5)
    assert s.rejected == {NON_FINITE_POSITION: 1, NON_FINITE_VALUE: 1}
    assert s.workspace_from == {"x": "data", "y": "data"}
    assert s.workspace.candidates().shape == (6 * 11, 2)
    half = survey(rec, y=(0.0, 10.0))
    assert half.workspace.x == (1.5, 4.0) and half.rejected[OUTSIDE] == 1
    assert half.workspace_from == {"x": "data", "y": "given"}


def test_measurements_are_ordered_by_time_stably():
    rec = recording([[0, 0], [1, 0], [2, 0], [3, 0]], [10, 11, 12, 13], times=[5, 1, 5, 0])
    assert survey(rec).values.tolist() == [13.0, 11.0, 10.0, 12.0]
    untimed = recording([[0, 0], [1, 0], [2, 0]], [3, 1, 2])
    assert survey(untimed).values.tolist() == [3.0, 1.0, 2.0]


def test_a_line_of_measurements_maps_on_one_row_of_candidates():
    s = survey(recording([[0, 2], [5, 2]], [1, 2]))
    assert s.workspace.candidates().tolist() == [[float(i), 2.0] for i in range(6)]


def test_unusable_recordings_say_why():
    with pytest.raises(RecordingError, match=r"no usable measurement among 2 \(1 non-finite"):
        survey(recording([[0, 0], [NAN, 1]], [NAN, 1]))
    with pytest.raises(RecordingError, match=r"every usable measurement is at \(1, 2\)"):
        survey(recording([[1, 2], [1, 2]], [1, 2]))
    with pytest.raises(RecordingError, match="all 2 usable positions are outside the workspace"):
        survey(recording([[1, 2], [2, 2]], [1, 2]), x=(5.0, 6.0), y=(0.0, 1.0))


@pytest.mark.parametrize(
    ("options", "option", "message"),
    [
        ({"spacing": 0.0}, "spacing", "must be > 0"),
        ({"spacing": -1.0}, "spacing", "must be > 0"),
        ({"spacing": NAN}, "spacing", "finite number"),
        ({"spacing": INF}, "spacing", "finite number"),
        ({"spacing": "1"}, "spacing", "must be a number"),
        ({"x": (0.0, NAN)}, "x", "finite number"),
        ({"x": (3.0, 1.0)}, "x", "LOW < HIGH, got 3 1"),
        ({"y": (2.0, 2.0)}, "y", "LOW < HIGH"),
        ({"spacing": 0.01}, "spacing", "0.01 m gives 401 x 301 = 120,701 candidates"),
    ],
)
def test_bad_options_name_the_option(options, option, message):
    rec = recording([[0, 0], [4, 3]], [1, 2])
    with pytest.raises(OptionError, match=message) as err:
        survey(rec, **options)
    assert err.value.option == option
