"""``adaptsamp fly`` and ``adaptsamp geojson`` on the command line, against the emulator."""

from __future__ import annotations

import json
import math
import signal
import socket
import subprocess
import sys
import time

import pytest
import yaml

from adaptsamp import Session
from adaptsamp.vehicle import Emulator
from tests.geo.sites import config, write_site

pytestmark = pytest.mark.timeout(180)


def _fly(*args, timeout=150):
    return subprocess.run(
        [sys.executable, "-m", "adaptsamp", "fly", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture
def study(tmp_path):
    site = write_site(tmp_path / "site.geojson")
    cfg = config(site)
    cfg["run"] = {"max_samples": 4}
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def _emulator(state_config):
    session = Session.from_config(state_config)
    frame = session.workspace.site.frame
    lat, lon = frame.to_latlon(*session.robots[0].position.tolist())
    return Emulator("udpin:127.0.0.1:0", home=(float(lat), float(lon)), frame=frame, speed=2000)


@pytest.mark.slow
def test_fly_a_mission_then_its_geojson(study, tmp_path):
    state, geo = tmp_path / "m.session", tmp_path / "m.geojson"
    with _emulator(study) as vehicle:
        result = _fly(
            study,
            "--connect",
            f"udpout:127.0.0.1:{vehicle.address[1]}",
            "--state",
            state,
            "--geojson",
            geo,
        )
        mode = vehicle.mode_name
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout.strip().splitlines()[-1])
    assert summary["samples"] == 4 and summary["session_samples"] == 4
    assert "budget spent: 4 samples" in result.stderr and mode == "RTL"
    features = json.loads(geo.read_text())["features"]
    assert sum(f["properties"]["kind"] == "sample" for f in features) == 4
    # The state holds the site's geometry (not its path) and the flat map's schedule.
    saved = json.loads(state.read_text())["recipe"]["config"]
    assert saved["workspace"]["site"]["type"] == "Polygon"
    assert saved["model"]["refit_every"] == 100
    out = tmp_path / "again.geojson"
    again = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "geojson", str(state), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert again.returncode == 0, again.stderr
    assert json.loads(out.read_text()) == json.loads(geo.read_text())
    # Flying the same state again without --resume is refused: it would lose the mission.
    refused = _fly(study, "--connect", "udpout:127.0.0.1:9", "--state", state)
    assert refused.returncode == 2
    assert "--resume continues its mission" in refused.stderr
    # Resumed, its budget is spent already: straight home, nothing more measured.
    with _emulator(study) as vehicle:
        resumed = _fly(
            study,
            "--connect",
            f"udpout:127.0.0.1:{vehicle.address[1]}",
            "--state",
            state,
            "--resume",
        )
        mode = vehicle.mode_name
    assert resumed.returncode == 0, resumed.stderr
    assert json.loads(resumed.stdout.strip().splitlines()[-1])["session_samples"] == 4
    assert mode == "RTL"


@pytest.mark.slow
def test_the_plan_is_a_qgroundcontrol_plan(study, tmp_path):
    out = tmp_path / "survey.plan"
    result = _fly(study, "--plan", out, "--set", "scenarios.RW.opening.samples=5")
    assert result.returncode == 0, result.stderr
    plan = json.loads(out.read_text())
    assert plan["fileType"] == "Plan" and plan["version"] == 1
    items = plan["mission"]["items"]
    assert [i["command"] for i in items] == [16] * 5 + [20]
    assert all(i["frame"] == 3 and i["params"][6] == 20.0 for i in items[:-1])
    fences = plan["geoFence"]["polygons"]
    assert [f["inclusion"] for f in fences] == [True, False]  # the site, its hole
    lat, lon = items[0]["params"][4:6]
    assert 47.37 <= lat <= 47.374 and 8.54 <= lon <= 8.546


@pytest.mark.slow
def test_no_heartbeat_exits_2_in_one_line(study, tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        result = _fly(
            study,
            "--connect",
            f"udpout:127.0.0.1:{port}",
            "--state",
            tmp_path / "s.session",
            "--heartbeat-timeout",
            "0.5",
        )
    assert result.returncode == 2
    assert (
        result.stderr.strip()
        .splitlines()[-1]
        .startswith("adaptsamp: error: --connect: no HEARTBEAT from a vehicle at")
    )
    assert "Traceback" not in result.stderr


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--connect", "serial:/dev/x:1", "--state", "s"],
            "--connect: 'serial:/dev/x:1': unknown scheme 'serial'",
        ),
        (["--connect", "udp:127.0.0.1:99999", "--state", "s"], "port 99999 is not in"),
        (["--connect", "udp:127.0.0.1:14550"], "--state: required"),
        (["--state", "s"], "--connect: required"),
        (
            ["--connect", "udp:127.0.0.1:14550", "--state", "s", "--altitude", "nan"],
            "argument --altitude",
        ),
        (
            ["--connect", "udp:127.0.0.1:14550", "--state", "s", "--link-timeout", "0"],
            "--link-timeout: must be > 0",
        ),
        (
            ["--connect", "udp:127.0.0.1:14550", "--state", "s", "--measure", "A_NAME_TOO_LONG"],
            "--measure: a NAMED_VALUE_FLOAT name has 1 to 10",
        ),
        (
            [
                "--connect",
                "udp:127.0.0.1:14550",
                "--state",
                "s",
                "--set",
                "workspace.site=nope.json",
            ],
            "workspace.site: nope.json: no such file",
        ),
    ],
)
def test_bad_input_exits_2_naming_it(study, tmp_path, args, message):
    args = [a if a != "s" else str(tmp_path / "s.session") for a in args]
    result = _fly(study, *args, timeout=120)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "s.session").exists()


@pytest.mark.slow
def test_a_rectangle_in_metres_is_refused(tmp_path):
    path = tmp_path / "metric.yaml"
    path.write_text(yaml.safe_dump({"sweep": {"scenarios": ["RW"], "variants": ["MaxVar"]}}))
    result = _fly(path, "--plan", tmp_path / "p.plan")
    assert result.returncode == 2
    assert "workspace: the session's workspace is not a site on the map" in result.stderr


@pytest.mark.slow
def test_ctrl_c_stops_the_flight_with_the_session_saved(study, tmp_path):
    state = tmp_path / "m.session"
    with _emulator(study) as vehicle:
        vehicle.speed = 20.0  # slow enough to be interrupted mid-mission
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "adaptsamp",
                "fly",
                str(study),
                "--connect",
                f"udpout:127.0.0.1:{vehicle.address[1]}",
                "--state",
                str(state),
                "--set",
                "run.max_samples=50",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            deadline = time.monotonic() + 120
            line = ""
            while "sample 1:" not in line and time.monotonic() < deadline:
                line = proc.stderr.readline()
                assert line or proc.poll() is None
            proc.send_signal(signal.SIGINT)
            _, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
    assert proc.returncode == 130, err
    assert "interrupted; the session is saved in" in err and "Traceback" not in err
    assert Session.load(state).num_samples >= 1


def test_fly_help_loads_neither_torch_nor_pymavlink():
    probe = (
        "import contextlib, io, sys\n"
        "from adaptsamp.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    code = main(['fly', '--help'])\n"
        "print(code, sorted({m.split('.')[0] for m in sys.modules}))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120
    )
    code, modules = result.stdout.split(" ", 1)
    assert code == "0"
    for heavy in ("torch", "pymavlink", "pyproj", "pandas", "pydantic"):
        assert f"'{heavy}'" not in modules


@pytest.mark.slow
def test_the_emulator_command_flies_for_a_bridge_that_listens(study, tmp_path):
    # The bridge listens (udp:), as QGroundControl does; the emulator sends to it (its
    # heartbeats repeat every second, so it may start first).
    from adaptsamp.vehicle import Bridge

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    session = Session.from_config(study)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "adaptsamp.vehicle.emulator",
            "--site",
            str(tmp_path / "site.geojson"),
            "--device",
            f"udpout:127.0.0.1:{port}",
            "--speed",
            "500",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        bridge = Bridge(session, f"udp:127.0.0.1:{port}", heartbeat_timeout_s=90)
        with bridge:
            samples = bridge.fly(samples=2)
        assert len(samples) == 2
        assert all(math.isfinite(s.value) for s in samples), [s.value for s in samples]
        assert samples[0].value != samples[1].value  # the field where it measured
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
    assert proc.returncode == 130, proc.stderr.read()
