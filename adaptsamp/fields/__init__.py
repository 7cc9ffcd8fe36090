"""Fields: the physical processes robots sample (truth + noisy measurement)."""

from adaptsamp.fields.bumps import GaussianBumps
from adaptsamp.fields.field import Field, source_points
from adaptsamp.fields.terrain import Terrain
from adaptsamp.fields.wifi import WiFiPathLoss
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
    "terrain",
    Terrain,
    description="heights of a window of a real elevation grid (jacksboro, topobathy)",
)

__all__ = ["FIELDS", "Field", "GaussianBumps", "Terrain", "WiFiPathLoss", "source_points"]
