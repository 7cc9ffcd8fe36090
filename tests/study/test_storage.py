"""Atomic files: a reader sees no file or a whole one; leftovers of a crash are never results;
a run file is held to its record; a full disk is one clear error."""

import hashlib
import json
import os
import stat
import sys

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from adaptsamp.config.errors import OutputError
from adaptsamp.engine import MapSnapshot, RunRecord
from adaptsamp.study.storage import (
    BadRunFile,
    clean_stale,
    inspect_run,
    is_complete,
    maps_path,
    record_path,
    run_path,
    write_atomic,
    write_run,
    write_text_atomic,
)
from tests.conftest import small_study
from tests.study.conftest import assert_same_bytes, cli, in_mount, needs_mount, write_yaml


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


# Run files and their records -------------------------------------------------------------
def maps_of(samples=(1, 2, 3)):
    """A run's maps table: a 150-candidate posterior after each sample."""
    rng = np.random.default_rng(1)
    shots = [
        MapSnapshot(s, rng.normal(-60, 5, 150).astype("f4"), rng.random(150).astype("f4"))
        for s in samples
    ]
    return RunRecord(maps=shots).maps_table()


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_run_file_carries_its_run_id_and_rows_and_its_record_both_checksums(tmp_path, frame):
    outcome = {"seconds": 1.5}
    written = write_run(frame.assign(run_id="r1"), tmp_path, "r1", outcome, maps=maps_of())
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["r1.json", "r1.parquet"]
    assert [p.name for p in (tmp_path / "maps").iterdir()] == ["r1.parquet"]
    meta = pq.read_metadata(run_path(tmp_path, "r1")).metadata
    assert meta[b"adaptsamp.run_id"] == b"r1" and meta[b"adaptsamp.rows"] == b"3"
    record = json.loads(record_path(tmp_path, "r1").read_text())
    assert record == {
        "run_id": "r1",
        "rows": 3,
        "sha256": digest(run_path(tmp_path, "r1")),
        "bytes": run_path(tmp_path, "r1").stat().st_size,
        "maps_sha256": digest(maps_path(tmp_path, "r1")),
        "seconds": 1.5,
    }
    assert inspect_run(tmp_path, "r1") == written


def test_the_same_table_gives_the_same_bytes(tmp_path, frame):
    a = write_run(frame, tmp_path / "a", "r1", {"seconds": 1.0}, maps=maps_of())
    b = write_run(frame, tmp_path / "b", "r1", {"seconds": 2.0}, maps=maps_of())
    assert a.sha256 == b.sha256
    assert digest(maps_path(tmp_path / "a", "r1")) == digest(maps_path(tmp_path / "b", "r1"))


@pytest.mark.parametrize("how", ["deleted", "truncated", "another run's"])
def test_a_run_whose_maps_are_damaged_is_not_done(tmp_path, frame, how):
    for run_id, samples in (("r1", (1, 2, 3)), ("r2", (1, 2))):
        write_run(frame.assign(run_id=run_id), tmp_path, run_id, {}, maps=maps_of(samples))
    path = maps_path(tmp_path, "r1")
    if how == "deleted":
        path.unlink()
    elif how == "truncated":
        path.write_bytes(path.read_bytes()[:100])
    else:
        path.write_bytes(maps_path(tmp_path, "r2").read_bytes())
    with pytest.raises(BadRunFile, match="its maps file maps/r1.parquet"):
        inspect_run(tmp_path, "r1")


@pytest.mark.parametrize("lose_record", [False, True])
def test_inspect_run_finds_out_every_kind_of_damage(tmp_path, frame, lose_record):
    for run_id in ("r1", "r2"):
        write_run(frame.assign(run_id=run_id), tmp_path, run_id, {}, maps=maps_of())
    path, data = run_path(tmp_path, "r1"), run_path(tmp_path, "r1").read_bytes()
    damaged = {
        "truncated": data[: len(data) // 2],
        "overwritten in part": data[:200] + bytes(200) + data[400:],
        "another run's file": run_path(tmp_path, "r2").read_bytes(),
    }
    for how, content in damaged.items():
        path.write_bytes(content)
        if lose_record:
            record_path(tmp_path, "r1").unlink(missing_ok=True)
        with pytest.raises(BadRunFile):
            inspect_run(tmp_path, "r1")
        write_run(frame.assign(run_id="r1"), tmp_path, "r1", {}, maps=maps_of())  # whole again
        assert inspect_run(tmp_path, "r1") is not None, how
    assert inspect_run(tmp_path, "r3") is None
    with pytest.raises(BadRunFile, match="differs from the manifest"):
        inspect_run(tmp_path, "r1", expected_sha256="0" * 64)


@pytest.mark.slow
@needs_mount
def test_a_full_disk_is_one_clear_error_and_nothing_is_half_written(tmp_path):
    cfg = small_study(["HT", "RW"], ["MaxMean", "baseline"], battery=30.0)
    study = write_yaml(tmp_path / "study.yaml", cfg)
    mnt, copy = tmp_path / "mnt", tmp_path / "copy"
    mnt.mkdir()
    script = f"""# then
{sys.executable} -m adaptsamp run {study} --out {mnt}/out --executor serial --quiet \\
    2> {tmp_path}/err || echo "$?" > {tmp_path}/rc
cp -a {mnt}/out {copy}
"""
    res = in_mount(mnt, script, size="40k")  # the manifest and about one run file
    assert res.returncode == 0, res.stderr
    code, err = int((tmp_path / "rc").read_text()), (tmp_path / "err").read_text()
    assert code in (1, 2) and "No space left on device" in err, err
    assert "Traceback" not in err and all(
        line.startswith("adaptsamp: ") for line in err.splitlines()
    )
    json.loads((copy / "manifest.json").read_text())  # whole
    assert not list(copy.rglob(".*.tmp"))  # nothing half-written left behind
    for file in (copy / "runs").glob("*.parquet"):
        assert inspect_run(copy, file.stem) is not None
    # With room again, the same command finishes the study to a clean run's files.
    rerun = cli("run", str(study), "--out", str(copy), "--executor", "serial", "--quiet")
    assert rerun.returncode == 0, rerun.stderr
    clean = cli(
        "run", str(study), "--out", str(tmp_path / "clean"), "--executor", "serial", "--quiet"
    )
    assert clean.returncode == 0
    assert_same_bytes(copy, tmp_path / "clean")


def test_run_files_are_not_flushed_to_disk_but_the_manifest_and_tables_are(
    tmp_path, frame, monkeypatch
):
    # Run files are held to their checksums, so a power failure that loses one makes it
    # run again; the files without a checksum (manifest, tables) are flushed.
    flushed = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (flushed.append(fd), real(fd)))
    write_run(frame.assign(run_id="r1"), tmp_path, "r1", {"seconds": 1.0}, maps=maps_of())
    assert flushed == []
    assert inspect_run(tmp_path, "r1") is not None
    write_text_atomic("{}\n", tmp_path / "manifest.json")
    write_atomic(frame, tmp_path / "steps.parquet")
    assert len(flushed) == 4  # each file, then its directory's rename


def test_clean_stale_keeps_temporary_names_a_study_never_writes(tmp_path):
    (tmp_path / ".precious.tmp").write_text("someone else's")
    (tmp_path / ".notes.txt.ab12.tmp").write_text("not a file a study writes")
    target = tmp_path / "elsewhere.parquet"
    target.write_text("the link's target")
    (tmp_path / ".run.parquet.ab12.tmp").symlink_to(target)  # a link, not a file of ours
    (tmp_path / ".run.parquet.k2j4.tmp").write_bytes(b"PAR1 half")
    assert clean_stale(tmp_path) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        ".notes.txt.ab12.tmp",
        ".precious.tmp",
        ".run.parquet.ab12.tmp",
        "elsewhere.parquet",
    ]
    assert target.read_text() == "the link's target"
