"""A vehicle that speaks MAVLink over UDP, for trying a mission without one.

:class:`Emulator` is a multirotor as ArduCopter presents itself to a ground
station, on a thread of its own, talking real MAVLink (pymavlink) over a UDP
socket: a HEARTBEAT every second (its mode, armed), ``GLOBAL_POSITION_INT``
at ``rate_hz``, a ``NAMED_VALUE_FLOAT`` measurement of its ``field`` where it
is at ``measure_hz``; it changes mode on ``COMMAND_LONG`` ``MAV_CMD_DO_SET_MODE``
and ``SET_MODE`` (acked with ``COMMAND_ACK``), flies in GUIDED towards the
last ``SET_POSITION_TARGET_GLOBAL_INT`` at ``speed`` m/s in a straight line,
returns home on ``MAV_CMD_NAV_RETURN_TO_LAUNCH`` (and in RTL), takes a mission
through the MISSION_* protocol (``MISSION_COUNT``, ``MISSION_REQUEST_INT`` per
item, ``MISSION_ACK``) and flies it in AUTO.

Its faults, to test a ground station against: ``drop_setpoints`` ignores that
many position targets first (a message lost), ``drop_requests`` leaves that many
mission requests unsent (the upload must retry), ``late_s`` delays every
measurement (a late message), :meth:`Emulator.go_silent` stops it talking (a
lost link: it flies on, as its own failsafe would decide).

Example:
    >>> with Emulator("udpin:127.0.0.1:0", home=(47.372, 8.543)) as vehicle:
    ...     print(vehicle.address)   # connect a ground station to udpout:127.0.0.1:PORT
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from adaptsamp.geo.frame import LocalFrame
from adaptsamp.vehicle.link import mavlink, open_link

#: ArduCopter's custom modes the emulator knows.
MODES = {"STABILIZE": 0, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6, "LAND": 9}
#: A measurement function of local ``x``, ``y`` (metres, the emulator's frame).
FieldFunction = Callable[[float, float], float]


@dataclass
class MissionItem:
    """A mission item as the vehicle received it (degrees, metres above home)."""

    seq: int
    command: int
    lat: float
    lon: float
    alt: float


class Emulator:
    """A MAVLink multirotor on a UDP socket (see the module's description).

    Args:
        device: The pymavlink connection it talks on: ``udpin:HOST:PORT`` (listens;
            port 0 picks a free one, :attr:`address` says which) or ``udpout:HOST:PORT``
            (sends to a ground station listening there).
        home: ``(lat, lon)`` where it starts and returns to, degrees.
        field: What it measures, a function of local ``x``, ``y`` in metres of
            ``frame`` (default: ``-40 - 0.1 * distance from home``).
        frame: The local frame ``field`` is in (default: centred on home).
        speed: Flight speed, m/s.
        name: The ``NAMED_VALUE_FLOAT`` name of its measurement (at most 10 characters).
        rate_hz: ``GLOBAL_POSITION_INT`` messages a second.
        measure_hz: Measurements a second.
        armed: Whether it is armed (flying) from the start.
        mode: Its mode at the start.
        drop_setpoints: Position targets ignored first (lost on the link).
        drop_requests: Mission item requests left unsent first.
        late_s: Delay of every measurement, seconds.
    """

    def __init__(
        self,
        device: str = "udpin:127.0.0.1:0",
        home: tuple[float, float] = (47.372, 8.543),
        field: FieldFunction | None = None,
        frame: LocalFrame | None = None,
        speed: float = 5.0,
        name: str = "WIFI",
        rate_hz: float = 20.0,
        measure_hz: float = 10.0,
        armed: bool = True,
        mode: str = "LOITER",
        drop_setpoints: int = 0,
        drop_requests: int = 0,
        late_s: float = 0.0,
    ) -> None:
        self.home = (float(home[0]), float(home[1]))
        self.frame = frame or LocalFrame(*self.home)
        hx, hy = self.frame.to_local(self.home[0], self.home[1])
        self.home_xy = (float(hx), float(hy))
        self.position = self.home_xy
        self.altitude = 20.0
        self.field = field or (
            lambda x, y: -40.0 - 0.1 * math.hypot(x - self.home_xy[0], y - self.home_xy[1])
        )
        self.speed = float(speed)
        self.name = name
        self.rate_hz, self.measure_hz = float(rate_hz), float(measure_hz)
        self.armed = armed
        self.mode = MODES[mode]
        self.drop_setpoints, self.drop_requests = drop_setpoints, drop_requests
        self.late_s = float(late_s)
        #: Every position target it took, ``(lat, lon, alt)``.
        self.setpoints: list[tuple[float, float, float]] = []
        #: The mission it holds.
        self.mission: list[MissionItem] = []
        #: Commands it acked: ``(command, result)``.
        self.acks: list[tuple[int, int]] = []
        #: When each ground station's HEARTBEAT came (``time.monotonic()``).
        self.gcs_heartbeats: list[float] = []
        self.target: tuple[float, float] | None = None
        self._mission_index = 0
        self._upload: dict[str, Any] | None = None
        self._late: list[tuple[float, float]] = []  # (due, value)
        self._silent = threading.Event()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._boot = time.monotonic()
        self.link = open_link(device, source_system=1, source_component=1)
        self._thread = threading.Thread(target=self._loop, name="mavlink-emulator", daemon=True)

    # Life ------------------------------------------------------------------------
    @property
    def address(self) -> tuple[str, int]:
        """``(host, port)`` of its socket (a ground station connects with udpout: there)."""
        host, port = self.link.port.getsockname()[:2]
        return str(host), int(port)

    def start(self) -> Emulator:
        """Start flying and talking (on its own thread)."""
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop its thread and close its socket."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5)
        self.link.close()

    def go_silent(self) -> None:
        """Stop sending (a lost link); it keeps flying to its target."""
        self._silent.set()

    def __enter__(self) -> Emulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def mode_name(self) -> str:
        """Its current mode's name."""
        return next((k for k, v in MODES.items() if v == self.mode), str(self.mode))

    def latlon(self) -> tuple[float, float]:
        """Where it is, ``(lat, lon)`` degrees."""
        lat, lon = self.frame.to_latlon(*self.position)
        return float(lat), float(lon)

    # The loop ----------------------------------------------------------------------
    def _loop(self) -> None:
        step = 0.01
        last = time.monotonic()
        next_beat = next_pos = next_measure = last
        while not self._stop.is_set():
            while True:
                try:
                    msg = self.link.recv_match(blocking=False)
                except (OSError, ValueError):
                    msg = None
                if msg is None:
                    break
                self._handle(msg)
            now = time.monotonic()
            self._fly(now - last)
            last = now
            if not self._silent.is_set():
                if now >= next_beat:
                    self._heartbeat()
                    next_beat = now + 1.0
                if now >= next_pos:
                    self._send_position()
                    next_pos = now + 1.0 / self.rate_hz
                if now >= next_measure:
                    value = float(self.field(*self.position))
                    if self.late_s > 0:
                        self._late.append((now + self.late_s, value))
                    else:
                        self._send_measurement(value)
                    next_measure = now + 1.0 / self.measure_hz
                while self._late and self._late[0][0] <= now:
                    self._send_measurement(self._late.pop(0)[1])
            time.sleep(step)

    def _ms(self) -> int:
        return int((time.monotonic() - self._boot) * 1000) & 0xFFFFFFFF

    def _heartbeat(self) -> None:
        m = mavlink
        base = m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | m.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.armed:
            base |= m.MAV_MODE_FLAG_SAFETY_ARMED
        self.link.mav.heartbeat_send(
            m.MAV_TYPE_QUADROTOR,
            m.MAV_AUTOPILOT_ARDUPILOTMEGA,
            base,
            self.mode,
            m.MAV_STATE_ACTIVE,
        )

    def _send_position(self) -> None:
        lat, lon = self.latlon()
        self.link.mav.global_position_int_send(
            self._ms(),
            int(round(lat * 1e7)),
            int(round(lon * 1e7)),
            int(self.altitude * 1000),
            int(self.altitude * 1000),
            0,
            0,
            0,
            0,
        )

    def _send_measurement(self, value: float) -> None:
        self.link.mav.named_value_float_send(self._ms(), self.name.encode(), value)

    def _fly(self, dt: float) -> None:
        target = self._goal()
        if target is None:
            return
        x, y = self.position
        dx, dy = target[0] - x, target[1] - y
        dist = math.hypot(dx, dy)
        reach = self.speed * dt
        if dist <= reach:
            self.position = target
            if self.mode == MODES["AUTO"] and self._mission_index < len(self.mission):
                self._mission_index += 1
        else:
            self.position = (x + dx / dist * reach, y + dy / dist * reach)

    def _goal(self) -> tuple[float, float] | None:
        if not self.armed:
            return None
        if self.mode in (MODES["RTL"], MODES["LAND"]):
            return self.home_xy
        if self.mode == MODES["GUIDED"]:
            return self.target
        if self.mode == MODES["AUTO"] and self._mission_index < len(self.mission):
            item = self.mission[self._mission_index]
            x, y = self.frame.to_local(item.lat, item.lon)
            return float(x), float(y)
        return None

    # Messages -----------------------------------------------------------------------
    def _handle(self, msg: Any) -> None:
        kind = msg.get_type()
        handler = getattr(self, f"_on_{kind.lower()}", None)
        if handler is not None:
            handler(msg)

    def _ack(self, command: int, result: int) -> None:
        self.acks.append((command, result))
        if not self._silent.is_set():
            self.link.mav.command_ack_send(command, result)

    def _on_command_long(self, msg: Any) -> None:
        m = mavlink
        if msg.command == m.MAV_CMD_DO_SET_MODE:
            mode = int(msg.param2)
            if mode in MODES.values():
                self.mode = mode
                self._ack(msg.command, m.MAV_RESULT_ACCEPTED)
            else:
                self._ack(msg.command, m.MAV_RESULT_DENIED)
        elif msg.command == m.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self.mode = MODES["RTL"]
            self._ack(msg.command, m.MAV_RESULT_ACCEPTED)
        elif msg.command == m.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = bool(msg.param1)
            self._ack(msg.command, m.MAV_RESULT_ACCEPTED)
        else:
            self._ack(msg.command, m.MAV_RESULT_UNSUPPORTED)

    def _on_heartbeat(self, msg: Any) -> None:
        if msg.type == mavlink.MAV_TYPE_GCS:
            self.gcs_heartbeats.append(time.monotonic())

    def _on_set_mode(self, msg: Any) -> None:
        if msg.custom_mode in MODES.values():
            self.mode = int(msg.custom_mode)
            self._ack(11, mavlink.MAV_RESULT_ACCEPTED)  # ArduPilot acks SET_MODE as command 11

    def _on_set_position_target_global_int(self, msg: Any) -> None:
        if self.drop_setpoints > 0:
            self.drop_setpoints -= 1
            return
        lat, lon = msg.lat_int / 1e7, msg.lon_int / 1e7
        self.setpoints.append((lat, lon, float(msg.alt)))
        if self.mode == MODES["GUIDED"]:
            x, y = self.frame.to_local(lat, lon)
            self.target = (float(x), float(y))
            self.altitude = float(msg.alt)

    def _on_mission_clear_all(self, msg: Any) -> None:
        self.mission, self._mission_index = [], 0
        self.link.mav.mission_ack_send(msg.get_srcSystem(), msg.get_srcComponent(), 0)

    def _on_mission_count(self, msg: Any) -> None:
        self._upload = {"count": int(msg.count), "items": {}}
        if msg.count == 0:
            self.mission, self._upload = [], None
            self.link.mav.mission_ack_send(msg.get_srcSystem(), msg.get_srcComponent(), 0)
            return
        self._request(0, msg)

    def _request(self, seq: int, msg: Any) -> None:
        if self.drop_requests > 0:
            self.drop_requests -= 1
            return
        if not self._silent.is_set():
            self.link.mav.mission_request_int_send(msg.get_srcSystem(), msg.get_srcComponent(), seq)

    def _on_mission_item_int(self, msg: Any) -> None:
        upload = self._upload
        if upload is None:
            return
        seq = int(msg.seq)
        upload["items"][seq] = MissionItem(seq, int(msg.command), msg.x / 1e7, msg.y / 1e7, msg.z)
        missing = [i for i in range(upload["count"]) if i not in upload["items"]]
        if missing:
            self._request(missing[0], msg)
            return
        self.mission = [upload["items"][i] for i in range(upload["count"])]
        self._mission_index, self._upload = 0, None
        self.link.mav.mission_ack_send(
            msg.get_srcSystem(), msg.get_srcComponent(), mavlink.MAV_MISSION_ACCEPTED
        )


def wifi_field(
    workspace: Any, source: tuple[float, float], noise: bool = True, seed: int = 0, **options: Any
) -> FieldFunction:
    """The project's simulated Wi-Fi field (``wifi``) on ``workspace``, as a measurement
    function of local ``x``, ``y``: its value there, plus its noise (seeded) if ``noise``.

    Args:
        workspace: The workspace (its bounds are the field's).
        source: The access point, local metres.
        noise: Whether each measurement adds the field's noise.
        seed: Seed of the noise.
        options: More options of the ``wifi`` field (``path_loss_exponent``, ...).
    """
    import torch

    from adaptsamp.fields import FIELDS
    from adaptsamp.registry import Component

    field = FIELDS.build(
        Component("wifi", {"source": [float(source[0]), float(source[1])], **options}),
        bounds=workspace.bounds,
    )
    generator = torch.Generator().manual_seed(seed)

    def measure(x: float, y: float) -> float:
        X = torch.tensor([[x, y]], dtype=torch.float64)
        with torch.no_grad():
            value = field(X, generator=generator) if noise else field.evaluate_true(X)
        return float(value.reshape(-1)[0])

    return measure


def main(argv: list[str] | None = None) -> int:
    """``python -m adaptsamp.vehicle.emulator``: a vehicle on a site, until Ctrl-C."""
    import argparse

    from adaptsamp.geo.config import site_workspace
    from adaptsamp.geo.site import SiteError, read_site

    p = argparse.ArgumentParser(prog="python -m adaptsamp.vehicle.emulator", description=__doc__)
    p.add_argument(
        "--device",
        default="udpout:127.0.0.1:14550",
        help="where it talks (udpout:HOST:PORT sends to a ground station; default "
        "udpout:127.0.0.1:14550, QGroundControl's)",
    )
    p.add_argument("--site", required=True, help="the site, a GeoJSON polygon file")
    p.add_argument(
        "--source",
        type=float,
        nargs=2,
        default=(0.0, 0.0),
        metavar=("X", "Y"),
        help="the Wi-Fi access point, local metres of the site (0 0: its middle)",
    )
    p.add_argument("--speed", type=float, default=5.0, help="flight speed, m/s (5)")
    p.add_argument("--name", default="WIFI", help="the NAMED_VALUE_FLOAT name (WIFI)")
    args = p.parse_args(argv)
    try:
        site = read_site(args.site)
    except SiteError as err:
        p.exit(2, f"emulator: error: --site: {err}\n")
    workspace = site_workspace(site, 1.0)
    home = workspace.candidates()[0].tolist()
    lat, lon = site.frame.to_latlon(*home)
    emulator = Emulator(
        args.device,
        home=(float(lat), float(lon)),
        field=wifi_field(workspace, tuple(args.source)),
        frame=site.frame,
        speed=args.speed,
        name=args.name,
    )
    with emulator:
        print(f"emulator: talking on {args.device}; Ctrl-C stops it", flush=True)
        try:
            while True:
                time.sleep(1)
        except KeyboardInterrupt:
            return 130
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
