"""A planned path as a QGroundControl ``.plan`` file, and the planned path of a session.

The ``.plan`` is QGroundControl's JSON plan format (``fileType: Plan``, version
1): a ``mission`` of simple items (a ``MAV_CMD_NAV_WAYPOINT`` per point, at an
altitude relative to home, then ``MAV_CMD_NAV_RETURN_TO_LAUNCH``), the site as
its ``geoFence`` (the boundary an inclusion polygon, each hole an exclusion
polygon) and no rally points. QGroundControl opens it (Plan, Open), shows the
path and the fence, and uploads both to the vehicle.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from adaptsamp.engine.team_session import BadMeasurementError
from adaptsamp.geo.export import site_of
from adaptsamp.geo.frame import LocalFrame

#: QGroundControl's firmware types: ArduPilot and PX4.
FIRMWARE = {"ardupilot": 3, "px4": 12}
#: MAV_FRAME_GLOBAL_RELATIVE_ALT and MAV_FRAME_MISSION.
_RELATIVE_ALT, _MISSION = 3, 2
_WAYPOINT, _RTL = 16, 20


def planned_path(session: Any, robot: int = 0, limit: int = 10_000) -> np.ndarray:
    """`n x 2` local waypoints the session plans for ``robot`` before any measurement:
    its opening's (a sweep's rows, a random walk's steps), in the site.

    Asked of a copy made from the session's recipe, so ``session`` is unchanged;
    waypoints outside the site (a sweep over the site's extent crosses its holes)
    are left out, as the bridge refuses to fly them.
    """
    recipe = session.recipe
    copy = type(session).from_config(recipe.config, recipe.scenario, recipe.variant, recipe.seed)
    points: list[list[float]] = []
    while copy.phase(robot) == "opening" and len(points) < limit:
        try:
            target = copy.ask(robot)
        except BadMeasurementError:  # the opening is over: the next target needs a map
            break
        if target is None:
            break
        x, y = (float(v) for v in target)
        inside = bool(copy.workspace.contains(target.unsqueeze(0))[0])
        if inside:
            points.append([x, y])
            copy.tell_invalid(robot, x, y)
        else:
            here = copy.robots[robot].position.tolist()
            copy.tell_invalid(robot, here[0], here[1])
    return np.asarray(points, dtype=np.float64).reshape(-1, 2)


def plan_file(
    frame: LocalFrame,
    points: np.ndarray,
    altitude: float,
    site: shapely.Polygon | None = None,
    home: tuple[float, float] | None = None,
    firmware: str = "ardupilot",
    speed: float = 5.0,
) -> dict[str, Any]:
    """The QGroundControl plan of local ``points`` (`n x 2` metres) at ``altitude`` m.

    Args:
        frame: The site's local frame.
        points: The waypoints, in order.
        altitude: Above home, metres.
        site: The site's polygon in local metres: the plan's geofence (None: none).
        home: ``(lat, lon)`` of the planned home (default: the first waypoint).
        firmware: ``ardupilot`` or ``px4``.
        speed: Cruise and hover speed, m/s.
    """
    xy = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    lat, lon = frame.to_latlon(xy[:, 0], xy[:, 1])
    items: list[dict[str, Any]] = []
    for i, (a, b) in enumerate(zip(lat, lon, strict=True)):
        items.append(
            {
                "AMSLAltAboveTerrain": None,
                "Altitude": altitude,
                "AltitudeMode": 1,
                "autoContinue": True,
                "command": _WAYPOINT,
                "doJumpId": i + 1,
                "frame": _RELATIVE_ALT,
                "params": [0, 0, 0, None, round(float(a), 9), round(float(b), 9), altitude],
                "type": "SimpleItem",
            }
        )
    items.append(
        {
            "autoContinue": True,
            "command": _RTL,
            "doJumpId": len(items) + 1,
            "frame": _MISSION,
            "params": [0, 0, 0, 0, 0, 0, 0],
            "type": "SimpleItem",
        }
    )
    if home is None:
        h_lat, h_lon = (lat[0], lon[0]) if len(xy) else frame.to_latlon(0.0, 0.0)
        home = (float(h_lat), float(h_lon))
    polygons = []
    if site is not None:
        rings = [(site.exterior, True)] + [(r, False) for r in site.interiors]
        for ring, inclusion in rings:
            coords = np.asarray(ring.coords)[:-1]
            r_lat, r_lon = frame.to_latlon(coords[:, 0], coords[:, 1])
            polygons.append(
                {
                    "inclusion": inclusion,
                    "polygon": [
                        [round(float(a), 9), round(float(b), 9)]
                        for a, b in zip(r_lat, r_lon, strict=True)
                    ],
                    "version": 1,
                }
            )
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "adaptsamp",
        "mission": {
            "version": 2,
            "firmwareType": FIRMWARE[firmware],
            "vehicleType": 2,  # MAV_TYPE_QUADROTOR
            "cruiseSpeed": speed,
            "hoverSpeed": speed,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": [float(home[0]), float(home[1]), 0],
            "items": items,
        },
        "geoFence": {"version": 2, "circles": [], "polygons": polygons},
        "rallyPoints": {"version": 2, "points": []},
    }


def session_plan(session: Any, robot: int = 0, altitude: float = 20.0) -> dict[str, Any]:
    """The plan of ``session``'s planned path (:func:`planned_path`), its site the fence."""
    workspace = site_of(session)
    site = workspace._site
    return plan_file(site.frame, planned_path(session, robot), altitude, site.polygon)


def write_plan(plan: dict[str, Any], path: str | Path) -> Path:
    """Write a plan to ``path`` atomically."""
    from adaptsamp.study.storage import write_text_atomic

    path = Path(path)
    write_text_atomic(json.dumps(plan, indent=2, allow_nan=False) + "\n", path)
    return path
