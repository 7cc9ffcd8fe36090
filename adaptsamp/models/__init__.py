"""Models: the Gaussian-process map of the field, its backends and its BoTorch models."""

from adaptsamp.models.backends import (
    DEFAULT_BACKEND,
    MAP_BACKENDS,
    MapFactory,
    backend_factory,
)
from adaptsamp.models.base import FieldMap, MapPrediction, ModelSettings
from adaptsamp.models.gp import build_gp, get_hyperparameters, set_hyperparameters
from adaptsamp.models.kernel import KERNELS
from adaptsamp.models.map import GPMap
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.reference import BoTorchLoopMap
from adaptsamp.models.replicated import ReplicatedData
from adaptsamp.models.replicated_gp import ReplicatedGP

__all__ = [
    "DEFAULT_BACKEND",
    "KERNELS",
    "MAP_BACKENDS",
    "BoTorchLoopMap",
    "FieldMap",
    "GPMap",
    "Hyperparameters",
    "MapFactory",
    "MapPrediction",
    "ModelSettings",
    "ReplicatedData",
    "ReplicatedGP",
    "backend_factory",
    "build_gp",
    "get_hyperparameters",
    "set_hyperparameters",
]
