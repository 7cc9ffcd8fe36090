"""The report's tables, formatted: summary as mean ± std, localisation, per source, differences.

Every table is a DataFrame of strings, one row per (scenario, variant) (and
source, for the per-source table), ready for HTML or Markdown.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import pandas as pd

from adaptsamp.report.data import Study
from adaptsamp.report.sources import by_source, source_label
from adaptsamp.report.style import squared, with_unit
from adaptsamp.study.summary import GROUP, METRICS

#: Decimals shown per metric.
DECIMALS = {"samples": 1, "rmse": 2, "variance": 2, "distance": 1}


def _header(metric: str, unit: str) -> str:
    units = {"samples": "", "rmse": unit, "variance": squared(unit), "distance": "m"}
    names = {"samples": "samples", "rmse": "RMSE", "variance": "variance", "distance": "distance"}
    return with_unit(names[metric], units[metric])


#: A value that is not defined: the RMSE of a cell whose runs took no sample.
UNDEFINED = "\u2013"


def mean_std(mean: float, std: float, decimals: int) -> str:
    """``mean ± std`` (just the mean when the std is undefined, for a single run; a dash
    when the mean is too)."""
    if math.isnan(mean):
        return UNDEFINED
    if math.isnan(std):
        return f"{mean:.{decimals}f}"
    return f"{mean:.{decimals}f} \u00b1 {std:.{decimals}f}"


def _cell_unit(metric: str, unit: str) -> str:
    """The unit of ``metric`` for values in ``unit``, as a cell's suffix (`` dBm²``)."""
    shown = {"rmse": unit, "variance": squared(unit)}.get(metric, "")
    return f" {shown}" if shown else ""


def _units(table: pd.DataFrame, units: Mapping[str, str]) -> tuple[str | None, list[str]]:
    """The one unit of the table's rows (None if they differ), and each row's."""
    rows = [units.get(str(s), "") for s in table["scenario"]]
    found = set(rows)
    return (found.pop() if len(found) == 1 else ("" if not found else None)), rows


def _metric_columns(table: pd.DataFrame, units: Mapping[str, str]) -> dict[str, list[str]]:
    """The metrics' columns, their units in the headers, or in each cell where the rows'
    fields differ in unit (a study whose scenarios have fields of their own)."""
    one, rows = _units(table, units)
    columns = {}
    for m in METRICS:
        cells = [
            mean_std(a, b, DECIMALS[m])
            for a, b in zip(table[f"{m}_mean"], table[f"{m}_std"], strict=True)
        ]
        if one is None:
            cells = [c + _cell_unit(m, u) for c, u in zip(cells, rows, strict=True)]
        columns[_header(m, "" if one is None else one)] = cells
    return columns


def summary_table(study: Study) -> pd.DataFrame:
    """Per (scenario, variant): runs and the final metrics as ``mean ± std``."""
    table = study.results.summary
    return pd.DataFrame(
        {
            "scenario": table["scenario"],
            "variant": table["variant"],
            "runs": table["runs"].astype(int).astype(str),
            **_metric_columns(table, study.units),
        }
    )


def localization_table(study: Study) -> pd.DataFrame:
    """Per (scenario, variant): % of runs localised at each checkpoint, and the runs that
    ended before the largest numeric checkpoint."""
    long = study.results.localization
    wide = long.pivot_table(
        index=GROUP, columns="checkpoint", values="accuracy_pct", sort=False
    ).reset_index()
    checkpoints = list(dict.fromkeys(long["checkpoint"]))
    out = pd.DataFrame({"scenario": wide["scenario"], "variant": wide["variant"]})
    for c in checkpoints:
        out[c] = [f"{v:.0f}" for v in wide[c]]
    numeric = [c for c in checkpoints if c.isdigit()]
    if numeric:
        ended = long[long["checkpoint"] == numeric[-1]].set_index(GROUP)["ended_before"]
        out[f"ended before {numeric[-1]}"] = [
            str(int(ended[(s, v)])) for s, v in zip(out["scenario"], out["variant"], strict=True)
        ]
    return out


def source_table(study: Study) -> pd.DataFrame:
    """Per (scenario, variant, source): runs, final metrics as ``mean ± std``, % localised at
    the last sample."""
    table = by_source(study.steps)
    return pd.DataFrame(
        {
            "scenario": table["scenario"],
            "variant": table["variant"],
            "source": [
                source_label(x, y)
                for x, y in zip(table["source_x"], table["source_y"], strict=True)
            ],
            "runs": table["runs"].astype(int).astype(str),
            **_metric_columns(table, study.units),
            "localised (%)": [f"{v:.0f}" for v in table["localized_last_pct"]],
        }
    )


def difference_table(studies: Sequence[Study]) -> pd.DataFrame:
    """Per (scenario, variant) of both studies: each final mean in both, and second - first.

    Also the % localised at the last sample. Rows in the first study's order.
    """
    a, b = studies
    left = a.results.summary.set_index(GROUP)
    right = b.results.summary.set_index(GROUP)
    last_a, last_b = (_last_accuracy(s) for s in studies)
    shared = [key for key in left.index if key in right.index]
    columns: dict[str, list[str]] = {
        "scenario": [k[0] for k in shared],
        "variant": [k[1] for k in shared],
    }
    # Both studies' units agree on every shared scenario (writer.check_units).
    one, rows = _units(pd.DataFrame({"scenario": columns["scenario"]}), a.units)
    pairs = [(m, f"{m}_mean", DECIMALS[m]) for m in METRICS]
    for metric, column, decimals in pairs:
        name = _header(metric, "" if one is None else one)
        suffix = [_cell_unit(metric, u) if one is None else "" for u in rows]
        for label, side in ((a.label, left), (b.label, right)):
            columns[f"{name} [{label}]"] = [
                f"{side.at[k, column]:.{decimals}f}{s}" for k, s in zip(shared, suffix, strict=True)
            ]
        columns[f"{name} \u0394"] = [
            f"{right.at[k, column] - left.at[k, column]:+.{decimals}f}{s}"
            for k, s in zip(shared, suffix, strict=True)
        ]
    columns[f"localised (%) [{a.label}]"] = [f"{last_a[k]:.0f}" for k in shared]
    columns[f"localised (%) [{b.label}]"] = [f"{last_b[k]:.0f}" for k in shared]
    columns["localised (%) \u0394"] = [f"{last_b[k] - last_a[k]:+.0f}" for k in shared]
    return pd.DataFrame(columns)


def _last_accuracy(study: Study) -> pd.Series:
    table = study.results.localization
    return table[table["checkpoint"] == "last"].set_index(GROUP)["accuracy_pct"]
