"""A live session's MCAP log: each call's measurement, pose, map and next target."""

import numpy as np
import pytest

from adaptsamp import Session
from adaptsamp.fields import FIELDS
from adaptsamp.mcap_log import SessionLog
from adaptsamp.recorded.mcap_files import read_log
from tests.conftest import small_study


def _bounds():
    import torch

    return torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=torch.float64)


def drive(session, steps, log=None, lose_at=None):
    """``steps`` ask/tell rounds of robot 0 on the Wi-Fi field (one reading lost at ``lose_at``)."""
    import torch

    field = FIELDS.build({"name": "wifi", "source": [4.0, 7.0]}, bounds=_bounds())
    gen = torch.Generator().manual_seed(0)
    for step in range(steps):
        target = session.ask(0)
        if log is not None:
            log.sync()
        if step == lose_at:
            session.tell_invalid(0, *target.tolist())
        else:
            value = float(field(target, generator=gen))
            session.tell(0, *target.tolist(), value=value)
        if log is not None:
            log.sync()


@pytest.fixture
def session():
    return Session.from_config(small_study(["RW"], ["MaxVar"]))


def test_a_session_log_reads_back_its_calls(tmp_path, session):
    path = tmp_path / "mission.mcap"
    with SessionLog(session, path) as log:
        drive(session, 8, log, lose_at=3)
        session.ask(0)
        log.sync()
    contents = read_log(path)
    told = [e for e in session.events if e[0] in ("tell", "lost")]
    samples = contents.samples
    assert contents.kind == "session" and contents.info["variant_title"] == "MaxVar"
    assert len(samples) == len(told) == 8
    np.testing.assert_array_equal(samples[["x", "y"]].to_numpy(), [e[2:4] for e in told])
    assert samples["valid"].tolist() == [e[0] == "tell" for e in told]
    assert np.isnan(samples["value"][3])
    values = [e[4] for e in told if e[0] == "tell"]
    np.testing.assert_array_equal(samples["value"][samples["valid"]].to_numpy(), values)
    np.testing.assert_array_equal(samples["time_s"], [e[-1] for e in told])
    # The last map logged is the session's map now (float32, as grids are kept).
    mean, variance = session.map()
    np.testing.assert_array_equal(contents.mean[-1], mean.numpy().astype(np.float32))
    np.testing.assert_array_equal(contents.variance[-1], variance.numpy().astype(np.float32))
    assert len(contents.mean) == 8  # one map per sync that told something
    # Every ask left a target: the 8 answered and the last, still pending.
    assert contents.topics["/adaptsamp/robot0/target"] == 9
    assert contents.topics["/adaptsamp/robot0/path"] == 1


def test_a_log_follows_its_session_loaded_anew(tmp_path, session):
    state = tmp_path / "robot.session"
    log = SessionLog(session, tmp_path / "m.mcap")
    drive(session, 3, log)
    session.save(state)
    again = Session.load(state)
    drive(again, 2)
    assert log.sync(again) == 2
    log.close()
    assert len(read_log(tmp_path / "m.mcap").samples) == 5


def test_a_session_log_that_fails_leaves_nothing_half_written(tmp_path, session):
    path = tmp_path / "m.mcap"
    with pytest.raises(RuntimeError), SessionLog(session, path) as log:
        drive(session, 2, log)
        raise RuntimeError("the mission ends")
    # Kept whole: what happened before the error is logged.
    assert len(read_log(path).samples) == 2
    assert [p.name for p in tmp_path.iterdir()] == ["m.mcap"]
