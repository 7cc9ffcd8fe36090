"""The local metric frame of a site: a transverse Mercator projection centred on it.

``x`` is east and ``y`` north, in metres, from the frame's origin ``(lat0, lon0)``
(the centre of the site's extent) on the WGS 84 ellipsoid, with scale 1 on the
central meridian. Over a site of at most :data:`MAX_SITE_KM` across the
projection's scale differs from 1 by less than 2e-5 (its error grows with the
square of the distance from the central meridian), and a point's round trip
lat/lon -> local -> lat/lon is exact to well under a millimetre.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: The widest site a local frame is made for (km, either side of its extent).
MAX_SITE_KM = 100.0


@dataclass(frozen=True)
class LocalFrame:
    """Latitude/longitude (WGS 84, degrees) to and from local ``x`` east, ``y`` north (m).

    Args:
        lat0: Latitude of the origin, degrees.
        lon0: Longitude of the origin (the central meridian), degrees.
    """

    lat0: float
    lon0: float
    _transformer: Any = field(default=None, init=False, repr=False, compare=False)

    @property
    def proj(self) -> str:
        """The PROJ string of the frame."""
        return (
            f"+proj=tmerc +lat_0={self.lat0!r} +lon_0={self.lon0!r} +k=1 +x_0=0 +y_0=0 "
            "+ellps=WGS84 +units=m +no_defs"
        )

    def _pyproj(self) -> Any:
        if self._transformer is None:
            from pyproj import CRS, Transformer  # loaded by a geographic workspace only

            transformer = Transformer.from_crs(
                CRS.from_epsg(4326), CRS.from_proj4(self.proj), always_xy=True
            )
            object.__setattr__(self, "_transformer", transformer)
        return self._transformer

    def to_local(self, lat: ArrayLike, lon: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """``(x, y)`` in metres of points at ``lat``, ``lon`` (degrees; arrays of one shape)."""
        x, y = self._pyproj().transform(
            np.asarray(lon, dtype=np.float64), np.asarray(lat, dtype=np.float64)
        )
        return np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)

    def to_latlon(self, x: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """``(lat, lon)`` in degrees of local points ``x``, ``y`` (metres)."""
        lon, lat = self._pyproj().transform(
            np.asarray(x, dtype=np.float64),
            np.asarray(y, dtype=np.float64),
            direction="INVERSE",
        )
        return np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64)

    def __getstate__(self) -> dict[str, Any]:
        # A session's snapshot pickles its workspace: the transformer is rebuilt on use.
        return {"lat0": self.lat0, "lon0": self.lon0}

    def __setstate__(self, state: dict[str, Any]) -> None:
        object.__setattr__(self, "lat0", state["lat0"])
        object.__setattr__(self, "lon0", state["lon0"])
        object.__setattr__(self, "_transformer", None)
