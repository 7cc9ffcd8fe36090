"""Motion models: where a robot is along a leg between waypoints, and how long it takes."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from torch import Tensor

from adaptsamp.options import Positive
from adaptsamp.registry import Registry


@dataclass(frozen=True)
class Leg:
    """One move between waypoints.

    Args:
        start: `d` Tensor, where the leg starts.
        end: `d` Tensor, where it ends.
        length: Distance travelled in metres.
        duration: Travel time in seconds.
    """

    start: Tensor
    end: Tensor
    length: float
    duration: float


class MotionModel(ABC):
    """Plans a leg between two points and tells where the robot is along it.

    The engine's clock advances by a leg's :attr:`Leg.duration` (plus the
    robot's sampling time); what the leg costs is the cost model's business.
    """

    @abstractmethod
    def leg(self, start: Tensor, end: Tensor) -> Leg:
        """The leg from `d` ``start`` to `d` ``end``."""

    @abstractmethod
    def position(self, leg: Leg, elapsed: float) -> Tensor:
        """`d` position ``elapsed`` seconds after the leg began (clamped to its ends)."""


class StraightLine(MotionModel):
    """Straight line at constant speed; a leg's length is the Euclidean distance.

    Args:
        speed: Speed in metres per second.
    """

    def __init__(self, speed: Positive) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        self.speed = float(speed)

    def leg(self, start: Tensor, end: Tensor) -> Leg:
        """Straight leg; its length is the Euclidean distance."""
        length = float((end - start).norm())
        return Leg(start, end, length, length / self.speed)

    def position(self, leg: Leg, elapsed: float) -> Tensor:
        """Linear interpolation along the leg."""
        if leg.duration <= 0 or elapsed >= leg.duration:
            return leg.end
        frac = max(elapsed, 0.0) / leg.duration
        return leg.start + frac * (leg.end - leg.start)


MOTION_MODELS: Registry[MotionModel] = Registry("motion_model", base=MotionModel)
MOTION_MODELS.add("straight_line", StraightLine)
