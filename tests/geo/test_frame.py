"""The local frame: lat/lon -> local -> lat/lon round trips and distances, with real pyproj."""

from __future__ import annotations

import numpy as np
import pyproj

from adaptsamp.geo import LocalFrame, bbox_site


def test_round_trip_within_a_centimetre_over_a_10_km_site():
    # A 10 km x 10 km site at mid latitude: its corners are 7 km from the origin.
    site = bbox_site([8.48, 47.33, 8.612, 47.42])
    lo, hi = site.x, site.y
    assert 9_900 < lo[1] - lo[0] < 10_100 and 9_900 < hi[1] - hi[0] < 10_100
    frame = site.frame
    rng = np.random.default_rng(0)
    lat = rng.uniform(47.33, 47.42, 2000)
    lon = rng.uniform(8.48, 8.612, 2000)
    x, y = frame.to_local(lat, lon)
    lat2, lon2 = frame.to_latlon(x, y)
    _, _, error_m = pyproj.Geod(ellps="WGS84").inv(lon, lat, lon2, lat2)
    assert np.abs(error_m).max() < 0.01
    # And local -> lat/lon -> local, over the whole extent.
    gx = rng.uniform(*lo, 2000)
    gy = rng.uniform(*hi, 2000)
    back = frame.to_local(*frame.to_latlon(gx, gy))
    assert np.hypot(back[0] - gx, back[1] - gy).max() < 0.01


def test_local_distances_are_the_ellipsoids_over_the_site():
    frame = LocalFrame(47.375, 8.546)
    rng = np.random.default_rng(1)
    lat = rng.uniform(47.33, 47.42, (500, 2))
    lon = rng.uniform(8.48, 8.612, (500, 2))
    x, y = frame.to_local(lat, lon)
    local = np.hypot(x[:, 0] - x[:, 1], y[:, 0] - y[:, 1])
    _, _, geodesic = pyproj.Geod(ellps="WGS84").inv(lon[:, 0], lat[:, 0], lon[:, 1], lat[:, 1])
    ok = geodesic > 100
    assert np.abs(local[ok] / geodesic[ok] - 1).max() < 1e-5


def test_the_origin_is_the_middle_and_axes_are_east_and_north():
    frame = LocalFrame(-33.9, 151.2)
    x, y = frame.to_local(-33.9, 151.2)
    assert abs(float(x)) < 1e-6 and abs(float(y)) < 1e-6
    x, y = frame.to_local(-33.9, 151.21)  # east
    assert float(x) > 900 and abs(float(y)) < 1
    x, y = frame.to_local(-33.89, 151.2)  # north
    assert float(y) > 1000 and abs(float(x)) < 1e-6


def test_a_frame_pickles_without_its_transformer():
    import pickle

    frame = LocalFrame(47.0, 8.0)
    frame.to_local(47.0, 8.0)
    again = pickle.loads(pickle.dumps(frame))
    assert again == frame
    assert np.allclose(again.to_local(47.01, 8.01), frame.to_local(47.01, 8.01))
