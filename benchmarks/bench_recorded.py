"""Benchmark: ``adaptsamp map`` on a large recorded survey, and what its sparse map costs.

Two parts, each against a reference measured in the same run:

- Speed. A survey CSV of ``--points`` measurements (default 10,000) of the
  Wi-Fi field at uniform random positions over the study's 9 x 14 m area is
  mapped by the command line, ``python -m adaptsamp map FILE --out DIR``, as a
  whole process, ``--repeats`` times; the reference is the same command on a
  survey small enough to stay on the exact map (``--threshold`` measurements) and
  the bare start-up of the command line (``--help``, which loads
  no torch).
  Medians of wall and CPU seconds (children's user + system time).
- Accuracy. On ``--exact-points`` measurements (default 3,000; the exact GP on
  all of them is still feasible), the exact map against the default map of
  ``map`` (the ``auto`` backend, exact up to ``--threshold`` distinct positions,
  then sparse, learning by the bound), the same sparse map learning on a subset,
  and a fit on a random subsample of ``--threshold`` measurements: fit seconds,
  RMSE and max |difference| of the posterior mean against the exact map, RMSE
  against the noise-free field, mean posterior variance over the exact one's,
  and the learned hyperparameters. Every fit runs on one BLAS thread.

Run as ``python benchmarks/bench_recorded.py`` (``--help`` for options).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from adaptsamp.engine.threads import one_thread
from adaptsamp.fields import FIELDS
from adaptsamp.models import GPMap
from adaptsamp.recorded import map_survey, read_recording, survey
from adaptsamp.recorded.survey_map import feed, recorded_model
from adaptsamp.workspace import Workspace

AREA = Workspace()


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--points", type=int, default=10_000, help="measurements of the speed survey")
    p.add_argument("--repeats", type=int, default=5, help="timed runs of each command")
    p.add_argument("--exact-points", type=int, default=3_000, help="size of the accuracy check")
    p.add_argument(
        "--threshold", type=int, default=1_000, help="distinct positions the map keeps exact"
    )
    p.add_argument(
        "--sources", default="4,7;0,0", help="access points of the accuracy check, 'x,y;x,y'"
    )
    p.add_argument("--warmup", type=int, default=1, help="untimed runs of each command first")
    p.add_argument("--skip-speed", action="store_true", help="the accuracy part only")
    p.add_argument("--skip-accuracy", action="store_true", help="the speed part only")
    p.add_argument("--json", type=Path, help="also write the figures here")
    return p.parse_args(argv)


def wifi_survey(n: int, source: tuple[float, float], seed: int) -> tuple[pd.DataFrame, Any]:
    """``n`` noisy measurements at uniform random positions, and the field measured."""
    field = FIELDS.build({"name": "wifi", "source": list(source)}, bounds=AREA.bounds)
    gen = torch.Generator().manual_seed(seed)
    extent = AREA.bounds[1] - AREA.bounds[0]
    points = AREA.bounds[0] + torch.rand(n, 2, generator=gen, dtype=torch.float64) * extent
    values = field(points, generator=gen)
    frame = pd.DataFrame(
        {"x": points[:, 0], "y": points[:, 1], "value": values, "time": 0.1 * np.arange(n)}
    )
    return frame, field


def timed(cmd: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of one run of ``cmd`` as a child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def speed(args: argparse.Namespace, tmp: Path) -> dict[str, Any]:
    big, small = tmp / "survey_big.csv", tmp / "survey_small.csv"
    wifi_survey(args.points, (4.0, 7.0), 1)[0].to_csv(big, index=False)
    wifi_survey(args.threshold, (4.0, 7.0), 1)[0].to_csv(small, index=False)
    cli = [sys.executable, "-m", "adaptsamp"]
    backend = {**recorded_model(AREA).backend.to_config(), "threshold": args.threshold}
    area = ["--x", *map(str, AREA.x), "--y", *map(str, AREA.y)]  # the inducing points fit
    budget = [*area, "--set", f"model.backend={json.dumps(backend)}"]
    commands = {
        "start-up (--help)": [*cli, "--help"],
        f"map, {args.threshold:,} points (exact)": [
            *cli,
            "map",
            str(small),
            "--out",
            str(tmp / "s"),
        ],
        f"map, {args.points:,} points": [*cli, "map", str(big), "--out", str(tmp / "b"), *budget],
    }
    for _ in range(args.warmup):  # page cache, byte-compiled modules
        for cmd in commands.values():
            timed(cmd)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in commands}
    for _ in range(args.repeats):  # in turns, so a drift of the machine hits all alike
        for name, cmd in commands.items():
            times[name].append(timed(cmd))
    rows = {
        name: {
            "wall_s": statistics.median(w for w, _ in runs),
            "cpu_s": statistics.median(c for _, c in runs),
            "wall_range_s": [min(w for w, _ in runs), max(w for w, _ in runs)],
        }
        for name, runs in times.items()
    }
    summary = json.loads((tmp / "b" / "map.json").read_text())
    print(
        f"\n== Speed: python -m adaptsamp map, medians of {args.repeats} runs after {args.warmup}"
    )
    print(f"{'command':34s} {'wall s':>8s} {'cpu s':>7s}  {'wall min-max':>13s}")
    for name, r in rows.items():
        lo, hi = r["wall_range_s"]
        print(f"{name:34s} {r['wall_s']:8.2f} {r['cpu_s']:7.2f}  {lo:6.2f}-{hi:<6.2f}")
    names = list(rows)
    ratio = rows[names[2]]["wall_s"] / rows[names[1]]["wall_s"]
    print(f"ratio {names[2]} / {names[1]}: {ratio:.2f} (wall)")
    print(
        f"{names[2]}: {summary['positions']['distinct']:,} distinct positions, "
        f"mapped by the {summary['backend']} backend"
    )
    return {"commands": rows, "ratio_big_over_exact": ratio, "big_summary": summary}


def _fit(points: np.ndarray, values: np.ndarray) -> tuple[GPMap, float]:
    with one_thread():
        fmap = GPMap(AREA.bounds, AREA.candidates())
        feed(fmap, torch.from_numpy(points), torch.from_numpy(values))
        start = time.process_time()
        fmap.refit()
        return fmap, time.process_time() - start


def accuracy(args: argparse.Namespace, tmp: Path) -> dict[str, Any]:
    print(
        f"\n== Accuracy: {args.exact_points:,} measurements; the exact map against the "
        f"default map (sparse beyond {args.threshold:,} positions), its sparse map learning "
        f"on a subset, and a fit on {args.threshold:,} of the measurements"
    )
    print(
        f"{'source':8s} {'route':22s} {'fit cpu s':>9s} {'RMSE vs exact':>13s} {'max |diff|':>10s} "
        f"{'RMSE vs truth':>13s} {'var / exact':>11s} {'l m':>6s} {'noise':>6s}"
    )
    out: dict[str, Any] = {}
    for text in args.sources.split(";"):
        source = tuple(float(v) for v in text.split(","))
        frame, field = wifi_survey(args.exact_points, source, 2)  # type: ignore[arg-type]
        path = tmp / "accuracy.csv"
        frame.to_csv(path, index=False)
        walked = survey(read_recording(path), x=AREA.x, y=AREA.y, spacing=AREA.spacing)
        truth = field.evaluate_true(AREA.candidates())
        exact, exact_s = _fit(walked.points.numpy(), walked.values.numpy())
        default = recorded_model(walked.workspace).backend.to_config()
        backend = {**default, "threshold": args.threshold}
        start = time.process_time()
        mapped = map_survey(walked, {"backend": backend})
        mapped_s = time.process_time() - start
        start = time.process_time()
        subset = map_survey(walked, {"backend": {**backend, "learn": "subset"}})
        subset_s = time.process_time() - start
        rng = np.random.default_rng(0)
        pick = rng.choice(args.exact_points, size=args.threshold, replace=False)
        sub, sub_s = _fit(walked.points.numpy()[pick], walked.values.numpy()[pick])
        reference = exact.predict()
        routes = {
            "exact": (reference.mean, reference.variance, exact.hyperparameters(), exact_s),
            "map (default)": (mapped.mean, mapped.variance, mapped.hyperparameters, mapped_s),
            "sparse, learn: subset": (
                subset.mean,
                subset.variance,
                subset.hyperparameters,
                subset_s,
            ),
            "subsample": (*_pred(sub), sub.hyperparameters(), sub_s),
        }
        out[text] = {}
        for route, (mean, var, hp, secs) in routes.items():
            diff = mean - reference.mean
            row = {
                "fit_cpu_s": secs,
                "rmse_vs_exact": float(diff.pow(2).mean().sqrt()),
                "max_abs_diff": float(diff.abs().max()),
                "rmse_vs_truth": float((mean - truth).pow(2).mean().sqrt()),
                "variance_ratio": float(var.mean() / reference.variance.mean()),
                "lengthscale_m": hp.lengthscale,
                "noise": hp.noise,
            }
            out[text][route] = row
            print(
                f"{text:8s} {route:22s} {secs:9.2f} {row['rmse_vs_exact']:13.4f} "
                f"{row['max_abs_diff']:10.3f} {row['rmse_vs_truth']:13.4f} "
                f"{row['variance_ratio']:11.3f} {hp.lengthscale:6.3f} {hp.noise:6.3f}"
            )
        cost = out[text]["map (default)"]["rmse_vs_truth"] / out[text]["exact"]["rmse_vs_truth"]
        speedup = exact_s / max(mapped_s, 1e-9)
        print(f"{text:8s} map / exact: RMSE vs truth x{cost:.3f}, fit {speedup:.0f}x faster")
    return out


def _pred(fmap: GPMap) -> tuple[torch.Tensor, torch.Tensor]:
    with one_thread():
        p = fmap.predict()
    return p.mean, p.variance


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    print("adaptsamp recorded-data benchmark (map on a 10,000-point CSV within 10 s)")
    print(
        f"python {platform.python_version()}, torch {torch.__version__}, {os.cpu_count()} cores, "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        figures = {} if args.skip_speed else {"speed": speed(args, Path(tmp))}
        if not args.skip_accuracy:
            figures["accuracy"] = accuracy(args, Path(tmp))
    print(f"\nload average at the end: {os.getloadavg()[0]:.2f}")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
