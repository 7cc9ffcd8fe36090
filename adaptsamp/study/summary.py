"""Summary tables over runs: final-sample statistics per (scenario, variant) (SPEC 8)."""

from __future__ import annotations

import pandas as pd

METRICS = ["samples", "rmse", "variance", "distance"]


def final_rows(steps: pd.DataFrame) -> pd.DataFrame:
    """The last row of every run (its final samples, RMSE, variance, distance)."""
    # Rows of a run are in sample order; keep the runs in the order given.
    return steps.groupby("run_id", sort=False).tail(1).rename(columns={"sample": "samples"})


def summarize(steps: pd.DataFrame) -> pd.DataFrame:
    """Per (scenario, variant): run count, mean and std of each final metric."""
    final = final_rows(steps)
    grouped = final.groupby(["scenario", "variant"], sort=False)
    out = grouped.size().rename("runs").to_frame()
    for metric in METRICS:
        out[f"{metric}_mean"] = grouped[metric].mean()
        out[f"{metric}_std"] = grouped[metric].std(ddof=1)
    return out.reset_index()
