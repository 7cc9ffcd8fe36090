"""Cost models: what a leg plus a measurement costs, and the battery that pays for it."""

from __future__ import annotations

from abc import ABC, abstractmethod

from adaptsamp.robots.motion import Leg


class CostModel(ABC):
    """Charges legs and measurements against a budget; never overspends it."""

    @abstractmethod
    def cost(self, leg: Leg) -> float:
        """Budget consumed by travelling ``leg`` and measuring at its end."""

    @property
    @abstractmethod
    def budget(self) -> float:
        """The full budget at the start of a run."""


class TimeBudget(CostModel):
    """Battery as a time budget: travel time plus a fixed time per sample (SPEC 5).

    Args:
        battery_s: Battery life in seconds.
        sample_time_s: Time to measure, update the model and ask for the next point.
    """

    def __init__(self, battery_s: float, sample_time_s: float) -> None:
        if battery_s <= 0:
            raise ValueError(f"battery_s must be > 0, got {battery_s}")
        if sample_time_s <= 0:
            raise ValueError(f"sample_time_s must be > 0, got {sample_time_s}")
        self.battery_s = float(battery_s)
        self.sample_time_s = float(sample_time_s)

    @property
    def budget(self) -> float:
        """Battery life in seconds."""
        return self.battery_s

    def cost(self, leg: Leg) -> float:
        """Seconds of battery for the leg and the measurement after it."""
        return leg.duration + self.sample_time_s


class Battery:
    """A robot's remaining budget under a cost model.

    Args:
        model: The cost model.
    """

    def __init__(self, model: CostModel) -> None:
        self.model = model
        self.remaining = model.budget

    def can_afford(self, leg: Leg) -> bool:
        """Whether the leg and its measurement fit in what is left."""
        # A hair of tolerance so a leg that exactly empties the battery still fits.
        return self.model.cost(leg) <= self.remaining + 1e-9

    def spend(self, leg: Leg) -> float:
        """Pay for the leg and its measurement; returns the cost."""
        if not self.can_afford(leg):
            raise ValueError("the battery cannot pay for this leg and measurement")
        cost = self.model.cost(leg)
        self.remaining -= cost
        return cost
