"""The study's tables over runs: final-sample statistics and localisation accuracy.

Every run counts, those that took no sample too: given the table of ``runs``
(``run_id``, ``scenario``, ``variant``), a run without rows is a run of zero
samples and distance, without a map (no RMSE or variance, never localised).
"""

from __future__ import annotations

import math

import pandas as pd

from adaptsamp.engine.run_record import ALL_FOUND, found_column, found_source

METRICS = ["samples", "rmse", "variance", "distance"]
GROUP = ["scenario", "variant"]
#: Where localisation is read (docs/method.md §7): after so many samples, half a run's, its last.
CHECKPOINTS: tuple[int | str, ...] = (10, 25, 35, 45, 50, "half", "last")
SUMMARY_COLUMNS = [*GROUP, "runs", *(f"{m}_{s}" for m in METRICS for s in ("mean", "std"))]
LOCALIZATION_COLUMNS = [*GROUP, "checkpoint", "runs", "ended_before", "accuracy_pct"]


#: The columns a table of runs needs (one row per run, in study order).
RUN_COLUMNS = ["run_id", *GROUP]


def _empty_runs(steps: pd.DataFrame, runs: pd.DataFrame | None) -> pd.DataFrame:
    """The runs of ``runs`` without a row in ``steps`` (they took no sample)."""
    if runs is None or runs.empty:
        return pd.DataFrame(columns=RUN_COLUMNS)
    seen = steps["run_id"].unique() if not steps.empty else []
    return runs.loc[~runs["run_id"].isin(seen), RUN_COLUMNS]


def _in_order(frame: pd.DataFrame, runs: pd.DataFrame) -> pd.DataFrame:
    order = {run_id: i for i, run_id in enumerate(runs["run_id"])}
    key = frame["run_id"].map(order)
    return frame.iloc[key.argsort(kind="stable")].reset_index(drop=True)


def final_rows(steps: pd.DataFrame, runs: pd.DataFrame | None = None) -> pd.DataFrame:
    """The last row of every run (its final samples, RMSE, variance, distance).

    Runs of ``runs`` without rows get ``samples`` and ``distance`` 0 and NaN
    ``rmse`` and ``variance``.
    """
    # Rows of a run are in sample order; keep the runs in the order given.
    final = (
        steps.groupby("run_id", sort=False).tail(1).rename(columns={"sample": "samples"})
        if not steps.empty
        else pd.DataFrame(columns=[*RUN_COLUMNS, *METRICS])
    )
    empty = _empty_runs(steps, runs)
    if empty.empty:
        return final
    zero = empty.assign(samples=0, rmse=math.nan, variance=math.nan, distance=0.0)
    both = pd.concat([final, zero], ignore_index=True) if not final.empty else zero
    return _in_order(both, runs)


def summarize(steps: pd.DataFrame, runs: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per (scenario, variant): run count, mean and std (ddof 1) of each final metric.

    A group of one run has a NaN std. With ``runs``, runs that took no sample
    count too (the means of RMSE and variance are over the runs with a map).
    """
    if steps.empty and _empty_runs(steps, runs).empty:
        return pd.DataFrame(columns=SUMMARY_COLUMNS)
    final = final_rows(steps, runs)
    grouped = final.groupby(GROUP, sort=False)
    out = grouped.size().rename("runs").to_frame()
    for metric in METRICS:
        out[f"{metric}_mean"] = grouped[metric].mean()
        out[f"{metric}_std"] = grouped[metric].std(ddof=1)
    return out.reset_index()


def checkpoint_sample(checkpoint: int | str, samples: int) -> int:
    """The sample at which a run of ``samples`` samples is read for ``checkpoint``.

    ``"last"`` is its last sample and ``"half"`` sample ``ceil(samples / 2)``. A
    numeric checkpoint beyond the run's end reads its last sample: a run that
    has stopped keeps its final map, so whether it has localised the source
    no longer changes (such runs are counted in ``ended_before``).
    """
    if checkpoint == "last":
        return samples
    if checkpoint == "half":
        return math.ceil(samples / 2)
    return min(int(checkpoint), samples)


def localization(
    steps: pd.DataFrame,
    checkpoints: tuple[int | str, ...] = CHECKPOINTS,
    runs: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Per (scenario, variant, checkpoint): the percentage of runs localised there.

    Columns: ``runs`` (all runs of the group), ``ended_before`` (runs with
    fewer samples than a numeric checkpoint, read at their last sample, see
    :func:`checkpoint_sample`) and ``accuracy_pct``. Checkpoints are strings
    (``"10"``, ..., ``"half"``, ``"last"``).

    When runs have several sources (their tables have ``found_<j>`` columns,
    see :func:`adaptsamp.metrics.sources_found`), the per-source breakdown
    follows: ``found_<j>_pct``, the percentage of runs that found source
    ``j``, and ``all_found_pct``, of runs that found every source. In a study
    that mixes fields, a one-source run counts its ``localized`` as its
    ``found_0`` and ``all_found``, and a run without a source ``j`` is left
    out of ``found_<j>_pct``. A study whose runs all have one source has no
    breakdown: ``accuracy_pct`` is that.

    With ``runs``, a run that took no sample counts, never localised (and as a
    one-source run in the breakdown).
    """
    flags = _flags(steps)
    empty = _empty_runs(steps, runs)
    if steps.empty and empty.empty:
        return pd.DataFrame(columns=[*LOCALIZATION_COLUMNS, *_pct(flags)[1:]])
    per_run = (
        steps.groupby("run_id", sort=False).agg(
            scenario=("scenario", "first"), variant=("variant", "first"), samples=("sample", "max")
        )
        if not steps.empty
        else pd.DataFrame(columns=[*GROUP, "samples"])
    )
    if not empty.empty:
        zero = empty.set_index("run_id")[GROUP].assign(samples=0)
        per_run = pd.concat([per_run, zero]) if not per_run.empty else zero
        per_run = _in_order(per_run.rename_axis("run_id").reset_index(), runs).set_index("run_id")
    # Each (scenario, variant) together, in study order; its checkpoints in the given order.
    per_run["group"] = per_run.groupby(GROUP, sort=False).ngroup()
    read = _flag_frame(steps, flags) if not steps.empty else None
    reads = []
    for order, checkpoint in enumerate(checkpoints):
        at = [checkpoint_sample(checkpoint, n) for n in per_run["samples"]]
        short = per_run["samples"] < checkpoint if isinstance(checkpoint, int) else False
        values = _read_at(read, flags, list(zip(per_run.index, at, strict=True)))
        reads.append(
            per_run[[*GROUP, "group"]]
            .assign(checkpoint=str(checkpoint), order=order, ended_before=short)
            .assign(**{flag: values[flag].to_numpy() for flag in flags})
        )
    long = pd.concat(reads).sort_values(["group", "order"], kind="stable")
    grouped = long.groupby([*GROUP, "checkpoint"], sort=False)
    pcts = zip(flags, _pct(flags), strict=True)
    table = pd.DataFrame(
        {
            "runs": grouped.size(),
            "ended_before": grouped["ended_before"].sum().astype(int),
            **{pct: 100.0 * grouped[flag].mean() for flag, pct in pcts},
        }
    )
    return table.reset_index()[[*LOCALIZATION_COLUMNS, *_pct(flags)[1:]]]


def _read_at(
    read: pd.DataFrame | None, flags: list[str], keys: list[tuple[str, int]]
) -> pd.DataFrame:
    """The flags at each ``(run_id, sample)``. A run read at sample 0 (it took none)
    found nothing: 0 for ``localized``, ``found_0`` and ``all_found``, NaN for the rest."""
    if read is not None and all(sample > 0 for _, sample in keys):
        return read.loc[keys].reset_index(drop=True)
    nothing = {
        f: 0.0 if f in ("localized", found_column(0), ALL_FOUND) else math.nan for f in flags
    }
    rows = [read.loc[key].to_dict() if read is not None and key[1] > 0 else nothing for key in keys]
    return pd.DataFrame(rows, columns=flags)


def _flags(steps: pd.DataFrame) -> list[str]:
    """``localized``, then ``found_<j>`` by source and ``all_found`` if any run has them."""
    sources = [j for c in steps.columns if (j := found_source(str(c))) is not None]
    if not sources:
        return ["localized"]
    return ["localized", *(found_column(j) for j in range(max(sources) + 1)), ALL_FOUND]


def _pct(flags: list[str]) -> list[str]:
    """The table's column for each flag (``localized`` -> ``accuracy_pct``)."""
    return ["accuracy_pct", *(f"{flag}_pct" for flag in flags[1:])]


def _flag_frame(steps: pd.DataFrame, flags: list[str]) -> pd.DataFrame:
    """The flags of every row as floats (1, 0; NaN where a run has no such source),
    indexed by (run_id, sample)."""
    localized = steps["localized"].astype(float)
    out = pd.DataFrame({"localized": localized})
    # A one-source run (no found columns): its localized is its found_0 and all_found.
    one_source = steps[ALL_FOUND].isna() if ALL_FOUND in steps else None
    for flag in flags[1:]:
        value = steps[flag].astype(float) if flag in steps else pd.Series(float("nan"), steps.index)
        if one_source is not None and flag in (found_column(0), ALL_FOUND):
            value = value.where(~one_source, localized)
        out[flag] = value
    out.index = pd.MultiIndex.from_arrays([steps["run_id"], steps["sample"]])
    return out
