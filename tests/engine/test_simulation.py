"""Single-robot runs end to end through the engine: battery, order, determinism."""

import math

import pandas as pd
import pytest

from adaptsamp.acquisition import STUDY_VARIANTS
from adaptsamp.study import execute, expand, parse_study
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
