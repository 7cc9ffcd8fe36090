"""adaptsamp.Session: ask/tell by hand reproduces the engine's run; save/load; bad state files."""

from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest
import yaml

from adaptsamp import Session
from adaptsamp.engine import SessionError
from adaptsamp.engine.run_record import RunRecord
from adaptsamp.runs import RunSpec, simulate
from adaptsamp.session import session as online_session
from adaptsamp.session.resume import snapshot_path
from adaptsamp.session.session import SessionStateError, _checksum, editing
from adaptsamp.study import ConfigError, expand, parse_study
from tests.conftest import small_study


def run_of(scenario: str, variant: str, battery: float, **extra) -> tuple[dict, RunSpec, RunRecord]:
    cfg = small_study([scenario], [variant], battery=battery, **extra)
    spec = expand(parse_study(cfg))[0]
    return cfg, spec, simulate(spec)


def drive(session: Session, record: RunRecord, start: int = 0, stop: int | None = None) -> None:
    """Make the engine's calls by hand, from its rows: each robot asks at the start; after
    each measurement, its robot tells it and asks again (and retires after its last).

    Checks, step by step, that the waypoint asked is the one the run measured at, that
    the time is the run's and that the map is the run's map after that sample.
    """
    rows = record.rows
    last = {row.robot: i for i, row in enumerate(rows)}
    if start == 0:
        for r in range(len(session.robots)):
            session.ask(r)
    for i in range(start, len(rows) if stop is None else stop):
        row = rows[i]
        target = session.ask(row.robot)  # already pending: the same waypoint again
        assert target.tolist() == [row.x, row.y], f"step {i}: waypoint"
        session.tell(row.robot, row.x, row.y, row.value)
        assert session.clock[row.robot] == row.time_s, f"step {i}: time"
        mean, variance = session.map()
        snapshot = record.maps[i]
        assert snapshot.sample == row.sample
        assert np.array_equal(mean.numpy().astype(np.float32), snapshot.mean), f"step {i}"
        assert np.array_equal(variance.numpy().astype(np.float32), snapshot.variance)
        hp = session.field_map.hyperparameters()
        assert (hp.lengthscale, hp.noise) == (row.lengthscale, row.noise)
        assert session.phase(row.robot) == row.phase
        session.ask(row.robot)
        if last[row.robot] == i:
            session.retire(row.robot)


@pytest.mark.parametrize(
    ("scenario", "variant", "battery"),
    [("RW", "MaxVarMaxMean", 90.0), ("HT", "Alpha0.5", 80.0), ("DVP", "MaxVar", 60.0)],
)
def test_ask_tell_by_hand_reproduces_the_engines_run_step_for_step(scenario, variant, battery):
    cfg, spec, record = run_of(scenario, variant, battery)
    assert len(record.rows) > 15 and record.rows[-1].phase == "adaptive"
    session = Session.from_config(cfg, seed=spec.seed)
    assert len(session.robots) == len(spec.team)
    drive(session, record)
    assert session.num_samples == len(record.rows)
    if variant == "MaxVarMaxMean":
        assert session.variant.switched  # the variant's own state went along


def test_save_and_load_mid_run_gives_the_identical_next_ask_and_run(tmp_path):
    cfg, spec, record = run_of("DVP", "MaxVarMaxMean", 60.0)
    session = Session.from_config(cfg, seed=spec.seed)
    half = len(record.rows) // 2
    drive(session, record, stop=half)
    path = tmp_path / "dvp.session"
    session.save(path)
    loaded = Session.load(path)
    assert loaded.summary() == session.summary()
    assert loaded.events == session.events
    assert loaded.variant.switched == session.variant.switched
    for a, b in zip(loaded.walks, session.walks, strict=True):
        assert np.array_equal(a.get_state().numpy(), b.get_state().numpy())
    assert np.array_equal(loaded.map()[0].numpy(), session.map()[0].numpy())
    drive(loaded, record, start=half)  # the rest of the run, exactly as the engine's
    drive(session, record, start=half)
    assert loaded.summary() == session.summary()


def test_a_session_names_its_scenario_and_variant(tmp_path):
    cfg = small_study(["RW", "DVP"], ["MaxVar", "MaxMean"])
    with pytest.raises(ConfigError, match=r"scenario: the config sweeps 2 scenarios \(RW, DVP\)"):
        Session.from_config(cfg)
    with pytest.raises(ConfigError, match=r"variant: the config sweeps 2 variants"):
        Session.from_config(cfg, scenario="RW")
    with pytest.raises(ConfigError, match="scenario: .*'XX'"):
        Session.from_config(cfg, scenario="XX", variant="MaxVar")
    with pytest.raises(ConfigError, match="variant: 'Nope' is neither a variant of the sweep"):
        Session.from_config(cfg, scenario="RW", variant="Nope")
    s = Session.from_config(cfg, scenario="DVP", variant="UCB")  # any variant by name
    assert (s.scenario_name, s.variant_title, len(s.robots)) == ("DVP", "UCB", 3)
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(cfg))
    s = Session.from_config(path, "RW", "MaxMean", overrides=["scenarios.RW.opening.samples=2"])
    assert s.openings[0].steps == 2
    bad = {**cfg, "workspace": {"spacing": float("nan")}}
    with pytest.raises(ConfigError, match="workspace.spacing"):
        Session.from_config(bad, "RW", "MaxVar")


# State files -------------------------------------------------------------------------
@pytest.fixture
def saved(tmp_path):
    cfg = small_study(["RW"], ["MaxVar"])
    session = Session.from_config(cfg)
    for _ in range(3):
        x, y = session.ask(0).tolist()
        session.tell(0, x, y, -50.0 + x)
    session.ask(0)
    path = tmp_path / "rw.session"
    session.save(path)
    return path


def rewrite(path, change):
    state = json.loads(path.read_text())
    state.pop("sha256")
    change(state)
    state["sha256"] = _checksum(state)
    path.write_text(json.dumps(state))


def edit_a_value(path):
    state = json.loads(path.read_text())
    state["events"][1][4] += 1.0  # a measurement changed by hand, the checksum kept
    path.write_text(json.dumps(state))


BAD_FILES = {
    "empty": (lambda p: p.write_text(""), "the state file is empty"),
    "truncated": (
        lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]),
        "a truncated or corrupt one",
    ),
    "binary": (lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n\x00"), "not UTF-8 text"),
    "foreign": (lambda p: p.write_text('{"name": "x"}'), "a foreign file"),
    "list": (lambda p: p.write_text("[1, 2]"), "a foreign file"),
    "version": (lambda p: rewrite(p, lambda s: s.update(version=99)), "format version 99"),
    "edited": (edit_a_value, "its content does not match its checksum"),
    "NaN": (
        lambda p: p.write_text(p.read_text().replace('"lengthscale": ', '"lengthscale": NaN,', 1)),
        "NaN is not a number",
    ),
    "replays otherwise": (
        lambda p: rewrite(p, lambda s: s["summary"].update(samples=7)),
        "its calls do not replay to the state it recorded",
    ),
    "bad event": (
        lambda p: rewrite(p, lambda s: s["events"].append(["tell", 0, 99.0, 1.0, -3.0, 80.0])),
        r"cannot replay its calls \(robot 0: \(99, 1\) is outside the workspace",
    ),
    "bad config": (
        lambda p: rewrite(p, lambda s: s["recipe"]["config"].update(seed="x")),
        "its config is refused: seed",
    ),
}


@pytest.mark.parametrize("kind", BAD_FILES)
def test_a_bad_state_file_is_refused_with_its_reason_and_left_as_it_was(saved, kind):
    damage, message = BAD_FILES[kind]
    damage(saved)
    before = saved.read_bytes()
    with pytest.raises(SessionStateError, match=message) as err, editing(saved) as session:
        session.tell(0, 1.0, 1.0, -50.0)
    assert str(saved) in str(err.value) and "\n" not in str(err.value)
    assert saved.read_bytes() == before


def test_a_missing_state_file_says_how_to_make_one(tmp_path):
    with pytest.raises(SessionStateError, match="no such state file .*adaptsamp session new"):
        Session.load(tmp_path / "none.session")


def test_a_refused_call_inside_editing_leaves_the_file_as_it_was(saved):
    before = saved.read_bytes()
    with pytest.raises(SessionError, match="outside the workspace"), editing(saved) as session:
        session.tell(0, 50.0, 1.0, -50.0)
    assert saved.read_bytes() == before
    with editing(saved) as session:
        x, y = session.robots[0].heading_to.tolist()
        session.tell(0, x, y, -49.0)
    assert Session.load(saved).num_samples == 4


# Resuming from the snapshot ----------------------------------------------------------
BACKENDS = [
    "fast",
    {"name": "auto", "threshold": 8, "inducing": 30},
    {"name": "sparse", "inducing": 30},
    "botorch",
]


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS, ids=["fast", "auto", "sparse", "botorch"])
def test_a_load_takes_the_snapshot_without_a_fit_and_goes_on_as_the_engines_run(
    tmp_path, backend, monkeypatch
):
    cfg, spec, record = run_of("DVP", "MaxVarMaxMean", 60.0, model={"backend": backend})
    session = Session.from_config(cfg, seed=spec.seed)
    half = len(record.rows) // 2
    drive(session, record, stop=half)
    path = tmp_path / "dvp.session"
    session.save(path)
    assert snapshot_path(path).is_file()
    fits = []
    kind = type(session.field_map)
    refit = kind.refit
    monkeypatch.setattr(kind, "refit", lambda self: fits.append(1) or refit(self))
    resumed = Session.load(path)
    assert resumed.resumed and fits == []  # no call made again, no re-fit
    monkeypatch.undo()
    snapshot_path(path).unlink()
    replayed = Session.load(path)
    assert not replayed.resumed
    for loaded in (resumed, replayed):
        assert loaded.summary() == session.summary() and loaded.events == session.events
        drive(loaded, record, start=half)  # the rest of the run, exactly as the engine's
    assert resumed.summary() == replayed.summary()


def test_a_snapshot_not_sealed_to_the_state_by_this_user_is_replayed_instead(
    saved, tmp_path, monkeypatch
):
    expected = Session.load(saved).summary()
    snapshot = snapshot_path(saved)
    good = snapshot.read_bytes()
    damaged = bytearray(good)
    damaged[-10] ^= 1
    other = tmp_path / "other.session"
    second = Session.load(saved)
    second.tell(0, 1.0, 1.0, -60.0)
    second.save(other)
    cases = {
        "changed": bytes(damaged),
        "cut short": good[: len(good) // 2],
        "another state's": snapshot_path(other).read_bytes(),
        "not one": b"\x80\x04K\x01.",  # a bare pickle, unsealed
    }
    for why, data in cases.items():
        snapshot.write_bytes(data)
        loaded = Session.load(saved)
        assert not loaded.resumed, why
        assert loaded.summary() == expected, why
    snapshot.write_bytes(good)
    assert Session.load(saved).resumed
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "another user"))  # another key
    assert not Session.load(saved).resumed


def test_editing_a_replayed_state_writes_its_snapshot(saved):
    snapshot_path(saved).unlink()
    with editing(saved) as session:
        assert not session.resumed
    assert snapshot_path(saved).is_file() and Session.load(saved).resumed


# Forged and special state files ---------------------------------------------------------
FORGED_EVENTS = {
    "empty event": ([], "event 3: not a call"),
    "a number": (5, "event 3: not a call"),
    "short tell": (["tell", 0, 1.0], "event 3: tell takes 5 arguments, not 2"),
    "robot as text": (["ask", "0", 3.0], "event 3: ask: the robot must be a whole number"),
    "robot as bool": (["retire", True], "event 3: retire: the robot must be a whole number"),
    "value as text": (["tell", 0, 1.0, 1.0, "-50", 9.0], "event 3: tell: '-50' is not a finite"),
    "no time": (["ask", 0, None], "event 3: ask: None is not a finite number"),
    "unhashable kind": ([["ask"], 0, 1.0], "event 3: unknown kind"),
}


@pytest.mark.parametrize("kind", FORGED_EVENTS)
def test_a_forged_event_with_a_valid_checksum_is_refused_in_one_line(saved, kind):
    event, message = FORGED_EVENTS[kind]

    def forge(state):
        state["events"][3:3] = [event]

    rewrite(saved, forge)
    with pytest.raises(SessionStateError, match=re.escape(message)) as err:
        Session.load(saved)
    assert str(saved) in str(err.value) and "\n" not in str(err.value)


def test_deep_nesting_is_refused_without_a_recursion_error(saved):
    saved.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(SessionStateError, match="nested deeper than"):
        Session.load(saved)
    saved.write_text('{"format": "adaptsamp-session", "a": ' + "[" * 5000 + "]" * 5000 + "}")
    with pytest.raises(SessionStateError, match="nested deeper than"):
        Session.load(saved)


def test_a_state_that_is_not_a_regular_file_is_refused_without_reading_it(tmp_path):
    zero = tmp_path / "zero.session"
    zero.symlink_to("/dev/zero")
    with pytest.raises(SessionStateError, match="not a regular file"):
        Session.load(zero)
    fifo = tmp_path / "fifo.session"
    os.mkfifo(fifo)
    with pytest.raises(SessionStateError, match="not a regular file"):  # no wait for a writer
        Session.load(fifo)
    with pytest.raises(SessionStateError, match="not a regular file"):
        Session.load(tmp_path)


def test_a_state_file_past_the_size_cap_is_refused(saved, monkeypatch):
    monkeypatch.setattr(online_session, "MAX_STATE_BYTES", 100)
    with pytest.raises(SessionStateError, match="larger than"):
        Session.load(saved)


def test_a_value_too_large_for_a_map_is_refused_and_the_session_unchanged(saved):
    session = Session.load(saved)
    before = session.summary()
    with pytest.raises(SessionError, match="too large for a map"):
        session.tell(0, 1.0, 1.0, 1e308)
    assert session.summary() == before
    session.tell(0, 1.0, 1.0, -1e9)  # large, and a map's still
