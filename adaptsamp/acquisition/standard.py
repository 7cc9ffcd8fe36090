"""The field's standard acquisition functions beside alpha/beta, BoTorch's own, over the candidates.

Each is the BoTorch class itself, with one constructor shape the variants
call: ``(model, candidates, pending=None, **options)``, `c x d` candidates,
`n' x d` pending points (targets other robots are heading to, not yet
measured) and the function's own typed options. They run unchanged on any
backend's BoTorch model.

- :class:`UCB`: ``mu + sqrt(beta) * sigma`` (the study's alpha/beta weights
  ``sigma^2`` instead).
- :class:`PosteriorStdDev`: ``sigma``, pure exploration.
- :class:`IntegratedVariance`: minus the posterior variance averaged over
  the candidates once ``x`` is measured: global, non-myopic exploration.
- :class:`MaxValueEntropy`: information about the field's maximum over the
  candidates, for source seeking.

Pending points enter :class:`IntegratedVariance` and :class:`MaxValueEntropy`
through BoTorch's ``X_pending`` (fantasies). The analytic two have none in
BoTorch; they see the model conditioned on the pending points at their
posterior mean (the "kriging believer"), which leaves the mean as it is and
gives the variance exactly as it will be once those points are measured.
"""

from __future__ import annotations

from typing import Annotated

import torch
from botorch.acquisition.active_learning import qNegIntegratedPosteriorVariance
from botorch.acquisition.analytic import PosteriorStandardDeviation, UpperConfidenceBound
from botorch.acquisition.max_value_entropy_search import qMaxValueEntropy
from botorch.models.model import Model
from botorch.sampling.normal import SobolQMCNormalSampler
from pydantic import Field, Strict
from torch import Tensor

from adaptsamp.options import PositiveWeight, Seed, Switch

#: The most Monte-Carlo draws of one kind max-value entropy makes: its cost per sample is
#: the product of its draws over every candidate, so each is bounded where one sample
#: still takes seconds (its defaults draw 10 maxima, 128 measurements, 16 fantasies).
MAX_DRAWS = 1024
#: A count of Monte-Carlo draws, in [1, MAX_DRAWS].
Draws = Annotated[int, Strict(), Field(gt=0, le=MAX_DRAWS)]
#: The most fantasies of the pending points (each is a copy of the model).
MAX_FANTASIES = 64
Fantasies = Annotated[int, Strict(), Field(gt=0, le=MAX_FANTASIES)]


def condition_on_pending(model: Model, pending: Tensor | None) -> Model:
    """``model`` after observing ``pending`` at its posterior mean (kriging believer).

    Args:
        model: A single-output BoTorch model that supports ``condition_on_observations``.
        pending: `n' x d` Tensor of points to be measured, or None.

    Returns:
        ``model`` itself without pending points; otherwise the conditioned model,
        whose mean is ``model``'s and whose variance counts one measurement
        (with the model's noise) at each pending point.
    """
    if pending is None or pending.shape[-2] == 0:
        return model
    with torch.no_grad():
        believed = model.posterior(pending).mean  # type: ignore[attr-defined]
    return model.condition_on_observations(pending, believed)


class UCB(UpperConfidenceBound):
    """Upper confidence bound ``mu(x) + sqrt(beta) * sigma(x)`` (BoTorch's, analytic).

    Args:
        model: A single-output BoTorch model.
        candidates: `c x d` Tensor of the candidate set (not needed by UCB).
        pending: `n' x d` Tensor of pending points, or None.
        beta: Weight of exploration, in (0, 1e6]; its square root multiplies ``sigma``
            (the ``UCB`` variant's default is 2).
    """

    def __init__(
        self,
        model: Model,
        candidates: Tensor,
        pending: Tensor | None = None,
        *,
        beta: PositiveWeight,
    ) -> None:
        super().__init__(condition_on_pending(model, pending), beta=beta)


class PosteriorStdDev(PosteriorStandardDeviation):
    """Posterior standard deviation ``sigma(x)`` (BoTorch's, analytic): pure exploration.

    Args:
        model: A single-output BoTorch model.
        candidates: `c x d` Tensor of the candidate set (not needed here).
        pending: `n' x d` Tensor of pending points, or None.
    """

    def __init__(self, model: Model, candidates: Tensor, pending: Tensor | None = None) -> None:
        super().__init__(condition_on_pending(model, pending))


class IntegratedVariance(qNegIntegratedPosteriorVariance):
    """Minus the mean posterior variance over the candidates after measuring ``x`` (qNIPV).

    The candidates are the integration points (``mc_points``), so the value
    is minus the map's mean variance -- the study's variance metric -- as it
    would be after one more measurement at ``x`` (and at the pending points).

    Args:
        model: A single-output BoTorch model that supports ``fantasize``.
        candidates: `c x d` Tensor of the candidate set.
        pending: `n' x d` Tensor of pending points, or None.
    """

    def __init__(self, model: Model, candidates: Tensor, pending: Tensor | None = None) -> None:
        # A GP's variance after conditioning does not depend on the fantasised
        # values; one fixed-seed sample keeps the global RNG untouched.
        sampler = SobolQMCNormalSampler(sample_shape=torch.Size([1]), seed=0)
        super().__init__(model, mc_points=candidates, sampler=sampler, X_pending=pending)


class MaxValueEntropy(qMaxValueEntropy):
    """Max-value entropy search over the candidates (BoTorch's qMaxValueEntropy).

    The field's maximum is sampled over the candidate set alone (BoTorch
    would append the model's training inputs, which differ between backends:
    normalised, replicated or not). Every random draw -- max values, ``y``
    samples, fantasies of pending points -- comes from ``seed``, so a run is
    reproducible and the global RNG is untouched.

    Args:
        model: A single-output BoTorch model (``fantasize`` for pending points).
        candidates: `c x d` Tensor of the candidate set.
        pending: `n' x d` Tensor of pending points, or None.
        num_mv_samples: Samples of the maximum (at most :data:`MAX_DRAWS`).
        num_y_samples: Samples of the measurement at ``x`` (at most :data:`MAX_DRAWS`).
        num_fantasies: Fantasies of the pending points' measurements (at most
            :data:`MAX_FANTASIES`).
        use_gumbel: Gumbel approximation of the maximum's distribution
            (otherwise joint posterior samples over the candidates).
        seed: Seed of every random draw.
    """

    def __init__(
        self,
        model: Model,
        candidates: Tensor,
        pending: Tensor | None = None,
        *,
        num_mv_samples: Draws = 10,
        num_y_samples: Draws = 128,
        num_fantasies: Fantasies = 16,
        use_gumbel: Switch = True,
        seed: Seed = 0,
    ) -> None:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            super().__init__(
                model,
                candidates,
                num_fantasies=num_fantasies,
                num_mv_samples=num_mv_samples,
                num_y_samples=num_y_samples,
                use_gumbel=use_gumbel,
                X_pending=pending,
                train_inputs=candidates[:0],
            )
