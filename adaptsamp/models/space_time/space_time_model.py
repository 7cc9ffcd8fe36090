"""The map over space and time as a BoTorch ``SingleTaskGP`` on ``(x, y, t)``.

Its kernel is a product of a spatial kernel (the map's, ``model.kernel``) on
``(x, y)`` and a temporal kernel on ``t`` with its own lengthscale, the
timescale ``tau``:

    k((q, t), (q', t')) = sigma_f^2 r_s(|q - q'| / l) r_t(|t - t'| / tau)

so two measurements at one place a timescale apart are correlated by
``r_t(1)`` (``exp(-1/2)`` for the squared exponential): old measurements lose
weight as the field changes. Inputs are the spatial coordinates over the side of
the workspace's normalising cube (as for every map) and the time over a time
unit (the timescale a fit starts from), so the model's temporal lengthscale
starts at 1. The model predicts at one time, :class:`AppendTime`'s: a point
``(x, y)`` asked of it (by an acquisition function, or the map's prediction on
the candidates) is ``(x, y, now)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from botorch.models import SingleTaskGP
from botorch.models.transforms.input import ChainedInputTransform, InputTransform, Normalize
from botorch.models.transforms.outcome import Standardize
from gpytorch.constraints import GreaterThan
from gpytorch.kernels import Kernel, ScaleKernel
from gpytorch.means import ZeroMean
from gpytorch.priors import LogNormalPrior
from torch import Tensor

from adaptsamp.models import priors as P
from adaptsamp.models.kernels import MapKernel
from adaptsamp.models.kernels.map_kernel import lengthscale_options, scaled
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.single_task import make_likelihood, square_bounds

#: The log-scale of the temporal lengthscale's LogNormal prior (with the priors on),
#: centred on the timescale a fit starts from: a factor ``e^0.5`` (1.65) either way is one sd.
TIMESCALE_PRIOR_SCALE = 0.5
#: The smallest temporal lengthscale, in units of the starting timescale.
MIN_TIMESCALE = P.MIN_LENGTHSCALE


class AppendTime(InputTransform, torch.nn.Module):
    """Makes a point of space ``(x, y)`` the point ``(x, y, now)`` of space and time.

    A point that has its time already (the model's training inputs) passes as
    it is, so the model is asked about space alone and answers at ``now``.

    Args:
        space_dim: ``d``, the spatial dimension.
        now: The time the model predicts at, seconds.
    """

    now: Tensor

    def __init__(self, space_dim: int, now: float) -> None:
        super().__init__()
        self.space_dim = int(space_dim)
        self.transform_on_train = True
        self.transform_on_eval = True
        self.transform_on_fantasize = True
        self.register_buffer("now", torch.tensor(float(now), dtype=torch.float64))

    def transform(self, X: Tensor) -> Tensor:
        """`batch x n x d` points of space -> `batch x n x (d + 1)`; `... x (d + 1)` as is."""
        if X.shape[-1] == self.space_dim + 1:
            return X
        if X.shape[-1] != self.space_dim:
            raise ValueError(
                f"points must have {self.space_dim} coordinates (or {self.space_dim + 1} "
                f"with their time), got {X.shape[-1]}"
            )
        stamp = self.now.to(X).expand(*X.shape[:-1], 1)
        return torch.cat([X, stamp], dim=-1)


class SpaceTimeGP(SingleTaskGP):
    """A ``SingleTaskGP`` on ``(x, y, t)`` whose input transform starts with
    :class:`AppendTime` (``input_transform["stamp"]``): points of space are taken at its
    time, in a posterior as in conditioning on new observations (a fantasy's)."""

    def condition_on_observations(
        self, X: Tensor, Y: Tensor, noise: Tensor | None = None, **kwargs: Any
    ) -> Any:
        """BoTorch's, with points of space stamped with the model's time first (BoTorch keeps
        the untransformed points beside its training inputs, which have their time)."""
        stamp: Any = self.input_transform["stamp"]  # type: ignore[index]
        if noise is not None:
            kwargs["noise"] = noise
        return super().condition_on_observations(stamp.transform(X), Y, **kwargs)


@dataclass(frozen=True)
class SpaceTimeHyperparameters:
    """The map's hyperparameters and its timescale, in the model's units.

    Args:
        space: Lengthscale (over the normalising cube's side), signal and noise
            variances (standardised outcomes), as :class:`Hyperparameters`.
        timescale: The temporal lengthscale over the time unit.
    """

    space: Hyperparameters
    timescale: float

    @classmethod
    def initial(cls) -> SpaceTimeHyperparameters:
        """Where a cold fit starts: a fresh BoTorch model's values, timescale 1 time unit."""
        return cls(Hyperparameters.initial(), 1.0)


def space_time_kernel(
    spatial: MapKernel, temporal: MapKernel, space_dim: int, use_priors: bool
) -> ScaleKernel:
    """``ScaleKernel(spatial on (x, y) * temporal on t)`` with the map's hyperpriors.

    Args:
        spatial: The map's kernel, on the first ``space_dim`` inputs.
        temporal: The temporal kernel's family, on the last input.
        space_dim: ``d``.
        use_priors: Put the hyperpriors on (the map's on space and the signal, a
            LogNormal on the timescale around its start).
    """
    space: Kernel = spatial.base_module(
        active_dims=tuple(range(space_dim)), **lengthscale_options(use_priors)
    )
    prior = LogNormalPrior(0.0, TIMESCALE_PRIOR_SCALE) if use_priors else None
    time: Kernel = temporal.base_module(
        active_dims=(space_dim,),
        lengthscale_prior=prior,
        lengthscale_constraint=GreaterThan(MIN_TIMESCALE, transform=None),
    )
    return scaled(space * time, use_priors)


def build_space_time_gp(
    train_X: Tensor,
    train_Y: Tensor,
    bounds: Tensor,
    time_unit: float,
    now: float,
    kernel: ScaleKernel,
    use_priors: bool,
) -> SpaceTimeGP:
    """A ``SingleTaskGP`` on `n x (d + 1)` points ``(x, y, t)`` that predicts at ``now``.

    Outcomes are standardised (BoTorch's ``Standardize``) with a zero prior mean,
    as the map's default; space is normalised by the workspace's cube, time by
    ``time_unit``.

    Args:
        train_X: `n x (d + 1)` Tensor of measurements' locations (m) and times (s).
        train_Y: `n x 1` Tensor of the measurements.
        bounds: `2 x d` workspace bounds.
        time_unit: Seconds per unit of the model's time.
        now: The time the model predicts at, seconds.
        kernel: From :func:`space_time_kernel` (the model takes it over).
        use_priors: The noise's hyperprior on (MAP) or off.

    Returns:
        The model, in train mode, at :meth:`SpaceTimeHyperparameters.initial`.
    """
    d = int(bounds.shape[-1])
    cube = square_bounds(bounds.to(torch.float64))
    time_axis = torch.tensor([[0.0], [float(time_unit)]], dtype=torch.float64)
    space_time_bounds = torch.cat([cube, time_axis], dim=-1)
    transform = ChainedInputTransform(
        stamp=AppendTime(d, now), normalize=Normalize(d=d + 1, bounds=space_time_bounds)
    )
    model = SpaceTimeGP(
        train_X,
        train_Y,
        likelihood=make_likelihood(use_priors),
        mean_module=ZeroMean(),
        covar_module=kernel,
        input_transform=transform,
        outcome_transform=Standardize(m=1),
    )
    model.to(torch.float64)
    set_space_time_hyperparameters(model, SpaceTimeHyperparameters.initial())
    return model


def _factors(model: SingleTaskGP) -> tuple[Any, Any]:
    """The spatial and the temporal factor of a model's product kernel."""
    space, time = model.covar_module.base_kernel.kernels
    return space, time


def set_space_time_hyperparameters(model: SingleTaskGP, hp: SpaceTimeHyperparameters) -> None:
    """Load ``hp`` into a model built by :func:`build_space_time_gp`."""
    space, time = _factors(model)
    space.lengthscale = torch.tensor(hp.space.lengthscale, dtype=torch.float64)
    time.lengthscale = torch.tensor(hp.timescale, dtype=torch.float64)
    model.covar_module.outputscale = torch.tensor(hp.space.outputscale, dtype=torch.float64)
    model.likelihood.noise = torch.tensor(hp.space.noise, dtype=torch.float64)


def get_space_time_hyperparameters(model: SingleTaskGP) -> SpaceTimeHyperparameters:
    """Read the hyperparameters of a model built by :func:`build_space_time_gp`."""
    space, time = _factors(model)
    return SpaceTimeHyperparameters(
        Hyperparameters(
            lengthscale=float(space.lengthscale.item()),
            outputscale=float(model.covar_module.outputscale.item()),
            noise=float(model.likelihood.noise.item()),
        ),
        float(time.lengthscale.item()),
    )


def freeze_timescale(model: SingleTaskGP) -> None:
    """Keep the model's timescale out of its fits."""
    _, time = _factors(model)
    time.raw_lengthscale.requires_grad_(False)
