"""The run-level guard: every run ends, at a limit derived from its team and stated."""

import math

import pytest
import torch

from adaptsamp.acquisition import VARIANTS, AcquisitionSettings
from adaptsamp.engine import RunSetup, Simulation
from adaptsamp.engine.limits import FALLBACK_MAX_SAMPLES, RobotLimit, RunLimitError, RunLimits
from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import FitSettings
from adaptsamp.robots import COST_MODELS, UAV, CostModel, RobotSpec, make_robot_state
from adaptsamp.scenarios import random_walk_first
from adaptsamp.workspace import Workspace


class Free(CostModel):
    """A cost model that never runs out (a plugin's bug the guard must survive)."""

    def __init__(self, battery_s: float, sample_time_s: float) -> None:
        self.sample_time_s = sample_time_s

    @property
    def budget(self) -> float:
        return 1.0

    def cost(self, leg):
        return 0.0


COST_MODELS.add("test_free", Free)


def simulation(robot: RobotSpec, limits: RunLimits | None = None) -> Simulation:
    ws = Workspace()
    field = WiFiPathLoss(ws.bounds, source=(4.0, 7.0))
    scenario = random_walk_first(ws.bounds, [robot], walk_samples=3)
    variant = VARIANTS.build("MaxVar", settings=AcquisitionSettings())
    setup = RunSetup(field, ws, scenario, "MaxVar", FitSettings(), 1, limits or RunLimits())
    return Simulation(setup, variant)


def test_the_time_budget_states_its_limits():
    limit = RobotLimit.of(make_robot_state(0, UAV), RunLimits())
    assert limit.max_samples == math.floor(500 / 2.15) == 232
    assert limit.max_time_s == pytest.approx(500.0)
    assert limit.samples_from == ("what TimeBudget(battery_s=500, sample_time_s=2.15) can pay for")


def test_the_runs_settings_override_the_cost_models_limits():
    limit = RobotLimit.of(make_robot_state(0, UAV), RunLimits(max_samples=7, max_time_s=9.5))
    assert (limit.max_samples, limit.max_time_s) == (7, 9.5)
    assert (limit.samples_from, limit.time_from) == ("run.max_samples", "run.max_time_s")


def test_a_cost_model_that_states_no_limit_gets_the_fallback():
    free = RobotSpec(start=(4.5, 0.0), speed=3.6, battery_s=1, sample_time_s=1, cost="test_free")
    limit = RobotLimit.of(make_robot_state(0, free), RunLimits())
    assert limit.max_samples == FALLBACK_MAX_SAMPLES and limit.max_time_s == math.inf


def test_a_run_whose_battery_never_runs_out_stops_at_its_limit():
    free = RobotSpec(start=(4.5, 0.0), speed=3.6, battery_s=1, sample_time_s=1, cost="test_free")
    sim = simulation(free, RunLimits(max_samples=12))
    with pytest.raises(RunLimitError) as err:
        sim.run()
    assert str(err.value) == (
        "robot 0 would take measurement 13, past its limit of 12 (run.max_samples); "
        "set run.max_samples to allow more"
    )
    assert len(sim.record.rows) == 12


def test_an_infinite_battery_stops_at_the_time_limit():
    endless = RobotSpec(start=(4.5, 0.0), speed=3.6, battery_s=math.inf, sample_time_s=2.0)
    sim = simulation(endless, RunLimits(max_time_s=30.0))
    with pytest.raises(
        RunLimitError, match=r"would measure at 3\d\.?\d* s, past its limit of 30 s"
    ):
        sim.run()
    assert sim.record.rows[-1].time_s <= 30.0


def test_an_infinite_battery_without_settings_still_ends():
    endless = RobotSpec(start=(4.5, 0.0), speed=3.6, battery_s=math.inf, sample_time_s=2.0)
    limit = RobotLimit.of(make_robot_state(0, endless), RunLimits())
    assert limit.max_samples == FALLBACK_MAX_SAMPLES
    assert "states none" in limit.samples_from


def test_a_run_within_its_battery_never_meets_the_guard():
    # The derived limits are what the battery can pay for: never reached first.
    short = RobotSpec(start=(4.5, 0.0), speed=3.6, battery_s=21.5, sample_time_s=2.15)
    record = simulation(short).run()
    limit = RobotLimit.of(make_robot_state(0, short), RunLimits())
    assert len(record.rows) <= limit.max_samples == 10
    assert torch.tensor([r.time_s for r in record.rows]).max() <= limit.max_time_s
