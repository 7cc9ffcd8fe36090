"""Cost models: a robot's budget in its own unit, and what a leg plus a measurement costs.

A cost model never moves the clock: the engine advances simulated time by the
motion model's leg duration plus the robot's sampling time. The cost model
only says how much of its budget (seconds, joules, metres) that leg and the
measurement at its end use, so that a robot never starts what it cannot pay for.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import torch

from adaptsamp.options import Distance, Duration, Energy, NonNegativeEnergy, NonNegativePower
from adaptsamp.registry import Registry
from adaptsamp.robots.motion import Leg

#: Slack on affordability, so a leg that exactly empties the battery still fits.
AFFORD_TOLERANCE = 1e-9


class CostModel(ABC):
    """Charges legs and measurements against a budget.

    Attributes:
        unit: The budget's unit, for the records (``"s"``, ``"J"``, ``"m"``).
    """

    unit: str = ""

    @property
    @abstractmethod
    def budget(self) -> float:
        """The full budget at the start of a run."""

    @abstractmethod
    def cost(self, leg: Leg, sample_time_s: float) -> float:
        """Budget used by travelling ``leg`` and then measuring for ``sample_time_s``."""

    def max_samples(self, sample_time_s: float) -> float:
        """The most measurements the full budget can pay for (``inf`` if they cost nothing).

        The budget over the cost of measuring where the robot stands (no leg is
        cheaper than none). The engine's run-level guard takes it as a robot's limit.
        """
        least = self.cost(_STAY, sample_time_s)
        ratio = (self.budget + AFFORD_TOLERANCE) / least if least > 0 else math.inf
        return float(math.floor(ratio)) if math.isfinite(ratio) else math.inf

    def max_time_s(self, sample_time_s: float) -> float:
        """The longest simulated time the full budget can last (``inf`` if it cannot say)."""
        return math.inf


#: A leg of no length: measuring again where the robot stands.
_STAY = Leg(torch.zeros(2, dtype=torch.float64), torch.zeros(2, dtype=torch.float64), 0.0, 0.0)


def _positive(name: str, value: float) -> None:
    if not value > 0:
        raise ValueError(f"{name} must be > 0, got {value}")


class TimeBudget(CostModel):
    """A battery that lasts a fixed time: travel time plus the sampling time (the study's).

    Args:
        battery_s: Battery life in seconds, in (0, 1e6].
    """

    unit = "s"

    def __init__(self, battery_s: Duration = 500.0) -> None:
        _positive("battery_s", battery_s)
        self.battery_s = float(battery_s)

    @property
    def budget(self) -> float:
        """Battery life in seconds."""
        return self.battery_s

    def max_time_s(self, sample_time_s: float) -> float:
        """``battery_s``: the battery is the robot's time."""
        return self.battery_s + AFFORD_TOLERANCE

    def cost(self, leg: Leg, sample_time_s: float) -> float:
        """Seconds of battery for the leg and the measurement after it."""
        return leg.duration + sample_time_s


class EnergyBudget(CostModel):
    """A battery of given energy: joules per metre travelled and per measurement, plus power
    drawn all the time (a UAV's hover, a ground robot's electronics).

    Args:
        capacity_j: Usable battery energy in joules, in (0, 1e10].
        j_per_m: Energy per metre travelled, in [0, 1e10] J/m.
        j_per_sample: Energy per measurement (the sensor, the radio), in [0, 1e10] J.
        power_w: Power drawn while travelling and while measuring, in [0, 1e6] W.
    """

    unit = "J"

    def __init__(
        self,
        capacity_j: Energy,
        j_per_m: NonNegativeEnergy = 0.0,
        j_per_sample: NonNegativeEnergy = 0.0,
        power_w: NonNegativePower = 0.0,
    ) -> None:
        _positive("capacity_j", capacity_j)
        if min(j_per_m, j_per_sample, power_w) < 0:
            raise ValueError("j_per_m, j_per_sample and power_w must be >= 0")
        if not (j_per_sample > 0 or power_w > 0):
            raise ValueError("a measurement must cost energy: set j_per_sample or power_w > 0")
        self.capacity_j = float(capacity_j)
        self.j_per_m = float(j_per_m)
        self.j_per_sample = float(j_per_sample)
        self.power_w = float(power_w)

    @property
    def budget(self) -> float:
        """Battery energy in joules."""
        return self.capacity_j

    def max_time_s(self, sample_time_s: float) -> float:
        """With power drawn all the time, the battery lasts ``capacity_j / power_w``."""
        return self.capacity_j / self.power_w + AFFORD_TOLERANCE if self.power_w > 0 else math.inf

    def cost(self, leg: Leg, sample_time_s: float) -> float:
        """Joules for the leg and the measurement after it."""
        moving = self.j_per_m * leg.length
        return moving + self.j_per_sample + self.power_w * (leg.duration + sample_time_s)


class DistanceBudget(CostModel):
    """A budget of distance travelled (a tether, a fuel range), plus a distance
    equivalent per measurement.

    Args:
        max_m: Distance the robot may travel, in metres, in (0, 1e7].
        m_per_sample: Budget charged per measurement, in metres, in (0, 1e7]: what
            measuring costs in distance terms. It must be > 0, or a robot that keeps
            measuring where it stands would never spend its budget.
    """

    unit = "m"

    def __init__(self, max_m: Distance, m_per_sample: Distance) -> None:
        _positive("max_m", max_m)
        _positive("m_per_sample", m_per_sample)
        self.max_m = float(max_m)
        self.m_per_sample = float(m_per_sample)

    @property
    def budget(self) -> float:
        """The distance budget in metres."""
        return self.max_m

    def cost(self, leg: Leg, sample_time_s: float) -> float:
        """Metres of budget for the leg and the measurement after it."""
        return leg.length + self.m_per_sample


class Battery:
    """A robot's remaining budget under a cost model.

    Args:
        model: The cost model.
        sample_time_s: The robot's time per measurement.
    """

    def __init__(self, model: CostModel, sample_time_s: float) -> None:
        self.model = model
        self.sample_time_s = float(sample_time_s)
        self.remaining = model.budget

    @property
    def used(self) -> float:
        """Budget spent so far, in the cost model's unit."""
        return self.model.budget - self.remaining

    def can_afford(self, leg: Leg) -> bool:
        """Whether the leg and its measurement fit in what is left."""
        return self.model.cost(leg, self.sample_time_s) <= self.remaining + AFFORD_TOLERANCE

    def spend(self, leg: Leg) -> float:
        """Pay for the leg and its measurement; returns the cost."""
        if not self.can_afford(leg):
            raise ValueError("the battery cannot pay for this leg and measurement")
        cost = self.model.cost(leg, self.sample_time_s)
        self.remaining -= cost
        return cost


COST_MODELS: Registry[CostModel] = Registry("cost_model", base=CostModel)
COST_MODELS.add("time_budget", TimeBudget)
COST_MODELS.add("energy", EnergyBudget)
COST_MODELS.add("distance_budget", DistanceBudget)
