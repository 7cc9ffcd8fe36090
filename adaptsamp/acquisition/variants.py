"""The variants of a scenario: named information functions with their run state.

A variant is instantiated once per run (it may remember things, such as
MaxVarMaxMean's switch). Each time a robot asks for a waypoint the engine hands
it a :class:`Decision` (the map as a BoTorch model, the candidates, which of them
the robot may choose, where it is, where the others are heading); the variant
returns a BoTorch acquisition function over the candidates, and the waypoint
is the allowed candidate that maximises it (:func:`choose_candidate`). How a
score becomes a waypoint -- the tie rule, whether the robot's own position is a
candidate -- is the same for every variant: :class:`Selection`, options every
variant takes (the registry sets them), applied in :meth:`Variant.choose`.
"""

from __future__ import annotations

import inspect
import typing
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Annotated, Any, Literal

import torch
from botorch.acquisition import AcquisitionFunction
from botorch.models.model import Model
from torch import Tensor

from adaptsamp.acquisition.interest_trace import InterestTrace
from adaptsamp.acquisition.mean_variance import MaxVarMaxMean, MeanVariance
from adaptsamp.acquisition.path_information import PathAcquisition, PathInformation
from adaptsamp.acquisition.sequential_information import SequentialInformation
from adaptsamp.acquisition.standard import (
    UCB,
    IntegratedVariance,
    MaxValueEntropy,
    PosteriorStdDev,
)
from adaptsamp.options import PositiveMagnitude, Switch, Weight
from adaptsamp.registry import Component, ComponentOf, Registry

#: How the information function's terms are scaled: raw units, or min-max over the candidates.
Scale = Literal["raw", "minmax"]
#: Whose posterior variance a variant reads: of the field ``f``, or of a measurement
#: ``y = f + noise`` (the map's ``posterior(X, observation_noise=True)``).
Variance = Literal["f", "y"]
#: Which of the allowed candidates with the best score is chosen.
Ties = Literal["lowest_index", "nearest"]
#: Scores within this share of the best one's magnitude (at least 1) tie, for ``ties: nearest``.
TIE_TOLERANCE = 1e-9
#: Choices an acquisition is evaluated on at once (BoTorch's ``optimize_acqf_discrete``'s).
DISCRETE_BATCH = 2048


@dataclass(frozen=True)
class Decision:
    """What a variant knows when a robot asks for its next waypoint.

    Args:
        model: The current map as a BoTorch model (raw units).
        candidates: `c x d` Tensor of all candidates.
        allowed: `c` bool Tensor, the candidates this robot may choose (its
            region, minus points other robots are heading to).
        position: `d` Tensor, the robot's position.
        pending: `p x d` Tensor, the targets other robots are heading to.
        robot: The asking robot's index in the team.
        time: Simulated seconds since the start.
        travel: The robot's legs from ``position`` to `n x d` points, by its own
            motion model: their lengths (m) and durations (s), two `n` Tensors.
            None where no motion model is known (a replay of recorded data).
    """

    model: Model
    candidates: Tensor
    allowed: Tensor
    position: Tensor
    pending: Tensor
    robot: int = 0
    time: float = 0.0
    travel: Callable[[Tensor], tuple[Tensor, Tensor]] | None = None


@dataclass(frozen=True)
class Selection:
    """How every variant turns its scores into a waypoint: options all variants take.

    Args:
        ties: Which of several allowed candidates with the best score wins:
            ``lowest_index`` (the plain argmax, the first in candidate order) or
            ``nearest`` (the nearest to the robot; scores within 1e-9 of the
            best's magnitude count as equal; then the lowest index).
        revisit: Whether the robot's own position stays a candidate, so that it
            may measure again where it stands (false: it must move, unless no
            other candidate is allowed).
    """

    ties: Ties = "lowest_index"
    revisit: Switch = True

    def restrict(self, decision: Decision) -> Decision:
        """``decision`` without the robot's own position among the allowed candidates,
        if ``revisit`` is false and another candidate is left."""
        if self.revisit:
            return decision
        here = (decision.candidates == decision.position).all(dim=-1)
        elsewhere = decision.allowed & ~here
        return replace(decision, allowed=elsewhere) if bool(elsewhere.any()) else decision


class Variant(ABC):
    """One variant of a scenario, instantiated per run (it may carry run state).

    A new variant declares its options in ``__init__``'s signature (see
    :mod:`adaptsamp.options`) and implements :meth:`acquisition`; it also takes
    the options of :class:`Selection`, which the registry sets as
    :attr:`selection` and :meth:`choose` applies.
    """

    #: False for the scenario's non-adaptive baseline.
    adaptive: bool = True
    #: The tie rule and whether the own position is a candidate (set by the registry).
    selection: Selection = Selection()

    @abstractmethod
    def acquisition(self, decision: Decision) -> AcquisitionFunction:
        """The information function for this decision, given the current map."""

    def choose(self, decision: Decision) -> int:
        """Index of the candidate to go to next: the allowed argmax of :meth:`acquisition`,
        under the variant's :attr:`selection`."""
        decision = self.selection.restrict(decision)
        acqf = self.acquisition(decision)
        nearest_to = decision.position if self.selection.ties == "nearest" else None
        return choose_candidate(acqf, decision.candidates, decision.allowed, nearest_to)

    def path_information(self, decision: Decision) -> PathInformation:
        """How a planner scores whole paths for this decision.

        The acquisition's own exact path information where it has one
        (:class:`~adaptsamp.acquisition.path_information.PathAcquisition`, such as
        :class:`~adaptsamp.acquisition.interest_trace.InterestTrace`); otherwise the
        acquisition summed along each path, each point scored on the map conditioned
        on the path's earlier points
        (:class:`~adaptsamp.acquisition.sequential_information.SequentialInformation`).
        For a path of one point it is :meth:`acquisition`'s value. Like
        :meth:`acquisition`, it is called once per decision (it may move the
        variant's run state as :meth:`choose` does).
        """
        acqf = self.acquisition(decision)
        if isinstance(acqf, PathAcquisition):
            return acqf.path_information()
        return SequentialInformation(self, decision, acqf)


class WeightedVariant(Variant):
    """``alpha * mean + beta * variance`` with fixed weights (the study's five variants).

    Args:
        alpha: Weight of the posterior mean (exploitation), in [-1e6, 1e6].
        beta: Weight of the posterior variance (exploration), in [-1e6, 1e6].
        scale: ``raw`` (mean in the field's units, variance in units^2, as the
            study applies the formula) or ``minmax`` (each term normalised to
            [0, 1] over the candidates).
        variance: ``f`` (the posterior variance of the field) or ``y`` (of a
            measurement, ``f``'s plus the noise, as the reference code base
            predicts it).
    """

    def __init__(
        self, alpha: Weight, beta: Weight, scale: Scale = "raw", variance: Variance = "f"
    ) -> None:
        self.alpha, self.beta, self.scale, self.variance = alpha, beta, scale, variance

    def acquisition(self, decision: Decision) -> AcquisitionFunction:
        """A :class:`MeanVariance` with this variant's weights."""
        return MeanVariance(
            decision.model,
            self.alpha,
            self.beta,
            scale=self.scale,
            candidates=decision.candidates,
            observation_noise=self.variance == "y",
        )


class SwitchingVariant(Variant):
    """MaxVar until the mean posterior variance over the candidates falls below a
    threshold, then MaxMean for good (the study's MaxVarMaxMean).

    Args:
        threshold: Mean posterior variance (the field's units^2) that ends exploration,
            in (0, 1e12]. The study gives no value; 5 dBm^2 is this project's default.
        scale: ``raw`` or ``minmax``, as in :class:`WeightedVariant`.
        variance: ``f`` or ``y``, as in :class:`WeightedVariant`: the variance
            explored and compared with the threshold.
    """

    def __init__(
        self, threshold: PositiveMagnitude = 5.0, scale: Scale = "raw", variance: Variance = "f"
    ) -> None:
        self.threshold, self.scale, self.variance = threshold, scale, variance
        self.switched = False

    def acquisition(self, decision: Decision) -> AcquisitionFunction:
        """A :class:`MaxVarMaxMean`; records whether it has switched."""
        acqf = MaxVarMaxMean(
            decision.model,
            decision.candidates,
            threshold=self.threshold,
            switched=self.switched,
            scale=self.scale,
            observation_noise=self.variance == "y",
        )
        self.switched = acqf.switched
        return acqf


class BaselineVariant(Variant):
    """The scenario's non-adaptive baseline: the opening behaviour, never the map."""

    adaptive = False

    def acquisition(self, decision: Decision) -> AcquisitionFunction:
        """Never called: a baseline run does not consult an information function."""
        raise TypeError("the baseline variant has no information function")


class AcquisitionVariant(Variant):
    """A variant that builds ``acquisition_class(model, candidates, pending, **options)`` at
    every decision (see :func:`acquisition_variant`).

    Args:
        acquisition_class: A BoTorch acquisition function of that constructor shape.
        options: Its keyword options.
    """

    def __init__(self, acquisition_class: type[AcquisitionFunction], options: dict[str, Any]):
        self.acquisition_class, self.options = acquisition_class, options

    def acquisition(self, decision: Decision) -> AcquisitionFunction:
        """The acquisition on the current map, the other robots' targets as pending points."""
        pending = decision.pending if len(decision.pending) else None
        make: Any = self.acquisition_class
        return make(decision.model, decision.candidates, pending, **self.options)


class AcquisitionVariantFactory:
    """The variant factory of an acquisition class (what :func:`acquisition_variant` makes).

    Its signature is the class's keyword-only parameters (their annotations,
    defaults and docstring), so the registry reads the variant's typed options
    from the class itself. It pickles by reference: as the class (its module
    and name) given to :func:`acquisition_variant` again, so a variant
    registered in a module the pool's workers can import reaches them.

    Args:
        acquisition_class: A BoTorch acquisition function called as
            ``(model, candidates, pending=None, *, **options)``.
    """

    def __init__(self, acquisition_class: type[AcquisitionFunction]) -> None:
        self.acquisition_class = acquisition_class
        init: Any = acquisition_class.__init__
        hints = typing.get_type_hints(init, include_extras=True)
        params = [
            p.replace(annotation=hints.get(p.name, Any))
            for p in inspect.signature(acquisition_class).parameters.values()
            if p.kind is p.KEYWORD_ONLY
        ]
        self.__signature__ = inspect.Signature(params)
        self.__annotations__ = {p.name: p.annotation for p in params}
        self.__doc__ = acquisition_class.__doc__
        # Where the registry says it comes from: the acquisition's own module.
        self.__module__ = acquisition_class.__module__
        self.__qualname__ = self.__name__ = f"{acquisition_class.__name__}Variant"

    def __call__(self, **options: Any) -> Variant:
        return AcquisitionVariant(self.acquisition_class, options)

    def __reduce__(self) -> tuple[Any, tuple[type[AcquisitionFunction]]]:
        return acquisition_variant, (self.acquisition_class,)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, AcquisitionVariantFactory)
            and other.acquisition_class is self.acquisition_class
        )

    def __hash__(self) -> int:
        return hash((AcquisitionVariantFactory, self.acquisition_class))

    def __repr__(self) -> str:
        cls = self.acquisition_class
        return f"acquisition_variant({cls.__module__}.{cls.__qualname__})"


def acquisition_variant(acquisition_class: type[AcquisitionFunction]) -> Callable[..., Variant]:
    """A variant factory for an acquisition class called as
    ``(model, candidates, pending=None, *, **options)``.

    The class's keyword-only parameters become the variant's typed options
    (their annotations, defaults and docstring), so ``adaptsamp list`` and the
    config schema document them from the class itself. The factory pickles as
    the class by reference, so ``VARIANTS.add("Mine", acquisition_variant(Mine))``
    in a module the workers can import runs on the process pool.
    """
    return AcquisitionVariantFactory(acquisition_class)


VARIANTS: Registry[Variant] = Registry("variant", base=Variant, shared=("selection", Selection))
VARIANTS.add("weighted", WeightedVariant)
for _name, _alpha in [
    ("MaxMean", 1.0),
    ("Alpha0.75", 0.75),
    ("Alpha0.5", 0.5),
    ("Alpha0.25", 0.25),
    ("MaxVar", 0.0),
]:
    VARIANTS.add(
        _name,
        WeightedVariant,
        description=f"alpha = {_alpha:g}, beta = {1 - _alpha:g} (the study's)",
        alpha=_alpha,
        beta=1.0 - _alpha,
    )
VARIANTS.add("MaxVarMaxMean", SwitchingVariant)
VARIANTS.add("baseline", BaselineVariant)
VARIANTS.add("UCB", acquisition_variant(UCB), beta=2.0)
VARIANTS.add("PosteriorStdDev", acquisition_variant(PosteriorStdDev))
VARIANTS.add("IntegratedVariance", acquisition_variant(IntegratedVariance))
VARIANTS.add("MaxValueEntropy", acquisition_variant(MaxValueEntropy))
VARIANTS.add("InterestTrace", acquisition_variant(InterestTrace))

#: The type of an option that names a variant (``inner: MaxVar`` or ``{name: UCB, beta: 4}``),
#: validated against :data:`VARIANTS` with its own options (errors at ``inner.beta``).
VariantSpec = Annotated[Component, ComponentOf(VARIANTS)]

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


def choose_candidate(
    acqf: AcquisitionFunction,
    candidates: Tensor,
    allowed: Tensor,
    nearest_to: Tensor | None = None,
) -> int:
    """Index of the allowed candidate maximising ``acqf``.

    Ties go to the lowest index, or, given ``nearest_to``, to the candidate
    nearest to it among those whose score lies within :data:`TIE_TOLERANCE` of
    the best's magnitude (then to the lowest index).

    Args:
        acqf: An analytic acquisition function.
        candidates: `c x d` Tensor of all candidates.
        allowed: `c` bool Tensor of the candidates the robot may choose.
        nearest_to: `d` Tensor, the robot's position, or None.

    Returns:
        The index into ``candidates`` of the chosen point.
    """
    index = allowed.nonzero().squeeze(-1)
    choices = candidates[index]
    if nearest_to is not None:
        with torch.no_grad():
            scores = acqf(choices.unsqueeze(-2))
        best = scores.max()
        tied = scores >= best - TIE_TOLERANCE * max(1.0, float(best.abs()))
        distance = torch.where(tied, (choices - nearest_to).norm(dim=-1), torch.inf)
        return int(index[int(torch.argmin(distance))])  # the first of equal minima
    # BoTorch's optimize_acqf_discrete at q = 1, without its checks and copies: the same
    # batches of at most DISCRETE_BATCH choices, and torch.argmax, the first maximum.
    with torch.no_grad():
        scores = torch.cat([acqf(X) for X in choices.unsqueeze(-2).split(DISCRETE_BATCH)])
    return int(index[int(torch.argmax(scores))])
