"""Motion and cost models: legs, positions, budgets in their own units, the registries."""

import pytest
import torch

from adaptsamp.registry import Component
from adaptsamp.robots import (
    COST_MODELS,
    MOTION_MODELS,
    Battery,
    DistanceBudget,
    EnergyBudget,
    Leg,
    StraightLine,
    TimeBudget,
)

D = torch.float64


def test_straight_line_leg_and_position():
    motion = StraightLine(speed=2.0)
    a, b = torch.tensor([0.0, 0.0], dtype=D), torch.tensor([3.0, 4.0], dtype=D)
    leg = motion.leg(a, b)
    assert leg.length == pytest.approx(5.0)
    assert leg.duration == pytest.approx(2.5)
    torch.testing.assert_close(motion.position(leg, 1.25), torch.tensor([1.5, 2.0], dtype=D))
    torch.testing.assert_close(motion.position(leg, 99.0), b)
    assert motion.leg(a, a).duration == 0.0


def test_battery_never_overspends_and_the_last_leg_fits():
    battery = Battery(TimeBudget(battery_s=10.0), sample_time_s=2.0)
    motion = StraightLine(speed=1.0)
    origin = torch.zeros(2, dtype=D)
    step = motion.leg(origin, torch.tensor([1.0, 0.0], dtype=D))  # 1 s + 2 s
    spent = 0
    while battery.can_afford(step):
        battery.spend(step)
        spent += 1
    assert spent == 3 and battery.remaining == pytest.approx(1.0)
    assert battery.used == pytest.approx(9.0)
    with pytest.raises(ValueError):
        battery.spend(step)
    # A leg that exactly empties what is left still fits.
    exact = Battery(TimeBudget(battery_s=3.0), sample_time_s=2.0)
    assert exact.can_afford(step)


def test_each_cost_model_charges_in_its_own_unit():
    leg = Leg(torch.zeros(2, dtype=D), torch.tensor([3.0, 4.0], dtype=D), 5.0, 2.5)
    assert TimeBudget(100.0).cost(leg, 2.0) == pytest.approx(4.5)  # s
    energy = EnergyBudget(capacity_j=1000.0, j_per_m=10.0, j_per_sample=3.0, power_w=2.0)
    assert energy.cost(leg, 2.0) == pytest.approx(10 * 5 + 3 + 2 * (2.5 + 2.0))  # J
    assert DistanceBudget(max_m=50.0, m_per_sample=0.5).cost(leg, 2.0) == pytest.approx(5.5)
    assert (TimeBudget.unit, EnergyBudget.unit, DistanceBudget.unit) == ("s", "J", "m")


@pytest.mark.parametrize(
    "make",
    [
        lambda: TimeBudget(battery_s=0),
        lambda: EnergyBudget(capacity_j=-1, j_per_sample=1),
        lambda: EnergyBudget(capacity_j=10),  # measuring would be free: never ends
        lambda: DistanceBudget(max_m=10, m_per_sample=0),
    ],
)
def test_cost_models_reject_budgets_that_cannot_work(make):
    with pytest.raises(ValueError):
        make()


def test_rejects_non_positive_speed():
    with pytest.raises(ValueError, match="speed"):
        StraightLine(0.0)


def test_registries_build_from_components():
    assert isinstance(MOTION_MODELS.build(Component("straight_line", {"speed": 1.0})), StraightLine)
    assert isinstance(COST_MODELS.build("time_budget"), TimeBudget)
    built = COST_MODELS.build(Component("energy", {"capacity_j": 10.0, "j_per_sample": 1.0}))
    assert isinstance(built, EnergyBudget) and built.budget == 10.0
    assert {"time_budget", "energy", "distance_budget"} <= set(COST_MODELS.names())
