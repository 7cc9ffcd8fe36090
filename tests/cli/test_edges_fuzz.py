"""Fuzzing what a config does not hold: the study directory (links and special files where a
study writes), session state files (forged, cut, special) and the numbers a shell passes
(negative, huge, in any notation). Every case ends in exit 0 or in exit 2 with one line and
no traceback, and nothing outside what the command owns is touched."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptsamp.models.interface import MAX_MEASUREMENT
from adaptsamp.session.session import _checksum
from tests.cli.test_study_fuzz import COUNTS, FUZZ, call
from tests.conftest import small_study

# The study directory ------------------------------------------------------------------------
OUT_TRICKS = ["lock link", "lock fifo", "runs link", "maps link", "runs file", "tmp link"]


def tiny_study(root: Path) -> Path:
    config = root / "study.yaml"
    config.write_text(yaml.safe_dump(small_study(["HT"], ["baseline"], battery=20.0)))
    return config


def plant(out: Path, trick: str, victim: Path) -> None:
    """Put ``trick`` where the study writes in ``out``, aimed at ``victim``."""
    out.mkdir(exist_ok=True)
    if trick == "lock link":
        (out / ".lock").symlink_to(victim / "precious")
    elif trick == "lock fifo":
        os.mkfifo(out / ".lock")
    elif trick in ("runs link", "maps link"):
        (out / trick.split()[0]).symlink_to(victim)
    elif trick == "runs file":
        (out / "runs").write_text("not a directory")
    else:  # a temporary name of the study's pattern, a link to someone's file
        (out / ".manifest.json.ab12.tmp").symlink_to(victim / "precious")


@settings(FUZZ, max_examples=12)
@given(st.sampled_from(OUT_TRICKS))
def test_links_and_special_files_where_a_study_writes_never_touch_their_targets(trick):
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        victim = root / "victim"
        victim.mkdir()
        (victim / "precious").write_bytes(b"p" * 150)
        (victim / ".precious.tmp").write_text("mine")
        out = root / "out"
        plant(out, trick, victim)
        code, _, err, _ = call("run", str(tiny_study(root)), "--out", str(out), "--quiet")
        assert "Traceback" not in err, err
        if trick == "tmp link":  # the link is not the study's own file: left, target intact
            assert code == 0, err
            assert (out / ".manifest.json.ab12.tmp").is_symlink()
        else:
            assert code == 2 and len(err.strip().splitlines()) == 1, err
        assert (victim / "precious").read_bytes() == b"p" * 150
        assert sorted(p.name for p in victim.iterdir()) == [".precious.tmp", "precious"]
    COUNTS[f"out: {trick}"] += 1


# Session state files --------------------------------------------------------------------------
JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 5) | st.floats(-1e3, 1e3) | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=3), inner),
    max_leaves=12,
)


def new_state(root: Path) -> Path:
    config = root / "robot.yaml"
    config.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar"])))
    state = root / "robot.session"
    assert call("session", "new", str(config), "--state", str(state))[0] == 0
    assert call("session", "tell", str(state), "4", "7", "-50")[0] == 0
    return state


def forge(state: Path, change) -> None:
    data = json.loads(state.read_text())
    data.pop("sha256")
    change(data)
    data["sha256"] = _checksum(data)
    state.write_text(json.dumps(data))


@st.composite
def damage(draw: st.DrawFn) -> tuple[str, object]:
    kind = draw(st.sampled_from(["event", "events", "cut", "flip", "special", "deep", "huge"]))
    if kind in ("event", "events"):
        return kind, draw(JSON)
    if kind in ("cut", "flip"):
        return kind, draw(st.floats(0, 1))
    if kind == "special":
        return kind, draw(st.sampled_from(["/dev/zero", "/dev/null", "fifo", "dir", "dangling"]))
    if kind == "deep":
        return kind, draw(st.sampled_from([100, 10_000, 200_000]))
    return kind, draw(st.sampled_from([1, 10]))


def apply_damage(state: Path, kind: str, arg: object) -> None:
    if kind == "event":
        forge(state, lambda d: d["events"].append(arg))
    elif kind == "events":
        forge(state, lambda d: d.update(events=arg))
    elif kind == "cut":
        data = state.read_bytes()
        state.write_bytes(data[: int(len(data) * arg)])
    elif kind == "flip":
        data = bytearray(state.read_bytes())
        data[min(int(len(data) * arg), len(data) - 1)] ^= 0x20
        state.write_bytes(bytes(data))
    elif kind == "special":
        state.unlink()
        if arg == "fifo":
            os.mkfifo(state)
        elif arg == "dir":
            state.mkdir()
        elif arg == "dangling":
            state.symlink_to(state.with_name("nowhere"))
        else:
            state.symlink_to(arg)
    elif kind == "deep":
        state.write_text("[" * arg + "]" * arg)
    else:  # past the size cap, in MiB beyond it
        state.write_bytes(b" " * ((64 + arg) << 20))


@pytest.mark.slow
@settings(FUZZ, max_examples=40)
@given(damage())
def test_forged_cut_and_special_state_files_exit_2_in_one_line(case):
    kind, arg = case
    with tempfile.TemporaryDirectory() as tmp:
        state = new_state(Path(tmp))
        apply_damage(state, kind, arg)
        for argv in (["ask", str(state)], ["tell", str(state), "1", "1", "-60"]):
            code, _, err, _ = call("session", *argv)
            assert "Traceback" not in err, err
            # A forged call may be a valid one (["retire", 0]): then the session goes on.
            assert code == 2 or kind in ("event", "events"), (code, err)
            if code == 2:
                assert len(err.strip().splitlines()) == 1, err
    COUNTS[f"state: {kind}"] += 1


# Numbers from the shell ---------------------------------------------------------------------
@st.composite
def shell_numbers(draw: st.DrawFn) -> str:
    value = draw(
        st.floats(allow_nan=True, allow_infinity=True)
        | st.sampled_from([-1e308, 1e308, -5.2e1, -1e-9, 1e100, -1e100, 1.0000001e100, 0.0])
    )
    form = draw(st.sampled_from(["{!r}", "{:e}", "{:g}", "{:.3E}", "{:f}"]))
    text = form.format(value)
    return draw(st.sampled_from([text, text, "1_0", "\u0663", "-\uff15", " 5", "1e400", "-1e-400"]))


def is_map_value(text: str) -> bool:
    try:
        value = float(text)
    except ValueError:
        return False
    plain = text.isascii() and "_" not in text and text.strip() == text
    return plain and math.isfinite(value) and abs(value) <= MAX_MEASUREMENT


@pytest.mark.slow
@settings(FUZZ, max_examples=60)
@given(st.lists(shell_numbers(), min_size=1, max_size=4))
def test_negative_huge_and_odd_numbers_from_the_shell(texts):
    with tempfile.TemporaryDirectory() as tmp:
        state = new_state(Path(tmp))
        for text in texts:
            before = state.read_bytes()
            code, out, err, _ = call("session", "tell", str(state), "4", "7", text)
            assert "Traceback" not in err, err
            if is_map_value(text):
                assert code == 0, (text, err)
                assert json.loads(out)["robot"] == 0
            else:
                assert code == 2 and len(err.strip().splitlines()) == 1, (text, err)
                assert state.read_bytes() == before
    COUNTS["shell numbers"] += len(texts)
