"""The modelling choices the reference study leaves open, as prototypes over the project's API.

Each choice is a named :class:`Choice`: a ``map_factory`` for
:func:`adaptsamp.study.build` (the GP map: variance of ``f`` or of a
measurement, prior mean, hyperparameters, units), a patch of the built
:class:`~adaptsamp.engine.Simulation` (tie-breaking, the DVP cell generator,
the robot's own position as a candidate) and config overrides (acquisition
scale, priors). These are throwaway prototypes that measure what each choice
does; the project's own implementation of the winners comes as config keys.

The reference code base's GP (libgp, ``CovSum(CovSEiso, CovNoise)``) works
on raw measurements with a zero prior mean, starts from log-hyperparameters
(0.5, 0.5, 0.1) -- lengthscale e^0.5 m, signal std e^0.5, noise std e^0.1 --
and its ``var(x)`` evaluates the summed covariance at ``(x, x)``, where the
noise term counts: the predicted variance is that of a measurement
``y = f + noise``, not of ``f``.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from scipy.optimize import minimize
from torch import Tensor

from adaptsamp.acquisition import Decision
from adaptsamp.engine import Simulation
from adaptsamp.models import (
    MAP_BACKENDS,
    FieldMap,
    GPMap,
    MapFactory,
    MapPrediction,
    ModelSettings,
)
from adaptsamp.models.exact import PosteriorState, Standardized, log_posterior_density
from adaptsamp.models.fitting import LOG_BOUNDS
from adaptsamp.models.gp import normalising_cube
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.replicated import ReplicatedData
from adaptsamp.models.replicated_gp import ReplicatedGP, Replicates

#: libgp's starting log-hyperparameters: log lengthscale (m), log signal std, log noise std.
LIBGP_LOG_HYPER = (0.5, 0.5, 0.1)


def libgp_hyperparameters(extent: float) -> Hyperparameters:
    """libgp's start in the map's units: inputs over the cube side, raw outcome units."""
    log_ell, log_sf, log_sn = LIBGP_LOG_HYPER
    return Hyperparameters(math.exp(log_ell) / extent, math.exp(2 * log_sf), math.exp(2 * log_sn))


class MeasurementVarianceGP(ReplicatedGP):
    """The map's posterior whose variance is that of a measurement ``y = f + noise``."""

    def posterior(
        self,
        X: Tensor,
        output_indices: Any = None,
        observation_noise: Any = False,
        posterior_transform: Any = None,
        **kwargs: Any,
    ) -> Any:
        """The posterior of ``y`` at ``X`` (whatever ``observation_noise`` says)."""
        return super().posterior(X, output_indices, True, posterior_transform, **kwargs)


class MeasurementVarianceMap(GPMap):
    """Today's map; its information functions see the variance of a measurement."""

    def model(self) -> ReplicatedGP:
        """The current posterior of ``y`` as a BoTorch model."""
        base = super().model()
        out = MeasurementVarianceGP.__new__(MeasurementVarianceGP)
        out.__dict__ = base.__dict__
        return out


class PrototypeMap(FieldMap):
    """A GP map with every open modelling choice a parameter.

    Args:
        bounds: `2 x d` workspace bounds.
        candidates: `c x d` candidates.
        settings: What every map shares (``use_priors`` is read); the cold-start
            schedule and iteration cap are the fast backend's defaults.
        units: ``"standardised"`` (outcomes over the data's mean and std) or
            ``"raw"`` (dBm as measured).
        mean: ``"zero"`` (in those units: the data mean when standardised,
            0 dBm when raw), ``"data"`` (the data mean, in raw units too) or
            ``"constant"`` (learned: its GLS optimum at every evaluation of
            the likelihood).
        hyper: ``"learned"`` or ``"fixed"`` (at ``start``).
        start: ``"botorch"`` (today's cold start, cold starts on schedule) or
            ``"libgp"`` (the code base's values; warm-started local fits only).
        variance: ``"f"`` or ``"y"``: what the information functions see.
    """

    def __init__(
        self,
        bounds: Tensor,
        candidates: Tensor,
        settings: ModelSettings,
        *,
        units: str = "standardised",
        mean: str = "zero",
        hyper: str = "learned",
        start: str = "botorch",
        variance: str = "f",
    ) -> None:
        self.bounds = bounds
        self.lower, self.extent = normalising_cube(bounds)
        self.settings = settings
        self.fast = MAP_BACKENDS.entry("fast").defaults()
        self.units, self.mean, self.hyper, self.start, self.variance = (
            units,
            mean,
            hyper,
            start,
            variance,
        )
        self.data = ReplicatedData(self.lower.numpy(), self.extent, candidates.numpy())
        self.initial = (
            libgp_hyperparameters(self.extent) if start == "libgp" else Hyperparameters.initial()
        )
        self.hp = self.initial
        self.offset = 0.0
        self._theta: np.ndarray | None = None
        self._fits = 0
        self._state: PosteriorState | None = None

    @property
    def num_samples(self) -> int:
        return self.data.num_observations

    def add(self, x: Tensor, y: float) -> None:
        self.data.add(x.numpy(), float(y))
        self._state = None

    # Data in the GP's units, with the prior mean taken out --------------------------
    def _scale(self) -> tuple[float, float]:
        """``(centre, scale)`` of the GP's units; the prior mean sits at ``centre``."""
        if self.units == "standardised":
            return self.data.standardization()
        return (self.data.standardization()[0] if self.mean == "data" else 0.0), 1.0

    def _data(self, constant: float) -> Standardized:
        centre, scale = self._scale()
        offset = centre + scale * constant
        return Standardized(
            sqdist=self.data.sqdist,
            counts=self.data.counts,
            means=(self.data.means - offset) / scale,
            within_ss=float(self.data.within_ss.sum()) / scale**2,
            num_observations=self.data.num_observations,
            y_mean=offset,
            y_std=scale,
        )

    def _gls_constant(self, hp: Hyperparameters) -> float:
        """The constant prior mean that maximises the likelihood at ``hp`` (GLS)."""
        if self.mean != "constant":
            return 0.0
        base = self._data(0.0)
        A = hp.outputscale * np.exp(-0.5 / hp.lengthscale**2 * base.sqdist)
        A[np.diag_indices_from(A)] += hp.noise / base.counts
        L = np.linalg.cholesky(A)
        ones = np.linalg.solve(L, np.ones(len(base.means)))
        ybar = np.linalg.solve(L, base.means)
        return float(ones @ ybar / (ones @ ones))

    # Fitting ---------------------------------------------------------------------------
    def _loss(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        hp = Hyperparameters(*map(float, np.exp(theta)))
        try:
            data = self._data(self._gls_constant(hp))
            value, grad = log_posterior_density(hp, data, self.settings.use_priors)
        except np.linalg.LinAlgError:
            return 1e25, np.zeros(3)
        if not math.isfinite(value):
            return 1e25, np.zeros(3)
        # The constant is at its optimum: its own gradient is zero (envelope theorem).
        n = data.num_observations
        return -value / n, -grad / n

    def _fit_from(self, theta: np.ndarray) -> tuple[np.ndarray, float]:
        res = minimize(
            self._loss,
            np.clip(theta, *np.array(LOG_BOUNDS).T),
            jac=True,
            method="L-BFGS-B",
            bounds=LOG_BOUNDS,
            options={"maxiter": self.fast["max_iterations"], "gtol": 1e-6},
        )
        return res.x, float(res.fun)

    def refit(self) -> bool:
        self._state = None
        if self.hyper == "fixed":
            self.offset = self._gls_constant(self.hp)
            return True
        start = np.log([self.initial.lengthscale, self.initial.outputscale, self.initial.noise])
        tries = [start if self._theta is None else self._theta]
        every, first = self.fast["cold_start_every"], self.fast["cold_start_first"]
        cold = self._fits < max(first, 1) or (every > 0 and self._fits % every == 0)
        if self.start == "botorch" and self._theta is not None and cold:
            tries.append(start)
        self._fits += 1
        best = min((self._fit_from(t) for t in tries), key=lambda r: r[1])
        if not (np.isfinite(best[0]).all() and best[1] < 1e25):
            return False
        self._theta = best[0]
        self.hp = Hyperparameters(*map(float, np.exp(best[0])))
        self.offset = self._gls_constant(self.hp)
        return True

    # Posterior ---------------------------------------------------------------------------
    def _posterior_state(self) -> PosteriorState:
        if self._state is None:
            if self.hyper == "fixed" and self.mean == "constant":
                self.offset = self._gls_constant(self.hp)
            self._state = PosteriorState.build(self.hp, self._data(self.offset))
        return self._state

    def predict(self) -> MapPrediction:
        mean, var = self._posterior_state().predict(self.data.eval_sqdist)
        return MapPrediction(torch.from_numpy(mean), torch.from_numpy(var))

    def model(self) -> ReplicatedGP:
        d = self.data
        points = torch.from_numpy(d.points.copy())
        replicates = Replicates(d.raw_points.copy(), d.counts.copy(), d.means.copy(), self.bounds)
        cls = MeasurementVarianceGP if self.variance == "y" else ReplicatedGP
        return cls(self._posterior_state(), points, self.lower, self.extent, replicates)

    def hyperparameters(self) -> Hyperparameters:
        return self.hp.to_field_units(self.extent, self._scale()[1] ** 2)


# Engine choices (patches of a built Simulation) -------------------------------------------
def _ties_nearest(sim: Simulation) -> None:
    """Among candidates whose score equals the best (to 1e-9 relative), the nearest wins."""
    variant = sim.variant

    def choose(decision: Decision) -> int:
        acqf = variant.acquisition(decision)
        with torch.no_grad():
            score = acqf(decision.candidates.unsqueeze(-2))
        score = torch.where(decision.allowed, score, -torch.inf)
        best = score.max()
        tie = decision.allowed & (score >= best - 1e-9 * max(1.0, float(best.abs())))
        dist = (decision.candidates - decision.position).norm(dim=-1)
        return int(torch.argmin(torch.where(tie, dist, torch.inf)))

    if variant.adaptive:
        variant.choose = choose  # type: ignore[method-assign]


def _cells_from_targets(sim: Simulation) -> None:
    """DVP cells generated by each robot's target while it travels (not where it is now)."""

    def team_positions(self: Simulation, time: float) -> Tensor:
        return torch.stack(
            [r.heading_to if r.heading_to is not None else r.position for r in self.robots]
        )

    sim._team_positions = types.MethodType(team_positions, sim)  # type: ignore[method-assign]


def _not_own_position(sim: Simulation) -> None:
    """A robot never chooses the candidate it stands on (no repeat in place)."""
    original = sim._region

    def region(self: Simulation, robot: Any, time: float) -> Any:
        test, here = original(robot, time), robot.position

        def inside(points: Tensor) -> Tensor:
            mask = test(points)
            elsewhere = mask & ~(points == here).all(dim=-1)
            # A cell holding no other candidate keeps the robot's own point.
            return elsewhere if elsewhere.any() else mask

        return inside

    sim._region = types.MethodType(region, sim)  # type: ignore[method-assign]


def prototype(**options: str) -> MapFactory:
    """A map factory of :class:`PrototypeMap` with these options."""

    def factory(*, bounds: Tensor, candidates: Tensor, settings: ModelSettings) -> FieldMap:
        return PrototypeMap(bounds, candidates, settings, **options)

    return factory


@dataclass(frozen=True)
class Choice:
    """One setting of the open choices.

    Args:
        name: Short label.
        what: What differs from today's behaviour.
        map_factory: The map of its runs.
        patches: Changes to each built simulation.
        overrides: Config ``key=value`` overrides.
    """

    name: str
    what: str
    map_factory: MapFactory = GPMap
    patches: tuple[Callable[[Simulation], None], ...] = ()
    overrides: tuple[str, ...] = field(default_factory=tuple)


LIBGP = dict(units="raw", mean="zero", hyper="fixed", start="libgp")
CHOICES: dict[str, Choice] = {
    c.name: c
    for c in [
        Choice("today", "data mean (standardised), learned with priors, f-variance, raw scale"),
        Choice(
            "y-var",
            "today, information functions on the variance of y = f + noise",
            MeasurementVarianceMap,
        ),
        Choice(
            "no-priors",
            "today, hyperparameters by pure maximum likelihood",
            overrides=("model.priors=false",),
        ),
        Choice("minmax", "today, min-max scaled terms", overrides=("acquisition.scale=minmax",)),
        Choice(
            "const-mean",
            "learned constant prior mean (standardised), priors",
            prototype(mean="constant"),
        ),
        Choice(
            "libgp-fixed-y",
            "libgp: raw dBm, zero mean, fixed (0.5, 0.5, 0.1), y-variance",
            prototype(**LIBGP, variance="y"),
        ),
        Choice("libgp-fixed-f", "libgp's fixed model, f-variance", prototype(**LIBGP)),
        Choice(
            "raw-learned-y",
            "raw dBm, zero mean, learned (MLE) warm from libgp's start, y-var",
            prototype(units="raw", start="libgp", variance="y"),
            overrides=("model.priors=false",),
        ),
        Choice(
            "raw-const-y",
            "raw dBm, learned constant mean, MLE warm from libgp's start, y-var",
            prototype(units="raw", mean="constant", start="libgp", variance="y"),
            overrides=("model.priors=false",),
        ),
        Choice(
            "libgp-fixed-y-minmax",
            "libgp's fixed model, y-variance, min-max scale",
            prototype(**LIBGP, variance="y"),
            overrides=("acquisition.scale=minmax",),
        ),
        Choice(
            "libgp-datamean-y",
            "libgp's fixed hyperparameters (raw units), data-mean prior, y-var",
            prototype(units="raw", mean="data", hyper="fixed", start="libgp", variance="y"),
        ),
        Choice(
            "libgp-fixed-y-above0",
            "libgp's fixed model, y-var, field shifted above 0 dBm "
            "(P_tx 125 dBm: the zero prior mean lies below the data)",
            prototype(**LIBGP, variance="y"),
            overrides=("field.tx_power_dbm=125",),
        ),
        Choice(
            "libgp-datamean-y-minmax",
            "libgp's fixed hyperparameters, data-mean prior, y-var, min-max scale",
            prototype(units="raw", mean="data", hyper="fixed", start="libgp", variance="y"),
            overrides=("acquisition.scale=minmax",),
        ),
        Choice(
            "libgp-datamean-y-t2",
            "libgp's fixed hyperparameters, data-mean prior, y-var, MaxVarMaxMean threshold 2",
            prototype(units="raw", mean="data", hyper="fixed", start="libgp", variance="y"),
            overrides=("acquisition.threshold=2.0",),
        ),
        Choice(
            "ties-nearest",
            "today, ties among equal scores go to the nearest candidate",
            patches=(_ties_nearest,),
        ),
        Choice(
            "cells-targets",
            "today, DVP cells generated by the robots' targets in transit",
            patches=(_cells_from_targets,),
        ),
        Choice(
            "not-here",
            "today, a robot's own position is not a candidate",
            patches=(_not_own_position,),
        ),
    ]
}
