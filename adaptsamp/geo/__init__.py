"""Geographic workspaces: a field site on the map, in a local metric frame.

A site is a GeoJSON polygon in latitude and longitude (its holes no-go areas) or
a lat/lon box (:mod:`adaptsamp.geo.site`), projected to a transverse Mercator
frame centred on it (:class:`LocalFrame`: ``x`` east, ``y`` north, metres), where
the workspace, its candidates and all geometry live (:class:`GeoWorkspace`);
positions go back to lat/lon as GeoJSON (:mod:`adaptsamp.geo.geojson`,
:func:`session_geojson`). A config names a site with ``workspace: {site: PATH}``
or ``workspace: {bbox: [west, south, east, north]}`` (:mod:`adaptsamp.geo.config`).
"""

from adaptsamp.geo.export import session_geojson, write_session_geojson
from adaptsamp.geo.frame import MAX_SITE_KM, LocalFrame
from adaptsamp.geo.geojson import collection, write_geojson
from adaptsamp.geo.site import Site, SiteError, bbox_site, read_site
from adaptsamp.geo.workspace import GeoWorkspace

__all__ = [
    "MAX_SITE_KM",
    "GeoWorkspace",
    "LocalFrame",
    "Site",
    "SiteError",
    "bbox_site",
    "collection",
    "read_site",
    "session_geojson",
    "write_geojson",
    "write_session_geojson",
]
