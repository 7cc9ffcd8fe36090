"""Source localisation accuracy against the checkpoints, one panel per scenario.

The numeric checkpoints (after so many samples) are joined by a line; the
checkpoints relative to a run's length (half, last) are drawn as points
apart, after a separator, since they do not follow on in samples. Variants
are spread a little sideways so that equal accuracies stay visible.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from adaptsamp.report import layout, style
from adaptsamp.report.data import Study

#: Height of one row of panels, in inches; two panels a row at a column's width.
ROW_HEIGHT_IN = 1.75
LEGEND_HEIGHT_IN = 0.55
COLUMNS = 2
#: Sideways spread of a checkpoint's points (one per variant and study), in x units.
SPREAD = 0.36


def figure_size(scenarios: int) -> tuple[float, float]:
    """Size in inches of the localisation figure for ``scenarios`` panels."""
    rows = math.ceil(scenarios / COLUMNS)
    return (style.COLUMN_WIDTH_IN, round(rows * ROW_HEIGHT_IN + LEGEND_HEIGHT_IN, 2))


def localization_figure(studies: Sequence[Study], scenarios: Sequence[str]) -> Figure:
    """Percentage of runs localised at each checkpoint, a line per variant (and study).

    The points of a line are the ``accuracy_pct`` of the study's localisation
    table, checkpoints in its order; a second study's lines are dashed.
    """
    variants = list(dict.fromkeys(v for s in studies for v in s.variants))
    styles = style.variant_styles(variants)
    slots = len(variants) * len(studies)
    offsets = (np.arange(slots) - (slots - 1) / 2) * (SPREAD / max(slots - 1, 1))
    checkpoints = list(
        dict.fromkeys(c for s in studies for c in s.results.localization["checkpoint"])
    )
    numeric = [c.isdigit() for c in checkpoints]
    with style.figure(*figure_size(len(scenarios))) as fig:
        rows = math.ceil(len(scenarios) / COLUMNS)
        axes = np.atleast_1d(fig.subplots(rows, COLUMNS, sharex=True, sharey=True)).ravel()
        for ax in axes[len(scenarios) :]:
            ax.axis("off")
        for ax, scenario in zip(axes, scenarios, strict=False):
            for k, study in enumerate(studies):
                table = study.results.localization
                table = table[table["scenario"] == scenario]
                for variant, rows_ in table.groupby("variant", sort=False):
                    slot = variants.index(str(variant)) * len(studies) + k
                    label = variant if len(studies) == 1 else f"{variant} [{study.label}]"
                    _line(
                        ax,
                        rows_,
                        checkpoints,
                        numeric,
                        offsets[slot],
                        styles[str(variant)],
                        k,
                        label,
                    )
            if not all(numeric):
                ax.axvline(numeric.index(False) - 0.5, color="0.8", linewidth=0.6)
            ax.set_title(scenario)
            ax.set_ylim(-5, 105)
            ax.set_yticks([0, 50, 100])
            ax.set_xticks(range(len(checkpoints)), checkpoints)
        for ax in axes[::COLUMNS]:
            ax.set_ylabel("localised (%)")
        for ax in axes[len(scenarios) - COLUMNS : len(scenarios)]:
            ax.set_xlabel("checkpoint (samples)")
        handles = [
            Line2D([], [], color=styles[v].color, marker=styles[v].marker, markersize=3, label=v)
            for v in variants
        ]
        if len(studies) > 1:
            handles += [
                Line2D([], [], color="0.45", linestyle=ls, label=s.label)
                for ls, s in zip(style.STUDY_LINESTYLES, studies, strict=False)
            ]
        layout.fit_legend(fig, handles, 3, loc="outside upper center")
    return fig


def _line(ax, rows, checkpoints, numeric, offset, line, study, label) -> None:
    """One variant's accuracies: numeric checkpoints joined, the others as points."""
    at = {c: i for i, c in enumerate(checkpoints)}
    x = np.array([at[c] for c in rows["checkpoint"]], dtype=float) + offset
    y = rows["accuracy_pct"].to_numpy()
    joined = np.array([numeric[at[c]] for c in rows["checkpoint"]])
    common = dict(color=line.color, marker=line.marker, markersize=3, linewidth=1.0)
    ax.plot(x[joined], y[joined], linestyle=style.STUDY_LINESTYLES[study], label=label, **common)
    ax.plot(x[~joined], y[~joined], linestyle="none", **common)
