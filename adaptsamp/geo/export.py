"""A session's positions in lat/lon: one GeoJSON FeatureCollection of the mission.

Its features, each with a ``kind`` property: the ``site`` (its holes kept), a
``sample`` per measurement (robot, sample number, value, time), a ``path`` per
robot (its start, then every point it measured at), each robot's next
``target`` while it has one, and with a partition each robot's ``cell`` of the
team's positions now (clipped to the site).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import shapely

from adaptsamp.geo.geojson import (
    Feature,
    collection,
    path_feature,
    point_features,
    polygon_feature,
    write_geojson,
)
from adaptsamp.geo.workspace import GeoWorkspace


def site_of(session: Any) -> GeoWorkspace:
    """The :class:`GeoWorkspace` of ``session`` (an ask/tell session).

    Raises:
        ValueError: If the session's workspace is a rectangle in metres, not a site.
    """
    workspace = session.workspace
    if not isinstance(workspace, GeoWorkspace) or workspace.site is None:
        raise ValueError(
            "the session's workspace is not a site on the map: give the config "
            "workspace.site (a GeoJSON polygon) or workspace.bbox"
        )
    return workspace


def session_geojson(session: Any) -> dict[str, Any]:
    """The GeoJSON FeatureCollection of ``session``'s site, samples, paths, targets, cells.

    Args:
        session: An ask/tell session (:class:`adaptsamp.Session`) on a site.

    Raises:
        ValueError: If its workspace is not a site.
    """
    workspace = site_of(session)
    site = workspace._site
    frame = site.frame
    features: list[Feature] = [polygon_feature(frame, site.polygon, {"kind": "site"})]
    robots = len(session.robots)
    paths: list[list[list[float]]] = [[list(r.start)] for r in session.scenario.team]
    samples: list[list[float]] = []
    properties: list[dict[str, Any]] = []
    counts = [0] * robots
    for event in session.events:
        if event[0] not in ("tell", "lost"):
            continue
        robot, x, y = event[1], event[2], event[3]
        paths[robot].append([x, y])
        counts[robot] += 1
        if event[0] == "tell":
            samples.append([x, y])
            properties.append(
                {
                    "kind": "sample",
                    "robot": robot,
                    "sample": counts[robot],
                    "value": event[4],
                    "time_s": event[5],
                }
            )
    if samples:
        features += point_features(frame, np.asarray(samples), properties)
    for robot, path in enumerate(paths):
        features.append(path_feature(frame, np.asarray(path), {"kind": "path", "robot": robot}))
    for state in session.robots:
        if state.heading_to is not None:
            features += point_features(
                frame, state.heading_to.numpy()[None], [{"kind": "target", "robot": state.index}]
            )
    if session.partition is not None:
        now = max(session.clock)
        cells = session.partition.cells(session.team_positions(now))
        for robot, cell in enumerate(cells):
            clipped = shapely.intersection(cell, site.polygon)
            for part in getattr(clipped, "geoms", [clipped]):
                if isinstance(part, shapely.Polygon) and not part.is_empty:
                    features.append(polygon_feature(frame, part, {"kind": "cell", "robot": robot}))
    return collection(features)


def write_session_geojson(session: Any, path: str | Path) -> Path:
    """Write :func:`session_geojson` of ``session`` to ``path`` (atomically)."""
    return write_geojson(session_geojson(session), path)


def table_geojson(workspace: GeoWorkspace, table: Any) -> dict[str, Any]:
    """The GeoJSON FeatureCollection of a run's table on a site: the ``site``, a ``sample``
    per row (``robot``, ``sample``, ``value``, ``time_s``, ``valid``) and a ``path`` per
    robot (its measurements in order).

    Args:
        workspace: The run's workspace (a site).
        table: The run's table (a pandas DataFrame with ``robot``, ``sample``,
            ``time_s``, ``x``, ``y``, ``value``, ``valid``).
    """
    site = workspace._site
    frame = site.frame
    features: list[Feature] = [polygon_feature(frame, site.polygon, {"kind": "site"})]
    if len(table):
        rows = table.sort_values(["time_s", "robot", "sample"], kind="stable")
        properties = [
            {
                "kind": "sample",
                "robot": int(r.robot),
                "sample": int(r.sample),
                "value": None if not np.isfinite(r.value) else float(r.value),
                "time_s": float(r.time_s),
                "valid": bool(r.valid),
            }
            for r in rows.itertuples()
        ]
        features += point_features(frame, rows[["x", "y"]].to_numpy(), properties)
        for robot, own in rows.groupby("robot", sort=True):
            xy = own[["x", "y"]].to_numpy()
            features.append(path_feature(frame, xy, {"kind": "path", "robot": int(robot)}))
    return collection(features)
