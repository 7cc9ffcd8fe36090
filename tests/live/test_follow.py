"""Following a state file: each save shows, a file that cannot be read keeps the last state."""

import json

import pytest

from adaptsamp import Session
from adaptsamp.engine.simulation import SAMPLE_HOOKS
from adaptsamp.live import LiveFeed
from adaptsamp.live.follow import StateFollower
from adaptsamp.live.runs import showing_runs
from adaptsamp.session.session import SessionStateError
from tests.live.conftest import step


def state_of(feed):
    return json.loads(feed.message(-1, 0)[0])


def test_each_save_of_the_state_shows(tmp_path, session):
    path = tmp_path / "robot.session"
    session.save(path)
    feed = LiveFeed()
    follower = StateFollower(path, feed, Session.load)
    assert follower.poll() and state_of(feed)["state"]["samples"] == 1
    assert not follower.poll()  # unchanged: not loaded again
    step(session)
    session.save(path)
    assert follower.poll()
    message = state_of(feed)
    assert message["state"]["samples"] == 2 and len(message["samples"]) == 2


def test_a_state_gone_bad_keeps_the_last_good_one_and_says_why(tmp_path, session):
    path = tmp_path / "robot.session"
    session.save(path)
    feed = LiveFeed()
    follower = StateFollower(path, feed, Session.load)
    follower.poll()
    path.write_text("{cut")
    assert not follower.poll()
    message = state_of(feed)
    assert message["status"].startswith("cannot read robot.session:")
    assert message["state"]["samples"] == 1
    session.save(path)
    assert follower.poll() and state_of(feed)["status"] == ""


def test_a_state_that_never_loads_is_raised(tmp_path):
    follower = StateFollower(tmp_path / "none.session", LiveFeed(), Session.load)
    with pytest.raises(SessionStateError, match="none.session"):
        follower.poll()


def test_watching_runs_leaves_no_hook_behind():
    with pytest.raises(RuntimeError), showing_runs(LiveFeed()):
        assert len(SAMPLE_HOOKS) == 1
        raise RuntimeError
    assert SAMPLE_HOOKS == []
