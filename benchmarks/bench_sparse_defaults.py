"""Benchmark: the sparse map's defaults against the exact map on one stream of ~3,000 samples.

One seeded stream of noisy Wi-Fi measurements at uniformly drawn candidates of a
100 x 100 m area at 1 m (``bench_scale.make_stream``) feeds:

- the exact map (the fast backend), its hyperparameters re-learned at doubling
  sample counts (warm starts), as a map refitted every sample would have them at
  the end;
- sparse maps on ``configs/large.yaml``'s schedule (re-learned every 100 samples
  and on a 4-sigma residual): the defaults (``learn: bound``, a lattice of two
  points per lengthscale along each axis, at most ``max_inducing``), the previous
  defaults (``learn: subset``, 400 inducing points) and ``large.yaml``'s
  (``learn: bound``, 900).

For each: the final map's RMSE against the field and against the exact map, its
lengthscale and inducing points, ms per sample (add, refit, predict over the
candidates) as mean and median over the last 500 samples, and the whole stream's
seconds.

Run as ``python benchmarks/bench_sparse_defaults.py`` (``--samples``, ``--side``).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import torch
from threadpoolctl import threadpool_limits

from adaptsamp.metrics import rmse
from adaptsamp.models import GPMap, ModelSettings, SparseGPMap

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_scale import make_stream, step  # noqa: E402

#: The sparse maps measured: label -> options.
SPARSE = {
    "defaults (bound, two per lengthscale)": {},
    "previous defaults (subset, 400)": {"inducing": 400, "learn": "subset"},
    "large.yaml (bound, 900)": {"inducing": 900, "learn": "bound"},
}


def exact_map(stream: Any, n: int) -> tuple[torch.Tensor, float, float]:
    """The exact map of the first ``n`` samples -> its mean, lengthscale (m) and seconds."""
    m = GPMap(stream.bounds, stream.candidates, ModelSettings())
    start, stop = time.perf_counter(), 50
    for i, (x, y) in enumerate(zip(stream.points[:n], stream.values[:n], strict=True), 1):
        m.add(x, y)
        if i in (stop, n):
            m.refit()
            stop *= 2
    mean = m.predict().mean
    return mean, m.hyperparameters().lengthscale, time.perf_counter() - start


def sparse_map(stream: Any, n: int, options: dict[str, Any]) -> dict[str, Any]:
    """A sparse map fed the first ``n`` samples on large.yaml's schedule."""
    settings = ModelSettings(refit_every=100, surprise_residual=4.0)
    m = SparseGPMap(stream.bounds, stream.candidates, settings, **options)
    start = time.perf_counter()
    times = [step(m, x, y) for x, y in zip(stream.points[:n], stream.values[:n], strict=True)]
    return {
        "mean": m.predict().mean,
        "lengthscale": m.hyperparameters().lengthscale,
        "inducing": m.num_inducing,
        "fits": m.fits.count,
        "seconds": time.perf_counter() - start,
        "end_mean_ms": statistics.fmean(times[-500:]),
        "end_median_ms": statistics.median(times[-500:]),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--side", type=int, default=100)
    p.add_argument("--samples", type=int, default=3000)
    p.add_argument("--maps", nargs="+", choices=list(SPARSE), default=list(SPARSE))
    args = p.parse_args(argv)
    with threadpool_limits(1):
        stream = make_stream(args.side, args.samples)
        n = args.samples
        exact, exact_l, exact_s = exact_map(stream, n)
        exact_rmse = rmse(exact, stream.truth)
        c = stream.candidates.shape[0]
        print(f"{n} samples on {c} candidates")
        print(f"exact map: RMSE {exact_rmse:.4f} dBm, lengthscale {exact_l:.2f} m, {exact_s:.1f} s")
        print(
            "| sparse map | inducing | lengthscale m | RMSE dBm | / exact | vs exact map dBm"
            " | ms a sample, last 500: mean (median) | whole s |"
        )
        for label in args.maps:
            r = sparse_map(stream, n, SPARSE[label])
            value = rmse(r["mean"], stream.truth)
            gap = rmse(r["mean"], exact)
            print(
                f"| {label} | {r['inducing']} | {r['lengthscale']:.2f} | {value:.4f} | "
                f"{value / exact_rmse:.4f} | {gap:.4f} | {r['end_mean_ms']:.1f} "
                f"({r['end_median_ms']:.1f}) | {r['seconds']:.1f} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
