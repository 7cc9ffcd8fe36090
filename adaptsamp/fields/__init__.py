"""Fields: the physical processes robots sample (truth + noisy measurement)."""

from adaptsamp.fields.bumps import GaussianBumps
from adaptsamp.fields.field import Field, source_points
from adaptsamp.fields.moving import Drift, MovingWiFi
from adaptsamp.fields.terrain import Terrain
from adaptsamp.fields.wifi import WiFiPathLoss
from adaptsamp.fields.wifi_walls import WiFiWalls
from adaptsamp.registry import Registry

#: Fields: factories called with the workspace ``bounds`` (`2 x d`), then their options.
FIELDS: Registry[Field] = Registry("field", context=("bounds",), base=Field)
FIELDS.add(
    "wifi",
    WiFiPathLoss,
    description="Wi-Fi signal strength of one access point (log-distance path loss)",
)
FIELDS.add(
    "bumps",
    GaussianBumps,
    description="a sum of random Gaussian bumps scaled to a maximum of 1 (the IPP benchmark)",
)
FIELDS.add(
    "moving_wifi",
    MovingWiFi,
    description="Wi-Fi signal strength of an access point drifting at a constant velocity",
)
FIELDS.add(
    "wifi_walls",
    WiFiWalls,
    description="Wi-Fi path loss less a fixed loss per wall crossed from the access point",
)
FIELDS.add(
    "terrain",
    Terrain,
    description="heights of a window of a real elevation grid (jacksboro, topobathy)",
)

__all__ = [
    "FIELDS",
    "Drift",
    "Field",
    "GaussianBumps",
    "MovingWiFi",
    "Terrain",
    "WiFiPathLoss",
    "WiFiWalls",
    "source_points",
]
