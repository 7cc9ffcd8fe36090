"""A robot's specification (what it is) and its state during a run (where it is)."""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
from torch import Tensor

from adaptsamp.registry import Component
from adaptsamp.robots.cost import Battery
from adaptsamp.robots.motion import Leg, MotionModel, RouteLeg


@dataclass(frozen=True)
class RobotSpec:
    """What a robot is: where it starts, how it moves, what a measurement takes, its budget.

    Args:
        start: ``(x, y)`` start position in metres.
        sample_time_s: Seconds per measurement (measure, update the map, ask for the next point).
        motion: Its motion model (``adaptsamp.robots.MOTION_MODELS``) with options.
        cost: Its cost model (``adaptsamp.robots.COST_MODELS``) with options.
        name: Label in the records.
    """

    start: tuple[float, float]
    sample_time_s: float
    motion: Component
    cost: Component = field(default_factory=lambda: Component("time_budget"))
    name: str = "robot"


def straight_line(speed: float) -> Component:
    """The straight-line motion model at ``speed`` m/s."""
    return Component("straight_line", {"speed": speed})


#: The single-robot runs' UAV. The study gives only the 500 s battery; speed and
#: time per sample are estimated from its reported sample counts and distances.
UAV = RobotSpec(start=(4.5, 0.0), sample_time_s=2.15, motion=straight_line(3.6), name="uav")
UGV_STARTS = [(3.0, 2.0), (3.0, 10.0), (7.0, 7.0)]
#: The multi-robot runs' three UGVs (500 s batteries; speed and time per sample estimated).
UGVS = [
    RobotSpec(start=s, sample_time_s=3.2, motion=straight_line(0.8), name=f"ugv{i}")
    for i, s in enumerate(UGV_STARTS)
]


@dataclass
class RobotState:
    """A robot during a run: position, budget, distance and the leg under way.

    Args:
        index: Position in the team (ties between robots go to the lower index).
        spec: The robot's specification.
        motion: Its motion model.
        battery: Its budget under its cost model.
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
        if isinstance(self.leg, RouteLeg):
            return self.motion.position_along(self.leg, time - self.departed)
        return self.motion.position(self.leg, time - self.departed)

    @property
    def heading_to(self) -> Tensor | None:
        """`d` target of the leg under way (until its measurement ends), else None."""
        return None if self.leg is None else self.leg.end

    def busy_for(self, leg: Leg) -> float:
        """Seconds from setting out on ``leg`` to the end of the measurement at its end."""
        return leg.duration + self.spec.sample_time_s
