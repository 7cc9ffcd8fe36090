"""The bridge against the emulator: real MAVLink over UDP loopback, every wait bounded."""

from __future__ import annotations

import math
import socket
import time

import numpy as np
import pytest
import shapely
import torch

from adaptsamp import Session
from adaptsamp.vehicle import (
    Bridge,
    Emulator,
    GeofenceError,
    LinkLostError,
    NoHeartbeatError,
    NoMeasurementError,
)
from adaptsamp.vehicle.emulator import wifi_field
from tests.geo.sites import config, polygon

pytestmark = pytest.mark.timeout(120)


def _session(**run):
    cfg = config(polygon())
    cfg["run"] = run or {"max_samples": 6}
    return Session.from_config(cfg)


def _emulator(session, **options):
    frame = session.workspace.site.frame
    start = session.robots[0].position.tolist()
    lat, lon = frame.to_latlon(*start)
    options.setdefault("speed", 2000.0)  # a leg of the 450 m site in a few messages
    return Emulator("udpin:127.0.0.1:0", home=(float(lat), float(lon)), frame=frame, **options)


def _bridge(session, vehicle, **options):
    options.setdefault("link_timeout_s", 2.0)
    options.setdefault("measurement_timeout_s", 3.0)
    options.setdefault("heartbeat_timeout_s", 5.0)
    return Bridge(session, f"udpout:127.0.0.1:{vehicle.address[1]}", **options)


def _inside(session, setpoints):
    frame = session.workspace.site.frame
    polygon_ = session.workspace.site.polygon
    for lat, lon, _ in setpoints:
        x, y = frame.to_local(lat, lon)
        assert shapely.dwithin(polygon_, shapely.Point(float(x), float(y)), 0.05)


def test_a_whole_short_mission(tmp_path):
    session = _session(max_samples=6)
    field = wifi_field(session.workspace, (50.0, 50.0), noise=False)
    state = tmp_path / "mission.session"
    with _emulator(session, field=field) as vehicle:
        with _bridge(session, vehicle, state=state) as bridge:
            samples = bridge.fly()
        assert vehicle.mode_name == "RTL"  # home when the budget is spent
        commands = [c for c, _ in vehicle.acks]
        assert commands == [176, 20]  # GUIDED, then return to launch, both acked
        setpoints = list(vehicle.setpoints)
    assert len(samples) == 6 and session.num_samples == 6
    # Each value is the field's where the vehicle measured: within the arrival radius of
    # the target (the Wi-Fi field's slope there is well under 1 dBm a metre).
    for s in samples:
        assert abs(s.value - field(s.x, s.y)) < 1.0
    assert all(s.step_ms is not None and s.step_ms >= 0 for s in samples[:-1])
    assert samples[-1].step_ms is None
    # Every target sent was the session's, in lat/lon, inside the site.
    _inside(session, setpoints)
    told = session.points().numpy()
    assert np.allclose(told, [[s.x, s.y] for s in samples])
    again = Session.load(state)
    assert again.num_samples == 6 and again.summary() == session.summary()


def test_the_link_lost_then_the_mission_resumed(tmp_path):
    session = _session(max_samples=8)
    state = tmp_path / "mission.session"
    with _emulator(session) as vehicle:
        calls = []

        def measure(fix):
            calls.append(fix)
            if len(calls) == 3:
                vehicle.go_silent()  # the radio drops after the third measurement
            return -40.0 - len(calls)

        bridge = _bridge(session, vehicle, state=state, measure=measure, link_timeout_s=1.0)
        with bridge, pytest.raises(LinkLostError, match="the link is lost .* saved in"):
            bridge.fly()
        pending = session.robots[0].heading_to
    assert len(bridge.samples) == 3
    saved = Session.load(state)
    assert saved.num_samples == 3
    assert saved.robots[0].heading_to is not None
    assert saved.robots[0].heading_to.tolist() == pending.tolist()
    # A new link (the vehicle back in range): the pending target is sent again first.
    with _emulator(saved) as vehicle:
        bridge = _bridge(saved, vehicle, state=state, measure=lambda fix: -45.0)
        with bridge:
            bridge.fly()
        first = vehicle.setpoints[0]
    frame = saved.workspace.site.frame
    x, y = frame.to_local(first[0], first[1])
    assert math.hypot(float(x) - pending[0], float(y) - pending[1]) < 0.05
    final = Session.load(state)
    assert final.num_samples == 8
    assert final.points()[:3].tolist() == saved.points()[:3].tolist()


def test_a_target_outside_the_geofence_is_refused_and_never_sent():
    session = _session()
    hole = session.workspace.site.polygon.interiors[0].centroid
    with _emulator(session) as vehicle, _bridge(session, vehicle) as bridge:
        with pytest.raises(GeofenceError, match="outside the workspace: not sent"):
            bridge.goto(hole.x, hole.y)
        with pytest.raises(GeofenceError):
            bridge.goto(1e5, 0.0)
        with pytest.raises(GeofenceError):
            bridge.goto(float("nan"), 0.0)
        bridge.goto(0.0, 0.0)  # inside: sent
        bridge._pump(0.5)
        assert len(vehicle.setpoints) >= 1
        _inside(session, vehicle.setpoints)


def test_a_sweep_across_a_hole_flies_only_what_is_inside():
    # A sweep over the site's extent puts waypoints in the hole: those are refused.
    cfg = config(polygon())
    cfg["sweep"]["scenarios"] = ["HT"]
    cfg["scenarios"] = {"HT": {"opening": {"rows": 5, "cols": 5}}}
    cfg["run"] = {"max_samples": 30}
    session = Session.from_config(cfg)
    lines = []
    with _emulator(session) as vehicle:
        bridge = _bridge(
            session, vehicle, measure=lambda fix: -50.0 + 0.01 * fix.x, log=lines.append
        )
        with bridge:
            bridge.fly(samples=25)
        setpoints = list(vehicle.setpoints)
    refused = [line for line in lines if line.startswith("refused:")]
    assert refused, lines
    _inside(session, setpoints)
    flown = torch.tensor([[s.x, s.y] for s in bridge.samples], dtype=torch.float64)
    assert len(flown) >= 15 and bool(session.workspace.contains(flown).all())


def test_dropped_setpoints_and_late_measurements_still_fly():
    session = _session(max_samples=3)
    with _emulator(session, drop_setpoints=2, late_s=0.3) as vehicle:
        bridge = _bridge(session, vehicle, resend_s=0.2)
        with bridge:
            samples = bridge.fly()
    assert len(samples) == 3


def test_a_mission_uploaded_with_acks_and_a_lost_request_retried():
    session = _session()
    points = [[0.0, 0.0], [-50.0, 0.0], [-50.0, 50.0]]
    with (
        _emulator(session, drop_requests=1) as vehicle,
        _bridge(session, vehicle, command_timeout_s=0.5) as bridge,
    ):
        bridge.upload_mission(points)
        mission = list(vehicle.mission)
        hole = session.workspace.site.polygon.interiors[0].centroid
        with pytest.raises(GeofenceError, match="nothing uploaded"):
            bridge.upload_mission([[0.0, 0.0], [hole.x, hole.y]])
        assert len(vehicle.mission) == 3
    frame = session.workspace.site.frame
    assert [m.seq for m in mission] == [0, 1, 2]
    for item, (x, y) in zip(mission, points, strict=True):
        lx, ly = frame.to_local(item.lat, item.lon)
        assert math.hypot(float(lx) - x, float(ly) - y) < 0.05
        assert item.command == 16


def test_no_heartbeat_is_a_clear_error():
    # A port nobody listens on.
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        bridge = Bridge(_session(), f"udpout:127.0.0.1:{port}", heartbeat_timeout_s=0.5)
        with pytest.raises(
            NoHeartbeatError, match=r"no HEARTBEAT from a vehicle at .* within 0.5 s"
        ):
            bridge.connect()


def test_a_measurement_that_never_comes_stops_with_the_session_saved(tmp_path):
    session = _session()
    state = tmp_path / "m.session"
    with _emulator(session, name="RSSI") as vehicle:
        bridge = _bridge(session, vehicle, state=state, measurement_timeout_s=0.5)
        with bridge, pytest.raises(NoMeasurementError, match="'WIFI' came .* names: RSSI"):
            bridge.fly()
    assert Session.load(state).num_samples == 0


def test_a_vehicle_not_armed_is_refused():
    from adaptsamp.vehicle import CommandError

    session = _session()
    with _emulator(session, armed=False) as vehicle, _bridge(session, vehicle) as bridge:
        with pytest.raises(CommandError, match="not armed"):
            bridge.fly()
        assert vehicle.acks == []


def test_a_ctrl_c_inside_a_session_call_waits_for_its_end():
    import os
    import signal

    from adaptsamp.vehicle.bridge import deferred_interrupt

    done = []
    before = signal.getsignal(
        signal.SIGINT
    )  # SIG_IGN where the suite was started in the background
    with pytest.raises(KeyboardInterrupt), deferred_interrupt():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)
        done.append(True)  # the call's work finishes before the interrupt
    assert done == [True]
    assert signal.getsignal(signal.SIGINT) is before  # the handler it found, put back


@pytest.mark.parametrize(
    "option, value",
    [
        ("altitude", float("nan")),
        ("link_timeout_s", float("inf")),
        ("arrival_radius", 0),
        ("resend_s", True),
        ("measure", ""),
    ],
)
def test_a_bad_option_is_refused_naming_it(option, value):
    with pytest.raises(ValueError, match=f"^{option}: "):
        Bridge(_session(), "udp:127.0.0.1:14550", **{option: value})


def test_a_session_on_a_rectangle_is_refused():
    session = Session.from_config({"sweep": {"scenarios": ["RW"], "variants": ["MaxVar"]}})
    with pytest.raises(ValueError, match="not a site on the map"):
        Bridge(session, "udp:127.0.0.1:14550")


def test_the_ground_station_heartbeat_goes_on_while_the_bridge_is_busy():
    session = _session(max_samples=2)
    window = []
    with _emulator(session) as vehicle:

        def slow(fix):  # a sensor read that takes 2.5 s, as a long map refit would
            start = time.monotonic()
            time.sleep(2.5)
            window.append((start, time.monotonic()))
            return -50.0

        with _bridge(session, vehicle, measure=slow) as bridge:
            bridge.fly()
        beats = list(vehicle.gcs_heartbeats)
    start, end = window[0]
    assert sum(start <= t <= end for t in beats) >= 2
