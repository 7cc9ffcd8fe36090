"""A run's spec: everything that defines one run, fully resolved; its hash is the run id."""

from __future__ import annotations

import hashlib
import json
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ConfigDict

from adaptsamp.config.schema import (
    ModelConfig,
    PlanningConfig,
    Point,
    RecordConfig,
    RunConfig,
    WorkspaceConfig,
)
from adaptsamp.registry import Component
from adaptsamp.robots import RobotSpec
from adaptsamp.scenarios import Scenario

if TYPE_CHECKING:
    pass

#: Changes whenever a change of the code would change a run's results: it is part of
#: every run's id, so a study directory is never resumed with runs of older code.
ALGORITHM_VERSION = 3  # 3: run files gain the valid column, their run id and row count


class RunSpec(BaseModel):
    """Everything that defines one run, fully resolved; its hash is the ``run_id``."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)
    study: str
    scenario: str
    variant: Component
    source: Point | None
    trial: int
    seed: int
    workspace: WorkspaceConfig
    field: Component
    model: ModelConfig
    team: tuple[RobotSpec, ...]
    opening: Component
    partition: Component | None
    record: RecordConfig = RecordConfig()
    run: RunConfig = RunConfig()
    #: How its robots plan; None: the reference study's one greedy step.
    planning: PlanningConfig | None = None

    @property
    def run_id(self) -> str:
        """A stable 16-hex-digit id of what makes the run's results.

        It hashes the run's settings that differ from the defaults (so a new
        option with a default changes no id), its seed, and
        :data:`ALGORITHM_VERSION` (so results of older code are never reused).
        The study's name is not part of it.
        """
        payload = json.dumps(
            {"algorithm": ALGORITHM_VERSION, **self.identity()}, sort_keys=True, default=str
        )
        return hashlib.sha256(payload.encode()).hexdigest()[:16]

    def identity(self) -> dict[str, Any]:
        """What the run id hashes: every setting that differs from its default."""
        dump = self.model_dump(mode="json", exclude_defaults=True, exclude={"study"})
        dump["variant"] = _plain_component(self.variant, with_label=False)
        dump["field"] = _plain_component(self.field)
        dump["opening"] = _plain_component(self.opening)
        dump["partition"] = _plain_component(self.partition)
        dump["team"] = [_robot_identity(r) for r in self.team]
        if self.planning is not None:
            plan = self.planning.model_dump(mode="json", exclude_defaults=True)
            plan["planner"] = _plain_component(self.planning.planner, with_label=False)
            dump["planning"] = plan
        return dump

    def info(self) -> dict[str, Any]:
        """Run-level columns repeated on every row of the run's table."""
        sx, sy = self.source if self.source is not None else (float("nan"), float("nan"))
        return {
            "run_id": self.run_id,
            "scenario": self.scenario,
            "variant": self.label,
            "source_x": float(sx),
            "source_y": float(sy),
            "trial": self.trial,
            "seed": self.seed,
            **({} if self.planning is None else {"planner": self.planning.planner.title}),
        }

    @property
    def label(self) -> str:
        """How tables and the report name the run's variant: its title, and on a planning
        run its planner's too (``MaxVar · lookahead(depth=3)``), so that the runs of
        two planners are never one group."""
        if self.planning is None:
            return self.variant.title
        return f"{self.variant.title} · {self.planning.planner.title}"

    def scenario_setup(self) -> Scenario:
        """The run's scenario: its team, opening, partition and planning."""
        if self.planning is None:
            return Scenario(self.scenario, self.team, self.opening, self.partition)
        planning = self.planning.planning()
        return Scenario(self.scenario, self.team, self.opening, self.partition, planning)


def _plain_component(c: Component | None, with_label: bool = True) -> Any:
    if c is None:
        return None
    plain = c.to_config()
    if not with_label and isinstance(plain, dict):
        plain.pop("label", None)
        if set(plain) == {"name"}:
            plain = plain["name"]
    return plain


def _robot_identity(robot: RobotSpec) -> dict[str, Any]:
    return {
        "start": list(robot.start),
        "sample_time_s": robot.sample_time_s,
        "motion": _plain_component(robot.motion),
        "cost": _plain_component(robot.cost),
    }
