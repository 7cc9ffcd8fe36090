"""Fields: the physical processes robots sample (truth + noisy measurement)."""

from adaptsamp.fields.base import Field
from adaptsamp.fields.wifi import WiFiPathLoss
from adaptsamp.registry import Registry

FIELDS: Registry[Field] = Registry("field")
FIELDS.add("wifi", WiFiPathLoss, description="log-distance path-loss RSS of one access point")

__all__ = ["FIELDS", "Field", "WiFiPathLoss"]
