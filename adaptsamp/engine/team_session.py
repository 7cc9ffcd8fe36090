"""The ask/tell session of a team: the map, the decisions and the robots' state.

A :class:`TeamSession` is the planner of one run, whoever supplies its
measurements. A robot asks for its next waypoint (:meth:`TeamSession.ask`: its
opening first, then the variant's choice over the candidates of its region,
skipping the points other robots are heading to) and tells what it measured
(:meth:`TeamSession.tell`: the map takes the value and re-learns). The simulation
(:mod:`adaptsamp.engine.simulation`) drives a session with its clock and its
field; a robot drives one with the world's measurements
(:class:`adaptsamp.TeamSession`, in :mod:`adaptsamp.session.session`, adds the config and
the state file). The
two are one code path, so a simulated run and the same run told by hand give
the same targets and maps.

Time is in seconds since the session started. An ``ask`` happens at the time
of the robot's last ``tell`` unless given; a ``tell`` without a time happens
when the robot's motion model says it arrives and has measured (its departure,
plus the leg's travel time, plus its sampling time), as in the simulation.

A robot may tell a point it was not asked for (a real robot rarely stops
exactly on its waypoint, and may measure on the way): the measurement is mapped
where it was taken, the robot is there now, and the leg it was on is over.

Every call that changes the session is appended to :attr:`TeamSession.events`;
applying them to a fresh session with the same setup (:meth:`TeamSession.apply`)
rebuilds the whole state bit for bit (map data, fitted hyperparameters and
the optimiser's warm start, the variant's own state, the openings' progress
and random streams, the robots' positions and pending targets), whatever the
map backend.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable, Sequence
from functools import partial
from typing import Any

import torch
from torch import Tensor

from adaptsamp.acquisition import Decision, Variant
from adaptsamp.deprecation import renamed
from adaptsamp.engine.path_following import PathFollower
from adaptsamp.engine.seeding import generator
from adaptsamp.graphs import MotionGraph, StraightGraph
from adaptsamp.models import GPMap, MapFactory, MapPrediction, ModelSettings
from adaptsamp.models.interface import MAX_MEASUREMENT
from adaptsamp.partition import PARTITIONS, Partition
from adaptsamp.planners import PLANNERS, PlanRequest
from adaptsamp.robots import RobotState, make_robot_state
from adaptsamp.robots.motion import Leg
from adaptsamp.scenarios import OPENINGS, Opening, Request, Scenario
from adaptsamp.scenarios.openings import RegionTest
from adaptsamp.workspace import DTYPE, Workspace

#: One call that changed a session: its kind and its arguments, as plain numbers.
Event = tuple[Any, ...]


class SessionError(ValueError):
    """A call the session refuses (bad input): the session is unchanged.

    ``str(err)`` is one line naming the problem.
    """


class BadMeasurementError(RuntimeError):
    """A run has no valid measurement to map from, or its field gave a NaN or inf it must
    fail on."""


class TeamSession:
    """The planner of a team: robots ask for waypoints and tell their measurements.

    Args:
        workspace: The area and its candidates.
        scenario: The team, its opening and its partition.
        variant: A fresh instance of the variant (it may hold run state).
        map_factory: A map backend with its options bound, called as
            ``map_factory(bounds=, candidates=, settings=)``; the fast backend
            :class:`~adaptsamp.models.GPMap` with its defaults unless given.
        settings: What every map backend shares (priors, refit schedule).
        seed: Seeds the robots' random streams (the random walk's steps, the planners').
        graph: The graph the robots move on (a workspace with obstacles has one); None:
            the workspace's candidates joined by straight legs. Given, or with a
            scenario that plans (``scenario.planning``), the robots follow their
            planners' paths on it; else they take the reference study's one greedy step.
    """

    def __init__(
        self,
        workspace: Workspace,
        scenario: Scenario,
        variant: Variant,
        map_factory: MapFactory = GPMap,
        settings: ModelSettings = ModelSettings(),
        seed: int = 0,
        graph: MotionGraph | None = None,
    ) -> None:
        self.workspace = workspace
        self.scenario = scenario
        self.variant = variant
        bounds = workspace.bounds
        self.candidates = workspace.candidates()
        self._corners = bounds[0], bounds[1]
        self.field_map = map_factory(bounds=bounds, candidates=self.candidates, settings=settings)
        self.robots = [make_robot_state(i, s) for i, s in enumerate(scenario.team)]
        self.partition: Partition | None = None
        if scenario.partition is not None:
            self.partition = PARTITIONS.build(scenario.partition, bounds=bounds, team=scenario.team)
        baseline = not variant.adaptive
        self.openings: list[Opening | None] = [
            OPENINGS.build(scenario.opening, bounds=bounds, start=r.position, baseline=baseline)
            for r in self.robots
        ]
        self.walks = [generator(seed, "walk", r.index) for r in self.robots]
        #: Each robot's path follower, or None on the reference study's one greedy step.
        self.followers: list[PathFollower] | None = None
        self.graph: MotionGraph | None = None
        planning = scenario.planning
        if (graph is not None or not planning.reference) and variant.adaptive:
            self.graph = StraightGraph(self.candidates) if graph is None else graph
            end = planning.budget.end if planning.budget is not None else None
            end_node = None
            if end is not None:
                end_node = self.graph.nearest(torch.tensor(end, dtype=DTYPE))
            self.followers = [
                PathFollower(PLANNERS.build(planning.planner), self.graph, planning, end_node)
                for _ in self.robots
            ]
            self.plan_streams = [generator(seed, "plan", r.index) for r in self.robots]
        #: Each robot's time of its last call (when its next ``ask`` happens by default).
        self.clock = [0.0] * len(self.robots)
        #: All measurements told so far, lost ones (:meth:`tell_invalid`) included.
        self.measurements = 0
        #: Every call that changed the session, in order (see :meth:`apply`).
        self.events: list[Event] = []

    # Asking --------------------------------------------------------------------
    def ask(self, robot: int = 0, time: float | None = None) -> Tensor | None:
        """The next waypoint of ``robot``: its opening's, then the variant's.

        A robot that has a waypoint it has not yet told a measurement for gets
        the same one again. None once the robot has nothing more to do (a
        baseline's opening is over, or it was retired).

        Args:
            robot: Its index in the team.
            time: Seconds since the start (default: the robot's last call).

        Returns:
            `2` Tensor, the waypoint (a candidate once the opening is over), or None.

        Raises:
            SessionError: For an unknown robot or a bad time (nothing changed).
        """
        state = self._robot(robot)
        if state.done:
            return None
        if state.leg is not None:
            return state.leg.end
        earliest = self.clock[robot]
        at = earliest if time is None else self._time(state, time, earliest, "its last call")
        leg = self._next_leg(state, at)
        if leg is None:
            state.done = True
            # A planning robot may have travelled on to its end point, unmeasured.
            self.clock[robot] = max(at, self.clock[robot])
            self.events.append(("done", robot, at))
            return None
        state.leg, state.departed = leg, at
        self.clock[robot] = at
        self.events.append(("ask", robot, at))
        return leg.end

    def retire(self, robot: int) -> None:
        """``robot`` stops for good (its budget is spent): it is heading nowhere."""
        state = self._robot(robot)
        state.leg, state.done = None, True
        self.events.append(("retire", robot))

    # Telling -------------------------------------------------------------------
    def tell(self, robot: int, x: float, y: float, value: float, time: float | None = None) -> bool:
        """``robot`` measured ``value`` at ``(x, y)``: map it and re-learn.

        Args:
            robot: Its index in the team.
            x: Where it measured, metres (inside the workspace).
            y: Where it measured, metres.
            value: The measurement (a finite number, at most
                :data:`~adaptsamp.models.interface.MAX_MEASUREMENT` in magnitude).
            time: Seconds since the start (default: when its motion model says it
                has arrived and measured).

        Returns:
            False if this measurement's hyperparameter fit failed (the old ones kept).

        Raises:
            SessionError: For an unknown robot, a point outside the workspace, a
                NaN or infinite value or coordinate, or a bad time (nothing changed).
        """
        self._robot(robot)
        if not _is_number(value):
            raise SessionError(f"robot {robot}: the value must be a number, got {value!r}")
        if not math.isfinite(value):
            raise SessionError(f"robot {robot}: the value {value} is not a finite number")
        if abs(value) > MAX_MEASUREMENT:
            raise SessionError(
                f"robot {robot}: the value {value:g} is too large for a map (at most "
                f"{MAX_MEASUREMENT:g} in magnitude: the map's sums of squares must stay finite)"
            )
        state, target, length, at = self._arrival(robot, x, y, time)
        self.field_map.add_at(target, float(value), at)  # a map over time stamps it with `at`
        fit_ok = self.field_map.refit()
        self._arrive(state, target, length, at)
        self.events.append(("tell", robot, float(x), float(y), float(value), at))
        return fit_ok

    def tell_invalid(self, robot: int, x: float, y: float, time: float | None = None) -> None:
        """``robot`` measured at ``(x, y)`` but got no number: it is there, the map unchanged.

        Raises:
            SessionError: As :meth:`tell` (nothing changed).
        """
        state, target, length, at = self._arrival(robot, x, y, time)
        self._arrive(state, target, length, at)
        self.events.append(("lost", robot, float(x), float(y), at))

    def _arrival(
        self, robot: int, x: float, y: float, time: float | None
    ) -> tuple[RobotState, Tensor, float, float]:
        """The checked point, leg length and time of ``robot``'s measurement at ``(x, y)``."""
        state = self._robot(robot)
        for name, v in (("x", x), ("y", y)):
            if not _is_number(v) or not math.isfinite(v):
                raise SessionError(f"robot {robot}: {name} = {v!r} is not a finite number")
        leg = state.leg
        if leg is not None and leg.end.tolist() == [x, y]:
            target, departed = leg.end, state.departed
        else:
            target = torch.tensor([float(x), float(y)], dtype=DTYPE)
            if not bool(self.workspace.contains(target.unsqueeze(0))):
                (x_lo, y_lo), (x_hi, y_hi) = self.workspace.bounds.tolist()
                raise SessionError(
                    f"robot {robot}: ({x:g}, {y:g}) is outside the workspace "
                    f"[{x_lo:g}, {x_hi:g}] x [{y_lo:g}, {y_hi:g}]"
                )
            leg = state.motion.leg(state.position, target)
            departed = self.clock[robot]
        arrives = departed + state.busy_for(leg)
        at = arrives if time is None else self._time(state, time, departed, "it set out")
        return state, target, leg.length, at

    def _arrive(self, state: RobotState, target: Tensor, length: float, time: float) -> None:
        state.position, state.leg = target, None
        state.distance += length
        state.samples += 1
        self.measurements += 1
        self.clock[state.index] = time

    # The map -------------------------------------------------------------------
    def map(self) -> tuple[Tensor, Tensor]:
        """The posterior on the candidates: `c` mean and `c` variance of ``f``.

        Raises:
            SessionError: Before the first measurement.
        """
        prediction = self.prediction()
        return prediction.mean, prediction.variance

    def prediction(self) -> MapPrediction:
        """The map's :class:`~adaptsamp.models.MapPrediction` on the candidates.

        Raises:
            SessionError: Before the first measurement.
        """
        if self.field_map.num_samples == 0:
            raise SessionError("the session has no measurement yet: tell one first")
        return self.field_map.predict()

    @property
    def num_samples(self) -> int:
        """The measurements the map holds."""
        return self.field_map.num_samples

    def phase(self, robot: int) -> str:
        """``"opening"`` while ``robot``'s opening goes on, then ``"adaptive"``."""
        return "opening" if self.openings[self._robot(robot).index] is not None else "adaptive"

    def team_positions(self, time: float) -> Tensor:
        """`n x 2` positions of the team at ``time`` (along their legs, by their motion models)."""
        # A position mid-leg lies between two points of the workspace, but a motion
        # model's arithmetic may round it a hair outside (0 - 2e-16): clamp it back.
        positions = torch.stack([r.position_at(time) for r in self.robots])
        return positions.clamp_(*self._corners)

    def points(self) -> Tensor:
        """`n x 2` locations of the measurements told, in order (lost ones left out)."""
        told = [e[2:4] for e in self.events if e[0] == "tell"]
        return torch.tensor(told, dtype=DTYPE).reshape(-1, 2)

    # Replaying -----------------------------------------------------------------
    def apply(self, events: Iterable[Sequence[Any]]) -> None:
        """Make the calls ``events`` record (another session's :attr:`events`), in order.

        Raises:
            SessionError: An event this session refuses, or one it does not know.
        """
        calls: dict[str, Callable[..., Any]] = {
            "ask": lambda r, t: self.ask(r, t),
            "done": lambda r, t: self.ask(r, t),
            "retire": self.retire,
            "tell": self.tell,
            "lost": self.tell_invalid,
        }
        for i, event in enumerate(events):
            problem = event_problem(event)
            if problem is not None:
                raise SessionError(f"event {i}: {problem}")
            kind, *args = event
            try:
                calls[kind](*args)
            except TypeError as err:
                raise SessionError(f"event {i} ({kind}): {err}") from None

    def planning_summary(self) -> dict[str, Any]:
        """A planning run's figures: ``path_length`` (m, the team's), ``reached_end``
        (every robot stands at its end point, or has none), ``planning_s`` (seconds in the
        planners) and ``plans``; empty on the reference study's one greedy step."""
        if self.followers is None or self.graph is None:
            return {}
        reached = True
        for robot, follower in zip(self.robots, self.followers, strict=True):
            if follower.end is not None:
                at_end = self.graph.nodes[follower.end]
                reached &= bool(robot.done) and float((robot.position - at_end).norm()) <= 1e-9
        return {
            "path_length": float(sum(r.distance for r in self.robots)),
            "reached_end": reached,
            "planning_s": float(sum(f.planning_s for f in self.followers)),
            "plans": int(sum(f.plans for f in self.followers)),
        }

    def summary(self) -> dict[str, Any]:
        """The state in plain numbers: samples, hyperparameters, and per robot its position,
        pending target, samples, distance and whether it is done."""
        hp = self.field_map.hyperparameters() if self.num_samples else None
        return {
            "measurements": self.measurements,
            "samples": self.num_samples,
            "hyperparameters": None
            if hp is None
            else {"lengthscale": hp.lengthscale, "outputscale": hp.outputscale, "noise": hp.noise},
            "robots": [
                {
                    "robot": r.index,
                    "position": r.position.tolist(),
                    "heading_to": None if r.heading_to is None else r.heading_to.tolist(),
                    "phase": self.phase(r.index),
                    "samples": r.samples,
                    "distance": r.distance,
                    "time": self.clock[r.index],
                    "done": r.done,
                }
                for r in self.robots
            ],
        }

    # Checks --------------------------------------------------------------------
    def _robot(self, robot: int) -> RobotState:
        if isinstance(robot, bool) or not isinstance(robot, int):
            raise SessionError(f"robot must be a whole number, got {robot!r}")
        if not 0 <= robot < len(self.robots):
            raise SessionError(
                f"unknown robot {robot}: the team has {len(self.robots)} "
                f"(robots 0 to {len(self.robots) - 1})"
            )
        return self.robots[robot]

    def _time(self, state: RobotState, time: float, earliest: float, since: str) -> float:
        if not _is_number(time) or not math.isfinite(time):
            raise SessionError(f"robot {state.index}: time {time!r} is not a finite number")
        if time < earliest:
            raise SessionError(
                f"robot {state.index}: time {time:g} s is before {since} ({earliest:g} s)"
            )
        return float(time)

    # Choosing targets ----------------------------------------------------------
    def _next_leg(self, robot: RobotState, time: float) -> Leg | None:
        opening = self.openings[robot.index]
        if opening is not None:
            target = opening.next_target(self._request(robot, time))
            if target is not None:
                return robot.motion.leg(robot.position, target)
            self.openings[robot.index] = None
        if not self.variant.adaptive:
            return None
        if self.followers is not None:
            return self._planned_leg(robot, time)
        return robot.motion.leg(robot.position, self._adaptive_target(robot, time))

    def _planned_leg(self, robot: RobotState, time: float) -> Leg | None:
        """The leg to ``robot``'s next measurement by its planner; None once it is done
        (it has then travelled the rest of its route, to the end point if it has one)."""
        assert self.followers is not None
        follower = self.followers[robot.index]
        polyline = follower.next_leg(
            robot.position,
            robot.distance,
            lambda node, budget, carried: self._plan_request(robot, time, node, budget, carried),
        )
        if polyline is None:
            rest = follower.rest
            if rest is not None and rest.shape[0] > 1:
                leg = robot.motion.leg_along(rest)
                robot.position = rest[-1]
                robot.distance += leg.length
                self.clock[robot.index] = time + leg.duration
            return None
        if polyline.shape[0] == 1:
            return robot.motion.leg(robot.position, polyline[0])
        return robot.motion.leg_along(polyline)

    def _plan_request(
        self, robot: RobotState, time: float, node: int, budget: float, carried: float
    ) -> PlanRequest:
        """What ``robot``'s planner knows for a plan from graph node ``node``."""
        assert self.graph is not None and self.followers is not None
        decision = self._decision(robot, time)
        region = self._region(robot, time)
        allowed = region(self.graph.nodes)
        pending = [decision.pending]
        team = []
        for other in self.robots:
            if other is not robot:
                follower = self.followers[other.index]
                pending.append(follower.pending())
                if follower.node is not None and not other.done:
                    allowed[follower.node] = False
                    teammate = follower.teammate(other.distance)
                    if self.partition is None and teammate is not None:
                        team.append(teammate)  # shares the workspace: plan the work out
        allowed[node] = True if not bool(allowed.any()) else bool(allowed[node])
        end = self.followers[robot.index].end
        return PlanRequest(
            decision=decision,
            information=self.variant.path_information(decision),
            graph=self.graph,
            start=node,
            allowed=allowed,
            budget=budget,
            end=end,
            sensing=self.scenario.planning.sensing,
            carried=carried,
            pending=torch.cat(pending),
            generator=self.plan_streams[robot.index],
            team=tuple(team),
        )

    def _request(self, robot: RobotState, time: float) -> Request:
        region = self._region(robot, time)
        return Request(
            position=robot.position,
            in_region=region,
            region_candidates=self._region_candidates(robot, region),
            candidates=self.candidates,
            generator=self.walks[robot.index],
        )

    def _region_candidates(self, robot: RobotState, region: RegionTest) -> Tensor:
        """`c` bool mask of the candidates in ``robot``'s region; if it holds none (a cell
        squeezed between candidates, as a power diagram's cell of a slow robot beside a
        fast one can be), the candidate nearest to the robot (ties: lowest index)."""
        inside = region(self.candidates)
        if bool(inside.any()):
            return inside
        nearest = int(torch.argmin((self.candidates - robot.position).norm(dim=-1)))
        inside[nearest] = True
        return inside

    def _region(self, robot: RobotState, time: float) -> RegionTest:
        """Membership test of ``robot``'s region at ``time``: its cell, or the workspace."""
        workspace, partition = self.workspace, self.partition
        if partition is None:
            return lambda points: workspace.contains(points)
        targets = [r.heading_to for r in self.robots]
        sites = partition.generators.points(self.team_positions(time), targets)
        index = robot.index
        return lambda points: workspace.contains(points) & partition.contains(sites, index, points)

    def _adaptive_target(self, robot: RobotState, time: float) -> Tensor:
        return self.candidates[self.variant.choose(self._decision(robot, time))]

    def _decision(self, robot: RobotState, time: float) -> Decision:
        """What ``robot``'s variant knows now: the map, its region's candidates minus
        the others' targets, where it is and where the others are heading."""
        in_cell = self._region_candidates(robot, self._region(robot, time))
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
        if self.field_map.num_samples == 0:
            raise BadMeasurementError(
                f"robot {robot.index} has no valid measurement to map from: every "
                "measurement of the opening was NaN or infinite"
            )
        return Decision(
            model=self.field_map.model(),
            candidates=self.candidates,
            allowed=allowed,
            position=robot.position,
            pending=torch.stack(pending) if pending else self.candidates[:0],
            robot=robot.index,
            time=time,
            travel=partial(robot.motion.legs, robot.position),
        )


#: The arguments of each kind of event, after its kind: ``r`` a robot, ``n`` a finite number.
EVENT_ARGUMENTS = {"ask": "rn", "done": "rn", "retire": "r", "tell": "rnnnn", "lost": "rnnn"}


def event_problem(event: Any) -> str | None:
    """What is wrong with ``event`` as a recorded call (its shape and its types), or None.

    A recorded call is ``[kind, robot, numbers...]`` as :data:`EVENT_ARGUMENTS` says;
    whether the session accepts it (a robot of the team, a point of the workspace) is
    the call's own check when it is made.
    """
    if not isinstance(event, list | tuple) or not event:
        return f"not a call ([kind, robot, ...]): {_short(event)}"
    kind = event[0]
    if not isinstance(kind, str) or kind not in EVENT_ARGUMENTS:
        return f"unknown kind {_short(kind)}"
    want = EVENT_ARGUMENTS[kind]
    if len(event) != 1 + len(want):
        return f"{kind} takes {len(want)} arguments, not {len(event) - 1}"
    for arg, what in zip(event[1:], want, strict=True):
        if what == "r" and (isinstance(arg, bool) or not isinstance(arg, int)):
            return f"{kind}: the robot must be a whole number, not {_short(arg)}"
        if what == "n" and not (_is_number(arg) and math.isfinite(arg)):
            return f"{kind}: {_short(arg)} is not a finite number"
    return None


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _is_number(value: Any) -> bool:
    """Whether ``value`` is a real number (not a bool, a string or a tensor)."""
    if type(value) is float:  # the common case, without the abstract class's check
        return True
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


__getattr__ = renamed(__name__, {"Session": "adaptsamp.engine.team_session.TeamSession"})
