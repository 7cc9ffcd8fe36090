"""The map as BoTorch ``SingleTaskGP`` models: the one a BoTorch fit learns, and the fast path's."""

from __future__ import annotations

import torch
from botorch.models import SingleTaskGP
from botorch.models.transforms.input import Normalize
from botorch.models.transforms.outcome import Standardize
from botorch.settings import validate_input_scaling
from gpytorch.constraints import GreaterThan
from gpytorch.likelihoods import GaussianLikelihood
from gpytorch.means import ConstantMean, Mean, ZeroMean
from gpytorch.priors import LogNormalPrior
from torch import Tensor

from adaptsamp.models import priors as P
from adaptsamp.models.kernel import KERNELS, se_kernel
from adaptsamp.models.priors import Hyperparameters


def square_bounds(bounds: Tensor) -> Tensor:
    """`2 x d` bounds of the smallest cube holding the workspace, same lower corner.

    Normalising by the cube, not the rectangle, keeps the kernel isotropic in
    metres, as the study's kernel is (``|q - q'|``); a per-axis normalisation
    would make one lengthscale mean 9 m along x and 14 m along y.
    """
    extent = (bounds[1] - bounds[0]).max()
    return torch.stack([bounds[0], bounds[0] + extent])


def normalising_cube(bounds: Tensor) -> tuple[Tensor, float]:
    """Lower corner (`d` Tensor) and side of :func:`square_bounds`.

    Inputs map to the unit cube as ``(x - lower) / side``.
    """
    cube = square_bounds(bounds)
    return cube[0], float(cube[1, 0] - cube[0, 0])


def make_likelihood(use_priors: bool = True) -> GaussianLikelihood:
    """Gaussian likelihood with BoTorch's LogNormal(-4, 1) noise prior."""
    prior = LogNormalPrior(P.NOISE_LOC, P.NOISE_SCALE) if use_priors else None
    return GaussianLikelihood(
        noise_prior=prior, noise_constraint=GreaterThan(P.MIN_NOISE, transform=None)
    )


#: Prior means: the study's ``f ~ GP(0, k)`` on standardised outcomes (the default,
#: and the fast path's), or SingleTaskGP's learned constant.
MEANS = {"zero": ZeroMean, "constant": ConstantMean}


def build_gp(
    train_X: Tensor,
    train_Y: Tensor,
    bounds: Tensor,
    use_priors: bool = True,
    mean: str = "zero",
    kernel: str = "se",
) -> SingleTaskGP:
    """A fresh BoTorch ``SingleTaskGP`` of the map, at the cold-start hyperparameters.

    Args:
        train_X: `n x 2` Tensor of sample locations (metres).
        train_Y: `n x 1` Tensor of measurements.
        bounds: `2 x 2` workspace bounds; inputs are normalised by their cube.
        use_priors: Whether to put the hyperpriors on (MAP) or fit by pure MLE.
        mean: ``"zero"`` (the study's, exactly the fast path's model) or ``"constant"``
            (BoTorch's default: a learned constant, a fourth hyperparameter).
        kernel: A name of :data:`~adaptsamp.models.kernel.KERNELS` (``"se"``:
            the fast path's kernel).

    Returns:
        The model, in train mode.
    """
    model = SingleTaskGP(
        train_X,
        train_Y,
        likelihood=make_likelihood(use_priors),
        mean_module=MEANS[mean](),
        covar_module=KERNELS.build(kernel, use_priors=use_priors),
        input_transform=Normalize(d=train_X.shape[-1], bounds=square_bounds(bounds)),
        outcome_transform=Standardize(m=1),
    )
    # Priors hold float32 buffers by default; in float64 the log prior is exact.
    model.to(torch.float64)
    set_hyperparameters(model, Hyperparameters.initial())
    return model


def set_hyperparameters(model: SingleTaskGP, hp: Hyperparameters) -> None:
    """Load ``hp`` into a model built by :func:`build_gp`."""
    model.covar_module.base_kernel.lengthscale = torch.tensor(hp.lengthscale, dtype=torch.float64)
    model.covar_module.outputscale = torch.tensor(hp.outputscale, dtype=torch.float64)
    model.likelihood.noise = torch.tensor(hp.noise, dtype=torch.float64)


def mean_constant(model: SingleTaskGP) -> float:
    """The prior mean's constant in standardised units (0 for a zero mean)."""
    mean: Mean = model.mean_module
    return float(mean.constant.detach()) if isinstance(mean, ConstantMean) else 0.0


def set_mean_constant(model: SingleTaskGP, value: float) -> None:
    """Set a constant prior mean (standardised units); a zero mean must get 0."""
    if isinstance(model.mean_module, ConstantMean):
        model.mean_module.constant.data.fill_(value)
    elif value != 0.0:
        raise ValueError("a zero-mean model has no constant to set")


def get_hyperparameters(model: SingleTaskGP) -> Hyperparameters:
    """Read the hyperparameters of a model built by :func:`build_gp`."""
    return Hyperparameters(
        lengthscale=float(model.covar_module.base_kernel.lengthscale.item()),
        outputscale=float(model.covar_module.outputscale.item()),
        noise=float(model.likelihood.noise.item()),
    )


def fixed_noise_gp(
    train_X: Tensor,
    train_Y: Tensor,
    train_Yvar: Tensor,
    bounds: Tensor,
    hp: Hyperparameters,
    y_mean: float,
    y_std: float,
) -> SingleTaskGP:
    """A ``SingleTaskGP`` with known noise per point, at fixed hyperparameters, in raw units.

    Fed the distinct points of replicated data with their mean measurements
    and ``train_Yvar = s^2 / n_i``, it is the posterior of the
    :func:`build_gp` model trained on every measurement: GP units scaled back
    by the standardisation (prior mean ``y_mean``, variances times
    ``y_std^2``), no outcome transform, so new observations and noise are in
    the field's raw units. Its parameters are frozen: it is a posterior, not a
    model to fit (its kernel carries no priors, which belong to GP units).

    Args:
        train_X: `m x d` Tensor of distinct points (metres).
        train_Y: `m x 1` Tensor of their mean measurements (raw units).
        train_Yvar: `m x 1` Tensor of the noise variance of each mean (raw units^2).
        bounds: `2 x d` workspace bounds; inputs are normalised by their cube.
        hp: Hyperparameters in GP units.
        y_mean: The standardisation mean (raw units).
        y_std: The standardisation std (raw units).

    Returns:
        The model, in eval mode.
    """
    with validate_input_scaling(False):  # raw dBm are not standardised, by design
        model = SingleTaskGP(
            train_X,
            train_Y,
            train_Yvar,
            mean_module=ConstantMean(),
            covar_module=se_kernel(use_priors=False),
            input_transform=Normalize(d=train_X.shape[-1], bounds=square_bounds(bounds)),
            outcome_transform=None,
        )
    model.to(torch.float64)
    dt = torch.float64
    model.covar_module.base_kernel.lengthscale = torch.tensor(hp.lengthscale, dtype=dt)
    model.covar_module.outputscale = torch.tensor(hp.outputscale * y_std**2, dtype=dt)
    model.mean_module.constant.data.fill_(y_mean)
    model.requires_grad_(False)
    return model.eval()
