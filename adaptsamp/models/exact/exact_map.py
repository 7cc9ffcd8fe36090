"""The fast map backend: measurements in, hyperparameters re-learned, posterior out."""

from __future__ import annotations

import functools
from dataclasses import replace
from functools import cached_property

import numpy as np
import torch
from torch import Tensor

from adaptsamp.models.candidates import CandidateIndex, CandidatePosterior
from adaptsamp.models.exact.fitting import (
    COLD_START_EVERY,
    COLD_START_FIRST,
    JUMP_TOLERANCE,
    MAX_ITERATIONS,
    RIVAL_MARGIN,
    FitHistory,
    FitOptions,
    FitResult,
)
from adaptsamp.models.exact.incremental import ExactPosterior, standardised_residual
from adaptsamp.models.exact.likelihood import Standardized, log_posterior_density
from adaptsamp.models.exact.replicated_data import ReplicatedData
from adaptsamp.models.exact.replicated_model import ReplicatedGP, Replicates
from adaptsamp.models.interface import (
    FieldMap,
    MapPrediction,
    ModelSettings,
    check_measurement,
    refuse_kernel,
)
from adaptsamp.models.kernels import MapKernel
from adaptsamp.models.map_choices import HyperparameterChoice, MapChoices, MeanChoice, Start, Units
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.single_task import normalising_cube
from adaptsamp.options import (
    Count,
    NonNegativeCount,
    NonNegativeWeight,
    PositiveMagnitude,
)


class GPMap(FieldMap):
    """A Gaussian-process map of the field, updated after every measurement (backend ``fast``).

    Holds replicated sufficient statistics (:class:`ReplicatedData`), re-learns
    the hyperparameters when :meth:`ModelSettings.refit_due` says so
    (warm-started, with guarded cold starts, see :mod:`adaptsamp.models.exact.fitting`)
    and predicts over the fixed candidates. A fit that fails keeps the
    previous hyperparameters and reports it. Its BoTorch model is a
    :class:`ReplicatedGP`. The kernel is ``settings.kernel`` (any
    :class:`~adaptsamp.models.kernels.MapKernel`; the squared exponential by default),
    exact for each. The prior mean, the units, fixed hyperparameters and the
    optimiser's start are the open modelling choices of
    :mod:`adaptsamp.models.map_choices`.

    Args:
        bounds: `2 x d` Tensor of workspace bounds.
        candidates: `c x d` Tensor of candidate points.
        settings: What every backend shares (priors, refit schedule, kernel).
        cold_start_every: Also fit from the cold-start values every ``k``-th
            refit and keep the better optimum, ``k`` in [0, 100000] (0: never on a
            schedule).
        cold_start_first: Also cold-start each of the first ``k`` refits, in
            [0, 100000], while the data are few and the optimum still moves far
            between samples.
        jump_tolerance: Also cold-start when the warm fit's loss per datum
            rose by more than this since the last fit (a stuck warm start), in (0, 1e6].
        max_iterations: L-BFGS-B iteration cap per fit, in [1, 100000].
        rival_margin: When a cold start finds a second local optimum (another
            basin), keep warm-starting it too while its loss per datum is
            within this of the best, and switch when it becomes the better
            one, in [0, 1e6] (0: track one optimum only).
        mean: The prior mean: ``data`` (the measurements' mean), ``constant``
            (learned) or ``zero`` (0 in raw units); a mean function (``path_loss``) is
            refused, naming the botorch backend, which learns it.
        units: Where the hyperparameters are learned: ``standardised`` or ``raw``.
        hyperparameters: ``learned``, ``libgp`` (fixed at the reference code
            base's values) or fixed ``{lengthscale, outputscale, noise}`` (m, raw units^2).
        start: Where cold fits start: ``botorch`` (a fresh BoTorch model's
            values) or ``libgp`` (the reference code base's).
    """

    @classmethod
    def kernel_refusal(cls, kernel: MapKernel) -> str | None:
        """Kernels with no closed form the fast path evaluates: neither stationary nor
        :attr:`~adaptsamp.models.kernels.MapKernel.located` (a plugin's kernel that has only
        its GPyTorch module)."""
        if kernel.stationary or kernel.located:
            return None
        return (
            "the fast backend takes kernels with a closed form (stationary ones, gibbs, attentive, "
            "and their sums and products): this one has only its GPyTorch module, which "
            "the botorch backend fits"
        )

    def __init__(
        self,
        bounds: Tensor,
        candidates: Tensor,
        settings: ModelSettings = ModelSettings(),
        *,
        cold_start_every: NonNegativeCount = COLD_START_EVERY,
        cold_start_first: NonNegativeCount = COLD_START_FIRST,
        jump_tolerance: PositiveMagnitude = JUMP_TOLERANCE,
        max_iterations: Count = MAX_ITERATIONS,
        rival_margin: NonNegativeWeight = RIVAL_MARGIN,
        mean: MeanChoice = "data",
        units: Units = "standardised",
        hyperparameters: HyperparameterChoice = "learned",
        start: Start = "botorch",
    ) -> None:
        self.bounds = bounds
        self.lower, self.extent = normalising_cube(bounds)
        self.candidates = candidates
        self.settings = settings
        self.cold_start_every = cold_start_every
        self.cold_start_first = cold_start_first
        self.kernel = settings.map_kernel
        refuse_kernel(type(self), self.kernel)
        self.choices = MapChoices(mean, units, hyperparameters, start, self.kernel)
        self.choices.refuse_mean_function("fast")
        # The exact likelihood of this kernel (the squared exponential's by default).
        self.density = functools.partial(log_posterior_density, kernel=self.kernel)
        self.fit_options = FitOptions(
            use_priors=settings.use_priors,
            max_iterations=max_iterations,
            jump_tolerance=jump_tolerance,
            rival_margin=rival_margin,
            mean_at=self.choices.with_mean if mean == "constant" else None,
        )
        self.fits = FitHistory(self.fit_options, cold_start_every, cold_start_first)
        self.data = ReplicatedData(
            self.lower.numpy(), self.extent, candidates.numpy(), per_axis=self.kernel.per_axis
        )
        fixed = self.choices.fixed(self.extent)
        initial = self.kernel.initial_hyperparameters(Hyperparameters.initial())
        self.hp = initial if fixed is None else fixed
        self._posterior: ExactPosterior | None = None
        self._current = False
        self._residual: float | None = None
        self._predicted: tuple[ExactPosterior, MapPrediction] | None = None
        self._standardized: Standardized | None = None

    @property
    def num_samples(self) -> int:
        """All measurements taken so far."""
        return self.data.num_observations

    def add(self, x: Tensor, y: float) -> None:
        """Add one measurement ``y`` at `d` location ``x``."""
        check_measurement(x, y)
        self._residual = self._standardised_residual(x, float(y))
        self.data.add(x.numpy(), float(y))
        self._current = False
        self._standardized = None

    def _standardised_residual(self, x: Tensor, y: float) -> float | None:
        """The new measurement's residual under the current posterior, if the rule is on."""
        if self.settings.surprise_residual is None or self._posterior is None:
            return None
        post = self._current_posterior()
        xn = (x.numpy() - self.data.lower) / self.data.extent
        points = self.data.points
        sqdist = self.kernel.reduce_axes((points - xn) ** 2)
        y_gp = (y - post.state.y_mean) / post.state.y_std
        return standardised_residual(post, sqdist, y_gp, xn, points)

    def refit(self) -> bool:
        """Re-learn the hyperparameters if the schedule or a surprise says so; False if the
        fit failed. Fixed hyperparameters are never refitted.

        Otherwise the posterior is brought up to date at the current
        hyperparameters (rank-one steps, :mod:`adaptsamp.models.exact.incremental`).
        """
        if self.choices.is_fixed:
            return True
        due = self.settings.refit_due(self.num_samples)
        last = self.fits.last
        if not due and last is not None:
            rise = None
            if self.settings.surprise_loss is not None:
                post = self._current_posterior()
                loss = post.loss(self._gp_data(post.hp), self.settings.use_priors)
                rise = loss - last.loss
            due = self.settings.surprised(self._residual, rise)
        if not due:
            return True
        data = self.standardized()
        initial = self.choices.initial(self.extent, data.y_std)
        result = self.fits.fit(data, self.density, initial=initial)
        if result.ok:
            self.hp = result.hp
        self._posterior = None
        return result.ok

    @property
    def _fit(self) -> FitResult | None:
        """The last usable fit."""
        return self.fits.last

    @property
    def num_fits(self) -> int:
        """Hyperparameter fits so far."""
        return self.fits.count

    @property
    def evaluations(self) -> int:
        """Evaluations of the loss over all fits."""
        return self.fits.evaluations

    def standardized(self) -> Standardized:
        """The data in the GP's units, computed once per sample (fit and posterior share it)."""
        if self._standardized is None:
            self._standardized = self.choices.standardize(self.data)
        return self._standardized

    def _current_posterior(self) -> ExactPosterior:
        """The posterior of all data: updated from the last one, or factorised afresh after a
        fit (or where an update loses positive definiteness)."""
        if self._posterior is not None and not self._current:
            try:
                self._posterior = self._posterior.update(
                    self.data, self._gp_data(self._posterior.hp)
                )
            except np.linalg.LinAlgError:
                self._posterior = None
        if self._posterior is None:
            self._posterior = self._factorised()
        self._current = True
        return self._posterior

    def _gp_data(self, hp: Hyperparameters) -> Standardized:
        """The data as the posterior at ``hp`` sees them: a learned constant prior mean
        taken out (its generalised least squares at ``hp``, :meth:`MapChoices.with_mean`)."""
        return self.choices.with_mean(hp, self.standardized())

    def _factorised(self) -> ExactPosterior:
        sqdist, candidates = self.data.eval_sqdist, self.data.eval_points
        try:
            data = self._gp_data(self.hp)
            return ExactPosterior.build(self.hp, data, sqdist, self.kernel, candidates)
        except np.linalg.LinAlgError:
            # Only reachable with hand-set hyperparameters; nudge the noise up.
            hp = replace(self.hp, noise=self.hp.noise * 10)
            return ExactPosterior.build(hp, self._gp_data(hp), sqdist, self.kernel, candidates)

    def predict(self) -> MapPrediction:
        """Posterior mean and variance of ``f`` over the candidates."""
        post = self._current_posterior()
        if self._predicted is None or self._predicted[0] is not post:
            mean, var = post.predict()
            self._predicted = post, MapPrediction(torch.from_numpy(mean), torch.from_numpy(var))
        return self._predicted[1]

    def hyperparameters(self) -> Hyperparameters:
        """The current hyperparameters in metres and raw units."""
        y_std = self.standardized().y_std
        return self.hp.to_field_units(self.extent, y_std**2)

    def model(self) -> ReplicatedGP:
        """The current posterior as a BoTorch model (for acquisition functions).

        Where fits are not every sample (``refit_every > 1``), it answers
        queries at the candidates from the posterior the map keeps (O(c));
        refitted every sample, it computes them on its factor, as the reference
        study's runs always have.
        """
        data, post = self.data, self._current_posterior()
        # Points are only ever appended (and growth copies them elsewhere), so
        # views of them stay valid; counts and means change in place.
        points = torch.from_numpy(data.points)
        replicates = Replicates(data.raw_points, data.counts.copy(), data.means.copy(), self.bounds)
        cache = None
        if self.settings.incremental:
            prediction = self.predict()
            cache = CandidatePosterior(self.index, prediction.mean, prediction.variance)
        return ReplicatedGP(post.state, points, self.lower, self.extent, replicates, cache)

    @cached_property
    def index(self) -> CandidateIndex:
        """Where query points sit among the candidates (built on first use)."""
        return CandidateIndex(self.candidates)
