"""The path-loss mean on Wi-Fi behind walls: RMSE and the source estimate against a constant mean.

Runs ``benchmarks/pathloss/wifi_walls.yaml`` (RW, MaxVar, the access point behind
three walls) twice through the study's own machinery (``expand`` and ``execute``):
with the config's learned constant prior mean, and with ``model.backend.mean:
path_loss``, both on the botorch backend, the same seeds and so the same random
walk. For each it prints, over the runs, the RMSE after ``--rmse-at`` samples and,
for the path-loss mean, how far its source estimate (``source_estimate_x``,
``source_estimate_y``) is from the true source after ``--source-at`` samples.

    python benchmarks/bench_pathloss.py                 # 10 trials, RMSE at 50, source at 25
    python benchmarks/bench_pathloss.py --trials 3 --json out.json
    python benchmarks/bench_pathloss.py --set "sweep.variants=[MaxMean]"  # any config override
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "benchmarks" / "pathloss" / "wifi_walls.yaml"
#: The two prior means compared: the constant GP (the config's) and the path-loss GP.
MEANS = {"constant": "constant", "path_loss": "path_loss"}


def specs(
    mean: str, trials: int, config: Path = CONFIG, overrides: list[str] | None = None
) -> list[Any]:
    """The runs of the config with ``model.backend.mean`` set to ``mean``."""
    from adaptsamp.study import expand, load_study

    given = [*(overrides or []), f"model.backend.mean={mean}", f"sweep.trials={trials}"]
    return expand(load_study(config, given))


def timed_execute(spec: Any) -> tuple[pd.DataFrame, float]:
    """One run's table (on one thread, as every run) and its wall seconds."""
    from adaptsamp.study import execute

    start = time.perf_counter()
    frame = execute(spec)
    return frame, time.perf_counter() - start


def run_all(runs: list[Any], jobs: int) -> list[tuple[pd.DataFrame, float]]:
    """Every run's table and seconds, in order, on the study's process pool of ``jobs``
    workers (1: in this process)."""
    if jobs <= 1:
        return [timed_execute(spec) for spec in runs]
    from adaptsamp.study.executors import process_pool

    with process_pool(jobs, None) as pool:
        return list(pool.map(timed_execute, runs))


def at_sample(frame: pd.DataFrame, sample: int) -> pd.Series | None:
    """The row of ``sample``, or None if the run ended before it."""
    rows = frame[frame["sample"] == sample]
    return None if rows.empty else rows.iloc[0]


def source_errors(frames: list[pd.DataFrame], sample: int) -> list[float]:
    """Per run, the distance of the source estimate from the true source at ``sample``."""
    errors = []
    for frame in frames:
        row = at_sample(frame, sample)
        if row is not None:
            dx = row["source_estimate_x"] - row["source_x"]
            dy = row["source_estimate_y"] - row["source_y"]
            errors.append(float(np.hypot(dx, dy)))
    return errors


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--rmse-at", type=int, default=50)
    p.add_argument("--source-at", type=int, default=25)
    p.add_argument("--radius", type=float, default=0.5, help="a source estimate's tolerance (m)")
    p.add_argument("--config", type=Path, default=CONFIG)
    p.add_argument("--set", action="append", default=[], help="a config override (repeatable)")
    p.add_argument("--json", type=Path, help="write the figures here")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (one run each)")
    args = p.parse_args()
    figures: dict[str, dict[str, object]] = {}
    planned = {
        label: specs(mean, args.trials, args.config, args.set) for label, mean in MEANS.items()
    }
    done = iter(run_all([s for runs in planned.values() for s in runs], args.jobs))
    for label, runs in planned.items():
        results = [next(done) for _ in runs]
        frames = [frame for frame, _ in results]
        seconds = sum(s for _, s in results)
        rows = [r for f in frames if (r := at_sample(f, args.rmse_at)) is not None]
        rmse = [float(r["rmse"]) for r in rows]
        entry: dict[str, object] = {
            "runs": len(frames),
            "rmse": rmse,
            "rmse_mean": float(np.mean(rmse)),
            "seconds": seconds,
        }
        errors = source_errors(frames, args.source_at) if "source_estimate_x" in frames[0] else []
        if errors:
            entry["source_error"] = errors
            entry["source_within_pct"] = 100.0 * float(np.mean(np.array(errors) <= args.radius))
        figures[label] = entry
        print(f"{label}: {len(frames)} runs, {seconds:.0f} s of runs")
        print(f"  RMSE at sample {args.rmse_at}: mean {np.mean(rmse):.3f} dBm, each "
              + " ".join(f"{v:.2f}" for v in rmse))  # fmt: skip
        if errors:
            print(f"  source estimate at sample {args.source_at}: within {args.radius} m in "
                  f"{entry['source_within_pct']:.0f}% of runs; errors (m) "
                  + " ".join(f"{v:.2f}" for v in errors))  # fmt: skip
    lower = 1 - figures["path_loss"]["rmse_mean"] / figures["constant"]["rmse_mean"]  # type: ignore[operator]
    figures["rmse_lower_pct"] = {"value": 100 * lower}
    print(
        f"path-loss mean's RMSE at sample {args.rmse_at}: {100 * lower:.1f}% lower (target >= 20%)"
    )
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
