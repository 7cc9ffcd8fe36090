"""Motion models: how a robot gets from one waypoint to the next."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from torch import Tensor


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
    """Plans a leg between two points and tells where the robot is along it."""

    @abstractmethod
    def leg(self, start: Tensor, end: Tensor) -> Leg:
        """The leg from `d` ``start`` to `d` ``end``."""

    @abstractmethod
    def position(self, leg: Leg, elapsed: float) -> Tensor:
        """`d` position ``elapsed`` seconds after the leg began (clamped to its end)."""


class StraightLine(MotionModel):
    """Straight line at constant speed (SPEC 5).

    Args:
        speed: Speed in metres per second.
    """

    def __init__(self, speed: float) -> None:
        if speed <= 0:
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
