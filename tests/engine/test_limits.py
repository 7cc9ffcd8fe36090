"""The run-level guard: every run ends, at a limit derived from its team and stated."""

import math

import pytest

from adaptsamp.acquisition import VARIANTS
from adaptsamp.engine import RunSetup, Simulation
from adaptsamp.engine.limits import FALLBACK_MAX_SAMPLES, RobotLimit, RunLimitError, RunLimits
from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import ModelSettings
from adaptsamp.registry import Component
from adaptsamp.robots import COST_MODELS, UAV, CostModel, RobotSpec, make_robot_state
from adaptsamp.robots.robot import straight_line
from adaptsamp.scenarios import Scenario
from adaptsamp.workspace import Workspace


class Free(CostModel):
    """A cost model under which nothing costs anything (a plugin's bug the guard survives)."""

    @property
    def budget(self) -> float:
        return 1.0

    def cost(self, leg, sample_time_s):
        return 0.0


class Endless(CostModel):
    """A time budget that never runs out."""

    unit = "s"

    @property
    def budget(self) -> float:
        return math.inf

    def cost(self, leg, sample_time_s):
        return leg.duration + sample_time_s


COST_MODELS.add("test_free", Free)
COST_MODELS.add("test_endless", Endless)


def robot(cost: str | Component, sample_time_s: float = 2.0) -> RobotSpec:
    cost = cost if isinstance(cost, Component) else Component(cost)
    return RobotSpec((4.5, 0.0), sample_time_s, straight_line(3.6), cost)


def simulation(spec: RobotSpec, limits: RunLimits | None = None) -> Simulation:
    ws = Workspace()
    field = WiFiPathLoss(ws.bounds, source=(4.0, 7.0))
    scenario = Scenario("RW", (spec,), Component("random_walk", {"samples": 3}))
    setup = RunSetup(
        field, ws, scenario, "MaxVar", ModelSettings(), 1, limits=limits or RunLimits()
    )
    return Simulation(setup, VARIANTS.build("MaxVar"))


def test_the_time_budget_states_its_limits():
    limit = RobotLimit.of(make_robot_state(0, UAV), RunLimits())
    assert limit.max_samples == math.floor(500 / 2.15) == 232
    assert limit.max_time_s == pytest.approx(500.0)
    assert limit.samples_from == (
        "what its cost model 'time_budget' (500 s) can pay for at 2.15 s a measurement"
    )


@pytest.mark.parametrize(
    ("cost", "samples"),
    [
        (Component("energy", {"capacity_j": 100.0, "j_per_sample": 3.0}), 33),
        (Component("energy", {"capacity_j": 100.0, "power_w": 2.0}), 25),
        (Component("distance_budget", {"max_m": 10.0, "m_per_sample": 0.3}), 33),
    ],
)
def test_every_built_in_cost_model_states_a_limit(cost, samples):
    limit = RobotLimit.of(make_robot_state(0, robot(cost)), RunLimits())
    assert limit.max_samples == samples


def test_the_runs_settings_override_the_cost_models_limits():
    limit = RobotLimit.of(make_robot_state(0, UAV), RunLimits(max_samples=7, max_time_s=9.5))
    assert (limit.max_samples, limit.max_time_s) == (7, 9.5)
    assert (limit.samples_from, limit.time_from) == ("run.max_samples", "run.max_time_s")


@pytest.mark.parametrize("cost", ["test_free", "test_endless"])
def test_a_cost_model_that_states_no_limit_gets_the_fallback(cost):
    limit = RobotLimit.of(make_robot_state(0, robot(cost)), RunLimits())
    assert limit.max_samples == FALLBACK_MAX_SAMPLES and limit.max_time_s == math.inf
    assert "states none" in limit.samples_from


def test_a_run_whose_budget_never_runs_out_stops_at_its_limit():
    sim = simulation(robot("test_free"), RunLimits(max_samples=12))
    with pytest.raises(RunLimitError) as err:
        sim.run()
    assert str(err.value) == (
        "robot 0 would take measurement 13, past its limit of 12 (run.max_samples); "
        "set run.max_samples to allow more"
    )
    assert len(sim.record.rows) == 12


def test_an_endless_battery_stops_at_the_time_limit():
    sim = simulation(robot("test_endless"), RunLimits(max_time_s=30.0))
    with pytest.raises(
        RunLimitError, match=r"would measure at 3\d\.?\d* s, past its limit of 30 s"
    ):
        sim.run()
    assert sim.record.rows[-1].time_s <= 30.0


def test_a_run_within_its_battery_never_meets_the_guard():
    # The derived limits are what the battery can pay for: never reached first.
    short = robot(Component("time_budget", {"battery_s": 21.5}), sample_time_s=2.15)
    record = simulation(short).run()
    limit = RobotLimit.of(make_robot_state(0, short), RunLimits())
    assert 0 < len(record.rows) <= limit.max_samples == 10
    assert max(r.time_s for r in record.rows) <= limit.max_time_s
