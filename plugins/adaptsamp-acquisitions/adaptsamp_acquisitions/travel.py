"""Travel cost: any variant's information, discounted by what it costs the robot to get there.

The study weighs information against distance by hand, comparing variants'
RMSE with the metres they travelled. :class:`TravelCost` puts the trade into
the choice itself, in the pattern of BoTorch's ``ProximalAcquisitionFunction``
(a wrapper that weights a base acquisition by the proximity of each point)
and its cost-aware utilities (information per unit cost). For a decision,
with ``a(x)`` the inner variant's information function and ``A`` the
candidates the robot may choose:

    u(x) = (a(x) - min_A a) / (max_A a - min_A a)     (clamped at 0; 1 where a is flat on A)
    c(x) = per_metre * length(x) + per_second * duration(x)
    I(x) = u(x) * exp(-c(x))                           (form: exponential)
    I(x) = u(x) / (1 + c(x))                           (form: ratio)

where ``length`` and ``duration`` are those of the robot's leg from where it
stands to ``x`` *by its own motion model* (Manhattan for a robot on a
lattice, an accelerating UAV's flight time): the engine hands them over with
the decision. ``u`` puts every inner variant on one footing, so the options
mean the same whatever it is: with ``exponential``, ``1 / per_metre`` is the
distance over which information loses a factor ``e``; ``ratio`` is the
information per unit of cost. With no cost (both rates 0) the choice is the
inner variant's own.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import torch
from botorch.acquisition import AcquisitionFunction
from botorch.utils.transforms import t_batch_mode_transform
from torch import Tensor

from adaptsamp.acquisition import VARIANTS, Decision, Variant, VariantSpec
from adaptsamp.options import NonNegativeWeight
from adaptsamp.registry import Component

Form = Literal["exponential", "ratio"]
#: The inner variant unless a config names one: pure exploration.
MAX_VAR = Component("MaxVar")
#: Lengths (m) and durations (s) of the legs to `n x d` points: two `n` Tensors.
Travel = Callable[[Tensor], tuple[Tensor, Tensor]]


class TravelDiscounted(AcquisitionFunction):
    """A base acquisition's normalised value, discounted by the travel cost (module docs).

    Args:
        acq_function: The base acquisition (analytic, `b x 1 x d` -> `b`).
        reachable: `k x d` Tensor of the points the robot may choose, over
            which the base values are normalised to [0, 1].
        travel: Lengths and durations of the robot's legs to `n x d` points.
        per_metre: Cost per metre of the leg.
        per_second: Cost per second of the leg.
        form: ``exponential`` or ``ratio``.
    """

    low: Tensor
    span: Tensor

    def __init__(
        self,
        acq_function: AcquisitionFunction,
        reachable: Tensor,
        travel: Travel,
        per_metre: float,
        per_second: float = 0.0,
        form: Form = "exponential",
    ) -> None:
        super().__init__(model=acq_function.model)
        self.acq_func = acq_function
        self.travel, self.form = travel, form
        self.per_metre, self.per_second = float(per_metre), float(per_second)
        with torch.no_grad():
            values = acq_function(reachable.unsqueeze(-2))
        self.register_buffer("low", values.min())
        self.register_buffer("span", values.max() - values.min())

    def cost(self, X: Tensor) -> Tensor:
        """`batch` travel cost of going to `batch x d` points ``X``."""
        points = X.reshape(-1, X.shape[-1])
        lengths, durations = self.travel(points)
        cost = self.per_metre * lengths.to(X)
        if self.per_second > 0:
            cost = cost + self.per_second * durations.to(X)
        return cost.reshape(X.shape[:-1])

    @t_batch_mode_transform(expected_q=1)  # type: ignore[arg-type]
    def forward(self, X: Tensor) -> Tensor:
        """Evaluate on `b x 1 x d` ``X``; returns a `b` Tensor."""
        values = self.acq_func(X)
        if self.span > 0:
            utility = ((values - self.low) / self.span).clamp_min(0.0)
        else:  # nothing to choose between: only the cost decides
            utility = torch.ones_like(values)
        cost = self.cost(X[..., 0, :])
        if self.form == "ratio":
            return utility / (1.0 + cost)
        return utility * torch.exp(-cost)


def straight_lines(position: Tensor) -> Travel:
    """Travel without a motion model: Euclidean lengths, durations unknown (NaN)."""

    def travel(points: Tensor) -> tuple[Tensor, Tensor]:
        lengths = (points - position.to(points)).norm(dim=-1)
        return lengths, torch.full_like(lengths, float("nan"))

    return travel


class TravelCost(Variant):
    """Any variant's information discounted by the robot's travel to each candidate.

    ``I(x) = u(x) exp(-(per_metre length(x) + per_second duration(x)))``, ``u``
    the inner variant's information normalised over the allowed candidates
    (``form: ratio`` divides by ``1 + cost`` instead); see the module docs.

    Args:
        inner: The variant whose information is discounted (a name, or a
            mapping with its name and options).
        per_metre: Cost per metre of the leg to a candidate, in [0, 1e6] (1 / the
            distance over which information loses a factor e).
        per_second: Cost per second of the leg, by the robot's motion model, in [0, 1e6].
        form: ``exponential`` (``u exp(-c)``) or ``ratio`` (``u / (1 + c)``).
    """

    def __init__(
        self,
        inner: VariantSpec = MAX_VAR,
        per_metre: NonNegativeWeight = 0.1,
        per_second: NonNegativeWeight = 0.0,
        form: Form = "exponential",
    ) -> None:
        self.inner = VARIANTS.build(inner)
        if not self.inner.adaptive:
            raise ValueError(f"inner: {inner.name!r} is not adaptive; it has no information")
        self.per_metre, self.per_second, self.form = per_metre, per_second, form

    def acquisition(self, decision: Decision) -> TravelDiscounted:
        """The inner variant's acquisition for this decision, discounted."""
        travel = decision.travel
        if travel is None:
            if self.per_second > 0:
                raise ValueError("per_second needs the robot's motion model, which is unknown here")
            travel = straight_lines(decision.position)
        return TravelDiscounted(
            self.inner.acquisition(decision),
            decision.candidates[decision.allowed],
            travel,
            self.per_metre,
            self.per_second,
            self.form,
        )
