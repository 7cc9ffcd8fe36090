"""The engine's ask/tell TeamSession: waypoints, measurements, refusals that change nothing."""

from __future__ import annotations

import copy
import math

import pytest
import torch

from adaptsamp.acquisition import VARIANTS
from adaptsamp.engine import SessionError, TeamSession
from adaptsamp.scenarios import SCENARIOS
from adaptsamp.workspace import Workspace


def session(scenario: str = "RW", variant: str = "MaxVar", seed: int = 1) -> TeamSession:
    return TeamSession(Workspace(), SCENARIOS.build(scenario), VARIANTS.build(variant), seed=seed)


def fingerprint(s: TeamSession) -> tuple:
    return (copy.deepcopy(s.events), s.summary(), s.num_samples)


def test_the_opening_comes_first_then_candidates_of_the_variant():
    s = session(variant="MaxVar")
    for step in range(15):  # RW: 15 random-walk samples
        assert s.phase(0) == "opening"
        x, y = s.ask(0).tolist()
        s.tell(0, x, y, -50.0 - step)
    target = s.ask(0)
    assert s.phase(0) == "adaptive"
    assert (s.candidates == target).all(dim=-1).any(), "an adaptive waypoint is a candidate"
    assert s.num_samples == 15 and s.measurements == 15


def test_ask_again_before_telling_gives_the_same_waypoint_and_records_nothing():
    s = session()
    first = s.ask(0)
    events = list(s.events)
    assert torch.equal(s.ask(0), first)
    assert s.events == events


def test_a_tell_without_a_time_happens_when_the_motion_model_says_it_arrives():
    s = session()
    target = s.ask(0)
    robot = s.robots[0]
    leg = robot.leg
    s.tell(0, float(target[0]), float(target[1]), -50.0)
    assert s.clock[0] == 0.0 + leg.duration + robot.spec.sample_time_s
    assert robot.distance == leg.length and robot.heading_to is None


def test_a_point_it_was_not_asked_for_is_mapped_where_it_was_taken():
    s = session()
    s.ask(0)
    start = s.robots[0].position.clone()
    s.tell(0, 2.25, 3.5, -61.0, time=4.0)
    robot = s.robots[0]
    assert robot.position.tolist() == [2.25, 3.5] and robot.heading_to is None
    assert robot.distance == pytest.approx(float((torch.tensor([2.25, 3.5]) - start).norm()))
    assert s.clock[0] == 4.0 and s.points().tolist() == [[2.25, 3.5]]


def test_a_team_member_never_gets_a_point_another_is_heading_to():
    s = session("DVP", "MaxVar")
    for r in range(3):
        for _ in range(5):  # the random-walk opening of each UGV
            x, y = s.ask(r).tolist()
            s.tell(r, x, y, -55.0 + x - y)
    targets = []
    for r in range(3):
        positions = s.team_positions(s.clock[r])  # the cells as the robot asks
        targets.append(s.ask(r))
        assert s.partition.contains(positions, r, targets[-1].unsqueeze(0)).item()
    assert len({tuple(t.tolist()) for t in targets}) == 3


def test_the_baseline_is_done_after_its_opening():
    s = session("HT", "baseline")
    for _ in range(36):
        x, y = s.ask(0).tolist()
        s.tell(0, x, y, -50.0)
    assert s.ask(0) is None and s.robots[0].done
    assert s.ask(0) is None


def test_the_map_before_any_measurement_is_refused():
    with pytest.raises(SessionError, match="no measurement yet"):
        session().map()


def test_the_map_is_the_posterior_on_the_candidates():
    s = session()
    for _ in range(4):
        x, y = s.ask(0).tolist()
        s.tell(0, x, y, -50.0 + x)
    mean, variance = s.map()
    assert mean.shape == variance.shape == (len(s.candidates),)
    assert torch.isfinite(mean).all() and (variance > 0).all()


BAD = [
    (dict(robot=3), "unknown robot 3: the team has 1"),
    (dict(robot=-1), "unknown robot -1"),
    (dict(robot=True), "robot must be a whole number"),
    (dict(x=9.5), r"\(9.5, 3\) is outside the workspace \[0, 9\] x \[0, 14\]"),
    (dict(y=-0.1), "outside the workspace"),
    (dict(value=math.nan), "the value nan is not a finite number"),
    (dict(value=math.inf), "the value inf is not a finite number"),
    (dict(value=-math.inf), "the value -inf is not a finite number"),
    (dict(value="-50"), "the value must be a number"),
    (dict(value=True), "the value must be a number"),
    (dict(x=math.nan), "x = nan is not a finite number"),
    (dict(y=math.inf), "y = inf is not a finite number"),
    (dict(time=math.nan), "time nan is not a finite number"),
    (dict(time=-1.0), r"time -1 s is before it set out \(2.98333 s\)"),
]


@pytest.mark.parametrize(("change", "message"), BAD, ids=[m for _, m in BAD])
def test_a_refused_tell_names_the_problem_and_changes_nothing(change, message):
    s = session()
    x, y = s.ask(0).tolist()
    s.tell(0, x, y, -50.0)
    s.ask(0)
    before = fingerprint(s)
    call = dict(robot=0, x=4.0, y=3.0, value=-52.0, time=None) | change
    with pytest.raises(SessionError, match=message):
        s.tell(**call)
    assert fingerprint(s) == before


def test_a_refused_ask_changes_nothing():
    s = session()
    x, y = s.ask(0).tolist()
    s.tell(0, x, y, -50.0, time=10.0)
    before = fingerprint(s)
    with pytest.raises(SessionError, match=r"time 5 s is before its last call \(10 s\)"):
        s.ask(0, time=5.0)
    with pytest.raises(SessionError, match="unknown robot 1"):
        s.ask(1)
    assert fingerprint(s) == before


def test_applying_the_events_to_a_fresh_session_rebuilds_it():
    s = session("RW", "MaxVarMaxMean")
    for step in range(20):
        x, y = s.ask(0).tolist()
        s.tell(0, x, y, -50.0 - 0.5 * step + x)
    s.ask(0)
    fresh = session("RW", "MaxVarMaxMean")
    fresh.apply(s.events)
    assert fresh.summary() == s.summary()
    assert fresh.variant.switched == s.variant.switched
    assert torch.equal(fresh.map()[0], s.map()[0])
    x, y = s.robots[0].heading_to.tolist()
    s.tell(0, x, y, -40.0)
    fresh.tell(0, x, y, -40.0)
    assert torch.equal(s.ask(0), fresh.ask(0))


def test_an_unknown_event_is_refused():
    with pytest.raises(SessionError, match="event 0: unknown kind 'jump'"):
        session().apply([("jump", 0)])
