"""A simulated run's MCAP log: written with ``record: {mcap: true}``, read back equal."""

import json

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader

from adaptsamp.config.errors import ConfigError
from adaptsamp.recorded import RecordingError, read_recording
from adaptsamp.recorded.mcap_files import LogReadError, read_log
from adaptsamp.study import run_study
from adaptsamp.study.storage import read_maps, read_run
from tests.conftest import small_study


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """An RW run and a 3-robot DVP run, each with its log."""
    out = tmp_path_factory.mktemp("mcap_study")
    cfg = small_study(["RW", "DVP"], ["MaxVar"], battery=60.0, record={"mcap": True})
    return run_study(cfg, out=out, executor="serial", progress=False)


def _plain(frame: pd.DataFrame) -> pd.DataFrame:
    """A run file's table with its list columns (Parquet gives arrays) as lists."""
    frame = frame.copy()
    for name in ("team_x", "team_y"):
        frame[name] = [list(map(float, v)) for v in frame[name]]
    return frame


def test_each_run_log_reads_back_equal_to_the_run_table(study):
    runs = study.manifest.with_status("done")
    assert len(runs) == 2
    for run in runs:
        log = read_log(study.out / "logs" / f"{run.run_id}.mcap")
        table = _plain(read_run(study.out / "runs" / f"{run.run_id}.parquet"))
        assert log.kind == "run" and log.info["run_id"] == run.run_id
        pd.testing.assert_frame_equal(log.samples, table)
        samples, mean, variance = read_maps(study.out / "maps" / f"{run.run_id}.parquet")
        np.testing.assert_array_equal(log.map_samples, samples)
        np.testing.assert_array_equal(log.mean, mean)
        np.testing.assert_array_equal(log.variance, variance)


def test_the_log_has_foxglove_channels_for_the_team(study):
    dvp = next(r for r in study.manifest.with_status("done") if r.scenario == "DVP")
    path = study.out / "logs" / f"{dvp.run_id}.mcap"
    log = read_log(path)
    rows = len(log.samples)
    for robot in range(3):
        assert log.topics[f"/adaptsamp/robot{robot}/pose"] == rows  # every robot, every sample
        assert log.topics[f"/adaptsamp/robot{robot}/path"] == 1
    # Each robot's next target is where it measured next: one fewer than its samples.
    assert sum(log.topics[f"/adaptsamp/robot{r}/target"] for r in range(3)) == rows - 3
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        names = {s.name for s in summary.schemas.values()}
        assert {"foxglove.PoseInFrame", "foxglove.PosesInFrame", "foxglove.Grid"} <= names
        assert {c.message_encoding for c in summary.channels.values()} == {"json"}
        grids = {
            c.topic: json.loads(m.data)
            for _, c, m in reader.iter_messages(
                topics=["/adaptsamp/map/mean", "/adaptsamp/map/variance"]
            )
        }
    for layer in ("mean", "variance"):
        message = grids[f"/adaptsamp/map/{layer}"]
        assert message["column_count"] == 10 and message["cell_size"] == {"x": 1.0, "y": 1.0}
        assert message["row_stride"] == 40 and message["cell_stride"] == 4
        assert message["fields"] == [{"name": layer, "offset": 0, "type": 7}]  # FLOAT32
        assert message["pose"]["position"] == {"x": -0.5, "y": -0.5, "z": 0.0}  # its corner


def test_a_run_log_maps_as_a_recording(study):
    rw = next(r for r in study.manifest.with_status("done") if r.scenario == "RW")
    recording = read_recording(study.out / "logs" / f"{rw.run_id}.mcap")
    table = read_run(study.out / "runs" / f"{rw.run_id}.parquet")
    assert recording.format == "mcap"
    np.testing.assert_array_equal(recording.points, table[["x", "y"]].to_numpy())
    np.testing.assert_array_equal(recording.values, table["value"].to_numpy())
    np.testing.assert_array_equal(recording.times, table["time_s"].to_numpy())
    assert recording.settings["log"] == "run" and recording.settings["run_id"] == rw.run_id
    with pytest.raises(RecordingError, match="an adaptsamp log .* takes no --pose-topic"):
        read_recording(study.out / "logs" / f"{rw.run_id}.mcap", pose_topic="/pose")


def test_no_log_without_the_option_and_the_run_ids_unchanged(tmp_path, study):
    cfg = small_study(["RW"], ["MaxVar"], battery=60.0)
    plain = run_study(cfg, out=tmp_path / "plain", executor="serial", progress=False)
    assert not (plain.out / "logs").exists()
    rw = next(r for r in study.manifest.runs if r.scenario == "RW")
    # mcap: true is a run setting of its own, like maps_every; the default keeps every id.
    (only,) = plain.manifest.runs
    assert only.run_id != rw.run_id
    off = small_study(["RW"], ["MaxVar"], battery=60.0, record={"mcap": False})
    again = run_study(off, out=tmp_path / "off", executor="serial", progress=False)
    assert again.manifest.runs[0].run_id == only.run_id


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_record_mcap_must_be_true_or_false(tmp_path, value):
    cfg = small_study(["RW"], ["MaxVar"], record={"mcap": value})
    with pytest.raises(ConfigError, match=r"record\.mcap"):
        run_study(cfg, out=tmp_path / "out", executor="serial", progress=False)
    assert not (tmp_path / "out").exists()


def test_malformed_logs_are_refused_by_name(tmp_path, study):
    run = study.manifest.with_status("done")[0]
    whole = (study.out / "logs" / f"{run.run_id}.mcap").read_bytes()
    cases = {
        "empty.mcap": (b"", "the file is empty"),
        "text.mcap": (b"x,y,value\n1,2,3\n", "not an MCAP file"),
        "cut.mcap": (whole[: len(whole) // 2], "not a whole MCAP log"),
        "flipped.mcap": (whole[:200] + bytes([whole[200] ^ 0xFF]) + whole[201:], "MCAP"),
    }
    for name, (data, message) in cases.items():
        path = tmp_path / name
        path.write_bytes(data)
        with pytest.raises(LogReadError, match=message):
            read_log(path)
