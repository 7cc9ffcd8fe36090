"""Models: the Gaussian-process map of the field, its backends and its BoTorch models."""

from adaptsamp.models.auto import AutoMap
from adaptsamp.models.backends import (
    DEFAULT_BACKEND,
    MAP_BACKENDS,
    MapFactory,
    backend_factory,
)
from adaptsamp.models.base import BackendOptionError, FieldMap, MapPrediction, ModelSettings
from adaptsamp.models.gp import build_gp, get_hyperparameters, set_hyperparameters
from adaptsamp.models.kernel import KERNELS
from adaptsamp.models.map import GPMap
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.reference import BoTorchLoopMap
from adaptsamp.models.replicated import ReplicatedData
from adaptsamp.models.replicated_gp import ReplicatedGP
from adaptsamp.models.sparse_gp import SparseGP
from adaptsamp.models.sparse_map import SparseGPMap

__all__ = [
    "DEFAULT_BACKEND",
    "KERNELS",
    "MAP_BACKENDS",
    "AutoMap",
    "BackendOptionError",
    "BoTorchLoopMap",
    "FieldMap",
    "GPMap",
    "Hyperparameters",
    "MapFactory",
    "MapPrediction",
    "ModelSettings",
    "ReplicatedData",
    "ReplicatedGP",
    "SparseGP",
    "SparseGPMap",
    "backend_factory",
    "build_gp",
    "get_hyperparameters",
    "set_hyperparameters",
]
