"""The run's GP map: measurements in, hyperparameters re-learned, posterior out."""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from adaptsamp.models.base import FieldMap, MapPrediction, RawHyperparameters
from adaptsamp.models.exact import PosteriorState, Standardized
from adaptsamp.models.fitting import FitResult, FitSettings, fit_hyperparameters
from adaptsamp.models.gp import normalising_cube
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.replicated import ReplicatedData
from adaptsamp.models.replicated_gp import ReplicatedGP


class GPMap(FieldMap):
    """A Gaussian-process map of the field, updated after every measurement.

    Holds replicated sufficient statistics (:class:`ReplicatedData`), re-learns
    the hyperparameters after a sample (warm-started, with guarded cold starts,
    see :mod:`adaptsamp.models.fitting`) and predicts over the fixed candidates.
    A fit that fails keeps the previous hyperparameters and reports it.

    Args:
        bounds: `2 x d` Tensor of workspace bounds.
        candidates: `c x d` Tensor of candidate points.
        settings: Fit settings.
    """

    def __init__(self, bounds: Tensor, candidates: Tensor, settings: FitSettings) -> None:
        self.lower, self.extent = normalising_cube(bounds)
        self.candidates = candidates
        self.settings = settings
        self.data = ReplicatedData(self.lower.numpy(), self.extent, candidates.numpy())
        self.hp = Hyperparameters.initial()
        self._fit: FitResult | None = None
        self._num_fits = 0
        self._state: PosteriorState | None = None
        self._standardized: Standardized | None = None
        self.evaluations = 0

    @property
    def num_samples(self) -> int:
        """All measurements taken so far."""
        return self.data.num_observations

    def add(self, x: Tensor, y: float) -> None:
        """Add one measurement ``y`` at `d` location ``x``."""
        self.data.add(x.numpy(), float(y))
        self._state = None
        self._standardized = None

    def refit(self) -> bool:
        """Re-learn the hyperparameters if the schedule says so; False if the fit failed."""
        n = self.num_samples
        if n == 0 or (n - 1) % self.settings.refit_every:
            return True
        every, first = self.settings.cold_start_every, self.settings.cold_start_first
        cold = self._num_fits < max(first, 1) or (every > 0 and self._num_fits % every == 0)
        result = fit_hyperparameters(self._fit, self.standardized(), self.settings, cold)
        self._num_fits += 1
        self.evaluations += result.evaluations
        if result.ok:
            self.hp, self._fit = result.hp, result
        self._state = None
        return result.ok

    def standardized(self) -> Standardized:
        """The data in the GP's units, computed once per sample (fit and posterior share it)."""
        if self._standardized is None:
            self._standardized = Standardized.from_data(self.data)
        return self._standardized

    def _posterior_state(self) -> PosteriorState:
        if self._state is None:
            try:
                self._state = PosteriorState.build(self.hp, self.standardized())
            except np.linalg.LinAlgError:
                # Only reachable with hand-set hyperparameters; nudge the noise up.
                hp = Hyperparameters(self.hp.lengthscale, self.hp.outputscale, self.hp.noise * 10)
                self._state = PosteriorState.build(hp, self.standardized())
        return self._state

    def predict(self) -> MapPrediction:
        """Posterior mean and variance of ``f`` over the candidates."""
        mean, var = self._posterior_state().predict(self.data.eval_sqdist)
        return MapPrediction(torch.from_numpy(mean), torch.from_numpy(var))

    def hyperparameters(self) -> RawHyperparameters:
        """The current hyperparameters in metres and raw units."""
        y_std = self.standardized().y_std
        return RawHyperparameters.from_model(self.hp, self.extent, y_std**2)

    def model(self) -> ReplicatedGP:
        """The current posterior as a BoTorch model (for acquisition functions)."""
        points = torch.from_numpy(self.data.points.copy())
        return ReplicatedGP(self._posterior_state(), points, self.lower, self.extent)
