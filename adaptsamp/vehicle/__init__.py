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
from adaptsamp.vehicle.emulator import Emulator
from adaptsamp.vehicle.link import LinkAddressError, check_address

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
