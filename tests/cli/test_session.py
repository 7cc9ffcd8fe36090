"""``adaptsamp session``: new, ask, tell, map, show; concurrent tells; bad input exits 2."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import yaml
from matplotlib.image import imread

from adaptsamp import Session
from adaptsamp.cli import main
from tests.conftest import small_study


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar"])))
    return path


@pytest.fixture
def state(tmp_path, config, capsys):
    path = tmp_path / "robot.session"
    assert main(["session", "new", str(config), "--state", str(path)]) == 0
    capsys.readouterr()
    return path


def call(capsys, *argv: str) -> tuple[int, dict | None, str]:
    code = main(["session", *argv])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == 0 and out.startswith("{") else None), err


def test_a_robot_scripted_from_the_shell(state, capsys, tmp_path):
    for step in range(6):
        code, asked, _ = call(capsys, "ask", str(state))
        assert code == 0 and asked["robot"] == 0 and not asked["done"]
        code, told, _ = call(capsys, "tell", str(state), str(asked["x"]), str(asked["y"]), "-50.5")
        assert code == 0 and told["samples"] == step + 1 and told["fit_ok"]
    code, asked, _ = call(capsys, "ask", str(state))
    assert asked["phase"] == "adaptive"  # the small study's walk is 5 samples
    code, shown, _ = call(capsys, "show", str(state))
    assert shown["samples"] == 6 and shown["robots"][0]["heading_to"] == [asked["x"], asked["y"]]
    png = tmp_path / "map.png"
    code, _, err = call(capsys, "map", str(state), "--out", str(png))
    assert code == 0, err
    assert imread(png).shape[0] > 100


def test_new_names_scenario_and_variant_and_will_not_replace_a_state(tmp_path, state, capsys):
    cfg = tmp_path / "two.yaml"
    cfg.write_text(yaml.safe_dump(small_study(["RW", "DVP"], ["MaxVar"])))
    other = tmp_path / "dvp.session"
    code, _, err = call(capsys, "new", str(cfg), "--state", str(other))
    assert code == 2 and "name one (--scenario)" in err and not other.exists()
    code, made, _ = call(capsys, "new", str(cfg), "--state", str(other), "--scenario", "DVP")
    assert code == 0 and made["robots"] == 3
    before = state.read_bytes()
    code, _, err = call(capsys, "new", str(cfg), "--state", str(state), "--scenario", "DVP")
    assert code == 2 and "exists" in err and state.read_bytes() == before
    code, _, err = call(capsys, "ask", str(other), "--robot", "2")
    assert code == 0


BAD_CALLS = [
    (["tell", "{s}", "20", "3", "-50"], "(20, 3) is outside the workspace"),
    (["tell", "{s}", "1", "3", "nan"], "argument value: not a finite number: 'nan'"),
    (["tell", "{s}", "1", "3", "inf"], "not a finite number: 'inf'"),
    (["tell", "{s}", "1", "3", "-50", "--time", "nan"], "not a finite number: 'nan'"),
    (["tell", "{s}", "1", "3", "-50", "--robot", "4"], "unknown robot 4: the team has 1"),
    (["ask", "{s}", "--robot", "1"], "unknown robot 1"),
    (["tell", "{s}", "1", "3", "-50", "--time", "-5"], "is before it set out"),
]


@pytest.mark.parametrize(("argv", "message"), BAD_CALLS, ids=[m for _, m in BAD_CALLS])
def test_bad_input_exits_2_with_its_reason_and_the_state_unchanged(state, capsys, argv, message):
    assert call(capsys, "tell", str(state), "4.5", "1", "-50")[0] == 0  # a first measurement
    before = state.read_bytes()
    code, _, err = call(capsys, *[a.format(s=state) for a in argv])
    assert code == 2
    assert message in err and err.startswith("adaptsamp: error:") and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert state.read_bytes() == before


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "the state file is empty"),
        (b'{"format": "adaptsamp-session", "version": 1, "rec', "truncated or corrupt"),
        (b"name: a study\n", "truncated or corrupt"),
        (b'{"format": "other"}', "a foreign file"),
        (b'{"format": "adaptsamp-session", "version": 0}', "format version 0"),
    ],
)
def test_a_bad_state_file_exits_2_and_is_left_as_it_was(tmp_path, capsys, content, message):
    path = tmp_path / "bad.session"
    path.write_bytes(content)
    for argv in (["ask", str(path)], ["tell", str(path), "1", "1", "-50"], ["show", str(path)]):
        code, _, err = call(capsys, *argv)
        assert code == 2 and message in err and str(path) in err, err
        assert path.read_bytes() == content


def test_the_map_of_an_empty_session_is_refused(state, capsys, tmp_path):
    png = tmp_path / "map.png"
    code, _, err = call(capsys, "map", str(state), "--out", str(png))
    assert code == 2 and "no measurement yet" in err and not png.exists()


@pytest.mark.slow
def test_concurrent_tells_on_one_state_file_all_land(state):
    tells = [
        subprocess.Popen(
            [sys.executable, "-m", "adaptsamp", "session", "tell", str(state), x, "2", value],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for x, value in (("1", "-61.5"), ("7", "-48.25"), ("4", "-55.0"))
    ]
    for process in tells:
        out, err = process.communicate(timeout=240)
        assert process.returncode == 0, err
        assert json.loads(out)["robot"] == 0
    session = Session.load(state)
    told = sorted(list(e[2:5]) for e in session.events if e[0] == "tell")
    assert told == [[1.0, 2.0, -61.5], [4.0, 2.0, -55.0], [7.0, 2.0, -48.25]]
    assert session.num_samples == 3


@pytest.mark.parametrize("value", ["-5.2e1", "-1e-9", "-52", "-.5", "-1E+2"])
def test_a_negative_reading_is_a_value_not_an_option(state, capsys, value):
    code, told, err = call(capsys, "tell", str(state), "4", "7", value)
    assert code == 0, err
    assert told["samples"] == 1
    (event,) = [e for e in Session.load(state).events if e[0] == "tell"]
    assert event[2:5] == (4.0, 7.0, float(value))


NOT_VALUES = [
    ("-inf", "argument value: not a finite number: '-inf'"),
    ("-nan", "argument value: not a finite number: '-nan'"),
    ("1_0", "argument value: not a number: '1_0'"),
    ("\u0663", "argument value: not a number: '\u0663'"),  # an Arabic-Indic three
    ("\uff15", "argument value: not a number: '\uff15'"),  # a full-width five
    ("1e400", "argument value: too large for a number: '1e400'"),
    ("1e308", "the value 1e+308 is too large for a map"),
    ("-1e308", "the value -1e+308 is too large for a map"),
]


@pytest.mark.parametrize(("value", "message"), NOT_VALUES, ids=[v for v, _ in NOT_VALUES])
def test_a_value_that_is_not_a_number_a_map_takes_exits_2_in_one_line(
    state, capsys, value, message
):
    before = state.read_bytes()
    code, _, err = call(capsys, "tell", str(state), "4", "7", value)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err and state.read_bytes() == before


def test_the_config_reader_and_the_cli_share_what_a_number_is(tmp_path, config, capsys):
    for text in ("1_0", "\u0663"):
        code = main(["validate", str(config), "--set", f"seed={text}"])
        assert code == 2 and "seed: must be a whole number" in capsys.readouterr().err


def forged(path, change):
    from adaptsamp.session.session import _checksum

    data = json.loads(path.read_text())
    data.pop("sha256")
    change(data)
    data["sha256"] = _checksum(data)
    path.write_text(json.dumps(data))


def test_forged_states_exit_2_in_one_line_without_a_traceback(state, capsys, tmp_path):
    assert call(capsys, "tell", str(state), "4", "7", "-50")[0] == 0
    cases = {
        "empty event": (lambda p: forged(p, lambda s: s["events"].append([])), "not a call"),
        "deep": (lambda p: p.write_text("[" * 100_000 + "]" * 100_000), "nested deeper"),
        "dev zero": (lambda p: (p.unlink(), p.symlink_to("/dev/zero")), "not a regular file"),
    }
    for why, (damage, message) in cases.items():
        path = tmp_path / f"{why}.session"
        path.write_bytes(state.read_bytes())
        damage(path)
        for argv in (["ask", str(path)], ["show", str(path)]):
            code, _, err = call(capsys, *argv)
            assert code == 2 and message in err and "Traceback" not in err, (why, err)
            assert len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_a_fifo_as_state_exits_2_at_once(tmp_path):
    fifo = tmp_path / "fifo.session"
    os.mkfifo(fifo)
    res = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "session", "ask", str(fifo)],
        capture_output=True,
        text=True,
        timeout=120,  # it blocked forever, waiting for a writer
    )
    assert res.returncode == 2 and "not a regular file" in res.stderr, res.stderr


def test_ask_resumes_from_the_snapshot_after_tells_from_the_shell(state, capsys):
    for _ in range(3):
        _, asked, _ = call(capsys, "ask", str(state))
        call(capsys, "tell", str(state), str(asked["x"]), str(asked["y"]), "-61.25")
    assert Session.load(state).resumed
    code, asked, _ = call(capsys, "ask", str(state))
    assert code == 0 and asked["samples"] == 3
