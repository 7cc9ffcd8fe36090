"""The variants of a scenario: named information functions with their run state (SPEC 4)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import torch
from botorch.acquisition import AcquisitionFunction
from botorch.models.model import Model
from botorch.optim import optimize_acqf_discrete
from torch import Tensor

from adaptsamp.acquisition.mean_variance import MaxVarMaxMean, MeanVariance
from adaptsamp.registry import Registry


@dataclass(frozen=True)
class AcquisitionSettings:
    """Settings shared by the variants of a study.

    Args:
        scale: ``"raw"`` or ``"minmax"`` (see :class:`MeanVariance`).
        threshold: MaxVarMaxMean's switch level of mean posterior variance.
    """

    scale: str = "raw"
    threshold: float = 5.0


class Variant(ABC):
    """One variant of a scenario, instantiated per run (it may carry run state)."""

    #: False for the scenario's non-adaptive baseline.
    adaptive: bool = True

    @abstractmethod
    def acquisition(self, model: Model, candidates: Tensor) -> AcquisitionFunction:
        """The information function for the next choice, given the current map."""


class WeightedVariant(Variant):
    """``alpha * mean + beta * variance`` with fixed weights."""

    def __init__(self, alpha: float, beta: float, settings: AcquisitionSettings) -> None:
        self.alpha, self.beta, self.settings = alpha, beta, settings

    def acquisition(self, model: Model, candidates: Tensor) -> AcquisitionFunction:
        """A :class:`MeanVariance` with this variant's weights."""
        return MeanVariance(
            model,
            self.alpha,
            self.beta,
            scale=self.settings.scale,
            candidates=candidates,
        )


class SwitchingVariant(Variant):
    """MaxVar, then MaxMean for good once the map is certain enough; remembers the switch."""

    def __init__(self, settings: AcquisitionSettings) -> None:
        self.settings = settings
        self.switched = False

    def acquisition(self, model: Model, candidates: Tensor) -> AcquisitionFunction:
        """A :class:`MaxVarMaxMean`; records whether it has switched."""
        acqf = MaxVarMaxMean(
            model,
            candidates,
            threshold=self.settings.threshold,
            switched=self.switched,
            scale=self.settings.scale,
        )
        self.switched = acqf.switched
        return acqf


class BaselineVariant(Variant):
    """The scenario's non-adaptive baseline: the opening behaviour, never the map."""

    adaptive = False

    def __init__(self, settings: AcquisitionSettings) -> None:
        self.settings = settings

    def acquisition(self, model: Model, candidates: Tensor) -> AcquisitionFunction:
        """Never called: a baseline run does not consult an information function."""
        raise TypeError("the baseline variant has no information function")


VARIANTS: Registry[Variant] = Registry("variant")
for _name, _alpha in [
    ("MaxMean", 1.0),
    ("Alpha0.75", 0.75),
    ("Alpha0.5", 0.5),
    ("Alpha0.25", 0.25),
    ("MaxVar", 0.0),
]:
    VARIANTS.add(_name, WeightedVariant, alpha=_alpha, beta=1.0 - _alpha)
VARIANTS.add("MaxVarMaxMean", SwitchingVariant)
VARIANTS.add("baseline", BaselineVariant)

#: The seven variants of every scenario, in the study's order.
STUDY_VARIANTS = [
    "MaxMean",
    "Alpha0.75",
    "Alpha0.5",
    "Alpha0.25",
    "MaxVar",
    "MaxVarMaxMean",
    "baseline",
]


def choose_candidate(acqf: AcquisitionFunction, candidates: Tensor, allowed: Tensor) -> int:
    """Index of the allowed candidate maximising ``acqf``; ties go to the lowest index.

    Args:
        acqf: An analytic acquisition function.
        candidates: `c x d` Tensor of all candidates.
        allowed: `c` bool Tensor of the candidates the robot may choose.

    Returns:
        The index into ``candidates`` of the chosen point.
    """
    index = allowed.nonzero().squeeze(-1)
    # optimize_acqf_discrete takes torch.argmax, which returns the first maximum.
    best, _ = optimize_acqf_discrete(acqf, q=1, choices=candidates[index])
    hit = (candidates[index] == best).all(dim=-1)
    return int(index[int(torch.nonzero(hit)[0])])
