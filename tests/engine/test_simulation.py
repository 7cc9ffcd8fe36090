"""Runs end to end through the engine: battery, order, determinism, numerical edges."""

import dataclasses
import math

import pandas as pd
import pytest
import torch

from adaptsamp.acquisition import STUDY_VARIANTS, VARIANTS
from adaptsamp.engine import RunRecord, RunSetup, Simulation
from adaptsamp.engine.simulation import BadMeasurementError
from adaptsamp.fields import Field, WiFiPathLoss
from adaptsamp.models import ModelSettings
from adaptsamp.options import PositiveInt
from adaptsamp.registry import Component
from adaptsamp.robots import MOTION_MODELS, UAV, UGVS
from adaptsamp.robots.motion import StraightLine
from adaptsamp.scenarios import OPENINGS, Opening, Scenario
from adaptsamp.study import execute, expand, parse_study
from adaptsamp.workspace import Workspace
from tests.conftest import small_study


def runs_of(cfg):
    return {(r.scenario, r.variant.title): r for r in expand(parse_study(cfg))}


@pytest.fixture(scope="module")
def single_robot_frames():
    runs = runs_of(small_study(["HT", "RW"], STUDY_VARIANTS, battery=45.0))
    return {key: execute(spec) for key, spec in runs.items()}


def test_every_variant_runs_and_metrics_are_sane(single_robot_frames):
    for (scenario, variant), df in single_robot_frames.items():
        assert len(df) > 0, (scenario, variant)
        assert (df["sample"] == range(1, len(df) + 1)).all()
        assert df["time_s"].is_monotonic_increasing
        assert df["distance"].is_monotonic_increasing
        for col in ["rmse", "variance", "distance", "time_s", "value"]:
            assert df[col].map(math.isfinite).all(), (scenario, variant, col)
        assert (df["variance"] > 0).all()
        assert df["fit_ok"].all()


def test_battery_is_never_overspent(single_robot_frames):
    for df in single_robot_frames.values():
        assert df["time_s"].iloc[-1] <= 45.0 + 1e-9
    # MaxMean stops when not even one more measurement in place fits.
    mm = single_robot_frames[("RW", "MaxMean")]
    assert 45.0 - mm["time_s"].iloc[-1] < 2.15


def test_ht_baseline_is_the_sweep_alone(single_robot_frames):
    base = single_robot_frames[("HT", "baseline")]
    assert len(base) == 9  # the small study sweeps 3 x 3
    assert set(base["phase"]) == {"opening"}
    maxvar = single_robot_frames[("HT", "MaxVar")]
    assert len(maxvar) > 9 and set(maxvar["phase"].iloc[9:]) == {"adaptive"}


def test_variants_share_the_opening_and_noise(single_robot_frames):
    # Common random numbers: same walk, same noise stream for every variant of a cell.
    base = single_robot_frames[("RW", "baseline")]
    for variant in STUDY_VARIANTS:
        df = single_robot_frames[("RW", variant)]
        pd.testing.assert_frame_equal(
            df[["x", "y", "value"]].iloc[:5],
            base[["x", "y", "value"]].iloc[:5],
            check_exact=True,
        )
    assert len(base) > 5 and set(base["phase"]) == {"opening"}


def test_adaptive_targets_are_candidates(single_robot_frames):
    df = single_robot_frames[("RW", "Alpha0.5")]
    adaptive = df[df["phase"] == "adaptive"]
    assert len(adaptive) > 0
    assert ((adaptive["x"] % 1 == 0) & (adaptive["y"] % 1 == 0)).all()


def test_same_seed_same_rows_bit_for_bit():
    cfg = small_study(["RW"], ["Alpha0.25", "MaxVarMaxMean"], battery=40.0)
    first = {k: execute(r) for k, r in runs_of(cfg).items()}
    second = {k: execute(r) for k, r in runs_of(cfg).items()}
    for key in first:
        pd.testing.assert_frame_equal(first[key], second[key], check_exact=True)


def test_another_seed_changes_the_walk():
    a = execute(runs_of(small_study(["RW"], ["baseline"], battery=30.0))[("RW", "baseline")])
    cfg = small_study(["RW"], ["baseline"], battery=30.0)
    cfg["seed"] = 8
    b = execute(runs_of(cfg)[("RW", "baseline")])
    assert not a[["x", "y"]].equals(b[["x", "y"]])


# Numerical stress: the engine's edges ---------------------------------------------------
class Constant(Field):
    """The same value everywhere (no signal to learn at all)."""

    def __init__(self, bounds, level: float = -40.0, noise_variance: float = 0.65):
        super().__init__(bounds, noise_variance)
        self.level = level

    def evaluate_true(self, X):
        return torch.full(X.shape[:-1], self.level, dtype=torch.float64)


class Holes(Field):
    """Wi-Fi-like, but ``bad`` (NaN or inf) wherever ``x > 6`` m."""

    def __init__(self, bounds, bad: float = math.nan):
        super().__init__(bounds, 0.65)
        self.bad = bad

    def evaluate_true(self, X):
        good = -40.0 - 3.0 * X[..., 0]
        return torch.where(X[..., 0] > 6, torch.full_like(good, self.bad), good)


class Stay(Opening):
    """Measures ``times`` times where the robot stands."""

    def __init__(self, times: int) -> None:
        self.left = times

    def next_target(self, request):
        self.left -= 1
        return request.position.clone() if self.left >= 0 else None


def stay(bounds, start, baseline, times: PositiveInt = 1000) -> Stay:
    """Measure ``times`` times at the start."""
    return Stay(times)


OPENINGS.add("test_stay", stay)
WALK = Component("random_walk", {"samples": 3, "step": 1.0})


def stress_run(
    field=None,
    workspace=None,
    robots=(UAV,),
    variant="MaxVar",
    opening=WALK,
    battery_s=40.0,
    on_bad="fail",
):
    budget = Component("time_budget", {"battery_s": battery_s})
    robots = tuple(dataclasses.replace(r, cost=budget) for r in robots)
    workspace = workspace or Workspace()
    field = field or WiFiPathLoss(workspace.bounds, source=(4.0, 7.0))
    partition = Component("voronoi") if len(robots) > 1 else None
    scenario = Scenario("stress", robots, opening, partition)
    setup = RunSetup(
        field, workspace, scenario, variant, ModelSettings(), 5, on_bad_measurement=on_bad
    )
    frame = RunRecord(Simulation(setup, VARIANTS.build(variant)).run().rows)
    return frame.to_frame()


def assert_sane(df, rows=None):
    assert len(df) > 0 if rows is None else len(df) == rows
    assert (df["sample"] == range(1, len(df) + 1)).all()
    for col in ["rmse", "variance", "lengthscale", "outputscale", "noise"]:
        assert df[col].map(math.isfinite).all(), col
    assert (df["variance"] >= 0).all()


def test_every_sample_at_one_point():
    df = stress_run(opening=Component("test_stay"), variant="baseline")
    assert_sane(df, rows=math.floor(40.0 / 2.15))
    assert df[["x", "y"]].drop_duplicates().shape[0] == 1
    assert df["fit_ok"].all()


def test_a_constant_field():
    for noise in (0.65, 1e-12):
        df = stress_run(field=Constant(Workspace().bounds, noise_variance=noise))
        assert_sane(df)
        assert df["rmse"].iloc[-1] < 1.0


def test_values_near_a_million_dbm():
    field = WiFiPathLoss(Workspace().bounds, source=(4.0, 7.0), tx_power_dbm=1e6)
    df = stress_run(field=field)
    assert_sane(df)
    assert (df["value"] > 9.9e5).all() and df["rmse"].iloc[-1] < 100


@pytest.mark.parametrize(("battery", "rows"), [(3.0, 1), (5.0, 2), (2.4, 0), (1e-9, 0)])
def test_a_battery_for_one_sample_or_none(battery, rows):
    # A leg of 1 m at 3.6 m/s plus 2.15 s of measuring costs 2.43 s.
    df = stress_run(battery_s=battery)
    assert len(df) == rows
    if rows:
        assert_sane(df, rows)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_bad_values_fail_the_run_by_default(bad):
    with pytest.raises(BadMeasurementError, match=r"^the field gave .* in its truth"):
        stress_run(field=Holes(Workspace().bounds, bad))


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_bad_measurements_skipped_are_recorded_and_kept_out_of_the_map(bad):
    # The walk starts in the defined part; MaxVar then heads for the undefined one.
    df = stress_run(Holes(Workspace().bounds, bad), on_bad="skip", battery_s=60.0)
    rejected = df[~df["valid"]]
    assert len(rejected) > 0 and (df.loc[df["x"] > 6, "valid"] == False).all()  # noqa: E712
    assert not rejected["value"].map(math.isfinite).any()
    assert (df["sample"] == range(1, len(df) + 1)).all()  # every measurement is a row
    mapped = df[df["sample"] > df["valid"].idxmax()]  # from the first valid one on
    for col in ["rmse", "variance", "lengthscale"]:
        assert mapped[col].map(math.isfinite).all(), col
    # A rejected measurement leaves the map as it was.
    for i in rejected.index[rejected.index > df["valid"].idxmax()]:
        assert df.loc[i, "rmse"] == df.loc[i - 1, "rmse"]


def test_an_opening_of_bad_measurements_only_fails_when_the_map_is_needed():
    ws = Workspace()
    start = dataclasses.replace(UAV, start=(8.0, 3.0))
    with pytest.raises(BadMeasurementError, match="no valid measurement to map from"):
        opening = Component("test_stay", {"times": 3})
        stress_run(Holes(ws.bounds), robots=(start,), opening=opening, on_bad="skip")


@pytest.mark.parametrize("spacing", [1.0, 0.25])
def test_a_one_metre_workspace(spacing):
    ws = Workspace((0.0, 1.0), (0.0, 1.0), spacing)
    field = WiFiPathLoss(ws.bounds, source=(0.5, 0.5))
    uav = dataclasses.replace(UAV, start=(0.5, 0.0))
    assert_sane(stress_run(field=field, workspace=ws, robots=(uav,)))
    ugvs = [
        dataclasses.replace(r, start=s)
        for r, s in zip(UGVS, [(0, 0), (1, 0), (0.5, 1)], strict=True)
    ]
    scenario_df = stress_run(field=field, workspace=ws, robots=ugvs)
    assert_sane(scenario_df)
    assert set(scenario_df["robot"]) == {0, 1, 2}


def test_a_quarter_metre_spacing_on_the_study_area():
    ws = Workspace(spacing=0.25)
    assert ws.candidates().shape == (37 * 57, 2)
    assert_sane(stress_run(workspace=ws, variant="Alpha0.5"))


class OutwardLine(StraightLine):
    """Straight legs whose positions mid-leg round outwards by a hair, as a lattice
    route's can (``0 - 2e-16``, ``9 + 1e-15``)."""

    def position(self, leg, elapsed):
        p = super().position(leg, elapsed)
        if leg.duration <= 0 or elapsed >= leg.duration:
            return p
        centre = torch.tensor([4.5, 7.0], dtype=p.dtype)
        return p + 1e-12 * torch.sign(p - centre)


def test_positions_a_rounding_outside_the_workspace_do_not_fail_a_dynamic_partition():
    # Found by the config fuzzer: DVP runs with the grid motion failed with 'robot 0 at
    # (9, 13.1) lies outside the workspace [0, 9] x [0, 14]'.
    MOTION_MODELS.add("outward_line", OutwardLine)
    try:
        cfg = small_study(["DVP"], ["MaxVar"], battery=40.0)
        team = cfg["scenarios"]["DVP"]["team"]
        team.update(starts=[[0, 0], [9, 14], [0, 14]], motion="outward_line")
        (spec,) = expand(parse_study(cfg))
        frame = execute(spec)
    finally:
        MOTION_MODELS.remove("outward_line")
    assert len(frame) > 10 and frame["rmse"].notna().all()
