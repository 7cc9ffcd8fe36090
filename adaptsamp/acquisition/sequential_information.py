"""A variant's acquisition summed along a path, each point scored after the earlier ones.

The default :class:`~adaptsamp.acquisition.path_information.PathInformation` of
every variant (:meth:`adaptsamp.acquisition.Variant.path_information`): the
first point of a path is scored by the variant's acquisition on the current
map; the `j`-th on the map conditioned on the path's first `j - 1` points, each
observed at the posterior mean there (BoTorch's ``condition_on_observations``,
the "kriging believer" with one fantasy where ``qMultiStepLookahead`` would draw
several). For an acquisition of the posterior variance this is exact: a GP's
variance at fixed hyperparameters does not depend on the measured values. The
`b` paths are conditioned in one batch (the conditioned model has batch shape
`b`). For a path of one point it is the acquisition's value, so a planner that
scores one waypoint chooses what the variant's :meth:`~adaptsamp.acquisition.Variant.choose`
chooses.

It needs a map whose model conditions on observations (the ``fast`` and
``botorch`` backends); the sparse backend's model does not, and a variant that
plans over paths on it raises ``NotImplementedError``.
"""

from __future__ import annotations

import copy
from dataclasses import replace
from typing import TYPE_CHECKING

import torch
from botorch.acquisition import AcquisitionFunction
from torch import Tensor

from adaptsamp.acquisition.path_information import PathInformation
from adaptsamp.acquisition.standard import condition_on_pending

if TYPE_CHECKING:
    from adaptsamp.acquisition.variants import Decision, Variant


class SequentialInformation(PathInformation):
    """A variant's acquisition summed over a path's points, each on the map conditioned on
    the points before it.

    Args:
        variant: The variant (its run state is not changed by the fantasised maps).
        decision: The decision the paths are planned for.
        first: The variant's acquisition on the current map (built once per decision).
    """

    def __init__(self, variant: Variant, decision: Decision, first: AcquisitionFunction) -> None:
        self.variant = variant
        self.decision = decision
        self.first = first
        self._believed = condition_on_pending(decision.model, decision.pending)
        self.batched = True

    def __call__(self, points: Tensor) -> Tensor:
        """`b` Tensor: the sum of each path's per-point acquisition values."""
        b = points.shape[0]
        with torch.no_grad():
            first = self.first(points[:, :1]).reshape(b)
            if self.batched:
                try:
                    return first + self._after_first(points, batched=True)
                except (RuntimeError, ValueError, IndexError):
                    # An acquisition that reads the map over all candidates at once (its
                    # min-max scale, a switch on the mean variance) takes one map at a
                    # time: the paths are conditioned one by one from now on.
                    self.batched = False
            rest = torch.cat(
                [self._after_first(path.unsqueeze(0), batched=False) for path in points]
            )
            return first + rest

    def _after_first(self, points: Tensor, batched: bool) -> Tensor:
        """`b`: the values of each path's points after its first, on a batch of `b` maps
        (``batched``) or, for one path, on maps of no batch shape."""
        b, m, _ = points.shape
        total = torch.zeros(b, dtype=points.dtype)
        model = self._believed
        for j in range(1, m):
            seen = points[:, j - 1 : j] if batched else points[0, j - 1 : j]
            believed = model.posterior(seen).mean  # type: ignore[attr-defined]
            model = model.condition_on_observations(seen, believed)
            fantasy = replace(self.decision, model=model, pending=self.decision.pending[:0])
            # A copy, so a fantasised map does not move the variant's run state.
            acqf = copy.copy(self.variant).acquisition(fantasy)
            total = total + acqf(points[:, j : j + 1]).reshape(b)
        return total
