"""Positions in lat/lon: GeoJSON of a session's samples, paths, next targets and cells.

Every writer takes local points (metres, ``x`` east, ``y`` north) and the site's
:class:`~adaptsamp.geo.frame.LocalFrame`, and gives RFC 7946 GeoJSON:
positions ``[longitude, latitude]`` in WGS 84 degrees.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from adaptsamp.geo.frame import LocalFrame

Feature = dict[str, Any]


def _positions(frame: LocalFrame, xy: np.ndarray) -> list[list[float]]:
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    lat, lon = frame.to_latlon(xy[:, 0], xy[:, 1])
    # 1e-9 degree is about 0.1 mm: the file stays readable without losing a position.
    return [[round(float(a), 9), round(float(b), 9)] for a, b in zip(lon, lat, strict=True)]


def point_features(
    frame: LocalFrame, xy: np.ndarray, properties: Sequence[Mapping[str, Any]] | None = None
) -> list[Feature]:
    """A Point feature per row of the `n x 2` local points ``xy``, with its properties."""
    props = properties or [{} for _ in range(len(np.asarray(xy).reshape(-1, 2)))]
    return [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": p}, "properties": dict(q)}
        for p, q in zip(_positions(frame, xy), props, strict=True)
    ]


def path_feature(frame: LocalFrame, xy: np.ndarray, properties: Mapping[str, Any]) -> Feature:
    """A LineString feature of the `n x 2` local path ``xy`` (a Point if it has one position)."""
    coordinates = _positions(frame, xy)
    geometry: dict[str, Any] = (
        {"type": "LineString", "coordinates": coordinates}
        if len(coordinates) > 1
        else {"type": "Point", "coordinates": coordinates[0]}
    )
    return {"type": "Feature", "geometry": geometry, "properties": dict(properties)}


def polygon_feature(
    frame: LocalFrame, polygon: shapely.Polygon, properties: Mapping[str, Any]
) -> Feature:
    """A Polygon feature of a local polygon (a Voronoi cell, the site), holes kept."""
    # RFC 7946: the boundary counterclockwise, holes clockwise.
    polygon = shapely.orient_polygons(polygon, exterior_cw=False)
    rings = [polygon.exterior, *polygon.interiors]
    coordinates = [_positions(frame, np.asarray(r.coords)) for r in rings]
    return {
        "type": "Feature",
        "geometry": {"type": "Polygon", "coordinates": coordinates},
        "properties": dict(properties),
    }


def collection(features: Sequence[Feature]) -> dict[str, Any]:
    """A FeatureCollection of ``features``."""
    return {"type": "FeatureCollection", "features": list(features)}


def write_geojson(data: Mapping[str, Any], path: str | Path) -> Path:
    """Write GeoJSON ``data`` to ``path`` atomically (a reader sees the old file or the new)."""
    path = Path(path)
    text = json.dumps(data, allow_nan=False) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path
