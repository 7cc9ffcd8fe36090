"""Models: the Gaussian-process map of the field, its backends and its BoTorch models."""

from adaptsamp.models.auto_map import AutoMap
from adaptsamp.models.backends import (
    DEFAULT_BACKEND,
    MAP_BACKENDS,
    MapFactory,
    backend_factory,
    kernel_refusal,
)
from adaptsamp.models.botorch_loop import BoTorchLoopMap
from adaptsamp.models.exact.exact_map import GPMap
from adaptsamp.models.exact.replicated_data import ReplicatedData
from adaptsamp.models.exact.replicated_model import ReplicatedGP
from adaptsamp.models.interface import BackendOptionError, FieldMap, MapPrediction, ModelSettings
from adaptsamp.models.kernels import KERNELS, MapKernel
from adaptsamp.models.means import MEANS, MeanFunction
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.single_task import build_gp, get_hyperparameters, set_hyperparameters
from adaptsamp.models.space_time import SpaceTimeMap
from adaptsamp.models.sparse.sparse_map import SparseGPMap
from adaptsamp.models.sparse.sparse_model import SparseGP

__all__ = [
    "DEFAULT_BACKEND",
    "KERNELS",
    "MAP_BACKENDS",
    "MEANS",
    "AutoMap",
    "BackendOptionError",
    "BoTorchLoopMap",
    "FieldMap",
    "GPMap",
    "Hyperparameters",
    "MapFactory",
    "MapKernel",
    "MapPrediction",
    "MeanFunction",
    "ModelSettings",
    "ReplicatedData",
    "ReplicatedGP",
    "SpaceTimeMap",
    "SparseGP",
    "SparseGPMap",
    "backend_factory",
    "build_gp",
    "get_hyperparameters",
    "kernel_refusal",
    "set_hyperparameters",
]
