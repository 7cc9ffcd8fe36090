"""Robots: specifications, teams, motion models and cost models (all pluggable)."""

from adaptsamp.robots.cost import (
    COST_MODELS,
    Battery,
    CostModel,
    DistanceBudget,
    EnergyBudget,
    TimeBudget,
)
from adaptsamp.robots.motion import MOTION_MODELS, Leg, MotionModel, StraightLine
from adaptsamp.robots.robot import UAV, UGVS, RobotSpec, RobotState, straight_line
from adaptsamp.robots.team import Team, override_team


def make_robot_state(index: int, spec: RobotSpec) -> RobotState:
    """A fresh :class:`RobotState` for ``spec``, its models built from the registries."""
    motion = MOTION_MODELS.build(spec.motion)
    battery = Battery(COST_MODELS.build(spec.cost), spec.sample_time_s)
    return RobotState(index=index, spec=spec, motion=motion, battery=battery)


__all__ = [
    "COST_MODELS",
    "MOTION_MODELS",
    "UAV",
    "UGVS",
    "Battery",
    "CostModel",
    "DistanceBudget",
    "EnergyBudget",
    "Leg",
    "MotionModel",
    "RobotSpec",
    "RobotState",
    "StraightLine",
    "Team",
    "TimeBudget",
    "make_robot_state",
    "override_team",
    "straight_line",
]
