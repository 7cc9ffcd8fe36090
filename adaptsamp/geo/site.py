"""A field site on the map: a GeoJSON polygon (holes are no-go areas) or a lat/lon box.

A :class:`Site` is read from GeoJSON (RFC 7946: positions are ``[longitude,
latitude]`` in WGS 84 degrees, an optional altitude ignored) or from a bounding
box ``[west, south, east, north]``, checked, and projected to its
:class:`~adaptsamp.geo.frame.LocalFrame`, centred on the middle of its extent.
Its geometry in metres is a Shapely polygon of that frame, straight edges
between the projected vertices.

Refused, with one line saying what is wrong (:class:`SiteError`; the config
prefixes the key): a GeoJSON that is not one polygon, a ring with fewer than
three distinct points or positions that are not finite numbers in range, a
boundary that crosses itself or a hole outside its boundary, a site across the
antimeridian (longitude 180), within 5 degrees of a pole, or wider than
:data:`~adaptsamp.geo.frame.MAX_SITE_KM`.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from adaptsamp.geo.frame import MAX_SITE_KM, LocalFrame

#: The largest GeoJSON file read for a site.
MAX_SITE_BYTES = 16 << 20
#: The most vertices a site's rings may have together.
MAX_VERTICES = 100_000
#: How close to a pole a site may come (degrees of latitude).
MAX_LATITUDE = 85.0


class SiteError(ValueError):
    """A site that cannot be used; ``str(err)`` is one line saying why."""


@dataclass(frozen=True, eq=False)
class Site:
    """A site: its local frame, its polygon there (metres) and what it was read from.

    Args:
        frame: The local frame, centred on the site's extent.
        polygon: The site in local metres (``x`` east, ``y`` north); its holes are
            the no-go areas.
        source: The site as plain data: ``{"type": "Polygon", "coordinates": ...}``
            (GeoJSON) or ``{"bbox": [west, south, east, north]}``.
    """

    frame: LocalFrame
    polygon: shapely.Polygon
    source: dict[str, Any] = field(repr=False)

    @property
    def x(self) -> tuple[float, float]:
        """``(x_lo, x_hi)`` of the site in its frame, metres."""
        lo, _, hi, _ = self.polygon.bounds
        return float(lo), float(hi)

    @property
    def y(self) -> tuple[float, float]:
        """``(y_lo, y_hi)`` of the site in its frame, metres."""
        _, lo, _, hi = self.polygon.bounds
        return float(lo), float(hi)

    def covers(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bool array: whether each local point lies in the site (boundaries included,
        holes excluded)."""
        return np.asarray(shapely.intersects_xy(self.polygon, x, y), dtype=bool)


def read_site(value: Any) -> Site:
    """The site of a GeoJSON file (a path) or a GeoJSON mapping.

    Raises:
        SiteError: A file that cannot be read, or a GeoJSON that is not a usable polygon.
    """
    if isinstance(value, str | Path):
        return _polygon_site(_read_file(Path(value)), f"{value}: ")
    if isinstance(value, Mapping):
        return _polygon_site(value, "")
    raise SiteError(
        f"must be a GeoJSON file's path or a GeoJSON polygon mapping, got {_short(value)}"
    )


def bbox_site(value: Any) -> Site:
    """The site of a box ``[west, south, east, north]`` (degrees, as GeoJSON's ``bbox``).

    Raises:
        SiteError: Not four finite numbers in range, west >= east (across the
            antimeridian) or south >= north.
    """
    if (
        isinstance(value, str | bytes | Mapping)
        or not isinstance(value, Sequence)
        or len(value) != 4
    ):
        raise SiteError(f"must be [west, south, east, north] in degrees, got {_short(value)}")
    west, south, east, north = (_number(v, f"[{i}]") for i, v in enumerate(value))
    for name, lon in (("west", west), ("east", east)):
        if not -180 <= lon <= 180:
            raise SiteError(f"{name} = {lon:g} is not a longitude in [-180, 180]")
    for name, lat in (("south", south), ("north", north)):
        if not -90 <= lat <= 90:
            raise SiteError(f"{name} = {lat:g} is not a latitude in [-90, 90]")
    if west >= east:
        raise SiteError(
            f"west ({west:g}) must be less than east ({east:g}); a box across the "
            "antimeridian (longitude 180) is not supported: split the site"
        )
    if south >= north:
        raise SiteError(f"south ({south:g}) must be less than north ({north:g})")
    ring = [[west, south], [east, south], [east, north], [west, north], [west, south]]
    site = _project([ring], "")
    return Site(site.frame, site.polygon, {"bbox": [west, south, east, north]})


# Reading GeoJSON ---------------------------------------------------------------
def _read_file(path: Path) -> Any:
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_SITE_BYTES + 1)
    except FileNotFoundError:
        raise SiteError(f"{path}: no such file") from None
    except OSError as err:
        raise SiteError(f"{path}: cannot read it ({err.strerror or err})") from None
    if len(raw) > MAX_SITE_BYTES:
        raise SiteError(f"{path}: larger than {MAX_SITE_BYTES >> 20} MiB, more than a site holds")
    try:
        return json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    except (UnicodeDecodeError, ValueError, RecursionError) as err:
        raise SiteError(f"{path}: not a GeoJSON file ({_why(err)})") from None


def _polygon_site(data: Any, where: str) -> Site:
    geometry = _one_polygon(data, where)
    coordinates = geometry.get("coordinates")
    rings = _rings(coordinates, where)
    site = _project(rings, where)
    plain = [[[float(v) for v in p[:2]] for p in ring] for ring in rings]
    return Site(site.frame, site.polygon, {"type": "Polygon", "coordinates": plain})


def _one_polygon(data: Any, where: str) -> Mapping[str, Any]:
    """The Polygon geometry of a Polygon, a Feature of one, or a FeatureCollection of one."""
    if not isinstance(data, Mapping):
        raise SiteError(f"{where}not a GeoJSON object (a mapping with 'type'), got {_short(data)}")
    kind = data.get("type")
    if kind == "FeatureCollection":
        features = data.get("features")
        if not isinstance(features, list) or len(features) != 1:
            count = len(features) if isinstance(features, list) else "no list of"
            raise SiteError(
                f"{where}not a polygon: a FeatureCollection of {count} features; a site is "
                "one polygon (its holes the no-go areas)"
            )
        return _one_polygon(features[0], where)
    if kind == "Feature":
        return _one_polygon(data.get("geometry"), where)
    if kind != "Polygon":
        raise SiteError(
            f"{where}not a polygon: a GeoJSON {_short(kind)}; a site is one Polygon (its holes "
            "the no-go areas)"
        )
    return data


def _rings(coordinates: Any, where: str) -> list[list[list[float]]]:
    if not isinstance(coordinates, list) or not coordinates:
        raise SiteError(f"{where}a Polygon's coordinates must be a list of rings")
    rings: list[list[list[float]]] = []
    total = 0
    for r, ring in enumerate(coordinates):
        name = "the boundary (ring 0)" if r == 0 else f"hole {r} (ring {r})"
        if not isinstance(ring, list):
            raise SiteError(f"{where}{name}: not a list of [longitude, latitude] positions")
        total += len(ring)
        if total > MAX_VERTICES:
            raise SiteError(f"{where}more than {MAX_VERTICES:,} vertices")
        points = []
        for i, p in enumerate(ring):
            if not isinstance(p, list) or not 2 <= len(p) <= 3:
                raise SiteError(
                    f"{where}{name}, position {i}: not [longitude, latitude], got {_short(p)}"
                )
            lon, lat = (_number(v, f"{name}, position {i}") for v in p[:2])
            if not -180 <= lon <= 180 or not -90 <= lat <= 90:
                raise SiteError(
                    f"{where}{name}, position {i}: [{lon:g}, {lat:g}] is not [longitude, "
                    "latitude] in degrees (GeoJSON puts the longitude first)"
                )
            points.append([lon, lat])
        if points and points[0] != points[-1]:
            points.append(points[0])  # RFC 7946 closes rings; an open one means the same
        if len({tuple(p) for p in points}) < 3:
            raise SiteError(f"{where}{name}: fewer than 3 distinct positions")
        rings.append(points)
    return rings


def _project(rings: list[list[list[float]]], where: str) -> Site:
    """Check the rings' extent and project them to a frame centred on it."""
    lons = np.array([p[0] for p in rings[0]])
    lats = np.array([p[1] for p in rings[0]])
    if lons.max() - lons.min() > 180:
        raise SiteError(
            f"{where}the site lies across the antimeridian (longitudes from {lons.min():g} to "
            f"{lons.max():g}); a site across longitude 180 is not supported: split it"
        )
    if np.abs(lats).max() > MAX_LATITUDE:
        raise SiteError(
            f"{where}the site reaches latitude {lats[np.abs(lats).argmax()]:g}, nearer than "
            f"{90 - MAX_LATITUDE:g} degrees to a pole"
        )
    frame = LocalFrame(float((lats.min() + lats.max()) / 2), float((lons.min() + lons.max()) / 2))
    local = []
    for ring in rings:
        arr = np.asarray(ring, dtype=np.float64)
        x, y = frame.to_local(arr[:, 1], arr[:, 0])
        local.append(np.stack([x, y], axis=-1))
    width = max(np.ptp(local[0][:, 0]), np.ptp(local[0][:, 1])) / 1000
    if not width <= MAX_SITE_KM:
        raise SiteError(
            f"{where}the site is {width:,.1f} km across, more than the {MAX_SITE_KM:g} km a "
            "local frame is made for"
        )
    polygon = shapely.Polygon(local[0], local[1:])
    if not polygon.is_valid:
        raise SiteError(f"{where}{_invalid(polygon, frame)}")
    if polygon.area <= 0:
        raise SiteError(f"{where}the polygon has no area")
    return Site(frame, polygon, {})


def _invalid(polygon: shapely.Polygon, frame: LocalFrame) -> str:
    """Why ``polygon`` is not valid, the place in lat/lon."""
    reason = shapely.is_valid_reason(polygon)
    match = re.match(r"([^\[]*)\[\s*([-\d.e+]+)\s+([-\d.e+]+)\s*\]", reason)
    if not match:
        return f"not a valid polygon ({reason})"
    what = match.group(1).strip()
    lat, lon = frame.to_latlon(float(match.group(2)), float(match.group(3)))
    place = f"near latitude {float(lat):.6f}, longitude {float(lon):.6f}"
    if what == "Self-intersection":
        return f"the polygon crosses itself {place}"
    if what == "Ring Self-intersection":
        return f"a ring touches itself {place}"
    if what == "Hole lies outside shell":
        return f"a hole lies outside the boundary {place}"
    return f"not a valid polygon: {what} {place}"


# Small helpers -------------------------------------------------------------------
def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SiteError(f"{where}: {_short(value)} is not a number")
    if not math.isfinite(value):
        raise SiteError(f"{where}: {value} is not a finite number")
    return float(value)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number GeoJSON holds")


def _why(err: Exception) -> str:
    if isinstance(err, json.JSONDecodeError):
        return f"{err.msg} at line {err.lineno}, column {err.colno}"
    if isinstance(err, UnicodeDecodeError):
        return f"not UTF-8 text at byte {err.start}"
    if isinstance(err, RecursionError):
        return "nested too deep"
    return str(err)
