"""The run loop: robots ask for waypoints, travel, measure and update one shared map.

The map, the decisions and the robots' state are the run's ask/tell
:class:`~adaptsamp.engine.team_session.TeamSession`; the loop drives it, supplying the
times (travel and sampling, in simulated time) and the field's measurements.

Robots act asynchronously in simulated time. Events are measurement
completions, processed in time order (ties: lower robot index first). A robot
that finishes a measurement adds it to the shared GP, which re-learns its
hyperparameters, and then asks for its next target using every sample taken
by any robot up to that moment. A single-robot run is a team of one.

Every run ends: a robot stops when its battery cannot pay for the next leg
and measurement, and the run-level guard (:mod:`adaptsamp.engine.limits`)
stops a run whose batteries would not. A measurement that is NaN or infinite
fails the run, or, if the run says so, is recorded (``valid`` false) and kept
out of the map.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch
from torch import Tensor

from adaptsamp.acquisition import Variant
from adaptsamp.engine.limits import RobotLimit, RunLimits
from adaptsamp.engine.run_record import MapSnapshot, RunRecord, SampleRow
from adaptsamp.engine.seeding import generator
from adaptsamp.engine.team_session import BadMeasurementError, TeamSession
from adaptsamp.fields import Field
from adaptsamp.graphs import MotionGraph
from adaptsamp.metrics import localized, mean_variance, rmse, sources_found
from adaptsamp.models import FieldMap, GPMap, MapFactory, ModelSettings
from adaptsamp.partition import Partition
from adaptsamp.robots import RobotState
from adaptsamp.scenarios import Scenario
from adaptsamp.workspace import Workspace

__all__ = ["BadMeasurementError", "BadMeasurementPolicy", "RunSetup", "Simulation"]

#: Called with the simulation after each sample of every run in this process (a live view
#: of a run); empty, as it is unless someone watches, the loop does nothing more.
SAMPLE_HOOKS: list[Callable[[Simulation], object]] = []

#: What a run does with a NaN or infinite measurement: fail, or record it and map without it.
BadMeasurementPolicy = Literal["fail", "skip"]


@dataclass(frozen=True)
class RunSetup:
    """Everything one run needs, built from a config.

    Args:
        field: The process to sample.
        workspace: The area and its candidates.
        scenario: The team, its opening and its partition.
        variant_name: Name of the variant (recorded).
        model: What every map backend shares (priors, refit schedule).
        seed: The run's seed (shared by all variants of a cell of the study).
        maps_every: Keep the posterior maps after every ``maps_every``-th sample
            (and after the last one, always) in :attr:`RunRecord.maps`.
        limits: The run-level guard's settings (unset: each robot's cost model's).
        on_bad_measurement: ``"fail"`` the run on a NaN or infinite value, or
            ``"skip"`` it: record it and leave it out of the map.
        graph: The graph the robots move on when the scenario plans (None: the
            workspace's candidates, straight legs).
    """

    field: Field
    workspace: Workspace
    scenario: Scenario
    variant_name: str
    model: ModelSettings
    seed: int
    maps_every: int = 1
    limits: RunLimits = RunLimits()
    on_bad_measurement: BadMeasurementPolicy = "fail"
    graph: MotionGraph | None = None


class Simulation:
    """One run of a scenario with one variant; :meth:`run` returns its trace.

    The run's :class:`~adaptsamp.engine.team_session.TeamSession` holds the map, the
    decisions and the robots' state; the simulation is the world around it:
    the clock, the field's measurements, the budgets and the records.

    Args:
        setup: The run's components.
        variant: A fresh instance of the variant (it may hold run state).
        map_factory: A map backend with its options bound (see
            :func:`adaptsamp.models.backend_factory`), called as
            ``map_factory(bounds=, candidates=, settings=)``; the fast
            backend :class:`GPMap` with its defaults unless given.
    """

    def __init__(self, setup: RunSetup, variant: Variant, map_factory: MapFactory = GPMap) -> None:
        self.setup = setup
        self.session = TeamSession(
            setup.workspace,
            setup.scenario,
            variant,
            map_factory,
            setup.model,
            setup.seed,
            graph=setup.graph,
        )
        self.candidates = self.session.candidates
        self.truth = setup.field.evaluate_true(self.candidates)
        # RMSE is taken where the truth is a number; a field undefined elsewhere fails
        # the run unless bad values are skipped.
        defined = torch.isfinite(self.truth)
        self.truth_defined: Tensor | None = None
        if not defined.all():
            self._bad_values(self.truth, "its truth on the candidates")
            self.truth_defined = defined
        self.sources = setup.field.sources
        self.limits = [RobotLimit.of(r, setup.limits) for r in self.robots]
        self.noise = generator(setup.seed, "noise")
        self._events: list[tuple[float, int]] = []
        self.record = RunRecord()
        self._last_map: MapSnapshot | None = None

    @property
    def variant(self) -> Variant:
        """The run's variant (its session's)."""
        return self.session.variant

    @property
    def robots(self) -> list[RobotState]:
        """The team's state (its session's)."""
        return self.session.robots

    @property
    def partition(self) -> Partition | None:
        """The team's partition of the workspace, if any (its session's)."""
        return self.session.partition

    @property
    def map(self) -> FieldMap:
        """The run's GP map (its session's)."""
        return self.session.field_map

    # The loop -----------------------------------------------------------------
    def run(self) -> RunRecord:
        """Simulate until no robot can afford another leg and measurement."""
        for robot in self.robots:
            self._dispatch(robot, 0.0)
        while self._events:
            time, index = heapq.heappop(self._events)
            self._complete(self.robots[index], time)
        maps = self.record.maps
        if self._last_map is not None and (not maps or maps[-1] is not self._last_map):
            maps.append(self._last_map)  # the final map, whatever the thinning
        self.record.planning = self.session.planning_summary()
        return self.record

    def _dispatch(self, robot: RobotState, time: float) -> None:
        """Give ``robot`` its next leg, or retire it when none is left or affordable."""
        if self.session.ask(robot.index, time) is None:
            return
        leg = robot.leg
        assert leg is not None
        if not robot.battery.can_afford(leg):
            self.session.retire(robot.index)
            return
        self.limits[robot.index].check(robot, time + robot.busy_for(leg))
        robot.battery.spend(leg)
        # The clock runs on travel and sampling time; the budget is the cost model's.
        heapq.heappush(self._events, (time + robot.busy_for(leg), robot.index))

    def _complete(self, robot: RobotState, time: float) -> None:
        """``robot`` has measured at the end of its leg: update the map, record, go on."""
        assert robot.leg is not None
        target = robot.leg.end
        x, y = float(target[0]), float(target[1])
        value = float(self.setup.field(target, generator=self.noise))
        valid = math.isfinite(value)
        fit_ok = True
        if valid:
            fit_ok = self.session.tell(robot.index, x, y, value, time)
        else:
            self._bad_values(torch.tensor([value]), f"a measurement at {target.tolist()}")
            self.session.tell_invalid(robot.index, x, y, time)
        self._record(robot, time, target, value, valid, fit_ok)
        self._dispatch(robot, time)
        for hook in SAMPLE_HOOKS:  # after the next ask: a live view shows the next target
            hook(self)

    def _bad_values(self, values: Tensor, what: str) -> None:
        """Fail on NaN or infinite ``values`` of the field, unless the run skips them."""
        if self.setup.on_bad_measurement == "skip":
            return
        bad = values[~torch.isfinite(values)]
        raise BadMeasurementError(
            f"the field gave {bad[0].item()} in {what} ({bad.numel()} of {values.numel()} "
            "values not finite); set run.on_bad_measurement: skip to record such values "
            "and map without them"
        )

    def _team_positions(self, time: float) -> Tensor:
        return self.session.team_positions(time)

    # Records ------------------------------------------------------------------
    def _record(
        self,
        robot: RobotState,
        time: float,
        target: Tensor,
        value: float,
        valid: bool,
        fit_ok: bool,
    ) -> None:
        team = self._team_positions(time)
        # Before any valid measurement there is no map: its columns are NaN.
        nan = math.nan
        if self.map.num_samples:
            pred, hp = self.map.predict(), self.map.hyperparameters()
            self._keep_map(pred.mean, pred.variance)
            mean, truth = pred.mean, self.truth
            if self.truth_defined is not None:
                mean, truth = mean[self.truth_defined], truth[self.truth_defined]
            quality = (
                rmse(mean, truth),
                mean_variance(pred.variance),
                localized(pred.mean, self.candidates, self.sources),
            )
            fitted = (hp.lengthscale, hp.outputscale, hp.noise)
            found = self._found(pred.mean)
        else:
            quality, fitted = (nan, nan, False), (nan, nan, nan)
            found = (False,) * self.sources.shape[0] if self.sources.shape[0] > 1 else ()
        self.record.rows.append(
            SampleRow(
                robot=robot.index,
                sample=self.session.measurements,
                time_s=time,
                x=float(target[0]),
                y=float(target[1]),
                value=value,
                valid=valid,
                rmse=quality[0],
                variance=quality[1],
                distance=sum(r.distance for r in self.robots),
                robot_distance=robot.distance,
                robot_budget_used=robot.battery.used,
                localized=quality[2],
                fit_ok=fit_ok,
                phase=self.session.phase(robot.index),
                lengthscale=fitted[0],
                outputscale=fitted[1],
                noise=fitted[2],
                team_x=team[:, 0].tolist(),
                team_y=team[:, 1].tolist(),
                found=found,
            )
        )

    def _found(self, mean: Tensor) -> tuple[bool, ...]:
        """Per source, whether it is found; nothing for one source (``localized`` says it)."""
        if self.sources.shape[0] < 2:
            return ()
        return tuple(sources_found(mean, self.candidates, self.sources).tolist())

    def _keep_map(self, mean: Tensor, variance: Tensor) -> None:
        """Keep the `c` posterior mean and variance of this sample if the thinning says so."""
        sample = self.session.measurements  # the row's sample: rejected measurements count
        self._last_map = MapSnapshot(
            sample,
            mean.detach().numpy().astype(np.float32),
            variance.detach().numpy().astype(np.float32),
        )
        if sample % self.setup.maps_every == 0:
            self.record.maps.append(self._last_map)
