"""Metrics against time: the curves are the run files' step functions, averaged."""

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from adaptsamp.report import style
from adaptsamp.report.timeseries import METRICS, SIZE_IN, curves, held, metrics_figure, time_grid


def run_files(out):
    return pd.concat(
        [pd.read_parquet(p) for p in sorted((out / "runs").glob("*.parquet"))], ignore_index=True
    )


def test_held_is_the_last_value_at_or_before_each_time():
    times = np.array([1.0, 2.5, 4.0])
    values = np.array([10.0, 20.0, 30.0])
    grid = np.array([0.5, 1.0, 2.0, 2.5, 3.9, 4.0, 9.0])
    np.testing.assert_array_equal(
        held(times, values, grid), [np.nan, 10.0, 10.0, 20.0, 20.0, 30.0, 30.0]
    )


def test_curves_average_the_runs_and_end_at_the_final_mean_and_std(study_dir):
    steps = run_files(study_dir)
    final = steps.groupby("run_id").tail(1)
    for scenario, rows in steps.groupby("scenario"):
        grid = time_grid(rows)
        assert grid[-1] == rows["time_s"].max()
        assert grid[0] == rows.groupby("run_id")["time_s"].min().max()
        for metric in ("rmse", "variance", "distance"):
            by_variant = curves(rows, metric, grid)
            assert set(by_variant) == set(rows["variant"])
            for variant, curve in by_variant.items():
                ends = final[(final["scenario"] == scenario) & (final["variant"] == variant)]
                assert curve.runs == len(ends) == 4
                assert curve.mean[-1] == pytest.approx(ends[metric].mean(), rel=1e-12)
                assert curve.std[-1] == pytest.approx(ends[metric].std(ddof=1), rel=1e-9)
                assert not np.isnan(curve.mean).any()


def test_a_curve_at_a_time_is_the_mean_of_the_runs_values_then(study_dir):
    steps = run_files(study_dir)
    rows = steps[(steps["scenario"] == "RW") & (steps["variant"] == "MaxVar")]
    grid = time_grid(steps[steps["scenario"] == "RW"])
    curve = curves(rows, "rmse", grid)["MaxVar"]
    t = grid[len(grid) // 2]
    expected = np.mean(
        [r.loc[r["time_s"] <= t, "rmse"].iloc[-1] for _, r in rows.groupby("run_id")]
    )
    assert curve.mean[len(grid) // 2] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("scenario", ["HT", "DVP"])
def test_figure_draws_one_line_per_variant_ending_at_the_summary_mean(study, scenario):
    fig = metrics_figure([study], scenario)
    summary = study.results.summary.set_index(["scenario", "variant"])
    axes = [ax for ax in fig.axes if ax.lines]
    assert len(axes) == len(METRICS)
    for ax, (metric, *_) in zip(axes, METRICS, strict=True):
        lines = [line for line in ax.lines if not line.get_label().startswith("_")]
        assert [line.get_label() for line in lines] == study.variants
        for line in lines:
            y = line.get_ydata()
            assert y[-1] == pytest.approx(
                summary.at[(scenario, line.get_label()), f"{metric}_mean"]
            )
    assert axes[1].get_yscale() == "log"  # the variance spans decades
    assert "RMSE (dBm)" in axes[0].get_ylabel() and "dBm\u00b2" in axes[1].get_ylabel()


def test_comparison_draws_both_studies_dashed_apart(study, n2_dir):
    from adaptsamp.report import open_study

    other = open_study(n2_dir, "n2")
    fig = metrics_figure([study, other], "RW")
    ax = fig.axes[0]
    labels = [line.get_label() for line in ax.lines]
    assert labels == [f"{v} [{study.label}]" for v in study.variants] + [
        f"{v} [n2]" for v in other.variants
    ]
    styles = {line.get_label(): line.get_linestyle() for line in ax.lines}
    assert styles["MaxVar [n2]"] == "--" and styles[f"MaxVar [{study.label}]"] == "-"


def test_png_and_svg_files_are_valid_images_of_the_stated_size(report):
    for scenario in ("HT", "RW", "FVP", "DVP"):
        png = report.out / f"metrics_{scenario}.png"
        with Image.open(png) as image:
            assert image.format == "PNG"
            assert image.size == style.pixel_size(*SIZE_IN)
        svg = (report.out / f"metrics_{scenario}.svg").read_text()
        assert svg.lstrip().startswith("<?xml") and "</svg>" in svg
