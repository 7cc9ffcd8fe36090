"""The config's ``workspace: {site: ...}`` and ``workspace: {bbox: ...}``.

A study's ``workspace:`` is a rectangle in metres unless it names a site:
``site:`` a GeoJSON file (a path, read relative to the working directory) or
a GeoJSON polygon written in the config, or ``bbox: [west, south, east,
north]`` in degrees. Its ``x`` and ``y`` are then the site's extent in its local
frame (given, they must be that extent), its candidates the grid points inside
the polygon, and every other coordinate of the config (starts, sources) is in
that frame: metres east and north of the middle of the site's extent.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Annotated, Any

from pydantic import Field, PlainSerializer, ValidationError
from pydantic_core import PydanticCustomError

from adaptsamp.geo.site import Site, SiteError, bbox_site, read_site

#: How far a given ``x`` or ``y`` may lie from the site's extent (m): a dumped config
#: read back.
EXTENT_TOLERANCE_M = 1e-6

SiteOption = Annotated[
    Any,
    PlainSerializer(lambda s: None if s is None else s.source, return_type=Any),
    Field(
        exclude_if=lambda v: v is None,
        description="a field site: a GeoJSON polygon file or mapping (longitude, latitude; "
        "holes are no-go areas), projected to a local frame in metres",
    ),
]
BoxOption = Annotated[
    Any,
    PlainSerializer(lambda s: None if s is None else s.source["bbox"], return_type=Any),
    Field(
        exclude_if=lambda v: v is None,
        description="a field site as a box [west, south, east, north] in degrees, projected "
        "to a local frame in metres",
    ),
]


def with_site(data: Any) -> Any:
    """``workspace:``'s mapping with its site read and its ``x``, ``y`` set to its extent.

    Raises:
        pydantic.ValidationError: Located at ``site``, ``bbox``, ``x`` or ``y``.
    """
    if not isinstance(data, Mapping):
        return data
    given = [k for k in ("site", "bbox") if data.get(k) is not None]
    if not given:
        return data
    if len(given) == 2:
        raise _error("bbox", "give workspace.site or workspace.bbox, not both")
    key = given[0]
    value = data[key]
    if isinstance(value, Site):
        site = value
    else:
        try:
            site = read_site(value) if key == "site" else bbox_site(value)
        except SiteError as err:
            raise _error(key, str(err)) from None
    extent = {"x": site.x, "y": site.y}
    for axis, (lo, hi) in extent.items():
        if axis in data and not _near(data[axis], (lo, hi)):
            raise _error(
                axis,
                f"a site's {axis} is its extent in its local frame, [{lo:.6f}, {hi:.6f}] m: "
                f"leave {axis} out with workspace.{key}",
            )
    return {**data, **extent, key: site}


@lru_cache(maxsize=8)
def site_workspace(site: Site, spacing: float) -> Any:
    """The :class:`~adaptsamp.geo.workspace.GeoWorkspace` of ``site`` (built once: a
    config asks for it at each of its checks)."""
    from adaptsamp.geo.workspace import GeoWorkspace

    return GeoWorkspace.of(site, spacing)


def _near(value: Any, extent: tuple[float, float]) -> bool:
    try:
        return all(
            abs(float(v) - e) <= EXTENT_TOLERANCE_M for v, e in zip(value, extent, strict=True)
        )
    except (TypeError, ValueError):
        return False


def _error(key: str, message: str) -> ValidationError:
    text = message.replace("{", "{{").replace("}", "}}")
    line = {"type": PydanticCustomError("config", text), "loc": (key,), "input": None}
    return ValidationError.from_exception_data("config", [line])  # type: ignore[list-item]
