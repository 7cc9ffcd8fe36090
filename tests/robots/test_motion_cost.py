import pytest
import torch

from adaptsamp.robots import (
    COST_MODELS,
    MOTION_MODELS,
    Battery,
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
    cost = TimeBudget(battery_s=10.0, sample_time_s=2.0)
    battery = Battery(cost)
    motion = StraightLine(speed=1.0)
    origin = torch.zeros(2, dtype=D)
    step = motion.leg(origin, torch.tensor([1.0, 0.0], dtype=D))  # 1 s + 2 s
    spent = 0
    while battery.can_afford(step):
        battery.spend(step)
        spent += 1
    assert spent == 3 and battery.remaining == pytest.approx(1.0)
    with pytest.raises(ValueError):
        battery.spend(step)
    # A leg that exactly empties what is left still fits.
    exact = Battery(TimeBudget(battery_s=3.0, sample_time_s=2.0))
    assert exact.can_afford(step)


@pytest.mark.parametrize(
    "kwargs",
    [{"battery_s": 0, "sample_time_s": 1}, {"battery_s": 5, "sample_time_s": -1}],
)
def test_time_budget_rejects_non_positive(kwargs):
    with pytest.raises(ValueError):
        TimeBudget(**kwargs)


def test_rejects_non_positive_speed():
    with pytest.raises(ValueError, match="speed"):
        StraightLine(0.0)


def test_registries_build_the_defaults():
    assert isinstance(MOTION_MODELS.build("straight_line", speed=1.0), StraightLine)
    assert isinstance(COST_MODELS.build("time_budget", battery_s=1, sample_time_s=1), TimeBudget)
