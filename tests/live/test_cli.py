"""``adaptsamp session serve`` and ``run --live`` from the shell: bad input, and Ctrl-C."""

import math
import socket

import pytest
import yaml

from adaptsamp.cli import main
from adaptsamp.recorded.mcap_files import read_log
from tests.conftest import small_study
from tests.live.conftest import get_json


@pytest.fixture
def state(tmp_path, session):
    path = tmp_path / "robot.session"
    session.save(path)
    return path


def one_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("adaptsamp: error:") and "\n" not in err and "Traceback" not in err, err
    return err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--poll", "0"], "--poll: must be > 0 seconds"),
        (["--poll", "nan"], "argument --poll"),
        (["--port", "70000"], "a port is 0 to 65535"),
        (["--port", "http"], "not a port number"),
    ],
)
def test_bad_serve_options_exit_2(state, capsys, extra, message):
    assert main(["session", "serve", str(state), *extra]) == 2
    assert message in one_error(capsys)


def test_a_state_that_cannot_be_loaded_exits_2(tmp_path, capsys):
    missing = tmp_path / "none.session"
    assert main(["session", "serve", str(missing), "--port", "0"]) == 2
    assert "none.session" in one_error(capsys)
    bad = tmp_path / "bad.session"
    bad.write_text("{not json")
    assert main(["session", "serve", str(bad), "--port", "0"]) == 2
    assert "bad.session" in one_error(capsys)


def test_a_port_in_use_and_a_log_that_is_a_directory_exit_2(state, tmp_path, capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["session", "serve", str(state), "--port", str(port)]) == 2
        assert f"--port {port}: cannot serve on 127.0.0.1:{port}" in one_error(capsys)
    assert main(["session", "serve", str(state), "--port", "0", "--mcap", str(tmp_path)]) == 2
    assert "is a directory" in one_error(capsys)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--executor", "dask"], "--executor dask: --live shows runs in this process"),
        (["--jobs", "2"], "--jobs: --live runs one run at a time"),
    ],
)
def test_run_live_refuses_runs_elsewhere(tmp_path, capsys, extra, message):
    config = tmp_path / "s.yaml"
    config.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar"])))
    out = tmp_path / "out"
    code = main(["run", str(config), "--out", str(out), "--live", "--live-port", "0", *extra])
    assert code == 2
    assert message in one_error(capsys)
    assert not out.exists()


def test_run_live_runs_the_study_as_without(tmp_path, capsys):
    config = tmp_path / "s.yaml"
    config.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar"], record={"mcap": True})))
    plain, live = tmp_path / "plain", tmp_path / "live"
    assert main(["run", str(config), "--out", str(plain), "--quiet", "--executor", "serial"]) == 0
    assert (
        main(["run", str(config), "--out", str(live), "--quiet", "--live", "--live-port", "0"]) == 0
    )
    assert "live map at http://127.0.0.1:" in capsys.readouterr().err
    (a,) = (plain / "runs").glob("*.parquet")
    (b,) = (live / "runs").glob("*.parquet")
    assert a.name == b.name and a.read_bytes() == b.read_bytes()  # watching changes nothing
    assert (live / "logs" / a.name.replace(".parquet", ".mcap")).is_file()


def test_ctrl_c_stops_serve_with_its_log_whole(state, session, command):
    log = state.with_suffix(".mcap")
    serve = command("session", "serve", str(state), "--port", "0", "--mcap", str(log))
    url = serve.line(containing="serving the live map").split(" at ")[1].split()[0]
    message = get_json(url + "state")
    assert message["state"]["samples"] == 1 and not math.isnan(message["samples"][0][3])
    assert serve.interrupt() == 130
    assert serve.line("err", containing="adaptsamp: interrupted")
    assert len(read_log(log).samples) == 1
    assert [p.name for p in state.parent.glob(".*.tmp")] == []
