"""The moving field: the static field with its source moved, measured and scored at each
measurement's time, and a path that leaves the workspace refused at its key."""

from __future__ import annotations

import math
import unittest

import pytest
import torch

from adaptsamp.engine.seeding import generator
from adaptsamp.fields import FIELDS, Drift, MovingWiFi, WiFiPathLoss
from adaptsamp.located import LocatedError
from adaptsamp.runs import build
from adaptsamp.study import ConfigError, execute, expand, parse_study
from adaptsamp.testing import FieldTestCase
from adaptsamp.testing.cases import WORKSPACE
from tests.conftest import small_study

BOUNDS = WORKSPACE.bounds
C = WORKSPACE.candidates()
RADIO = {"path_loss_exponent": 2.5, "tx_power_dbm": 15.0, "log_base": "10"}


class TestMovingWiFi(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return MovingWiFi(BOUNDS, (2.0, 3.0), velocity=(0.01, 0.02), duration_s=300.0)


@pytest.mark.parametrize("time_s", [0.0, 1.5, 120.0, 299.0, 300.0, 1e4])
def test_the_field_at_a_time_is_the_static_field_with_the_source_moved(time_s):
    field = MovingWiFi(BOUNDS, (2.0, 3.0), velocity=(0.01, -0.005), duration_s=300.0, **RADIO)
    moved = min(time_s, 300.0)
    source = (2.0 + 0.01 * moved, 3.0 - 0.005 * moved)
    static = WiFiPathLoss(BOUNDS, source, **RADIO)
    now = field.at(time_s)
    assert not now.moving and now.sources.tolist() == [list(source)]
    torch.testing.assert_close(now.evaluate_true(C), static.evaluate_true(C), rtol=0, atol=0)
    # Noise: the same stream gives the same measurement.
    a = now(C[:5], generator=torch.Generator().manual_seed(3))
    b = static(C[:5], generator=torch.Generator().manual_seed(3))
    assert torch.equal(a, b)


def test_at_time_zero_the_field_is_its_start_and_a_static_field_is_itself():
    field = MovingWiFi(BOUNDS, (2.0, 3.0), velocity=(0.01, 0.02))
    assert field.moving
    assert torch.equal(field.at(0.0).evaluate_true(C), field.evaluate_true(C))
    assert torch.equal(field.sources, torch.tensor([[2.0, 3.0]], dtype=torch.float64))
    wifi = WiFiPathLoss(BOUNDS, (2.0, 3.0))
    assert not wifi.moving and wifi.at(250.0) is wifi


def test_a_drift_moves_for_its_duration_then_stays():
    drift = Drift(torch.tensor([1.0, 1.0]), torch.tensor([0.5, 0.0]), 4.0)
    assert drift.position(2.0).tolist() == [2.0, 1.0]
    assert drift.position(10.0).tolist() == drift.end.tolist() == [3.0, 1.0]
    assert drift.refusal(BOUNDS) is None
    with pytest.raises(ValueError, match="finite"):
        drift.position(math.nan)


def test_a_path_leaving_the_workspace_is_refused_naming_the_velocity():
    with pytest.raises(LocatedError) as err:
        MovingWiFi(BOUNDS, (4.0, 7.0), velocity=(0.05, 0.0), duration_s=500.0)
    assert err.value.path == ("velocity",)
    assert "drifts from (4, 7) to (29, 7) in duration_s = 500 s" in str(err.value)
    assert "outside the workspace [0, 9] x [0, 14]" in str(err.value)


def _moving_study(**field):
    spec = {"name": "moving_wifi", "velocity": [0.01, 0.02], "duration_s": 45.0, **field}
    return small_study(["RW"], ["MaxVar"], battery=45.0, field=spec)


def test_a_config_whose_source_leaves_the_workspace_is_refused_at_field_velocity():
    cfg = _moving_study(velocity=[0.0, 0.2])  # from (4, 7): 9 m up in 45 s, to y = 16
    (spec,) = expand(parse_study(cfg))
    with pytest.raises(ConfigError) as err:
        build(spec)
    (message,) = err.value.messages
    assert message.startswith("field.velocity: the source drifts from (4, 7) to (4, 16)")


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"velocity": [math.nan, 0.0]}, "field.velocity[0]"),
        ({"velocity": [0.0, 1000.0]}, "field.velocity[1]"),
        ({"duration_s": -5.0}, "field.duration_s"),
        ({"duration_s": math.inf}, "field.duration_s"),
    ],
)
def test_bad_motion_options_are_refused_at_their_key(change, key):
    with pytest.raises(ConfigError) as err:
        parse_study(_moving_study(**change))
    assert any(m.startswith(f"{key}:") for m in err.value.messages), err.value.messages


def test_the_cli_refuses_a_path_leaving_the_workspace_with_exit_2(tmp_path, write_config):
    from adaptsamp.cli import main

    path = write_config(_moving_study(velocity=[0.0, 0.2]))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    assert not out.exists()


def test_a_run_measures_and_scores_at_each_measurements_time():
    (spec,) = expand(parse_study(_moving_study()))
    sim = build(spec)
    record = sim.run()
    frame = record.to_frame()
    field = FIELDS.build(spec.field, bounds=BOUNDS)
    noise = generator(spec.seed, "noise")
    for x, y, t, value in frame[["x", "y", "time_s", "value"]].itertuples(index=False):
        point = torch.tensor([x, y], dtype=torch.float64)
        assert value == float(field.at(t)(point, generator=noise))
    end = float(frame["time_s"].iloc[-1])
    assert torch.equal(sim.truth, field.at(end).evaluate_true(sim.candidates))
    assert torch.equal(sim.sources, field.at(end).sources)
    last = record.maps[-1]
    rmse = float(((torch.as_tensor(last.mean, dtype=torch.float64) - sim.truth) ** 2).mean().sqrt())
    assert frame["rmse"].iloc[-1] == pytest.approx(rmse, rel=1e-5)


def test_a_moving_field_that_stands_still_runs_as_the_static_field():
    wifi = small_study(["RW"], ["MaxVar"], battery=45.0)
    still = _moving_study(velocity=[0.0, 0.0])
    (a,), (b,) = expand(parse_study(wifi)), expand(parse_study(still))
    fa, fb = execute(a), execute(b)
    columns = [c for c in fa.columns if c not in ("run_id", "field")]
    assert fa[columns].equals(fb[columns])
