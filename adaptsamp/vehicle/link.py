"""The MAVLink link: a pymavlink connection from a checked address.

An address is pymavlink's: ``udp:HOST:PORT`` or ``udpin:HOST:PORT`` listens
there (a vehicle or its telemetry radio sends to it, as to QGroundControl's
14550), ``udpout:HOST:PORT`` sends there (to a vehicle listening), and
``tcp:HOST:PORT`` connects (ArduPilot's SITL serves 5760).
"""

from __future__ import annotations

import ipaddress
import re
from typing import Any

from pymavlink import mavutil

#: The MAVLink message definitions (ArduPilot's dialect, a superset of common).
mavlink: Any = mavutil.mavlink

#: The address forms a link is opened on.
SCHEMES = ("udp", "udpin", "udpout", "tcp")
_ADDRESS = re.compile(r"^(?P<scheme>[a-z]+):(?P<host>[^:\s]+):(?P<port>\d{1,5})$")


class LinkAddressError(ValueError):
    """An address a link cannot be opened on; ``str(err)`` is one line saying why."""


def check_address(address: str) -> tuple[str, str, int]:
    """``(scheme, host, port)`` of a link address.

    Raises:
        LinkAddressError: Not ``SCHEME:HOST:PORT`` of a scheme of :data:`SCHEMES` and a
            port in [0, 65535].
    """
    match = _ADDRESS.match(address) if isinstance(address, str) else None
    if match is None:
        raise LinkAddressError(
            f"{address!r} is not a link address: give udp:HOST:PORT (listen), "
            "udpout:HOST:PORT (send) or tcp:HOST:PORT"
        )
    scheme, host, port = match["scheme"], match["host"], int(match["port"])
    if scheme not in SCHEMES:
        raise LinkAddressError(
            f"{address!r}: unknown scheme {scheme!r} (one of {', '.join(SCHEMES)})"
        )
    if port > 65535:
        raise LinkAddressError(f"{address!r}: port {port} is not in [0, 65535]")
    if host != "localhost" and not re.match(r"^[A-Za-z0-9.-]+$", host):
        try:
            ipaddress.ip_address(host)
        except ValueError:
            raise LinkAddressError(f"{address!r}: {host!r} is not a host name or address") from None
    return scheme, host, port


def open_link(address: str, source_system: int = 255, source_component: int = 0) -> Any:
    """A pymavlink connection on ``address`` (see the module's description).

    Raises:
        LinkAddressError: A bad address, or one that cannot be opened (port in use,
            no such host, refused).
    """
    check_address(address)
    try:
        return mavutil.mavlink_connection(
            address,
            source_system=source_system,
            source_component=source_component,
            autoreconnect=False,
        )
    except OSError as err:
        raise LinkAddressError(f"{address}: cannot open it ({err.strerror or err})") from None
