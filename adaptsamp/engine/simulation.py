"""The run loop: robots ask for waypoints, travel, measure and update one shared map.

Robots act asynchronously in simulated time. Events are measurement
completions, processed in time order (ties: lower robot index first). A robot
that finishes a measurement adds it to the shared GP, which re-learns its
hyperparameters, and then asks for its next target using every sample taken
by any robot up to that moment. A single-robot run is a team of one.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from functools import partial

import numpy as np
import torch
from torch import Tensor

from adaptsamp.acquisition import Decision, Variant
from adaptsamp.engine.records import MapSnapshot, RunRecord, SampleRow
from adaptsamp.engine.seeding import generator
from adaptsamp.fields import Field
from adaptsamp.metrics import localized, mean_variance, rmse, sources_found
from adaptsamp.models import GPMap, MapFactory, ModelSettings
from adaptsamp.partition import PARTITIONS, Partition
from adaptsamp.robots import RobotState, make_robot_state
from adaptsamp.scenarios import OPENINGS, Opening, Request, Scenario
from adaptsamp.scenarios.openings import RegionTest
from adaptsamp.workspace import Workspace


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
    """

    field: Field
    workspace: Workspace
    scenario: Scenario
    variant_name: str
    model: ModelSettings
    seed: int
    maps_every: int = 1


class Simulation:
    """One run of a scenario with one variant; :meth:`run` returns its trace.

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
        self.variant = variant
        bounds = setup.workspace.bounds
        self.candidates = setup.workspace.candidates()
        self.truth = setup.field.evaluate_true(self.candidates)
        self.sources = setup.field.sources
        self.map = map_factory(bounds=bounds, candidates=self.candidates, settings=setup.model)
        scenario = setup.scenario
        self.robots = [make_robot_state(i, s) for i, s in enumerate(scenario.team)]
        self.partition: Partition | None = None
        if scenario.partition is not None:
            self.partition = PARTITIONS.build(scenario.partition, bounds=bounds, team=scenario.team)
        baseline = not variant.adaptive
        self.openings: list[Opening | None] = [
            OPENINGS.build(scenario.opening, bounds=bounds, start=r.position, baseline=baseline)
            for r in self.robots
        ]
        self.walks = [generator(setup.seed, "walk", r.index) for r in self.robots]
        self.noise = generator(setup.seed, "noise")
        self._events: list[tuple[float, int]] = []
        self.record = RunRecord()
        self._last_map: MapSnapshot | None = None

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
        return self.record

    def _dispatch(self, robot: RobotState, time: float) -> None:
        """Give ``robot`` its next leg, or retire it when none is left or affordable."""
        target = self._next_target(robot, time)
        if target is None:
            robot.done = True
            return
        leg = robot.motion.leg(robot.position, target)
        if not robot.battery.can_afford(leg):
            robot.done = True
            return
        robot.battery.spend(leg)
        robot.leg, robot.departed = leg, time
        # The clock runs on travel and sampling time; the budget is the cost model's.
        heapq.heappush(self._events, (time + robot.busy_for(leg), robot.index))

    def _complete(self, robot: RobotState, time: float) -> None:
        """``robot`` has measured at the end of its leg: update the map, record, go on."""
        assert robot.leg is not None
        target, length = robot.leg.end, robot.leg.length
        value = float(self.setup.field(target, generator=self.noise))
        self.map.add(target, value)
        fit_ok = self.map.refit()
        robot.position, robot.leg = target, None
        robot.distance += length
        robot.samples += 1
        self._record(robot, time, target, value, fit_ok)
        self._dispatch(robot, time)

    # Choosing targets ---------------------------------------------------------
    def _next_target(self, robot: RobotState, time: float) -> Tensor | None:
        opening = self.openings[robot.index]
        if opening is not None:
            target = opening.next_target(self._request(robot, time))
            if target is not None:
                return target
            self.openings[robot.index] = None
        if not self.variant.adaptive:
            return None
        return self._adaptive_target(robot, time)

    def _team_positions(self, time: float) -> Tensor:
        return torch.stack([r.position_at(time) for r in self.robots])

    def _request(self, robot: RobotState, time: float) -> Request:
        region = self._region(robot, time)

        return Request(
            position=robot.position,
            in_region=region,
            region_candidates=region(self.candidates),
            candidates=self.candidates,
            generator=self.walks[robot.index],
        )

    def _region(self, robot: RobotState, time: float) -> RegionTest:
        """Membership test of ``robot``'s region at ``time``: its cell, or the workspace."""
        workspace, partition = self.setup.workspace, self.partition
        if partition is None:
            return lambda points: workspace.contains(points)
        positions, index = self._team_positions(time), robot.index
        return lambda points: (
            workspace.contains(points) & partition.contains(positions, index, points)
        )

    def _adaptive_target(self, robot: RobotState, time: float) -> Tensor:
        in_cell = self._region(robot, time)(self.candidates)
        allowed = in_cell.clone()
        pending = []
        for other in self.robots:
            heading = other.heading_to
            if other is not robot and heading is not None:
                allowed &= ~(self.candidates == heading).all(dim=-1)
                pending.append(heading)
        if not allowed.any():
            # Every point of the cell is claimed: fall back to the whole cell.
            allowed = in_cell
        decision = Decision(
            model=self.map.model(),
            candidates=self.candidates,
            allowed=allowed,
            position=robot.position,
            pending=torch.stack(pending) if pending else self.candidates[:0],
            robot=robot.index,
            time=time,
            travel=partial(robot.motion.legs, robot.position),
        )
        return self.candidates[self.variant.choose(decision)]

    # Records ------------------------------------------------------------------
    def _record(
        self, robot: RobotState, time: float, target: Tensor, value: float, fit_ok: bool
    ) -> None:
        pred = self.map.predict()
        team = self._team_positions(time)
        hp = self.map.hyperparameters()
        self._keep_map(pred.mean, pred.variance)
        self.record.rows.append(
            SampleRow(
                robot=robot.index,
                sample=self.map.num_samples,
                time_s=time,
                x=float(target[0]),
                y=float(target[1]),
                value=value,
                rmse=rmse(pred.mean, self.truth),
                variance=mean_variance(pred.variance),
                distance=sum(r.distance for r in self.robots),
                robot_distance=robot.distance,
                robot_budget_used=robot.battery.used,
                localized=localized(pred.mean, self.candidates, self.sources),
                fit_ok=fit_ok,
                phase="opening" if self.openings[robot.index] is not None else "adaptive",
                lengthscale=hp.lengthscale,
                outputscale=hp.outputscale,
                noise=hp.noise,
                team_x=team[:, 0].tolist(),
                team_y=team[:, 1].tolist(),
                found=self._found(pred.mean),
            )
        )

    def _found(self, mean: Tensor) -> tuple[bool, ...]:
        """Per source, whether it is found; nothing for one source (``localized`` says it)."""
        if self.sources.shape[0] < 2:
            return ()
        return tuple(sources_found(mean, self.candidates, self.sources).tolist())

    def _keep_map(self, mean: Tensor, variance: Tensor) -> None:
        """Keep the `c` posterior mean and variance of this sample if the thinning says so."""
        sample = self.map.num_samples
        self._last_map = MapSnapshot(
            sample,
            np.asarray(mean.detach(), dtype=np.float32),
            np.asarray(variance.detach(), dtype=np.float32),
        )
        if sample % self.setup.maps_every == 0:
            self.record.maps.append(self._last_map)
