"""The figures docs/plugins.md quotes for the plugins' studies, read from their run files.

Run the study, then this on its directory::

    adaptsamp run configs/acquisitions.yaml --out results/acq --jobs 1
    python benchmarks/plugin_figures.py acquisitions results/acq

    adaptsamp run configs/robots.yaml --out results/robots --jobs 1
    python benchmarks/plugin_figures.py robots results/robots

Each figure is printed as ``name: value`` (the same names as the JSON of ``--json``);
``tests/test_readme_figures.py`` checks the docs' numbers against them.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from adaptsamp import load_results

TRAVEL = "TravelCost(inner=Alpha0.25, per_metre=0.2)"


def _final(steps: pd.DataFrame) -> pd.DataFrame:
    """The last row of every run, indexed by (scenario, variant, trial)."""
    last = steps.sort_values(["run_id", "sample"]).groupby("run_id").tail(1)
    return last.set_index(["scenario", "variant", "trial"]).sort_index()


def nearest_pending(run: pd.DataFrame) -> list[float]:
    """For each adaptive choice of a robot of one run, the distance (m) from its target to
    the nearest target another robot was heading to when it chose."""
    run = run.sort_values(["time_s", "robot"])
    heading = {r: rows[["time_s", "x", "y"]].to_numpy() for r, rows in run.groupby("robot")}
    out = []
    for robot, rows in run.groupby("robot"):
        times, targets = rows["time_s"].to_numpy(), rows[["x", "y"]].to_numpy()
        adaptive = rows["phase"].to_numpy() == "adaptive"
        for k in range(len(rows) - 1):
            if not adaptive[k]:
                continue
            others = [
                legs[legs[:, 0] > times[k]][0, 1:]
                for other, legs in heading.items()
                if other != robot and (legs[:, 0] > times[k]).any()
            ]
            if others:
                gaps = np.linalg.norm(np.array(others) - targets[k + 1], axis=1)
                out.append(float(gaps.min()))
    return out


def acquisitions(out: Path) -> dict[str, float | int]:
    """``configs/acquisitions.yaml``'s figures: TravelCost against Alpha0.25, qUCB against UCB.

    Per sample distances are the mean over a cell's runs of each run's distance over its
    samples; samples, RMSE and mean variance the summary's means (``summary.csv``).
    """
    results = load_results(out)
    summary = results.summary.set_index(["scenario", "variant"])
    final = _final(results.steps)
    per_sample = (final["distance"] / final["sample"]).groupby(level=[0, 1]).mean()
    figures: dict[str, float | int] = {"runs": len(results.manifest.runs)}
    for scenario in ("RW", "DVP"):
        for key, variant in (("travel", TRAVEL), ("alpha", "Alpha0.25")):
            figures[f"{scenario} {key} m per sample"] = float(per_sample[scenario, variant])
            figures[f"{scenario} {key} samples"] = float(
                summary.at[(scenario, variant), "samples_mean"]
            )
            figures[f"{scenario} {key} variance"] = float(
                summary.at[(scenario, variant), "variance_mean"]
            )
    last = results.localization[results.localization["checkpoint"] == "last"]
    found = last.set_index(["scenario", "variant"])["accuracy_pct"]
    for scenario in ("RW", "DVP"):
        figures[f"{scenario} travel localised %"] = float(found[scenario, TRAVEL])
        figures[f"{scenario} alpha localised %"] = float(found[scenario, "Alpha0.25"])
    steps = results.steps[results.steps["scenario"] == "DVP"]
    for variant in ("qUCB", "UCB"):
        for trial in sorted(steps["trial"].unique()):
            run = steps[(steps["variant"] == variant) & (steps["trial"] == trial)]
            figures[f"DVP {variant} trial {trial} median gap m"] = float(
                np.median(nearest_pending(run))
            )
        figures[f"DVP {variant} rmse"] = float(summary.at[("DVP", variant), "rmse_mean"])
        figures[f"DVP {variant} variance"] = float(summary.at[("DVP", variant), "variance_mean"])
    return figures


def robots(out: Path) -> dict[str, float | int]:
    """``configs/robots.yaml``'s figures: the samples of each robot of DVP's Alpha0.5 run."""
    results = load_results(out)
    steps = results.steps
    run = steps[(steps["scenario"] == "DVP") & (steps["variant"] == "Alpha0.5")]
    figures: dict[str, float | int] = {"runs": len(results.manifest.runs)}
    for robot, rows in run.groupby("robot"):
        figures[f"DVP Alpha0.5 robot {robot} samples"] = len(rows)
    return figures


STUDIES: dict[str, Callable[[Path], dict[str, float | int]]] = {
    "acquisitions": acquisitions,
    "robots": robots,
}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("study", choices=list(STUDIES), help="which plugin study DIR holds")
    p.add_argument("dir", type=Path, help="the study's directory")
    p.add_argument("--json", type=Path, help="also write the figures here")
    args = p.parse_args()
    figures = STUDIES[args.study](args.dir)
    for name, value in figures.items():
        print(f"{name}: {value:.4g}" if isinstance(value, float) else f"{name}: {value}")
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
