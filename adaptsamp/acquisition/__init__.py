"""Acquisition: information functions as BoTorch acquisition functions, and the variants."""

from adaptsamp.acquisition.mean_variance import MaxVarMaxMean, MeanVariance
from adaptsamp.acquisition.variants import (
    STUDY_VARIANTS,
    VARIANTS,
    BaselineVariant,
    Decision,
    Scale,
    StdDevVariant,
    SwitchingVariant,
    UCBVariant,
    Variant,
    VariantSpec,
    WeightedVariant,
    choose_candidate,
)

__all__ = [
    "STUDY_VARIANTS",
    "VARIANTS",
    "BaselineVariant",
    "Decision",
    "MaxVarMaxMean",
    "MeanVariance",
    "Scale",
    "StdDevVariant",
    "SwitchingVariant",
    "UCBVariant",
    "Variant",
    "VariantSpec",
    "WeightedVariant",
    "choose_candidate",
]
