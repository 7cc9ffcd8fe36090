"""The map over space and time: a product of a spatial and a temporal kernel on ``(x, y, t)``.

space_time_model (the BoTorch model, its kernel and hyperparameters) -> space_time_map
(``SpaceTimeMap``, backend ``spatiotemporal``).
"""

from adaptsamp.models.space_time.space_time_map import MAX_TIMESCALE, SpaceTimeMap, Timescale
from adaptsamp.models.space_time.space_time_model import (
    AppendTime,
    SpaceTimeGP,
    SpaceTimeHyperparameters,
    build_space_time_gp,
    space_time_kernel,
)

__all__ = [
    "MAX_TIMESCALE",
    "AppendTime",
    "SpaceTimeGP",
    "SpaceTimeHyperparameters",
    "SpaceTimeMap",
    "Timescale",
    "build_space_time_gp",
    "space_time_kernel",
]
