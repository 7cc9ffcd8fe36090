"""Information functions I(q) = alpha * mu(q) + beta * sigma^2(q) (docs/method.md §4).

They read the map through one contract, :mod:`adaptsamp.models.marginals`: the
q = 1 posterior mean and variance of any BoTorch ``Model``
(:func:`~adaptsamp.models.marginals.mean_and_variance`). A map's own model
answers it from its fast path; any other model (a plain ``SingleTaskGP``)
through its ``posterior``, with the same numbers.
"""

from __future__ import annotations

import torch
from botorch.acquisition.analytic import AnalyticAcquisitionFunction
from botorch.models.model import Model
from botorch.utils.transforms import t_batch_mode_transform
from torch import Tensor

from adaptsamp.models.marginals import mean_and_variance

SCALES = ("raw", "minmax")


def _unit(values: Tensor, lo: Tensor, hi: Tensor) -> Tensor:
    # A flat term (range 0) carries no information: it contributes 0, not NaN.
    span = hi - lo
    return torch.where(span > 0, (values - lo) / torch.where(span > 0, span, 1.0), 0.0)


class MeanVariance(AnalyticAcquisitionFunction):
    r"""Weighted sum of posterior mean and posterior variance.

    ``I(x) = alpha * mu(x) + beta * sigma^2(x)``. Unlike UCB (``sqrt(beta) *
    sigma``) the variance enters squared, as the study writes it. With
    ``scale="minmax"`` each term is min-max normalised over the candidate set
    given at construction, whose ranges are stored, so the acquisition stays a
    pure function of ``X``. With ``observation_noise`` the variance is that of a
    measurement, ``sigma^2(x)`` plus the map's noise: on the raw scale every
    score rises by ``beta`` times the noise, on the min-max scale nothing changes.

    Args:
        model: A single-output BoTorch model.
        alpha: Weight of the mean (exploitation).
        beta: Weight of the variance (exploration).
        scale: ``"raw"`` (dBm and dBm^2, the study's default) or ``"minmax"``.
        candidates: `c x d` Tensor of the candidate set; required for ``"minmax"``.
        observation_noise: Read the variance of a measurement ``y``, not of ``f``.
    """

    alpha: Tensor
    beta: Tensor
    mean_range: Tensor
    var_range: Tensor

    def __init__(
        self,
        model: Model,
        alpha: float,
        beta: float,
        scale: str = "raw",
        candidates: Tensor | None = None,
        observation_noise: bool = False,
    ) -> None:
        super().__init__(model=model)
        if scale not in SCALES:
            raise ValueError(f"scale must be one of {SCALES}, got {scale!r}")
        self.scale = scale
        self.observation_noise = observation_noise
        self.register_buffer("alpha", torch.as_tensor(alpha, dtype=torch.float64))
        self.register_buffer("beta", torch.as_tensor(beta, dtype=torch.float64))
        if scale == "minmax":
            if candidates is None:
                raise ValueError("scale='minmax' needs the candidate set")
            with torch.no_grad():
                mean, var = mean_and_variance(model, candidates.unsqueeze(-2), observation_noise)
            self.register_buffer("mean_range", torch.stack([mean.min(), mean.max()]))
            self.register_buffer("var_range", torch.stack([var.min(), var.max()]))

    @t_batch_mode_transform(expected_q=1)  # type: ignore[arg-type]
    def forward(self, X: Tensor) -> Tensor:
        """Evaluate on `b x 1 x d` ``X``; returns a `b` Tensor."""
        mean, var = mean_and_variance(self.model, X, self.observation_noise)
        if self.scale == "minmax":
            mean = _unit(mean, self.mean_range[0], self.mean_range[1])
            var = _unit(var, self.var_range[0], self.var_range[1])
        return self.alpha * mean + self.beta * var


class MaxVarMaxMean(MeanVariance):
    """MaxVar until the mean candidate variance falls below a threshold, then MaxMean.

    The switch is decided at construction from the model's posterior over the
    candidates (or forced by ``switched``, the run's memory that it already
    switched: once switched it stays on MaxMean).

    Args:
        model: A single-output BoTorch model.
        candidates: `c x d` Tensor of the candidate set.
        threshold: Mean posterior variance (raw units^2) that ends exploration.
        switched: Whether the run has already switched to MaxMean.
        scale: ``"raw"`` or ``"minmax"``, as in :class:`MeanVariance`.
        observation_noise: Explore, and compare with the threshold, the variance
            of a measurement ``y`` rather than of ``f``.
    """

    def __init__(
        self,
        model: Model,
        candidates: Tensor,
        threshold: float = 5.0,
        switched: bool = False,
        scale: str = "raw",
        observation_noise: bool = False,
    ) -> None:
        if not switched:
            with torch.no_grad():
                _, var = mean_and_variance(model, candidates.unsqueeze(-2), observation_noise)
            switched = bool(var.mean() < threshold)
        self.switched = switched
        alpha, beta = (1.0, 0.0) if switched else (0.0, 1.0)
        super().__init__(model, alpha, beta, scale, candidates, observation_noise)
