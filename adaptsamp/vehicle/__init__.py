"""A MAVLink vehicle on a session: the bridge that flies its targets, a vehicle emulator,
and QGroundControl plans.

:class:`Bridge` connects to a vehicle (pymavlink), flies the session's targets in
GUIDED (``SET_POSITION_TARGET_GLOBAL_INT``) or uploads them as a mission, takes
the measurements from a ``NAMED_VALUE_FLOAT`` or a callback, keeps to the
workspace (geofence), goes home when the budget is spent and leaves the session
saved and resumable if the link is lost. :class:`~adaptsamp.vehicle.emulator.Emulator`
is a vehicle speaking MAVLink over UDP; :func:`~adaptsamp.vehicle.plan.plan_file`
writes a QGroundControl ``.plan``. pymavlink loads with this package.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from adaptsamp.vehicle.bridge import (
    Bridge,
    CommandError,
    Fix,
    GeofenceError,
    LinkLostError,
    NoHeartbeatError,
    NoMeasurementError,
    Sample,
    VehicleError,
)
from adaptsamp.vehicle.link import LinkAddressError, check_address

if TYPE_CHECKING:
    from adaptsamp.vehicle.emulator import Emulator

__all__ = [
    "Bridge",
    "CommandError",
    "Emulator",
    "Fix",
    "GeofenceError",
    "LinkAddressError",
    "LinkLostError",
    "NoHeartbeatError",
    "NoMeasurementError",
    "Sample",
    "VehicleError",
    "check_address",
]


def __getattr__(name: str) -> Any:
    # Lazy, so that ``python -m adaptsamp.vehicle.emulator`` runs the module once.
    if name == "Emulator":
        from adaptsamp.vehicle.emulator import Emulator

        return Emulator
    raise AttributeError(f"module 'adaptsamp.vehicle' has no attribute {name!r}")
