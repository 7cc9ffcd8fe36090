"""Batch UCB for teams: a robot's target chosen jointly with the ones the others are heading to.

Robots of a team ask for targets one at a time, while the others are still on
their way. Scored alone (UCB), the best candidate is often right next to a
point another robot is about to measure: the team crowds one region. BoTorch's
``qUpperConfidenceBound`` scores a *batch*: the candidate ``x`` together with
the pending targets ``P`` (``X_pending``),

    qUCB(x) = E[ max over {x} + P of (mu + sqrt(beta pi / 2) |f - mu|) ],  f ~ posterior,

a Monte-Carlo mean over joint posterior samples. A candidate strongly
correlated with a pending target adds little to the batch's maximum, so the
robot goes where the map is uncertain *and* no one is going already. With
no pending targets (a single robot) it is UCB, ``mu + sqrt(beta) sigma``, up
to the samples' error. The samples are quasi-random (Sobol) from ``seed``,
so a run stays reproducible.
"""

from __future__ import annotations

import torch
from botorch.acquisition.monte_carlo import qUpperConfidenceBound
from botorch.sampling.normal import SobolQMCNormalSampler

from adaptsamp.acquisition import Decision, Variant
from adaptsamp.options import Count, PositiveWeight, Seed


class BatchUCB(Variant):
    """BoTorch's qUCB of the candidate with the other robots' pending targets.

    Args:
        beta: Exploration weight, as in UCB (``sqrt(beta)`` multiplies sigma), in (0, 1e6].
        samples: Quasi-Monte-Carlo samples of the joint posterior.
        seed: Seed of the samples.
    """

    def __init__(self, beta: PositiveWeight = 2.0, samples: Count = 256, seed: Seed = 0) -> None:
        self.beta, self.samples, self.seed = beta, samples, seed

    def acquisition(self, decision: Decision) -> qUpperConfidenceBound:
        """qUCB with ``X_pending`` the targets the other robots are heading to."""
        sampler = SobolQMCNormalSampler(sample_shape=torch.Size([self.samples]), seed=self.seed)
        pending = decision.pending if decision.pending.shape[0] else None
        return qUpperConfidenceBound(
            decision.model, beta=self.beta, sampler=sampler, X_pending=pending
        )
