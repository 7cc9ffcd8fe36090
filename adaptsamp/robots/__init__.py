"""Robots: specifications, motion models and cost models (all pluggable)."""

from adaptsamp.registry import Registry
from adaptsamp.robots.cost import Battery, CostModel, TimeBudget
from adaptsamp.robots.motion import Leg, MotionModel, StraightLine
from adaptsamp.robots.robot import UAV, UGVS, RobotSpec, RobotState

MOTION_MODELS: Registry[MotionModel] = Registry("motion_model")
MOTION_MODELS.add("straight_line", StraightLine, description="constant speed, straight legs")

COST_MODELS: Registry[CostModel] = Registry("cost_model")
COST_MODELS.add("time_budget", TimeBudget, description="travel time + fixed time per sample")


def make_robot_state(index: int, spec: RobotSpec) -> RobotState:
    """A fresh :class:`RobotState` for ``spec``, its models built from the registries."""
    motion = MOTION_MODELS.build(spec.motion, speed=spec.speed, **spec.motion_options)
    cost = COST_MODELS.build(
        spec.cost,
        battery_s=spec.battery_s,
        sample_time_s=spec.sample_time_s,
        **spec.cost_options,
    )
    return RobotState(index=index, spec=spec, motion=motion, battery=Battery(cost))


__all__ = [
    "COST_MODELS",
    "MOTION_MODELS",
    "UAV",
    "UGVS",
    "Battery",
    "CostModel",
    "Leg",
    "MotionModel",
    "RobotSpec",
    "RobotState",
    "StraightLine",
    "TimeBudget",
    "make_robot_state",
]
