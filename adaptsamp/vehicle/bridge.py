"""The bridge between a MAVLink vehicle and a session: it flies the session's targets.

:class:`Bridge` connects to a vehicle (PX4 or ArduPilot, or the
:mod:`~adaptsamp.vehicle.emulator`), waits for its HEARTBEAT, reads its
position from ``GLOBAL_POSITION_INT`` (projected to the site's local frame),
switches it to GUIDED and, sample after sample, asks the session for the
robot's next target, sends it as ``SET_POSITION_TARGET_GLOBAL_INT`` (again
every ``resend_s`` until the vehicle is there), waits until it is within
``arrival_radius`` of it, takes the measurement (the next ``NAMED_VALUE_FLOAT``
of the given name after it arrived, or a Python callback of its position) and
tells it to the session. Between a measurement and the next target sent the
bridge does only the session's ``tell`` and ``ask`` (the state is saved after
the target is sent), so the vehicle waits no longer than the map's step.

Safety:
    - **Geofence**: a target outside the workspace (outside the site's polygon,
      or in one of its holes) is never sent: :meth:`Bridge.goto` refuses it
      (:class:`GeofenceError`); in a mission the refusal is said and recorded
      as a lost measurement where the robot stands, and the session moves on.
      Legs are straight lines between targets: the bridge checks the targets,
      and the vehicle's own geofence (a ``.plan``'s, :mod:`adaptsamp.vehicle.plan`)
      guards the flight between them.
    - **Budget**: when the robot's budget is spent (``run.max_samples``,
      ``run.max_time_s`` of the config, else what its cost model pays for; the
      session's clock is the mission's seconds) or the session has nothing more
      for it, the vehicle is sent home (``MAV_CMD_NAV_RETURN_TO_LAUNCH``).
    - **Lost link**: no message from the vehicle for ``link_timeout_s`` stops the
      bridge (:class:`LinkLostError`) with the session saved; the vehicle is left
      to its own failsafe. Flying again with the saved state resumes the mission:
      the robot's pending target is sent again.

The bridge neither arms nor takes off: the operator launches the vehicle, then
the bridge flies it (a vehicle that is not armed is refused).
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from adaptsamp.engine.limits import RobotLimit, RunLimits
from adaptsamp.geo.export import site_of
from adaptsamp.vehicle.link import mavlink, open_link

#: Position-only targets: ignore velocity, acceleration, yaw and yaw rate.
POSITION_ONLY = 0b110111111000
#: Targets refused in a row (outside the geofence) before the mission stops.
MAX_REFUSED = 100
#: A measurement taken by the caller: a function of the vehicle's :class:`Fix`.
Measure = Callable[["Fix"], float]


class VehicleError(RuntimeError):
    """The vehicle did not do what the bridge needs; ``str(err)`` is one line."""


class NoHeartbeatError(VehicleError):
    """No HEARTBEAT came from the link's address in time."""


class LinkLostError(VehicleError):
    """The vehicle went silent in a mission (the session is saved)."""


class NoMeasurementError(VehicleError):
    """The measurement message did not come after the vehicle arrived (session saved)."""


class CommandError(VehicleError):
    """The vehicle refused a command or never acknowledged it."""


class GeofenceError(VehicleError):
    """A target outside the workspace: it was not sent."""


@dataclass(frozen=True)
class Fix:
    """Where the vehicle is: degrees, metres above home, and the local frame's metres.

    Args:
        lat: Latitude, degrees.
        lon: Longitude, degrees.
        alt: Altitude above home, metres.
        x: East of the site's origin, metres.
        y: North of the site's origin, metres.
        received: ``time.monotonic()`` when it came.
    """

    lat: float
    lon: float
    alt: float
    x: float
    y: float
    received: float


@dataclass
class Sample:
    """One sample of a mission, as the bridge flew it.

    Args:
        robot: The session's robot.
        x: Where it was mapped (the target reached), metres.
        y: Likewise.
        lat: Its latitude, degrees.
        lon: Its longitude, degrees.
        value: The measurement.
        step_ms: From the measurement's arrival to the next target sent (None for
            the last sample, after which no target was sent).
    """

    robot: int
    x: float
    y: float
    lat: float
    lon: float
    value: float
    step_ms: float | None = None


@dataclass
class _Seen:
    """What the link has brought: the latest of each kind, and the measurements since."""

    heartbeat: Any = None
    fix: Fix | None = None
    last_message: float = 0.0
    acks: dict[int, tuple[int, float]] = field(default_factory=dict)
    measurements: list[tuple[float, float]] = field(default_factory=list)  # (received, value)
    names: set[str] = field(default_factory=set)
    mission: list[Any] = field(default_factory=list)


class Bridge:
    """Flies a session's targets on a MAVLink vehicle (see the module's description).

    Args:
        session: The session (:class:`adaptsamp.Session`) on a site (``workspace.site``
            or ``workspace.bbox``): its targets are sent in lat/lon.
        link: The vehicle's address, ``udp:HOST:PORT`` (listen), ``udpout:HOST:PORT``
            or ``tcp:HOST:PORT`` (:mod:`adaptsamp.vehicle.link`).
        measure: The ``NAMED_VALUE_FLOAT`` name of the measurement (at most 10
            characters), or a function of the vehicle's :class:`Fix` that returns it.
        robot: The session's robot the vehicle is.
        state: Where the session is saved after each sample (None: not saved).
        altitude: Flight altitude above home, metres.
        arrival_radius: How near the target counts as there, metres.
        heartbeat_timeout_s: How long to wait for the vehicle's first HEARTBEAT.
        link_timeout_s: Silence from the vehicle that means the link is lost.
        measurement_timeout_s: How long after arriving to wait for the measurement.
        command_timeout_s: How long to wait for each acknowledgement (tried 3 times).
        resend_s: How often the current target is sent again until the vehicle is there.
        log: Where the bridge says what it does (one line each); None: silent.
    """

    def __init__(
        self,
        session: Any,
        link: str,
        measure: str | Measure = "WIFI",
        robot: int = 0,
        state: str | Path | None = None,
        altitude: float = 20.0,
        arrival_radius: float = 1.0,
        heartbeat_timeout_s: float = 10.0,
        link_timeout_s: float = 5.0,
        measurement_timeout_s: float = 10.0,
        command_timeout_s: float = 1.0,
        resend_s: float = 1.0,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.session = session
        self.workspace = site_of(session)
        self.frame = self.workspace._site.frame
        self.address = link
        if isinstance(measure, str) and not 0 < len(measure) <= 10:
            raise ValueError(
                f"measure: a NAMED_VALUE_FLOAT name has 1 to 10 characters, got {measure!r}"
            )
        self.measure = measure
        if isinstance(robot, bool) or not isinstance(robot, int):
            raise ValueError(f"robot: must be a whole number, got {robot!r}")
        if not 0 <= robot < len(session.robots):
            raise ValueError(
                f"robot: the team has robots 0 to {len(session.robots) - 1}, got {robot}"
            )
        self.robot = robot
        self.state = None if state is None else Path(state)
        for name, value in (
            ("altitude", altitude),
            ("arrival_radius", arrival_radius),
            ("heartbeat_timeout_s", heartbeat_timeout_s),
            ("link_timeout_s", link_timeout_s),
            ("measurement_timeout_s", measurement_timeout_s),
            ("command_timeout_s", command_timeout_s),
            ("resend_s", resend_s),
        ):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{name}: must be a number, got {value!r}")
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
        self.altitude = float(altitude)
        self.arrival_radius = float(arrival_radius)
        self.heartbeat_timeout_s = float(heartbeat_timeout_s)
        self.link_timeout_s = float(link_timeout_s)
        self.measurement_timeout_s = float(measurement_timeout_s)
        self.command_timeout_s = float(command_timeout_s)
        self.resend_s = float(resend_s)
        self.log = log or (lambda line: None)
        #: The samples flown by this bridge, in order.
        self.samples: list[Sample] = []
        self.conn: Any = None
        self.target_system = self.target_component = 0
        self._seen = _Seen()
        self._target: tuple[float, float] | None = None
        self._sent_at = 0.0
        #: Held while a message is sent (the heartbeat thread sends too).
        self._send_lock = threading.Lock()
        self._beating = threading.Event()
        self._beat_thread: threading.Thread | None = None
        self._clock0 = max(session.clock)
        self._start = time.monotonic()
        state_ = session.robots[self.robot]
        run = getattr(getattr(session, "config", None), "run", None)
        limits = RunLimits(getattr(run, "max_samples", None), getattr(run, "max_time_s", None))
        #: The robot's budget (samples and seconds) and where it comes from.
        self.limit = RobotLimit.of(state_, limits)

    # The link --------------------------------------------------------------------
    def connect(self) -> Bridge:
        """Open the link and wait for the vehicle's HEARTBEAT.

        Raises:
            LinkAddressError: A bad address.
            NoHeartbeatError: No HEARTBEAT within ``heartbeat_timeout_s``.
        """
        self.conn = open_link(self.address)
        self._beating.clear()
        beats = threading.Thread(target=self._heartbeats, name="gcs-heartbeat", daemon=True)
        beats.start()
        self._beat_thread = beats
        deadline = time.monotonic() + self.heartbeat_timeout_s
        while self._vehicle_heartbeat() is None:
            if time.monotonic() > deadline:
                self.close()
                raise NoHeartbeatError(
                    f"no HEARTBEAT from a vehicle at {self.address} within "
                    f"{self.heartbeat_timeout_s:g} s: is it on, and its telemetry sent to this "
                    "address?"
                )
            self._pump(0.05)
        self.log(f"vehicle {self.target_system} at {self.address}")
        return self

    def close(self) -> None:
        """Close the link (the vehicle goes on as its own failsafe decides)."""
        self._beating.set()
        if self._beat_thread is not None:
            self._beat_thread.join(timeout=5)
            self._beat_thread = None
        if self.conn is not None:
            with self._send_lock:
                self.conn.close()
                self.conn = None

    def _heartbeats(self) -> None:
        """Our HEARTBEAT every second, on a thread of its own: the vehicle hears its ground
        station while the map re-learns (a GCS failsafe waits a few seconds)."""
        while not self._beating.is_set():
            with self._send_lock:
                if self.conn is None:
                    return
                self.conn.mav.heartbeat_send(
                    mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
                )
            self._beating.wait(1.0)

    def __enter__(self) -> Bridge:
        return self.connect()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _vehicle_heartbeat(self) -> Any:
        return self._seen.heartbeat

    def _pump(self, seconds: float, until: Callable[[], bool] | None = None) -> None:
        """Read the link for ``seconds`` (or until ``until()`` holds), keeping what came;
        send the current target again when it is due."""
        end = time.monotonic() + seconds
        while until is None or not until():
            now = time.monotonic()
            if self._target is not None and now - self._sent_at >= self.resend_s:
                self._send_target(*self._target)
            wait = end - now
            msg = self.conn.recv_match(blocking=wait > 0, timeout=max(wait, 0.0))
            if msg is None:
                if time.monotonic() >= end:
                    return
                continue
            self._take(msg, time.monotonic())
            if time.monotonic() >= end:
                return

    def _take(self, msg: Any, now: float) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return
        if self._seen.heartbeat is not None and msg.get_srcSystem() != self.target_system:
            return  # another system on the link (a second ground station)
        seen = self._seen
        if kind == "HEARTBEAT":
            if msg.type == mavlink.MAV_TYPE_GCS:
                return
            if seen.heartbeat is None:  # the first vehicle heard is the one flown
                self.target_system = msg.get_srcSystem()
                self.target_component = msg.get_srcComponent()
            seen.heartbeat = msg
        seen.last_message = now
        if kind == "GLOBAL_POSITION_INT":
            lat, lon = msg.lat / 1e7, msg.lon / 1e7
            x, y = self.frame.to_local(lat, lon)
            seen.fix = Fix(lat, lon, msg.relative_alt / 1000, float(x), float(y), now)
        elif kind == "NAMED_VALUE_FLOAT":
            name = msg.name.rstrip("\x00") if isinstance(msg.name, str) else msg.name
            seen.names.add(str(name))
            if name == self.measure:
                seen.measurements.append((now, float(msg.value)))
                del seen.measurements[:-100]
        elif kind == "COMMAND_ACK":
            seen.acks[int(msg.command)] = (int(msg.result), now)
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"):
            seen.mission.append(msg)

    def _check_link(self) -> None:
        if time.monotonic() - self._seen.last_message > self.link_timeout_s:
            self._save()
            saved = f"; the session is saved in {self.state}" if self.state else ""
            raise LinkLostError(
                f"no message from the vehicle for {self.link_timeout_s:g} s: the link is lost "
                f"and the vehicle is left to its own failsafe{saved}; fly again to resume"
            )

    # Commands --------------------------------------------------------------------
    def command(self, command: int, *params: float) -> None:
        """Send ``COMMAND_LONG`` ``command`` and wait for its accepting ``COMMAND_ACK``.

        Raises:
            CommandError: Refused, or not acknowledged after 3 tries.
        """
        values = [*params, 0, 0, 0, 0, 0, 0, 0][:7]
        for attempt in range(3):
            asked = time.monotonic()
            with self._send_lock:
                self.conn.mav.command_long_send(
                    self.target_system, self.target_component, command, attempt, *values
                )
            deadline = asked + self.command_timeout_s
            while time.monotonic() < deadline:
                self._pump(0.02)
                ack = self._seen.acks.get(command)
                if ack is not None and ack[1] >= asked:
                    if ack[0] == mavlink.MAV_RESULT_ACCEPTED:
                        return
                    raise CommandError(
                        f"the vehicle refused {_command_name(command)} (result {ack[0]})"
                    )
            self._check_link()
        raise CommandError(
            f"the vehicle did not acknowledge {_command_name(command)} in 3 tries of "
            f"{self.command_timeout_s:g} s"
        )

    def set_mode(self, mode: str) -> None:
        """Switch the vehicle to ``mode`` (GUIDED, RTL, ...), acknowledged.

        Raises:
            CommandError: A mode the vehicle does not have, refused, or not acknowledged.
        """
        mapping = self.conn.mode_mapping() or {}
        if mode not in mapping:
            raise CommandError(f"the vehicle has no mode {mode!r} (it has {', '.join(mapping)})")
        number = mapping[mode]
        # ArduPilot's modes are custom mode numbers; PX4's (base, main, sub) triples.
        main, sub = (number[1], number[2]) if isinstance(number, tuple) else (number, 0)
        self.command(
            mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, main, sub
        )
        self.log(f"mode {mode}")

    def guided(self) -> None:
        """Refuse a vehicle that is not armed; switch it to GUIDED."""
        hb = self._seen.heartbeat
        if not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
            raise CommandError(
                "the vehicle is not armed: the bridge neither arms nor takes off; launch it, "
                "then fly"
            )
        modes = self.conn.mode_mapping() or {}
        if "GUIDED" not in modes and "OFFBOARD" in modes:
            # PX4 flies position targets in OFFBOARD, and leaves it when they stop
            # coming at 2 Hz: send them four times a second.
            self.resend_s = min(self.resend_s, 0.25)
            self.set_mode("OFFBOARD")
            return
        self.set_mode("GUIDED")

    def return_to_launch(self) -> None:
        """Send the vehicle home (``MAV_CMD_NAV_RETURN_TO_LAUNCH``, acknowledged)."""
        self._target = None
        self.command(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)
        self.log("return to launch")

    # Targets ---------------------------------------------------------------------
    def inside(self, x: float, y: float) -> bool:
        """Whether local ``(x, y)`` lies in the workspace (the geofence)."""
        point = torch.tensor([[float(x), float(y)]], dtype=torch.float64)
        return all(math.isfinite(v) for v in (x, y)) and bool(self.workspace.contains(point)[0])

    def goto(self, x: float, y: float) -> None:
        """Send the vehicle to local ``(x, y)`` (metres) at the bridge's altitude.

        Raises:
            GeofenceError: ``(x, y)`` lies outside the workspace: nothing was sent.
        """
        if not self.inside(x, y):
            lat, lon = self.frame.to_latlon(x, y)
            raise GeofenceError(
                f"target ({x:.2f}, {y:.2f}) m (latitude {float(lat):.7f}, longitude "
                f"{float(lon):.7f}) is outside the workspace: not sent"
            )
        self._target = (float(x), float(y))
        self._send_target(x, y)

    def _send_target(self, x: float, y: float) -> None:
        lat, lon = self.frame.to_latlon(x, y)
        with self._send_lock:
            self._send_position_target(lat, lon)
        self._sent_at = time.monotonic()

    def _send_position_target(self, lat: Any, lon: Any) -> None:
        self.conn.mav.set_position_target_global_int_send(
            int((time.monotonic() - self._start) * 1000) & 0xFFFFFFFF,
            self.target_system,
            self.target_component,
            mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            POSITION_ONLY,
            int(round(float(lat) * 1e7)),
            int(round(float(lon) * 1e7)),
            self.altitude,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
        )

    def position(self) -> Fix:
        """The vehicle's latest position (waiting for one if none came yet).

        Raises:
            LinkLostError: No position within ``link_timeout_s``.
        """
        while self._seen.fix is None:
            self._pump(0.05)
            self._check_link()
        return self._seen.fix

    def _arrive(self, x: float, y: float) -> Fix:
        """Wait until the vehicle is within ``arrival_radius`` of ``(x, y)``."""

        def there() -> bool:
            fix = self._seen.fix
            return fix is not None and math.hypot(fix.x - x, fix.y - y) <= self.arrival_radius

        while not there():
            self._pump(0.05, until=there)
            self._check_link()
        assert self._seen.fix is not None
        return self._seen.fix

    def _measurement(self, fix: Fix) -> tuple[float, float]:
        """``(received, value)`` of the measurement at ``fix``."""
        if callable(self.measure):
            value = self.measure(fix)
            return time.monotonic(), value
        deadline = fix.received + self.measurement_timeout_s

        def came() -> bool:
            return any(r >= fix.received for r, _ in self._seen.measurements)

        while True:
            for received, value in self._seen.measurements:
                if received >= fix.received:
                    self._seen.measurements.clear()
                    return received, value
            if time.monotonic() > deadline:
                self._save()
                names = ", ".join(sorted(self._seen.names)) or "none"
                raise NoMeasurementError(
                    f"no NAMED_VALUE_FLOAT {self.measure!r} came within "
                    f"{self.measurement_timeout_s:g} s of arriving (the vehicle sends the names: "
                    f"{names}); the session is saved"
                )
            self._pump(0.05, until=came)
            self._check_link()

    # The mission -------------------------------------------------------------------
    def budget_spent(self) -> str | None:
        """Why the robot's budget is spent (samples or seconds), or None."""
        robot = self.session.robots[self.robot]
        if robot.samples >= self.limit.max_samples:
            return f"{robot.samples} samples, its limit ({self.limit.samples_from})"
        now = self._now()
        if now >= self.limit.max_time_s:
            return f"{now:.0f} s, its limit ({self.limit.time_from})"
        return None

    def _now(self) -> float:
        """Seconds since the session started: its clock when the bridge began, plus since."""
        return self._clock0 + (time.monotonic() - self._start)

    def fly(self, samples: int | None = None) -> list[Sample]:
        """Fly the mission: GUIDED, then target, arrive, measure, tell, until the budget is
        spent (then home), or ``samples`` more are taken (then the vehicle holds).

        Returns:
            The samples flown.

        Raises:
            LinkLostError, NoMeasurementError: The session saved; fly again to resume.
            CommandError: The vehicle refused GUIDED or was not armed.
            KeyboardInterrupt: Ctrl-C: the session saved, the vehicle holding its target.
        """
        if self.conn is None:
            self.connect()
        try:
            self.guided()
            self.position()
            self._mission(samples)
        finally:
            self._save()
        return self.samples

    def _mission(self, samples: int | None) -> None:
        taken = refused = 0
        last: tuple[Sample, float] | None = None  # the last sample and when its value came
        while samples is None or taken < samples:
            why = self.budget_spent()
            with deferred_interrupt():
                target = None if why else self.session.ask(self.robot, time=self._now())
            if target is None:
                self.log(f"budget spent: {why}" if why else "the session has no more targets")
                self.return_to_launch()
                return
            x, y = (float(v) for v in target)
            try:
                self.goto(x, y)
            except GeofenceError as err:
                self.log(f"refused: {err}")
                refused += 1
                if refused > MAX_REFUSED:
                    raise
                # Recorded as a lost measurement where the robot stands: the session moves on.
                at = self.session.robots[self.robot].position.tolist()
                with deferred_interrupt():
                    self.session.tell_invalid(self.robot, at[0], at[1], time=self._now())
                continue
            refused = 0
            if last is not None:
                last[0].step_ms = (self._sent_at - last[1]) * 1000
            self._save()
            fix = self._arrive(x, y)
            received, value = self._measurement(fix)
            with deferred_interrupt():
                self._tell(x, y, value)
            lat, lon = self.frame.to_latlon(x, y)
            sample = Sample(self.robot, x, y, float(lat), float(lon), value)
            self.samples.append(sample)
            self.log(f"sample {len(self.samples)}: {value:g} at ({x:.1f}, {y:.1f}) m")
            last = (sample, received)
            taken += 1
        self._target = None  # the vehicle holds where it is

    def _tell(self, x: float, y: float, value: float) -> None:
        if (
            not isinstance(value, int | float)
            or isinstance(value, bool)
            or not math.isfinite(value)
        ):
            # A reading that is not a number: the robot is there, the map unchanged.
            self.log(f"measurement {value!r} at ({x:.2f}, {y:.2f}) is not a finite number: lost")
            self.session.tell_invalid(self.robot, x, y, time=self._now())
            return
        self.session.tell(self.robot, x, y, float(value), time=self._now())

    def _save(self) -> None:
        if self.state is not None:
            self.session.save(self.state)

    # Missions ------------------------------------------------------------------------
    def upload_mission(self, points: Any) -> None:
        """Upload waypoints (`n x 2` local metres) as a mission (MISSION_COUNT, an item per
        MISSION_REQUEST_INT, MISSION_ACK), retried when a request does not come.

        Raises:
            GeofenceError: A point outside the workspace (nothing uploaded).
            CommandError: The vehicle refused the mission or did not answer.
        """
        xy = [(float(p[0]), float(p[1])) for p in points]
        for x, y in xy:
            if not self.inside(x, y):
                raise GeofenceError(
                    f"mission point ({x:.2f}, {y:.2f}) m is outside the workspace: nothing uploaded"
                )
        items = []
        for x, y in xy:
            lat, lon = self.frame.to_latlon(x, y)
            items.append((int(round(float(lat) * 1e7)), int(round(float(lon) * 1e7))))
        for _attempt in range(3):
            self._seen.mission.clear()
            with self._send_lock:
                self.conn.mav.mission_count_send(
                    self.target_system, self.target_component, len(items)
                )
            last = time.monotonic()
            while time.monotonic() - last < self.command_timeout_s:
                self._pump(0.01)
                while self._seen.mission:
                    msg = self._seen.mission.pop(0)
                    if msg.get_type() == "MISSION_ACK":
                        if msg.type == mavlink.MAV_MISSION_ACCEPTED:
                            self.log(f"mission of {len(items)} waypoints uploaded")
                            return
                        raise CommandError(
                            f"the vehicle refused the mission (MISSION_ACK type {msg.type})"
                        )
                    seq = int(msg.seq)
                    if not 0 <= seq < len(items):
                        continue
                    lat_i, lon_i = items[seq]
                    with self._send_lock:
                        self.conn.mav.mission_item_int_send(
                            self.target_system,
                            self.target_component,
                            seq,
                            mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                            mavlink.MAV_CMD_NAV_WAYPOINT,
                            int(seq == 0),
                            1,
                            0,
                            self.arrival_radius,
                            0,
                            math.nan,
                            lat_i,
                            lon_i,
                            self.altitude,
                        )
                    last = time.monotonic()
            self._check_link()
        raise CommandError(
            f"the vehicle did not take the mission in 3 tries of {self.command_timeout_s:g} s"
        )


@contextmanager
def deferred_interrupt() -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) that comes inside the block until it ends, so that a call of
    the session is made whole or not at all (on the main thread; elsewhere, nothing)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[Any] = []
    previous = signal.signal(signal.SIGINT, lambda *frame: caught.append(frame))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise KeyboardInterrupt


def _command_name(command: int) -> str:
    entry = mavlink.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None else f"command {command}"
