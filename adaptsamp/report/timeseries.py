"""RMSE, mean variance and cumulative distance against simulated time, per variant.

A run is a step function of time: its value after a sample holds until the
next one, and after its last sample for good (a run that has stopped keeps
its final map and distance, as the localisation table reads it too). The
curve of a variant is the mean over its runs on a common time grid, with a
band of one standard deviation (ddof 1, as the summary table), so its last
point, where every run has ended, is the summary's mean of the final values.

The mean variance falls by orders of magnitude and is drawn on a logarithmic
axis; there a band whose lower edge reaches 0 (std above the mean) is cut a
decade below the mean, where it would otherwise flicker down to the axis.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from adaptsamp.report import layout, style
from adaptsamp.report.data import Study

#: Points of the common time grid of a scenario.
GRID_POINTS = 240
#: Markers along a line (for greyscale prints), this many per line.
MARKERS_PER_LINE = 8
#: The metrics drawn, each with its axis label, how its unit follows the field's, and
#: its scale (the mean variance falls by orders of magnitude: logarithmic).
METRICS: tuple[tuple[str, str, str, str], ...] = (
    ("rmse", "RMSE", "unit", "linear"),
    ("variance", "mean variance", "squared", "log"),
    ("distance", "distance", "m", "linear"),
)
#: A logarithmic axis ends this factor below the lowest mean drawn, and a band on it
#: at most this other factor below its mean.
LOG_FLOOR = 3.0
LOG_BAND_CUT = 10.0
#: Opacity of the bands of one std (seven of them overlap).
BAND_ALPHA = 0.08
#: Size of a metrics figure, in inches: one paper column.
SIZE_IN = (style.COLUMN_WIDTH_IN, 5.6)


@dataclass(frozen=True)
class Curve:
    """One variant's metric against time.

    Args:
        time: `g` grid times in seconds.
        mean: `g` mean over runs.
        std: `g` standard deviation over runs (NaN for a single run).
        runs: How many runs it averages.
    """

    time: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    runs: int


def time_grid(steps: pd.DataFrame, points: int = GRID_POINTS) -> np.ndarray:
    """`points` times from the moment every run has a sample to the end of the last run."""
    first = steps.groupby("run_id", sort=False)["time_s"].min().max()
    return np.linspace(float(first), float(steps["time_s"].max()), points)


def held(times: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """`g` values of a run's step function (`n` sorted ``times``, `n` ``values``) on the grid.

    NaN before the run's first sample.
    """
    index = np.searchsorted(times, grid, side="right") - 1
    out = values[np.clip(index, 0, None)].astype(float)
    out[index < 0] = np.nan
    return out


def curves(steps: pd.DataFrame, metric: str, grid: np.ndarray) -> dict[str, Curve]:
    """Per variant (in study order): the mean and std over its runs of ``metric`` on ``grid``."""
    out = {}
    for variant, rows in steps.groupby("variant", sort=False):
        runs = [
            held(r["time_s"].to_numpy(), r[metric].to_numpy(), grid)
            for _, r in rows.groupby("run_id", sort=False)
        ]
        stack = np.vstack(runs)
        std = stack.std(axis=0, ddof=1) if len(runs) > 1 else np.full(len(grid), np.nan)
        out[str(variant)] = Curve(grid, stack.mean(axis=0), std, len(runs))
    return out


def metric_label(metric: str, unit: str) -> str:
    """The axis label of ``metric`` for a field whose values are in ``unit``."""
    for name, label, kind, _ in METRICS:
        if name == metric:
            shown = {"unit": unit, "squared": style.squared(unit)}.get(kind, kind)
            return style.with_unit(label, shown)
    raise KeyError(metric)


def metrics_figure(studies: Sequence[Study], scenario: str) -> Figure:
    """The metrics of every variant of ``scenario`` against time, one panel per metric.

    With two studies, the second's lines are dashed (same colour per variant).
    Each line's label is ``variant`` or ``variant [study]``; its data are the
    curve's grid times and means (what the tests read back).
    """
    frames = [s.steps[s.steps["scenario"] == scenario] for s in studies]
    grid = time_grid(pd.concat(frames))
    variants = list(dict.fromkeys(v for s in studies for v in s.variants))
    styles = style.variant_styles(variants)
    with style.figure(*SIZE_IN) as fig:
        axes = fig.subplots(len(METRICS), 1, sharex=True)
        for ax, (metric, _, _, scale) in zip(axes, METRICS, strict=True):
            lowest = np.inf
            for k, (study, frame) in enumerate(zip(studies, frames, strict=True)):
                for variant, curve in curves(frame, metric, grid).items():
                    label = variant if len(studies) == 1 else f"{variant} [{study.label}]"
                    _draw(ax, curve, styles[variant], style.STUDY_LINESTYLES[k], label, scale)
                    lowest = min(lowest, float(np.nanmin(curve.mean)))
            ax.set_ylabel(metric_label(metric, studies[0].unit_of(scenario)))
            if scale == "log":
                # A band whose lower edge is <= 0 runs down to the axis: the axis stops
                # below the lowest mean instead of decades under it.
                ax.set_yscale("log", nonpositive="clip")
                if lowest > 0:
                    ax.set_ylim(bottom=lowest / LOG_FLOOR)
            else:
                ax.set_ylim(bottom=0)
            ax.margins(x=0)
        axes[-1].set_xlabel("time (s)")
        _legend(fig, axes[0], variants, styles, [s.label for s in studies])
    return fig


def _draw(ax, curve: Curve, line: style.LineStyle, linestyle: str, label: str, scale: str) -> None:
    every = max(len(curve.time) // MARKERS_PER_LINE, 1)
    ax.plot(
        curve.time,
        curve.mean,
        color=line.color,
        linestyle=linestyle,
        marker=line.marker,
        markevery=(every // 2, every),
        markersize=3,
        label=label,
    )
    if curve.runs > 1:
        low = curve.mean - curve.std
        if scale == "log":
            low = np.maximum(low, curve.mean / LOG_BAND_CUT)
        ax.fill_between(
            curve.time,
            low,
            curve.mean + curve.std,
            color=line.color,
            alpha=BAND_ALPHA,
            linewidth=0,
        )


def _legend(fig: Figure, ax, variants: list[str], styles, labels: list[str]) -> None:
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=styles[v].color, marker=styles[v].marker, markersize=3, label=v)
        for v in variants
    ]
    if len(labels) > 1:
        handles += [
            Line2D([], [], color="0.45", linestyle=ls, label=label)
            for ls, label in zip(style.STUDY_LINESTYLES, labels, strict=False)
        ]
    layout.fit_legend(fig, handles, 3, loc="outside upper center", handlelength=2.2)
