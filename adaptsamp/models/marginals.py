"""The contract between the acquisitions and the map's model: posterior means and variances.

An analytic acquisition (MaxVar, MaxMean, the weighted mean-variance family) asks
the map's model one question at every sample: the posterior mean and variance at
`b x 1 x d` points (q = 1). :class:`Marginals` declares that question, and
:func:`mean_and_variance` asks it of any BoTorch ``Model``:

- a map's own model (:class:`~adaptsamp.models.map_model.MapModel`: the fast path's
  :class:`~adaptsamp.models.ReplicatedGP`, the sparse backend's
  :class:`~adaptsamp.models.SparseGP`) declares it itself, as the abstract
  :meth:`MapModel.marginal <adaptsamp.models.map_model.MapModel.marginal>`, and
  answers from its cached factor (or its candidates' posterior) without building
  a ``posterior``'s distribution objects;
- any other BoTorch model (a plain ``SingleTaskGP``, the ``botorch`` backend's, a
  plugin's) is adapted by :class:`PosteriorMarginals`, which reads its
  ``posterior``.

Both give the numbers of ``model.posterior(X, observation_noise=...)``: its mean
and its variance, floored where GPyTorch floors a posterior's variance. Tests hold
the two paths to each other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import gpytorch
from botorch.models.model import Model
from torch import Tensor

from adaptsamp.models.map_model import MapModel


class Marginals(Protocol):
    """What an analytic acquisition asks of a model: the q = 1 posterior."""

    def marginal(
        self, X: Tensor, observation_noise: bool | Tensor = False
    ) -> tuple[Tensor, Tensor]:
        """Mean and variance of ``f`` (or, with ``observation_noise``, of a measurement).

        Args:
            X: `batch_shape x 1 x d` points.
            observation_noise: False (latent ``f``), True (plus the model's noise)
                or a `batch_shape x 1 x 1` Tensor of noise variances to add.

        Returns:
            `batch_shape x 1` mean and `batch_shape x 1` variance.
        """
        ...


@dataclass(frozen=True)
class PosteriorMarginals:
    """Any BoTorch model's q = 1 posterior as :class:`Marginals`, read from ``posterior``.

    Args:
        model: A single-output BoTorch model.
    """

    model: Model

    def marginal(
        self, X: Tensor, observation_noise: bool | Tensor = False
    ) -> tuple[Tensor, Tensor]:
        """The mean and variance of ``model.posterior(X, observation_noise=...)``."""
        posterior = self.model.posterior(X, observation_noise=observation_noise)
        mean, variance = posterior.mean, posterior.variance  # type: ignore[attr-defined]
        return mean.squeeze(-1), variance.squeeze(-1)


def marginals(model: Model) -> Marginals:
    """``model`` itself if it declares :class:`Marginals` (a map's model), else its adapter."""
    return model if isinstance(model, MapModel) else PosteriorMarginals(model)


def mean_and_variance(
    model: Model, X: Tensor, observation_noise: bool | Tensor = False
) -> tuple[Tensor, Tensor]:
    """`b` posterior means and `b` variances at `b x 1 x d` points ``X``, of any model.

    Args:
        model: A single-output BoTorch model.
        X: `b x 1 x d` points.
        observation_noise: As in :meth:`Marginals.marginal`.
    """
    if isinstance(model, MapModel):
        mean, variance = model.marginal(X, observation_noise)
        # What a GPyTorch posterior's variance does to values below its floor.
        floor = gpytorch.settings.min_variance.value(variance.dtype)
        if bool(variance.lt(floor).any()):
            variance = variance.clamp_min(floor)
    else:
        mean, variance = PosteriorMarginals(model).marginal(X, observation_noise)
    return mean.squeeze(-1), variance.squeeze(-1)
