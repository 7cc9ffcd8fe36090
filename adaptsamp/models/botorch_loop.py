"""The plain BoTorch refit loop behind the engine's FieldMap interface: backend ``botorch``.

It keeps every raw measurement and refits a whole ``SingleTaskGP`` after every
sample, as a researcher would write it without the fast path: the reference the
fast path is checked and timed against, and the backend for kernels the fast path
lacks. :class:`LoopMap` is what any such loop shares (``benchmarks/sklearn_map.py``
builds scikit-learn's on it). Passed as ``map_factory`` to
:func:`adaptsamp.study.execute`, a loop shares the field, candidates, cost model and
seeds of a run with the engine by construction.
"""

from __future__ import annotations

import warnings

import torch
from botorch.exceptions.errors import ModelFittingError
from botorch.models import SingleTaskGP
from gpytorch.mlls import ExactMarginalLogLikelihood
from linear_operator.utils.errors import NanError, NotPSDError
from torch import Tensor

from adaptsamp.models.interface import FieldMap, MapPrediction, ModelSettings, check_measurement
from adaptsamp.models.kernels import KERNELS, MapKernel
from adaptsamp.models.map_choices import HyperparameterChoice, MapChoices, MeanChoice, Start, Units
from adaptsamp.models.means import FieldMean
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.single_task import (
    fit_reproducibly,
    get_hyperparameters,
    mean_constant,
    normalising_cube,
    set_hyperparameters,
    set_mean_constant,
)
from adaptsamp.workspace import DTYPE


class RawSamples:
    """Every measurement as taken, in order (no replicate compression)."""

    def __init__(self, d: int) -> None:
        self.X: list[Tensor] = []
        self.y: list[float] = []
        self.d = d

    def __len__(self) -> int:
        return len(self.y)

    def add(self, x: Tensor, y: float) -> None:
        self.X.append(x.detach().to(DTYPE).reshape(self.d))
        self.y.append(float(y))

    def tensors(self) -> tuple[Tensor, Tensor]:
        """`n x d` locations and `n x 1` measurements."""
        return torch.stack(self.X), torch.tensor(self.y, dtype=DTYPE).unsqueeze(-1)


class LoopMap(FieldMap):
    """What both reference loops share: every raw measurement and the workspace cube.

    Args:
        bounds: `2 x d` Tensor of workspace bounds.
        candidates: `c x d` Tensor of candidate points.
        settings: What every backend shares (priors, refit schedule).
    """

    def __init__(self, bounds: Tensor, candidates: Tensor, settings: ModelSettings) -> None:
        self.bounds = bounds.to(DTYPE)
        self.lower, self.extent = normalising_cube(self.bounds)
        self.candidates = candidates.to(DTYPE)
        self.settings = settings
        self.samples = RawSamples(bounds.shape[-1])
        self.failed_fits = 0

    @property
    def num_samples(self) -> int:
        """All measurements taken so far."""
        return len(self.samples)

    def add(self, x: Tensor, y: float) -> None:
        """Add one measurement ``y`` at `d` location ``x``."""
        check_measurement(x, y)
        self.samples.add(x, y)
        self._data_changed()

    def _data_changed(self) -> None:
        """Mark the fitted model as behind the data."""


class BoTorchLoopMap(LoopMap):
    """The plain BoTorch loop, backend ``botorch``: a new ``SingleTaskGP`` fit at every refit.

    Each scheduled refit builds :func:`~adaptsamp.models.build_gp` on all raw
    measurements and runs ``fit_gpytorch_mll`` with its defaults (L-BFGS-B
    from the start values, BoTorch's own retries). The prior mean, the units,
    fixed hyperparameters and the start are the open modelling choices of
    :mod:`adaptsamp.models.map_choices`, as for the fast path; a learned constant
    mean's value is kept in :attr:`mean_constant` (the model's units); every parameter
    of the kernel (the Gibbs kernel's lengthscale field too) is in :attr:`hp`. A failed
    fit keeps the previous hyperparameters on the new data, as
    :class:`~adaptsamp.models.GPMap` does. Its
    BoTorch model is the fitted ``SingleTaskGP`` itself.

    Args:
        bounds: `2 x d` Tensor of workspace bounds.
        candidates: `c x d` Tensor of candidate points.
        settings: What every backend shares (priors, refit schedule, kernel: the
            model's is ``settings.kernel``'s GPyTorch module).
        kernel: Deprecated, set ``model.kernel`` instead: a name of
            :data:`~adaptsamp.models.kernels.KERNELS` that overrides ``settings.kernel``
            (None: the settings' kernel).
        mean: The prior mean: ``data`` (the measurements' mean), ``constant``
            (BoTorch's learned ``ConstantMean``), ``zero`` (0 in raw units), or a mean
            function of :data:`~adaptsamp.models.means.MEANS` whose parameters each
            fit learns with the hyperparameters (``path_loss``, or ``{name: path_loss,
            log_base: "10"}``).
        units: Where the hyperparameters are learned: ``standardised`` or ``raw``.
        hyperparameters: ``learned``, ``libgp`` (fixed at the reference code
            base's values) or fixed ``{lengthscale, outputscale, noise}`` (m, raw units^2).
        start: Where each fit starts: ``botorch`` (a fresh model's values) or
            ``libgp`` (the reference code base's).
    """

    def __init__(
        self,
        bounds: Tensor,
        candidates: Tensor,
        settings: ModelSettings = ModelSettings(),
        *,
        kernel: str | None = None,
        mean: MeanChoice = "data",
        units: Units = "standardised",
        hyperparameters: HyperparameterChoice = "learned",
        start: Start = "botorch",
    ) -> None:
        super().__init__(bounds, candidates, settings)
        if kernel is not None:
            warnings.warn(
                "the botorch backend's kernel option is deprecated: set model.kernel",
                DeprecationWarning,
                stacklevel=2,
            )
        # An unknown name fails here, not at the first fit.
        self.kernel: MapKernel = settings.map_kernel if kernel is None else KERNELS.build(kernel)
        self.choices = MapChoices(mean, units, hyperparameters, start, self.kernel)
        fixed = self.choices.fixed(self.extent)
        initial = self.kernel.initial_hyperparameters(Hyperparameters.initial())
        self.hp = initial if fixed is None else fixed
        self.mean_constant = 0.0
        #: A mean function's fitted parameters (None before a fit, or without one).
        self.mean_state: dict[str, Tensor] | None = None
        self.gp: SingleTaskGP | None = None

    def _data_changed(self) -> None:
        self.gp = None

    def _build(self) -> SingleTaskGP:
        X, Y = self.samples.tensors()
        return self.choices.botorch_model(X, Y, self.bounds, use_priors=self.settings.use_priors)

    def refit(self) -> bool:
        """Build a new model on all measurements and fit it if the schedule says so."""
        if not self.choices.fits or not self.settings.refit_due(self.num_samples):
            return True
        gp = self._build()
        mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
        try:
            fit_reproducibly(mll, self.num_samples)
        except (ModelFittingError, NotPSDError, NanError):
            self.failed_fits += 1
            self.gp = None
            return False
        gp.eval()
        self.gp, self.hp = gp, get_hyperparameters(gp, self.kernel)
        self.mean_constant = mean_constant(gp) if self.choices.mean == "constant" else 0.0
        if isinstance(gp.mean_module, FieldMean):
            self.mean_state = {
                k: v.detach().clone() for k, v in gp.mean_module.state_dict().items()
            }
        return True

    def model(self) -> SingleTaskGP:
        """The fitted ``SingleTaskGP`` on every measurement, in eval mode."""
        if self.gp is None:
            # Off-schedule, fixed or after a failed fit: the current hyperparameters, new data.
            gp = self._build()
            set_hyperparameters(gp, self.hp, self.kernel)
            if self.choices.mean == "constant":
                set_mean_constant(gp, self.mean_constant)
            if self.mean_state is not None:  # the fitted mean function, on the new data
                gp.mean_module.load_state_dict(self.mean_state)
            gp.eval()
            self.gp = gp
        return self.gp

    def set_hyperparameters(self, hp: Hyperparameters, mean_constant: float = 0.0) -> None:
        """Load normalised/standardised ``hp`` (as :class:`GPMap` holds them) into the model.

        Args:
            hp: Kernel and noise hyperparameters.
            mean_constant: The ``ConstantMean`` in standardised units (0: :class:`GPMap`'s).
        """
        self.hp, self.mean_constant = hp, mean_constant
        self.gp = None

    def source_estimate(self) -> Tensor | None:
        """Where the mean function puts the source (`d` Tensor, metres), or None without
        a mean function that has one."""
        if self.choices.mean_function is None or self.num_samples == 0:
            return None
        mean = self.model().mean_module
        return mean.source_estimate() if isinstance(mean, FieldMean) else None

    def predict(self) -> MapPrediction:
        """Posterior mean and latent variance of ``f`` over the candidates."""
        with torch.no_grad():
            post = self.model().posterior(self.candidates)
        return MapPrediction(post.mean.squeeze(-1), post.variance.squeeze(-1))

    def hyperparameters(self) -> Hyperparameters:
        """The current hyperparameters in metres and raw units."""
        # Standardize's std (n - 1 convention, 1 for a single measurement), or 1 raw.
        y_std = self.choices.y_std(self.model())
        return self.hp.to_field_units(self.extent, y_std**2)
