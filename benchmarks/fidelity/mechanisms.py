"""Why the failing findings fail: the figures behind each mechanism, from a sweep's run tables.

Reads the run files of the studies ``sweep.py`` wrote (``OUT/n3/<choice>/``) and prints:

1. HT on the raw scale: after the 36-point sweep, the range of the map's mean
   and of its variance over the candidates, and the smallest beta (alpha =
   1 - beta) at which ``alpha * mean + beta * variance`` stops choosing
   MaxMean's point -- for the default map and for libgp's fixed model.
2. Parking: the share of adaptive legs of length zero (a robot measuring
   again where it stands), FVP against DVP, per variant.
3. Certainty: the learned lengthscale and the final variance of ``f`` and of
   a measurement ``y = f + noise`` against libgp's fixed model.

Run from the repository root after the sweep::

    python benchmarks/fidelity/mechanisms.py --out results/sensitivity
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from adaptsamp.models import FieldMap, backend_factory
from adaptsamp.study import load_results
from adaptsamp.workspace import Workspace

ROOT = Path(__file__).resolve().parents[2]
VARIANTS = ["MaxMean", "Alpha0.75", "Alpha0.5", "Alpha0.25", "MaxVar", "MaxVarMaxMean"]
BETAS = np.linspace(0.0, 1.0, 2001)


def ht_after_sweep(steps: pd.DataFrame, make: Callable[[], FieldMap]) -> dict[str, float]:
    """Medians over HT runs of the map after its sweep (the opening's samples)."""
    rows = []
    ht = steps[(steps["scenario"] == "HT") & (steps["variant"] == "MaxVar")]
    for _, run in ht.groupby("run_id", sort=False):
        m = make()
        for x, y, value in run[run["phase"] == "opening"][["x", "y", "value"]].to_numpy():
            m.add(torch.tensor([x, y], dtype=torch.float64), float(value))
            m.refit()
        pred = m.predict()
        mean, var = pred.mean.numpy(), pred.variance.numpy()
        best = int(np.argmax(mean))
        leave = next((b for b in BETAS if int(np.argmax((1 - b) * mean + b * var)) != best), np.nan)
        rows.append(
            {
                "mean range dBm": float(np.ptp(mean)),
                "variance range dBm^2": float(np.ptp(var)),
                "mean f-variance": float(var.mean()),
                "mean y-variance": float(var.mean() + m.hyperparameters().noise),
                "first beta leaving MaxMean's choice": float(leave),
                "lengthscale m": m.hyperparameters().lengthscale,
            }
        )
    return pd.DataFrame(rows).median().to_dict()


def parking(steps: pd.DataFrame, scenarios: Sequence[str] = ("FVP", "DVP")) -> pd.DataFrame:
    """Share of adaptive legs of length zero and metres per run, per (scenario, variant)."""
    out = []
    for (scenario, variant), group in steps.groupby(["scenario", "variant"], sort=False):
        if scenario not in scenarios or variant not in VARIANTS:
            continue
        legs = []
        for _, run in group.groupby(["run_id", "robot"], sort=False):
            d = run["robot_distance"].diff().fillna(run["robot_distance"].iloc[0])
            legs.append(d[run["phase"] == "adaptive"].to_numpy())
        flat = np.concatenate(legs)
        runs = group["run_id"].nunique()
        out.append(
            {
                "scenario": scenario,
                "variant": variant,
                "zero legs": float(np.mean(flat == 0)),
                "adaptive m per run": float(flat.sum() / runs),
            }
        )
    return pd.DataFrame(out)


def certainty(steps: pd.DataFrame) -> pd.DataFrame:
    """Final lengthscale, f- and y-variance and RMSE of MaxVar, per scenario (run means)."""
    final = steps.groupby("run_id", sort=False).tail(1)
    final = final[final["variant"] == "MaxVar"].assign(y_variance=lambda f: f.variance + f.noise)
    cols = ["lengthscale", "noise", "variance", "y_variance", "rmse"]
    return final.groupby("scenario", sort=False)[cols].mean().reset_index()


def main(argv: Sequence[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=ROOT / "results" / "sensitivity")
    args = p.parse_args(argv)
    default = load_results(args.out / "n3" / "default").steps
    ws = Workspace()
    bounds, cand = ws.bounds, ws.candidates()
    backends = {
        "default": backend_factory("fast"),
        "libgp fixed": backend_factory("fast", mean="zero", units="raw", hyperparameters="libgp"),
    }
    maps: dict[str, Callable[[], FieldMap]] = {
        name: (lambda f=factory: f(bounds=bounds, candidates=cand))
        for name, factory in backends.items()
    }
    print("1. HT after its sweep (medians over runs)")
    print(pd.DataFrame({k: ht_after_sweep(default, m) for k, m in maps.items()}).to_string())
    print("\n2. Parking: adaptive legs of length zero")
    print(parking(default).to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    for name in ("default", "libgp-fixed-y", "libgp-datamean-y"):
        path = args.out / "n3" / name
        if path.exists():
            print(f"\n3. Certainty of MaxVar's final map: {name}")
            steps = load_results(path).steps
            print(certainty(steps).to_string(index=False, float_format="{:.2f}".format))


if __name__ == "__main__":
    main()
