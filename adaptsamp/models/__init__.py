"""Models: the Gaussian-process map of the field (BoTorch reference + fast path)."""

from adaptsamp.models.base import FieldMap, MapPrediction, RawHyperparameters
from adaptsamp.models.fitting import FitSettings
from adaptsamp.models.gp import build_gp, get_hyperparameters, set_hyperparameters
from adaptsamp.models.map import GPMap
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.replicated import ReplicatedData
from adaptsamp.models.replicated_gp import ReplicatedGP

__all__ = [
    "FieldMap",
    "FitSettings",
    "GPMap",
    "Hyperparameters",
    "MapPrediction",
    "RawHyperparameters",
    "ReplicatedData",
    "ReplicatedGP",
    "build_gp",
    "get_hyperparameters",
    "set_hyperparameters",
]
