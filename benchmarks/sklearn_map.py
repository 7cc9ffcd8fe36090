"""The scikit-learn GP refit loop behind the FieldMap interface: a reference for benchmarks.

bench_engine.py times the project's map against it (and the plain BoTorch loop of
:mod:`adaptsamp.models.botorch_loop`); it needs scikit-learn, a benchmark-only dependency.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import torch
from botorch.models.model import Model
from botorch.posteriors.gpytorch import GPyTorchPosterior
from gpytorch.distributions import MultivariateNormal
from torch import Tensor

from adaptsamp.models import priors as P
from adaptsamp.models.botorch_loop import LoopMap
from adaptsamp.models.exact.likelihood import MIN_VARIANCE
from adaptsamp.models.interface import MapPrediction, ModelSettings
from adaptsamp.models.kernels import SquaredExponential
from adaptsamp.models.priors import Hyperparameters

DTYPE = torch.float64


def sklearn_kernel(hp: Hyperparameters, fixed: bool = False) -> Any:
    """The squared exponential plus white noise as a scikit-learn kernel.

    Args:
        hp: Hyperparameters (the starting values, or the fixed ones).
        fixed: Fix them (no fit); otherwise they are free within the box of
            :mod:`~adaptsamp.models.priors`.

    Returns:
        ``ConstantKernel * RBF + WhiteKernel`` (needs scikit-learn).
    """
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    def bounds(box: tuple[float, float]) -> Any:
        return "fixed" if fixed else box

    return ConstantKernel(hp.outputscale, bounds(P.OUTPUTSCALE_BOUNDS)) * RBF(
        hp.lengthscale, bounds(P.LENGTHSCALE_BOUNDS)
    ) + WhiteKernel(hp.noise, bounds(P.NOISE_BOUNDS))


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


class SklearnLoopMap(LoopMap):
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
        if not isinstance(settings.map_kernel, SquaredExponential):
            # scikit-learn's kernel here is written for the squared exponential alone.
            raise ValueError(
                f"model.kernel: the scikit-learn loop takes only se, got {settings.kernel.title}"
            )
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
