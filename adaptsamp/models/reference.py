"""GP refit loops (plain BoTorch, scikit-learn) behind the engine's FieldMap interface.

Each keeps every raw measurement and refits a whole GP after every sample, as
a researcher would write it without the fast path. :class:`BoTorchLoopMap` is
the ``botorch`` map backend (for checking the fast path, and for kernels it
lacks); both are the references the benchmark times the fast path against.
Passed as ``map_factory`` to :func:`adaptsamp.study.execute`, they share the
field, candidates, cost model and seeds of a run with the engine by
construction. :class:`SklearnLoopMap` needs scikit-learn (the ``dev`` extra).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import torch
from botorch.exceptions.errors import ModelFittingError
from botorch.fit import fit_gpytorch_mll
from botorch.models import SingleTaskGP
from botorch.models.model import Model
from botorch.posteriors.gpytorch import GPyTorchPosterior
from gpytorch.distributions import MultivariateNormal
from gpytorch.mlls import ExactMarginalLogLikelihood
from linear_operator.utils.errors import NotPSDError
from torch import Tensor

from adaptsamp.models.base import FieldMap, MapPrediction, ModelSettings, check_measurement
from adaptsamp.models.choices import HyperparameterChoice, MapChoices, PriorMean, Start, Units
from adaptsamp.models.exact import MIN_VARIANCE
from adaptsamp.models.gp import (
    get_hyperparameters,
    mean_constant,
    normalising_cube,
    set_hyperparameters,
    set_mean_constant,
)
from adaptsamp.models.kernel import KERNELS, sklearn_kernel
from adaptsamp.models.priors import Hyperparameters

DTYPE = torch.float64


class _RawSamples:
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


class _LoopMap(FieldMap):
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
        self.samples = _RawSamples(bounds.shape[-1])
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


class BoTorchLoopMap(_LoopMap):
    """The plain BoTorch loop, backend ``botorch``: a new ``SingleTaskGP`` fit at every refit.

    Each scheduled refit builds :func:`~adaptsamp.models.build_gp` on all raw
    measurements and runs ``fit_gpytorch_mll`` with its defaults (L-BFGS-B
    from the start values, BoTorch's own retries). The prior mean, the units,
    fixed hyperparameters and the start are the open modelling choices of
    :mod:`adaptsamp.models.choices`, as for the fast path; a learned constant
    mean's value is kept in :attr:`mean_constant` (the model's units). A
    failed fit keeps the previous hyperparameters on the new data, as
    :class:`~adaptsamp.models.GPMap` does. Its BoTorch model is the fitted
    ``SingleTaskGP`` itself.

    Args:
        bounds: `2 x d` Tensor of workspace bounds.
        candidates: `c x d` Tensor of candidate points.
        settings: What every backend shares (priors, refit schedule).
        kernel: A name of :data:`~adaptsamp.models.kernel.KERNELS`: ``"se"``
            (the fast path's), ``"matern52"``, ``"matern32"`` or a plugin's.
        mean: The prior mean: ``data`` (the measurements' mean), ``constant``
            (BoTorch's learned ``ConstantMean``) or ``zero`` (0 in raw units).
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
        kernel: str = "se",
        mean: PriorMean = "data",
        units: Units = "standardised",
        hyperparameters: HyperparameterChoice = "learned",
        start: Start = "botorch",
    ) -> None:
        super().__init__(bounds, candidates, settings)
        KERNELS.entry(kernel)  # an unknown name fails here, not at the first fit
        self.kernel = kernel
        self.choices = MapChoices(mean, units, hyperparameters, start)
        fixed = self.choices.fixed(self.extent)
        self.hp = Hyperparameters.initial() if fixed is None else fixed
        self.mean_constant = 0.0
        self.gp: SingleTaskGP | None = None

    def _data_changed(self) -> None:
        self.gp = None

    def _build(self) -> SingleTaskGP:
        X, Y = self.samples.tensors()
        return self.choices.botorch_model(
            X, Y, self.bounds, use_priors=self.settings.use_priors, kernel=self.kernel
        )

    def refit(self) -> bool:
        """Build a new model on all measurements and fit it if the schedule says so."""
        if not self.choices.fits or not self.settings.refit_due(self.num_samples):
            return True
        gp = self._build()
        mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
        try:
            fit_gpytorch_mll(mll)
        except (ModelFittingError, NotPSDError):
            self.failed_fits += 1
            self.gp = None
            return False
        gp.eval()
        self.gp, self.hp = gp, get_hyperparameters(gp)
        self.mean_constant = mean_constant(gp) if self.choices.mean == "constant" else 0.0
        return True

    def model(self) -> SingleTaskGP:
        """The fitted ``SingleTaskGP`` on every measurement, in eval mode."""
        if self.gp is None:
            # Off-schedule, fixed or after a failed fit: the current hyperparameters, new data.
            gp = self._build()
            set_hyperparameters(gp, self.hp)
            if self.choices.mean == "constant":
                set_mean_constant(gp, self.mean_constant)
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


class SklearnPosteriorModel(Model):
    """A fitted ``GaussianProcessRegressor`` as a BoTorch model of the latent ``f``.

    scikit-learn's predictive variance includes the fitted white noise; it is
    subtracted here, so the posterior is that of ``f`` (as BoTorch's is), unless
    ``observation_noise=True``.

    Args:
        regressor: A fitted regressor whose kernel is ``C * RBF + White``.
        lower: `d` Tensor, lower corner of the input normalisation.
        extent: Side of the input normalisation cube.
    """

    _num_outputs = 1

    def __init__(self, regressor: Any, lower: Tensor, extent: float) -> None:
        super().__init__()
        self.regressor = regressor
        self.lower = lower.to(DTYPE)
        self.extent = float(extent)
        # In raw units^2: sklearn's normalize_y rescales the kernel by y_std^2.
        self.noise = float(regressor.kernel_.k2.noise_level * regressor._y_train_std**2)

    @property
    def num_outputs(self) -> int:
        """One output: the field."""
        return 1

    def _inputs(self, X: Tensor) -> np.ndarray:
        return ((X.detach().to(DTYPE) - self.lower) / self.extent).numpy()

    def posterior(
        self,
        X: Tensor,
        output_indices: list[int] | None = None,
        observation_noise: bool | Tensor = False,
        posterior_transform: Any = None,
        **kwargs: Any,
    ) -> GPyTorchPosterior:
        """Posterior of ``f`` at `batch_shape x q x d` points ``X`` (raw units).

        ``q = 1`` (what analytic acquisitions ask for) takes one vectorised
        ``predict(return_std=True)`` over the whole batch; ``q > 1`` one
        ``predict(return_cov=True)`` per batch element.
        """
        batch, (q, d) = X.shape[:-2], X.shape[-2:]
        noise = self.noise if observation_noise is True else 0.0
        if q == 1:
            mu, sd = self.regressor.predict(self._inputs(X.reshape(-1, d)), return_std=True)
            var = np.maximum(sd**2 - self.noise, MIN_VARIANCE) + noise
            mean = torch.as_tensor(mu, dtype=DTYPE).reshape(*batch, 1)
            cov = torch.as_tensor(var, dtype=DTYPE).reshape(*batch, 1, 1)
        else:
            flat = X.reshape(-1, q, d)
            means, covs = [], []
            for Xb in flat:
                mu, c = self.regressor.predict(self._inputs(Xb), return_cov=True)
                c = c - self.noise * np.eye(q)
                np.fill_diagonal(c, np.maximum(np.diag(c), MIN_VARIANCE) + noise)
                means.append(torch.as_tensor(mu, dtype=DTYPE))
                covs.append(torch.as_tensor(c + 1e-12 * np.eye(q), dtype=DTYPE))
            mean = torch.stack(means).reshape(*batch, q)
            cov = torch.stack(covs).reshape(*batch, q, q)
        posterior = GPyTorchPosterior(MultivariateNormal(mean, cov))
        if posterior_transform is not None:
            return posterior_transform(posterior)
        return posterior


class SklearnLoopMap(_LoopMap):
    """The scikit-learn loop: ``GaussianProcessRegressor`` refitted on every measurement.

    Kernel ``ConstantKernel * RBF + WhiteKernel`` with ``normalize_y=True``,
    scikit-learn's default optimiser (L-BFGS-B on the log marginal likelihood,
    pure MLE: scikit-learn has no hyperpriors) and no restarts. Inputs are
    normalised by the workspace's square cube, as the BoTorch model's are, so
    the kernel is isotropic in metres and its hyperparameters, starting values
    (BoTorch's cold start) and bounds (BoTorch's lower constraints) mean the
    same as the other implementations'. A failed fit keeps the previous kernel.

    Args:
        bounds: `2 x d` Tensor of workspace bounds.
        candidates: `c x d` Tensor of candidate points.
        settings: What every backend shares (``refit_every`` is honoured; the
            regressor always fits by maximum likelihood, whatever ``use_priors`` says).
    """

    def __init__(
        self,
        bounds: Tensor,
        candidates: Tensor,
        settings: ModelSettings = ModelSettings(),
    ) -> None:
        super().__init__(bounds, candidates, settings)
        self.kernel = sklearn_kernel(Hyperparameters.initial())
        self.regressor: Any = None
        self._stale = True

    def _data_changed(self) -> None:
        self._stale = True

    def _fit(self, kernel: Any, optimize: bool) -> Any:
        from sklearn.gaussian_process import GaussianProcessRegressor

        X, Y = self.samples.tensors()
        gpr = GaussianProcessRegressor(
            kernel,
            normalize_y=True,
            n_restarts_optimizer=0,
            optimizer="fmin_l_bfgs_b" if optimize else None,
        )
        with warnings.catch_warnings():
            # Hyperparameters at a bound are expected early on (a few samples).
            warnings.simplefilter("ignore")
            return gpr.fit(self._inputs(X), Y.squeeze(-1).numpy())

    def _inputs(self, X: Tensor) -> np.ndarray:
        return ((X - self.lower) / self.extent).numpy()

    def set_hyperparameters(self, hp: Hyperparameters) -> None:
        """Fix the kernel at ``hp`` as :class:`GPMap` holds them (no fit).

        ``hp`` is in BoTorch's standardised units (``Standardize`` divides by
        the ``n - 1`` std, scikit-learn's ``normalize_y`` by the ``n`` one), so
        the variances are rescaled to give the same GP in raw units.
        """
        y = np.asarray(self.samples.y)
        ratio = float(y.var(ddof=1) / y.var()) if len(y) > 1 and y.var() > 0 else 1.0
        scaled = Hyperparameters(hp.lengthscale, hp.outputscale * ratio, hp.noise * ratio)
        kernel = sklearn_kernel(scaled, fixed=True)
        self.regressor, self._stale = self._fit(kernel, optimize=False), False

    def refit(self) -> bool:
        """Refit the regressor on all measurements if the schedule says so."""
        if not self.settings.refit_due(self.num_samples):
            return True
        try:
            gpr = self._fit(self.kernel, optimize=True)
        except (np.linalg.LinAlgError, ValueError):
            self.failed_fits += 1
            return False
        if not math.isfinite(float(gpr.log_marginal_likelihood_value_)):
            self.failed_fits += 1
            return False
        self.regressor, self._stale = gpr, False
        return True

    def _current(self) -> Any:
        if self._stale:
            # Off-schedule or after a failed fit: the last kernel on the new data.
            kernel = self.kernel if self.regressor is None else self.regressor.kernel_
            self.regressor, self._stale = self._fit(kernel, optimize=False), False
        return self.regressor

    def predict(self) -> MapPrediction:
        """Posterior mean and latent variance of ``f`` (white noise removed)."""
        gpr = self._current()
        mu, sd = gpr.predict(self._inputs(self.candidates), return_std=True)
        noise = gpr.kernel_.k2.noise_level * gpr._y_train_std**2
        var = np.maximum(sd**2 - noise, MIN_VARIANCE)
        return MapPrediction(torch.as_tensor(mu, dtype=DTYPE), torch.as_tensor(var, dtype=DTYPE))

    def model(self) -> SklearnPosteriorModel:
        """The fitted regressor as a BoTorch model (for acquisition functions)."""
        return SklearnPosteriorModel(self._current(), self.lower, self.extent)

    def hyperparameters(self) -> Hyperparameters:
        """The fitted hyperparameters in metres and raw units."""
        gpr = self._current()
        k = gpr.kernel_
        y_var = float(gpr._y_train_std**2)
        return Hyperparameters(
            float(k.k1.k2.length_scale) * self.extent,
            float(k.k1.k1.constant_value) * y_var,
            float(k.k2.noise_level) * y_var,
        )
