"""The study's metrics broken down by source position: which variants degrade for far sources.

Final values per (scenario, variant, source), mean +- one std over the runs;
on the logarithmic variance axis a bar reaching 0 is cut a decade below the
mean, as the bands of the metrics against time.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from adaptsamp.report import layout, style
from adaptsamp.report.data import Study
from adaptsamp.report.timeseries import LOG_BAND_CUT, metric_label
from adaptsamp.study.summary import GROUP, localization, summarize

SOURCE = ["source_x", "source_y"]
#: The final metrics drawn per source: (column of the table, axis label, scale).
PANELS: tuple[tuple[str, str], ...] = (
    ("rmse", "linear"),
    ("variance", "log"),
    ("distance", "linear"),
    ("localized", "linear"),
)
ROW_HEIGHT_IN = 1.55
LEGEND_HEIGHT_IN = 0.5
#: Width a column's title may take: its share of the page, less its axis' tick labels.
TITLE_WIDTH_IN = style.PAGE_WIDTH_IN / len(PANELS) - 0.25
#: Horizontal spread of a source's points (one per variant and study), in x units.
SPREAD = 0.7


def by_source(steps: pd.DataFrame) -> pd.DataFrame:
    """Per (scenario, variant, source): the summary's columns and ``localized_last_pct``.

    Each source's block is :func:`adaptsamp.study.summary.summarize` of its
    runs, and the percentage of them localised at their last sample, from
    :func:`adaptsamp.study.summary.localization`; rows in study order.
    """
    parts = []
    for order, (source, rows) in enumerate(steps.groupby(SOURCE, sort=False, dropna=False)):
        table = summarize(rows)
        last = localization(rows, ("last",)).set_index(GROUP)["accuracy_pct"]
        table["localized_last_pct"] = last.reindex(
            pd.MultiIndex.from_frame(table[GROUP])
        ).to_numpy()
        table.insert(2, "source_x", source[0])
        table.insert(3, "source_y", source[1])
        table["source_order"] = order
        parts.append(table)
    if not parts:
        return pd.DataFrame()
    table = pd.concat(parts, ignore_index=True)
    rank = {name: {v: i for i, v in enumerate(dict.fromkeys(steps[name]))} for name in GROUP}
    keys = [table[name].map(rank[name]) for name in GROUP]
    table = table.assign(_s=keys[0], _v=keys[1]).sort_values(
        ["_s", "_v", "source_order"], kind="stable"
    )
    return table.drop(columns=["_s", "_v", "source_order"]).reset_index(drop=True)


def source_label(x: float, y: float) -> str:
    """``(x, y)`` of a source, or ``none`` for a field without one."""
    return "none" if np.isnan(x) else f"({x:g}, {y:g})"


def figure_size(scenarios: int) -> tuple[float, float]:
    """Size in inches of the per-source figure for ``scenarios`` rows."""
    return (style.PAGE_WIDTH_IN, round(scenarios * ROW_HEIGHT_IN + LEGEND_HEIGHT_IN, 2))


def sources_figure(studies: Sequence[Study], scenarios: Sequence[str]) -> Figure:
    """Final RMSE, variance, distance (mean +- std) and % localised per source, a row per
    scenario, a point per variant (hollow for a comparison's second study)."""
    variants = list(dict.fromkeys(v for s in studies for v in s.variants))
    styles = style.variant_styles(variants)
    tables = [by_source(s.steps) for s in studies]
    sources = list(dict.fromkeys(label for t in tables for label in _labels(t)))
    slots = len(variants) * len(studies)
    offsets = (np.arange(slots) - (slots - 1) / 2) * (SPREAD / max(slots, 1))
    with style.figure(*figure_size(len(scenarios))) as fig:
        axes = fig.subplots(len(scenarios), len(PANELS), squeeze=False, sharex=True)
        for row, scenario in enumerate(scenarios):
            for col, (metric, scale) in enumerate(PANELS):
                ax = axes[row, col]
                for k, table in enumerate(tables):
                    rows = table[table["scenario"] == scenario]
                    for variant, vrows in rows.groupby("variant", sort=False):
                        slot = variants.index(str(variant)) * len(studies) + k
                        _points(ax, vrows, sources, metric, offsets[slot], styles[str(variant)], k)
                if scale == "log":
                    ax.set_yscale("log", nonpositive="clip")
                if metric == "localized":
                    ax.set_ylim(-5, 105)
                    ax.set_yticks([0, 50, 100])
                ax.set_xticks(range(len(sources)), sources)
                ax.tick_params(axis="x", labelrotation=45)
                # One unit: titles over the columns; the scenarios' own: over each panel.
                if row == 0 or studies[0].unit is None:
                    ax.set_title(
                        layout.wrap(
                            _title(metric, studies[0].unit_of(scenario)),
                            TITLE_WIDTH_IN,
                            style.RC["axes.titlesize"],
                        )
                    )
                if col == 0:
                    ax.set_ylabel(scenario, fontweight="bold")
        for ax in axes[-1]:
            ax.set_xlabel("source")
        layout.fit_legend(fig, _handles(variants, styles, studies), 7, loc="outside upper center")
    return fig


def _title(metric: str, unit: str) -> str:
    if metric == "localized":
        return "localised at last sample (%)"
    return "final " + metric_label(metric, unit)


def _labels(table: pd.DataFrame) -> list[str]:
    return [source_label(x, y) for x, y in zip(table["source_x"], table["source_y"], strict=True)]


def _points(
    ax, rows: pd.DataFrame, sources: list[str], metric: str, offset: float, line, study: int
) -> None:
    x = np.array([sources.index(label) for label in _labels(rows)], dtype=float) + offset
    if metric == "localized":
        y, err = rows["localized_last_pct"].to_numpy(), None
    else:
        y, std = rows[f"{metric}_mean"].to_numpy(), rows[f"{metric}_std"].to_numpy()
        err = None if np.isnan(std).all() else np.vstack([std, std])
        if err is not None and dict(PANELS)[metric] == "log":
            err[0] = np.minimum(std, y - y / LOG_BAND_CUT)  # as the bands of the time plots
    ax.errorbar(
        x,
        y,
        yerr=err,
        color=line.color,
        marker=line.marker,
        markersize=3,
        markerfacecolor=line.color if study == 0 else "none",
        linestyle="none",
        elinewidth=0.7,
        capsize=0,
    )


def _handles(variants, styles, studies) -> list[Line2D]:
    handles = [
        Line2D(
            [],
            [],
            color=styles[v].color,
            marker=styles[v].marker,
            markersize=3,
            linestyle="none",
            label=v,
        )
        for v in variants
    ]
    if len(studies) > 1:
        handles += [
            Line2D(
                [],
                [],
                color="0.45",
                marker="o",
                markersize=3,
                linestyle="none",
                markerfacecolor="0.45" if k == 0 else "none",
                label=s.label,
            )
            for k, s in enumerate(studies)
        ]
    return handles
