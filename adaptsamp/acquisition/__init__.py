"""Acquisition: information functions as BoTorch acquisition functions, and the variants."""

from adaptsamp.acquisition.interest_trace import (
    InterestTrace,
    InterestTraceInformation,
    PosteriorCovariance,
)
from adaptsamp.acquisition.mean_variance import MaxVarMaxMean, MeanVariance
from adaptsamp.acquisition.path_information import PathAcquisition, PathInformation
from adaptsamp.acquisition.sequential_information import SequentialInformation
from adaptsamp.acquisition.standard import (
    UCB,
    IntegratedVariance,
    MaxValueEntropy,
    PosteriorStdDev,
    condition_on_pending,
)
from adaptsamp.acquisition.variants import (
    STUDY_VARIANTS,
    VARIANTS,
    AcquisitionVariant,
    BaselineVariant,
    Decision,
    Scale,
    Selection,
    SwitchingVariant,
    Ties,
    Variance,
    Variant,
    VariantSpec,
    WeightedVariant,
    acquisition_variant,
    choose_candidate,
)

__all__ = [
    "STUDY_VARIANTS",
    "UCB",
    "VARIANTS",
    "AcquisitionVariant",
    "acquisition_variant",
    "BaselineVariant",
    "Decision",
    "IntegratedVariance",
    "InterestTrace",
    "InterestTraceInformation",
    "MaxValueEntropy",
    "MaxVarMaxMean",
    "MeanVariance",
    "PathAcquisition",
    "PathInformation",
    "PosteriorCovariance",
    "PosteriorStdDev",
    "Scale",
    "Selection",
    "SequentialInformation",
    "SwitchingVariant",
    "Ties",
    "Variance",
    "Variant",
    "VariantSpec",
    "WeightedVariant",
    "choose_candidate",
    "condition_on_pending",
]
