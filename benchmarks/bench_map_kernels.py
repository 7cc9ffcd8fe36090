"""Benchmark: the map's time per sample with each kernel, on a 300-sample map.

One map per kernel takes the same 300 measurements of the Wi-Fi field (distinct
random points of the default workspace, every tenth one revisited, seeded noise),
one at a time, re-learning its hyperparameters after each (``refit_every: 1``, the
faithful setting) and predicting over the candidates, as a run does. Printed per
kernel: the median and total wall time of ``add + refit + predict`` per sample, the
CPU time, the fits that failed and the final hyperparameters (field units).

    python benchmarks/bench_map_kernels.py                     # every kernel, 300 samples
    python benchmarks/bench_map_kernels.py --kernels se matern --samples 100
    python benchmarks/bench_map_kernels.py --kernels se --repeat 5   # the default path alone

The fast backend takes every stationary kernel; the Gibbs kernel runs on the botorch
backend (``SingleTaskGP`` and ``fit_gpytorch_mll`` after every sample), and so does the
``botorch-se`` row, its reference.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import torch

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import MAP_BACKENDS, ModelSettings
from adaptsamp.workspace import Workspace

#: name -> (backend, kernel as a config names it).
KERNELS: dict[str, tuple[str, Any]] = {
    "se": ("fast", "se"),
    "matern": ("fast", {"name": "matern", "nu": 2.5}),
    "se-ard": ("fast", {"name": "se", "ard": True}),
    "matern-ard": ("fast", {"name": "matern", "nu": 2.5, "ard": True}),
    "rational_quadratic": ("fast", "rational_quadratic"),
    "sum": ("fast", {"name": "sum", "kernels": ["se", {"name": "matern", "nu": 2.5}]}),
    "product": ("fast", {"name": "product", "kernels": ["se", {"name": "matern", "nu": 2.5}]}),
    "sparse-se-ard": ("sparse", {"name": "se", "ard": True}),
    "botorch-se": ("botorch", "se"),
    "gibbs": ("botorch", "gibbs"),
}


def measurements(samples: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """``samples`` locations (every tenth a revisit) and their noisy Wi-Fi measurements."""
    ws = Workspace()
    g = torch.Generator().manual_seed(seed)
    lo, hi = ws.bounds
    X = lo + torch.rand(samples, 2, generator=g, dtype=torch.float64) * (hi - lo)
    for i in range(10, samples, 10):
        X[i] = X[i - 7]
    field = WiFiPathLoss(ws.bounds, source=(4.0, 7.0))
    return X, field(X, generator=g)


def run(name: str, samples: int) -> dict[str, Any]:
    """Time one map with kernel ``name`` over ``samples`` measurements."""
    backend, kernel = KERNELS[name]
    ws = Workspace()
    X, Y = measurements(samples)
    settings = ModelSettings(kernel=kernel)
    options = {"inducing": 100} if backend == "sparse" else {}
    fmap = MAP_BACKENDS.build(
        {"name": backend, **options},
        bounds=ws.bounds,
        candidates=ws.candidates(),
        settings=settings,
    )
    walls, failed = [], 0
    cpu0 = time.process_time()
    for x, y in zip(X, Y, strict=True):
        t0 = time.perf_counter()
        fmap.add(x, float(y))
        failed += not fmap.refit()
        fmap.predict()
        walls.append(time.perf_counter() - t0)
    hp = fmap.hyperparameters()
    return {
        "kernel": name,
        "backend": backend,
        "median_ms": 1e3 * statistics.median(walls),
        "total_s": sum(walls),
        "cpu_s": time.process_time() - cpu0,
        "failed_fits": failed,
        "lengthscale_m": hp.lengthscale,
        "extra": ", ".join(f"{n}={v:.3g}" for n, v in getattr(hp, "extra", ())),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--kernels", nargs="+", default=list(KERNELS), choices=list(KERNELS))
    parser.add_argument("--samples", type=int, default=300)
    parser.add_argument("--repeat", type=int, default=1, help="runs of each kernel (best kept)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"{'kernel':20} {'backend':8} {'median ms':>10} {'total s':>9} {'cpu s':>8} "
          f"{'failed':>6}  lengthscale (m), further parameters")  # fmt: skip
    for name in args.kernels:
        best = min(
            (run(name, args.samples) for _ in range(args.repeat)), key=lambda r: r["total_s"]
        )
        print(
            f"{best['kernel']:20} {best['backend']:8} {best['median_ms']:10.2f} "
            f"{best['total_s']:9.2f} {best['cpu_s']:8.2f} {best['failed_fits']:6d}  "
            f"{best['lengthscale_m']:.3g} {best['extra']}"
        )


if __name__ == "__main__":
    main()
