"""Atomic files: a reader sees no file or a whole one; leftovers of a crash are never results."""

import os
import stat

import pandas as pd
import pytest

from adaptsamp.study.errors import OutputError
from adaptsamp.study.storage import (
    clean_stale,
    is_complete,
    run_path,
    write_atomic,
    write_text_atomic,
)


@pytest.fixture
def frame():
    return pd.DataFrame({"sample": [1, 2, 3], "rmse": [3.0, 2.0, 1.5], "localized": [0, 1, 1]})


def test_write_atomic_leaves_only_the_final_file(tmp_path, frame):
    path = run_path(tmp_path, "abc")
    write_atomic(frame, path)
    assert [p.name for p in path.parent.iterdir()] == ["abc.parquet"]
    pd.testing.assert_frame_equal(pd.read_parquet(path), frame, check_exact=True)
    assert is_complete(path)


def test_files_follow_the_umask_not_mkstemps_owner_only_mode(tmp_path, frame):
    path = tmp_path / "a.parquet"
    write_atomic(frame, path)
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


def test_a_failed_write_leaves_nothing(tmp_path):
    class Unwritable(pd.DataFrame):
        def to_parquet(self, *args, **kwargs):
            raise OSError("disk full")

    with pytest.raises(OutputError, match=r"x\.parquet: cannot write \(disk full\)"):
        write_atomic(Unwritable({"a": [1]}), tmp_path / "x.parquet")
    assert list(tmp_path.iterdir()) == []


def test_temporary_and_truncated_files_are_not_complete(tmp_path, frame):
    good = tmp_path / "good.parquet"
    write_atomic(frame, good)
    data = good.read_bytes()
    half = tmp_path / "half.parquet"
    half.write_bytes(data[: len(data) // 2])  # e.g. a copy cut short by another tool
    assert is_complete(good)
    assert not is_complete(half)
    assert not is_complete(tmp_path / "missing.parquet")
    assert not is_complete(tmp_path)


def test_clean_stale_removes_only_temporary_files(tmp_path, frame):
    write_atomic(frame, tmp_path / "keep.parquet")
    (tmp_path / ".keep.parquet.x1y2.tmp").write_bytes(b"PAR1 half")
    (tmp_path / ".manifest.json.q9.tmp").write_text("{")
    (tmp_path / "notes.tmp").write_text("not ours: no leading dot")
    assert clean_stale(tmp_path) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.parquet", "notes.tmp"]


def test_write_text_atomic_replaces_in_place(tmp_path):
    path = tmp_path / "manifest.json"
    write_text_atomic("one", path)
    write_text_atomic("two", path)
    assert path.read_text() == "two" and [p.name for p in tmp_path.iterdir()] == ["manifest.json"]


def test_maps_round_trip_and_a_run_is_done_only_with_both_files(tmp_path):
    import numpy as np

    from adaptsamp.engine import MapSnapshot, RunRecord
    from adaptsamp.study.storage import maps_path, read_maps, run_done, write_maps_atomic

    rng = np.random.default_rng(0)
    record = RunRecord(
        maps=[
            MapSnapshot(s, rng.normal(-60, 5, 150).astype("f4"), rng.random(150).astype("f4"))
            for s in (2, 4, 5)
        ]
    )
    assert not run_done(tmp_path, "abc")
    write_atomic(pd.DataFrame({"sample": [1, 2]}), run_path(tmp_path, "abc"))
    assert not run_done(tmp_path, "abc")  # the table alone is not a complete run
    write_maps_atomic(record.maps_table(), maps_path(tmp_path, "abc"))
    assert run_done(tmp_path, "abc")
    samples, mean, variance = read_maps(maps_path(tmp_path, "abc"))
    assert samples.tolist() == [2, 4, 5]
    np.testing.assert_array_equal(mean, np.stack([m.mean for m in record.maps]))
    np.testing.assert_array_equal(variance, np.stack([m.variance for m in record.maps]))
    assert not list((tmp_path / "maps").glob(".*"))
    maps_path(tmp_path, "abc").write_bytes(b"PAR1 cut short")
    assert not run_done(tmp_path, "abc")
