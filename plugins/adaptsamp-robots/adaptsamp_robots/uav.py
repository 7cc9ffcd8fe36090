"""A multirotor UAV: straight legs flown with a trapezoidal speed profile, and its hover power.

**Motion.** The UAV starts each leg at rest (it hovers while it measures),
accelerates at ``a`` up to its cruise ``speed`` ``v``, cruises, and brakes at
``b`` to stop over the target. A leg of length ``L`` takes

    T = v / a + v / b + (L - v^2 / (2a) - v^2 / (2b)) / v     if L >= v^2 / (2a) + v^2 / (2b),
    T = v_p / a + v_p / b,  v_p = sqrt(2 L a b / (a + b))      otherwise (it never reaches v),

so short hops cost relatively more time than at constant speed.

**Energy.** A hovering rotorcraft's ideal induced power, from momentum
theory, is ``P = (m g)^1.5 / sqrt(2 rho A)`` for a mass ``m``, air density
``rho`` and total rotor disc area ``A``; real rotors need ``P / FM`` (their
figure of merit ``FM``, about 0.5-0.7 for small propellers). The UAV draws
that power for all of its time aloft -- flying a leg and hovering while it
measures -- plus optional joules per metre (extra drag in forward flight)
and per measurement (the sensor, the radio).
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import Field, Strict
from torch import Tensor

from adaptsamp.options import (
    Acceleration,
    Energy,
    Interval,
    NonNegativeEnergy,
    Positive,
    Power,
    Speed,
)
from adaptsamp.robots import CostModel, Leg, MotionModel

#: Standard gravity, m/s^2.
G = 9.80665
#: An efficiency in (0, 1].
Efficiency = Annotated[float, Strict(), Field(gt=0, le=1, allow_inf_nan=False)]
#: A take-off mass in kg: (0, 1000].
Mass = Annotated[Positive, Interval(le=1000.0)]
#: The rotors' disc area in m^2: (0, 1000].
RotorArea = Annotated[Positive, Interval(le=1000.0)]
#: The air's density in kg/m^3: (0, 100].
Density = Annotated[Positive, Interval(le=100.0)]


class TrapezoidalFlight(MotionModel):
    """Straight legs from rest to rest: accelerate, cruise, decelerate.

    Args:
        speed: Cruise speed ``v`` in m/s, in (0, 100].
        acceleration: ``a``, m/s^2, in (0, 100].
        deceleration: ``b``, m/s^2, in (0, 100] (None: the same as ``acceleration``).
    """

    def __init__(
        self,
        speed: Speed,
        acceleration: Acceleration = 2.0,
        deceleration: Acceleration | None = None,
    ) -> None:
        braking = acceleration if deceleration is None else deceleration
        if not min(speed, acceleration, braking) > 0:
            raise ValueError("speed, acceleration and deceleration must be > 0")
        self.speed, self.acceleration, self.deceleration = speed, acceleration, braking

    def profile(self, length: float) -> tuple[float, float, float, float]:
        """Peak speed and the seconds spent accelerating, cruising and braking on a leg."""
        v, a, b = self.speed, self.acceleration, self.deceleration
        ramps = v * v / (2 * a) + v * v / (2 * b)
        if length >= ramps:
            return v, v / a, (length - ramps) / v, v / b
        peak = math.sqrt(2 * length * a * b / (a + b))
        return peak, peak / a, 0.0, peak / b

    def leg(self, start: Tensor, end: Tensor) -> Leg:
        """The straight leg; its duration from the speed profile."""
        length = float((end - start).norm())
        _, up, cruise, down = self.profile(length)
        return Leg(start, end, length, up + cruise + down)

    def distance(self, length: float, elapsed: float) -> float:
        """Metres flown ``elapsed`` seconds into a leg of ``length`` metres."""
        peak, up, cruise, down = self.profile(length)
        t = min(max(elapsed, 0.0), up + cruise + down)
        if t <= up:
            return 0.5 * self.acceleration * t * t
        if t <= up + cruise:
            return 0.5 * peak * up + peak * (t - up)
        left = up + cruise + down - t
        return length - 0.5 * self.deceleration * left * left

    def position(self, leg: Leg, elapsed: float) -> Tensor:
        """Along the straight line by the distance the profile has flown."""
        if leg.length <= 0 or elapsed >= leg.duration:
            return leg.end
        return leg.start + (leg.end - leg.start) * (self.distance(leg.length, elapsed) / leg.length)


class HoverEnergy(CostModel):
    """A multirotor's battery: hover power for all the time aloft, plus per metre and sample.

    ``cost = P (T_leg + t_sample) + j_per_m L + j_per_sample``, with ``P``
    from momentum theory (module docs) unless ``hover_w`` gives it.

    Args:
        capacity_j: Usable battery energy, J, in (0, 1e10] (the default lasts about
            500 s hovering with the default airframe).
        mass_kg: Take-off mass ``m``, kg, in (0, 1000].
        rotor_area_m2: Total disc area ``A`` of the rotors, m^2, in (0, 1000] (four
            24 cm propellers: 0.18).
        figure_of_merit: ``FM``, ideal over actual hover power, in (0, 1].
        air_density: ``rho``, kg/m^3, in (0, 100].
        hover_w: Measured hover power, W, in (0, 1e6]; replaces the estimate from
            the airframe when given.
        j_per_m: Extra energy per metre flown (forward-flight drag), J/m, in [0, 1e10].
        j_per_sample: Energy per measurement (the sensor, the radio), J, in [0, 1e10].
    """

    unit = "J"

    def __init__(
        self,
        capacity_j: Energy = 70_000.0,
        mass_kg: Mass = 1.5,
        rotor_area_m2: RotorArea = 0.18,
        figure_of_merit: Efficiency = 0.6,
        air_density: Density = 1.225,
        hover_w: Power | None = None,
        j_per_m: NonNegativeEnergy = 0.0,
        j_per_sample: NonNegativeEnergy = 0.0,
    ) -> None:
        if not capacity_j > 0:
            raise ValueError(f"capacity_j must be > 0, got {capacity_j}")
        self.capacity_j = float(capacity_j)
        if hover_w is None:
            ideal = (mass_kg * G) ** 1.5 / math.sqrt(2 * air_density * rotor_area_m2)
            hover_w = ideal / figure_of_merit
        self.hover_w = float(hover_w)
        self.j_per_m, self.j_per_sample = float(j_per_m), float(j_per_sample)

    @property
    def budget(self) -> float:
        """Battery energy in joules."""
        return self.capacity_j

    def cost(self, leg: Leg, sample_time_s: float) -> float:
        """Joules for flying ``leg`` and hovering to measure at its end."""
        aloft = leg.duration + sample_time_s
        return self.hover_w * aloft + self.j_per_m * leg.length + self.j_per_sample
