"""A robot's specification and its state during a run."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import torch
from torch import Tensor

from adaptsamp.robots.cost import Battery
from adaptsamp.robots.motion import Leg, MotionModel


@dataclass(frozen=True)
class RobotSpec:
    """What a robot is: where it starts, how it moves, what its battery holds.

    Args:
        start: ``(x, y)`` start position in metres.
        speed: Travel speed in m/s.
        battery_s: Battery life in seconds.
        sample_time_s: Seconds per measurement (measure, update, ask).
        motion: Name of the motion model (``adaptsamp.robots.MOTION_MODELS``).
        cost: Name of the cost model (``adaptsamp.robots.COST_MODELS``).
        name: Label in the records.
    """

    start: tuple[float, float]
    speed: float
    battery_s: float
    sample_time_s: float
    motion: str = "straight_line"
    cost: str = "time_budget"
    name: str = "robot"
    motion_options: dict[str, Any] = field(default_factory=dict)
    cost_options: dict[str, Any] = field(default_factory=dict)


#: SPEC 5 defaults, estimated from the study's sample counts and distances.
UAV = RobotSpec(start=(4.5, 0.0), speed=3.6, battery_s=500.0, sample_time_s=2.15, name="uav")
UGV_STARTS = [(3.0, 2.0), (3.0, 10.0), (7.0, 7.0)]
UGVS = [
    RobotSpec(start=s, speed=0.8, battery_s=500.0, sample_time_s=3.2, name=f"ugv{i}")
    for i, s in enumerate(UGV_STARTS)
]


@dataclass
class RobotState:
    """A robot during a run: position, battery, distance and the leg under way.

    Args:
        index: Position in the team (ties between robots go to the lower index).
        spec: The robot's specification.
        motion: Its motion model.
        battery: Its battery.
    """

    index: int
    spec: RobotSpec
    motion: MotionModel
    battery: Battery
    position: Tensor = field(init=False)
    distance: float = 0.0
    samples: int = 0
    leg: Leg | None = None
    departed: float = 0.0
    done: bool = False

    def __post_init__(self) -> None:
        self.position = torch.tensor(self.spec.start, dtype=torch.float64)

    def position_at(self, time: float) -> Tensor:
        """`d` position at simulated ``time`` (along the current leg, if any)."""
        if self.leg is None:
            return self.position
        return self.motion.position(self.leg, time - self.departed)

    @property
    def heading_to(self) -> Tensor | None:
        """`d` target of the leg under way (until its measurement ends), else None."""
        return None if self.leg is None else self.leg.end
