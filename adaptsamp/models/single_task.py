"""The map as BoTorch ``SingleTaskGP`` models: the one a BoTorch fit learns, and the fast path's."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from botorch.fit import fit_gpytorch_mll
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
from adaptsamp.models.kernels import KERNELS, SE, MapKernel
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.registry import Component


def fit_reproducibly(mll: Any, draw: int, **options: Any) -> None:
    """``fit_gpytorch_mll(mll, **options)``, its restarts' draws fixed by ``draw``.

    A BoTorch fit that fails or warns starts again from hyperparameters drawn from
    their priors with torch's global random stream, so that a map's fit would
    depend on whatever drew from that stream before it in the process (the runs
    before it on a worker). The fit here draws from a stream seeded with ``draw``
    (a map passes its number of measurements) and leaves the global one as it was.

    Raises:
        ModelFittingError: As ``fit_gpytorch_mll`` does when every attempt fails.
    """
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(draw)
        fit_gpytorch_mll(mll, **options)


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


#: A kernel: built, or as a config names it (``"se"``, ``{"name": "matern", "nu": 1.5}``).
KernelChoice = MapKernel | Component | str | Mapping[str, Any]


def map_kernel(kernel: KernelChoice) -> MapKernel:
    """The :class:`~adaptsamp.models.kernels.MapKernel` ``kernel`` is or names.

    Raises:
        UnknownNameError: If no kernel has that name.
        pydantic.ValidationError: For a bad option of the kernel.
    """
    return kernel if isinstance(kernel, MapKernel) else KERNELS.build(kernel)


#: Prior means: the study's ``f ~ GP(0, k)`` on standardised outcomes (the default,
#: and the fast path's), or SingleTaskGP's learned constant.
MEANS = {"zero": ZeroMean, "constant": ConstantMean}


def build_gp(
    train_X: Tensor,
    train_Y: Tensor,
    bounds: Tensor,
    use_priors: bool = True,
    mean: str = "zero",
    kernel: KernelChoice = "se",
    standardize: bool = True,
) -> SingleTaskGP:
    """A fresh BoTorch ``SingleTaskGP`` of the map, at the cold-start hyperparameters.

    Args:
        train_X: `n x 2` Tensor of sample locations (metres).
        train_Y: `n x 1` Tensor of measurements.
        bounds: `2 x 2` workspace bounds; inputs are normalised by their cube.
        use_priors: Whether to put the hyperpriors on (MAP) or fit by pure MLE.
        mean: ``"zero"`` (the study's, exactly the fast path's model) or ``"constant"``
            (BoTorch's default: a learned constant, a fourth hyperparameter).
        kernel: A :class:`~adaptsamp.models.kernels.MapKernel`, or a name (or
            mapping) of :data:`~adaptsamp.models.kernels.KERNELS` (``"se"``: the study's).
        standardize: Standardise the outcomes (BoTorch's ``Standardize``), or keep
            them in raw units.

    Returns:
        The model, in train mode.
    """
    with validate_input_scaling(standardize):  # raw outcomes are not standardised, by design
        model = SingleTaskGP(
            train_X,
            train_Y,
            likelihood=make_likelihood(use_priors),
            mean_module=MEANS[mean](),
            covar_module=map_kernel(kernel).module(use_priors),
            input_transform=Normalize(d=train_X.shape[-1], bounds=square_bounds(bounds)),
            outcome_transform=Standardize(m=1) if standardize else None,
        )
    # Priors hold float32 buffers by default; in float64 the log prior is exact.
    model.to(torch.float64)
    chosen = map_kernel(kernel)
    set_hyperparameters(model, chosen.initial_hyperparameters(Hyperparameters.initial()), chosen)
    return model


def set_hyperparameters(model: SingleTaskGP, hp: Hyperparameters, kernel: MapKernel = SE) -> None:
    """Load ``hp`` into a model built by :func:`build_gp` with ``kernel``."""
    kernel.load(model.covar_module, hp)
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


def get_hyperparameters(model: SingleTaskGP, kernel: MapKernel = SE) -> Hyperparameters:
    """Read the hyperparameters of a model built by :func:`build_gp` with ``kernel``."""
    return kernel.read(model.covar_module, float(model.likelihood.noise.item()))


class ReplicatedSingleTaskGP(SingleTaskGP):
    """A ``SingleTaskGP`` on the point means of replicated measurements, in raw units.

    Its training data are the distinct points, each point's mean measurement
    and that mean's noise variance ``train_Yvar = s^2 / n_i``, which gives
    the posterior of the GP trained on every measurement. A new observation,
    though, is one measurement: ``observation_noise=True``, ``fantasize`` and
    ``condition_on_observations`` add ``measurement_noise = s^2`` by default,
    where BoTorch would take the mean of the ``s^2 / n_i`` for a fixed-noise
    model. Fantasy and conditioned models are of this class again.

    Args:
        train_X: `m x d` Tensor of distinct points.
        train_Y: `m x 1` Tensor of their mean measurements.
        train_Yvar: `m x 1` Tensor of the noise variance of each mean.
        measurement_noise: Noise variance of one measurement.
        kwargs: Passed on to ``SingleTaskGP``.
    """

    def __init__(
        self,
        train_X: Tensor,
        train_Y: Tensor,
        train_Yvar: Tensor,
        measurement_noise: float,
        **kwargs: Any,
    ) -> None:
        super().__init__(train_X, train_Y, train_Yvar, **kwargs)
        self.measurement_noise = float(measurement_noise)

    def _one_measurement(self, X: Tensor) -> Tensor:
        # `1 x 1` broadcasts against any batch and q.
        return torch.full((1, 1), self.measurement_noise, dtype=X.dtype, device=X.device)

    def posterior(  # type: ignore[override]
        self,
        X: Tensor,
        output_indices: list[int] | None = None,
        observation_noise: bool | Tensor = False,
        posterior_transform: Any = None,
    ) -> Any:
        """BoTorch's posterior; ``observation_noise=True`` adds one measurement's noise."""
        if observation_noise is True:
            observation_noise = self._one_measurement(X)
        return super().posterior(X, output_indices, observation_noise, posterior_transform)

    def fantasize(  # type: ignore[override]
        self, X: Tensor, sampler: Any, observation_noise: Tensor | None = None, **kwargs: Any
    ) -> ReplicatedSingleTaskGP:
        """BoTorch's fantasize; each fantasy is one measurement (noise ``s^2``) by default."""
        if observation_noise is None:
            observation_noise = self._one_measurement(X)
        return super().fantasize(X, sampler, observation_noise=observation_noise, **kwargs)

    def condition_on_observations(  # type: ignore[override]
        self, X: Tensor, Y: Tensor, noise: Tensor | None = None, **kwargs: Any
    ) -> ReplicatedSingleTaskGP:
        """BoTorch's conditioning; each observation is one measurement (``s^2``) by default."""
        if self.prediction_strategy is None:
            # GPyTorch conditions only after a prediction has built its caches.
            self.posterior(X.reshape(-1, X.shape[-1])[:1])
        if noise is None:
            noise = torch.full_like(Y, self.measurement_noise)
        return super().condition_on_observations(X, Y, noise=noise, **kwargs)  # type: ignore[return-value]


def replicated_gp(
    train_X: Tensor,
    train_Y: Tensor,
    counts: Tensor,
    bounds: Tensor,
    hp: Hyperparameters,
    y_mean: float,
    y_std: float,
    kernel: MapKernel = SE,
) -> ReplicatedSingleTaskGP:
    """The :func:`build_gp` model's posterior at fixed hyperparameters, from point means.

    GP units are scaled back by the standardisation (prior mean ``y_mean``,
    variances times ``y_std^2``) and there is no outcome transform, so
    observations and noise are in the field's raw units. The parameters are
    frozen: it is a posterior, not a model to fit (its kernel carries no
    priors, which belong to GP units).

    Args:
        train_X: `m x d` Tensor of distinct points (metres).
        train_Y: `m x 1` Tensor of their mean measurements (raw units).
        counts: `m x 1` Tensor of the measurements at each point.
        bounds: `2 x d` workspace bounds; inputs are normalised by their cube.
        hp: Hyperparameters in GP units.
        y_mean: The standardisation mean (raw units).
        y_std: The standardisation std (raw units).
        kernel: The GP's kernel.

    Returns:
        The model, in eval mode.
    """
    dt = torch.float64
    noise = y_std**2 * hp.noise
    with validate_input_scaling(False):  # raw dBm are not standardised, by design
        model = ReplicatedSingleTaskGP(
            train_X,
            train_Y,
            noise / counts,
            measurement_noise=noise,
            mean_module=ConstantMean(),
            covar_module=kernel.module(use_priors=False),
            input_transform=Normalize(d=train_X.shape[-1], bounds=square_bounds(bounds)),
            outcome_transform=None,
        )
    model.to(dt)
    kernel.load(model.covar_module, kernel.in_outcome_units(hp, y_std**2))
    model.mean_module.constant.data.fill_(y_mean)
    model.requires_grad_(False)
    return model.eval()
