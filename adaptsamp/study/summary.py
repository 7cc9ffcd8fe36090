"""The study's tables over runs: final-sample statistics and localisation accuracy (SPEC 7-8)."""

from __future__ import annotations

import math

import pandas as pd

METRICS = ["samples", "rmse", "variance", "distance"]
GROUP = ["scenario", "variant"]
#: Where localisation is read (SPEC 7): after so many samples, half of the run's, its last.
CHECKPOINTS: tuple[int | str, ...] = (10, 25, 35, 45, 50, "half", "last")
SUMMARY_COLUMNS = [*GROUP, "runs", *(f"{m}_{s}" for m in METRICS for s in ("mean", "std"))]
LOCALIZATION_COLUMNS = [*GROUP, "checkpoint", "runs", "ended_before", "accuracy_pct"]


def final_rows(steps: pd.DataFrame) -> pd.DataFrame:
    """The last row of every run (its final samples, RMSE, variance, distance)."""
    # Rows of a run are in sample order; keep the runs in the order given.
    return steps.groupby("run_id", sort=False).tail(1).rename(columns={"sample": "samples"})


def summarize(steps: pd.DataFrame) -> pd.DataFrame:
    """Per (scenario, variant): run count, mean and std (ddof 1) of each final metric.

    A group of one run has a NaN std.
    """
    if steps.empty:
        return pd.DataFrame(columns=SUMMARY_COLUMNS)
    final = final_rows(steps)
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
    steps: pd.DataFrame, checkpoints: tuple[int | str, ...] = CHECKPOINTS
) -> pd.DataFrame:
    """Per (scenario, variant, checkpoint): the percentage of runs localised there.

    Columns: ``runs`` (all runs of the group), ``ended_before`` (runs with
    fewer samples than a numeric checkpoint, read at their last sample, see
    :func:`checkpoint_sample`) and ``accuracy_pct``. Checkpoints are strings
    (``"10"``, ..., ``"half"``, ``"last"``).
    """
    if steps.empty:
        return pd.DataFrame(columns=LOCALIZATION_COLUMNS)
    runs = steps.groupby("run_id", sort=False).agg(
        scenario=("scenario", "first"), variant=("variant", "first"), samples=("sample", "max")
    )
    # Each (scenario, variant) together, in study order; its checkpoints in the given order.
    runs["group"] = runs.groupby(GROUP, sort=False).ngroup()
    localized = steps.set_index(["run_id", "sample"])["localized"]
    reads = []
    for order, checkpoint in enumerate(checkpoints):
        at = [checkpoint_sample(checkpoint, n) for n in runs["samples"]]
        short = runs["samples"] < checkpoint if isinstance(checkpoint, int) else False
        reads.append(
            runs[[*GROUP, "group"]].assign(
                checkpoint=str(checkpoint),
                order=order,
                localized=localized.loc[list(zip(runs.index, at, strict=True))].to_numpy(),
                ended_before=short,
            )
        )
    long = pd.concat(reads).sort_values(["group", "order"], kind="stable")
    grouped = long.groupby([*GROUP, "checkpoint"], sort=False)
    table = pd.DataFrame(
        {
            "runs": grouped.size(),
            "ended_before": grouped["ended_before"].sum().astype(int),
            "accuracy_pct": 100.0 * grouped["localized"].mean(),
        }
    )
    return table.reset_index()[LOCALIZATION_COLUMNS]
