"""Motion models: where a robot is along a leg between waypoints, and how long it takes."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import torch
from torch import Tensor

from adaptsamp.options import Speed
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


@dataclass(frozen=True)
class RouteLeg(Leg):
    """A leg along a polyline (a route on a graph, :meth:`MotionModel.leg_along`).

    Args:
        via: `k x d` Tensor of the polyline's vertices, its start and end included.
    """

    via: Tensor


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

    def leg_along(self, vertices: Tensor) -> Leg:
        """The leg that follows the `k x d` polyline ``vertices`` (k >= 2): its pieces'
        lengths and durations summed."""
        pieces = [self.leg(a, b) for a, b in zip(vertices[:-1], vertices[1:], strict=True)]
        if len(pieces) == 1:
            return pieces[0]
        length = sum(p.length for p in pieces)
        duration = sum(p.duration for p in pieces)
        return RouteLeg(vertices[0], vertices[-1], length, duration, vertices)

    def position_along(self, leg: Leg, elapsed: float) -> Tensor:
        """`d` position ``elapsed`` seconds into a leg along a polyline: on the piece the
        time falls in, by this model's own :meth:`position`."""
        if not isinstance(leg, RouteLeg):
            return self.position(leg, elapsed)
        for a, b in zip(leg.via[:-1], leg.via[1:], strict=True):
            piece = self.leg(a, b)
            if elapsed < piece.duration:
                return self.position(piece, elapsed)
            elapsed -= piece.duration
        return leg.end

    def legs(self, start: Tensor, ends: Tensor) -> tuple[Tensor, Tensor]:
        """Lengths (m) and durations (s) of the legs from `d` ``start`` to each of `n x d`
        ``ends``: two `n` float64 Tensors (what a travel-aware variant weighs)."""
        legs = [self.leg(start, end) for end in ends]
        lengths = torch.tensor([leg.length for leg in legs], dtype=torch.float64)
        return lengths, torch.tensor([leg.duration for leg in legs], dtype=torch.float64)


class StraightLine(MotionModel):
    """Straight line at constant speed; a leg's length is the Euclidean distance.

    Args:
        speed: Speed in metres per second, in (0, 100].
    """

    def __init__(self, speed: Speed) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        self.speed = float(speed)

    def leg(self, start: Tensor, end: Tensor) -> Leg:
        """Straight leg; its length is the Euclidean distance."""
        length = float((end - start).norm())
        return Leg(start, end, length, length / self.speed)

    def legs(self, start: Tensor, ends: Tensor) -> tuple[Tensor, Tensor]:
        """Euclidean lengths and their times at :attr:`speed`, all at once."""
        lengths = (ends - start).to(torch.float64).norm(dim=-1)
        return lengths, lengths / self.speed

    def position(self, leg: Leg, elapsed: float) -> Tensor:
        """Linear interpolation along the leg."""
        if leg.duration <= 0 or elapsed >= leg.duration:
            return leg.end
        frac = max(elapsed, 0.0) / leg.duration
        return leg.start + frac * (leg.end - leg.start)


MOTION_MODELS: Registry[MotionModel] = Registry("motion_model", base=MotionModel)
MOTION_MODELS.add("straight_line", StraightLine)
