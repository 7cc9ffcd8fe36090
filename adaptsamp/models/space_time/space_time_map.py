"""A map over space and time: backend ``spatiotemporal``.

For a field that changes while the robots sample it (a source that drifts), a
map of space alone averages what was measured over the whole run. This map
stamps every measurement with its time and puts a temporal kernel beside the
spatial one (:mod:`~adaptsamp.models.space_time.space_time_model`): it predicts
the field at the latest time it was told, and a measurement a few timescales
old counts little. The timescale is learned with the other hyperparameters (or
held fixed); with a timescale far beyond the run's length the map is the plain
BoTorch loop's (backend ``botorch``).
"""

from __future__ import annotations

import math
from typing import Annotated

import torch
from botorch.exceptions.errors import ModelFittingError
from botorch.models import SingleTaskGP
from gpytorch.mlls import ExactMarginalLogLikelihood
from linear_operator.utils.errors import NotPSDError
from torch import Tensor

from adaptsamp.located import LocatedError
from adaptsamp.models.botorch_loop import LoopMap
from adaptsamp.models.interface import KernelSpec, MapPrediction, ModelSettings
from adaptsamp.models.kernels import KERNELS, MapKernel
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.single_task import fit_reproducibly
from adaptsamp.models.space_time.space_time_model import (
    SpaceTimeHyperparameters,
    build_space_time_gp,
    freeze_timescale,
    get_space_time_hyperparameters,
    set_space_time_hyperparameters,
    space_time_kernel,
)
from adaptsamp.options import Interval, Positive, Switch
from adaptsamp.registry import Component
from adaptsamp.workspace import DTYPE

#: The longest timescale, in seconds (about 30 years: a field that does not change).
MAX_TIMESCALE = 1e9
#: A timescale in seconds, in (0, MAX_TIMESCALE].
Timescale = Annotated[Positive, Interval(le=MAX_TIMESCALE)]
#: The temporal kernel unless the backend's ``temporal`` says otherwise.
DEFAULT_TEMPORAL = Component("se")


class SpaceTimeMap(LoopMap):
    """A ``SingleTaskGP`` on ``(x, y, t)`` refit at every scheduled refit (backend
    ``spatiotemporal``).

    Its kernel is the map's spatial kernel (``model.kernel``) times a temporal
    kernel of lengthscale ``tau``, the timescale. Each measurement is stamped
    with its time (:meth:`add_at`; :meth:`add` stamps it with the latest time
    told); :meth:`predict` and :meth:`model` answer at the latest time told.
    Each scheduled refit builds the model on all measurements and runs
    ``fit_gpytorch_mll`` from a cold start (the timescale from ``timescale``),
    as the ``botorch`` backend does; a failed fit keeps the previous
    hyperparameters. The outcomes are standardised with a zero prior mean (the
    map's default).

    Args:
        bounds: `2 x d` Tensor of workspace bounds.
        candidates: `c x d` Tensor of candidate points.
        settings: What every backend shares (priors, refit schedule, the spatial kernel).
        temporal: The temporal kernel's family, a name of
            :data:`~adaptsamp.models.kernels.KERNELS` (``se``, ``matern12``, ...).
        timescale: The timescale ``tau`` in seconds a fit starts from (or keeps, if
            it is not learned), in (0, 1e9].
        learn_timescale: Learn the timescale with the other hyperparameters (True)
            or hold it at ``timescale``.

    Raises:
        LocatedError: At ``timescale``, for one that is not a finite number > 0.
    """

    def __init__(
        self,
        bounds: Tensor,
        candidates: Tensor,
        settings: ModelSettings = ModelSettings(),
        *,
        temporal: KernelSpec = DEFAULT_TEMPORAL,
        timescale: Timescale = 300.0,
        learn_timescale: Switch = True,
    ) -> None:
        super().__init__(bounds, candidates, settings)
        if isinstance(timescale, bool) or not isinstance(timescale, int | float):
            raise LocatedError(("timescale",), "must be a number of seconds", timescale)
        if not (math.isfinite(timescale) and 0 < timescale <= MAX_TIMESCALE):
            raise LocatedError(
                ("timescale",), f"must be a finite number in (0, {MAX_TIMESCALE:g}] s", timescale
            )
        self.spatial: MapKernel = settings.map_kernel
        self.temporal: MapKernel = KERNELS.build(temporal)
        self.time_unit = float(timescale)
        self.learn_timescale = bool(learn_timescale)
        self.times: list[float] = []
        self.now = 0.0
        self.hp = SpaceTimeHyperparameters.initial()
        self.gp: SingleTaskGP | None = None

    def add_at(self, x: Tensor, y: float, time: float) -> None:
        """Add one measurement ``y`` at `d` location ``x``, taken ``time`` seconds in.

        Raises:
            ValueError: If ``y``, ``x`` or ``time`` is not finite.
        """
        if isinstance(time, bool) or not math.isfinite(time):
            raise ValueError(f"measurement {y!r} at {x.tolist()}: time {time!r} is not finite")
        super().add(x, y)  # checks the measurement before anything is kept
        self.times.append(float(time))
        self.now = max(self.now, float(time))

    def add(self, x: Tensor, y: float) -> None:
        """Add one measurement ``y`` at `d` location ``x``, at the latest time told."""
        self.add_at(x, y, self.now)

    def _data_changed(self) -> None:
        self.gp = None

    def _build(self) -> SingleTaskGP:
        X, Y = self.samples.tensors()
        t = torch.tensor(self.times, dtype=DTYPE).unsqueeze(-1)
        use_priors = self.settings.use_priors
        kernel = space_time_kernel(self.spatial, self.temporal, X.shape[-1], use_priors)
        gp = build_space_time_gp(
            torch.cat([X, t], dim=-1), Y, self.bounds, self.time_unit, self.now, kernel, use_priors
        )
        if not self.learn_timescale:
            freeze_timescale(gp)
        return gp

    def refit(self) -> bool:
        """Build a new model on all measurements and fit it if the schedule says so."""
        if not self.settings.refit_due(self.num_samples):
            return True
        gp = self._build()
        mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
        try:
            fit_reproducibly(mll, self.num_samples)
        except (ModelFittingError, NotPSDError):
            self.failed_fits += 1
            self.gp = None
            return False
        gp.eval()
        self.gp, self.hp = gp, get_space_time_hyperparameters(gp)
        return True

    def model(self) -> SingleTaskGP:
        """The ``SingleTaskGP`` on every measurement, in eval mode, answering at the latest
        time told: it takes points ``(x, y)`` (`batch x q x d`) as any map's model."""
        if self.gp is None:
            # Off-schedule or after a failed fit: the current hyperparameters, new data.
            gp = self._build()
            set_space_time_hyperparameters(gp, self.hp)
            gp.eval()
            self.gp = gp
        return self.gp

    def predict(self) -> MapPrediction:
        """Posterior mean and latent variance of ``f`` over the candidates, at the latest time."""
        with torch.no_grad():
            post = self.model().posterior(self.candidates)
        return MapPrediction(post.mean.squeeze(-1), post.variance.squeeze(-1))

    def _y_std(self) -> float:
        stdvs: Tensor = self.model().outcome_transform.stdvs  # type: ignore[union-attr,assignment]
        return float(stdvs.squeeze())

    def hyperparameters(self) -> Hyperparameters:
        """The spatial hyperparameters in metres and raw units (:attr:`timescale` the time's)."""
        return self.hp.space.to_field_units(self.extent, self._y_std() ** 2)

    @property
    def timescale(self) -> float:
        """The current timescale ``tau`` in seconds."""
        return self.hp.timescale * self.time_unit
