"""What differs across BLAS kernels: the quick study's runs under several OpenBLAS kernel sets.

Each kernel set runs the 28 runs of ``configs/quick.yaml`` in a process of its
own (``OPENBLAS_CORETYPE=<set>``; ``default`` leaves the environment as it is)
and is compared run by run with the default set: bit-identical or not, the
trajectory (positions, robots, sample counts, measured values) the same or
where it first differs, and the largest relative difference of the fitted
floats (RMSE, variance, hyperparameters).

    python benchmarks/bench_kernels.py                       # every x86-64 kernel set below
    python benchmarks/bench_kernels.py --kernels Prescott Zen --runs "HT MaxVar"
    python benchmarks/bench_kernels.py --reference tests/study/quick_reference.parquet

``--reference`` also writes the default set's tables as one Parquet file (a ``key``
column names the run): the reference the test suite compares with.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
#: OpenBLAS kernel sets every x86-64 CPU with AVX2 can run (SkylakeX and Cooperlake need
#: AVX-512: add them with --kernels on a CPU that has it).
KERNELS = ["default", "Prescott", "Core2", "Nehalem", "Atom", "Sandybridge", "Bulldozer", "Zen"]


def child(out: Path, config: Path, runs: list[str] | None) -> None:
    """Run the study's runs here and write each table and this process's numerical stack."""
    from adaptsamp.study import execute, expand, load_study
    from adaptsamp.testing.reproducibility import numerical_stack, run_key

    out.mkdir(parents=True, exist_ok=True)
    for spec in expand(load_study(config)):
        key = run_key(spec.scenario, spec.variant.title)
        if runs is None or key in runs:
            execute(spec).to_parquet(out / f"{key}.parquet")
    (out / "stack.json").write_text(json.dumps(numerical_stack()))


def run_kernel(kernel: str, out: Path, config: Path, runs: list[str] | None) -> dict:
    """Run :func:`child` under one kernel set; returns its numerical stack."""
    env = dict(os.environ)
    if kernel != "default":
        env["OPENBLAS_CORETYPE"] = kernel
    cmd = [sys.executable, __file__, "--child", str(out), "--config", str(config)]
    for key in runs or []:
        cmd += ["--runs", key]
    subprocess.run(cmd, env=env, check=True)
    return json.loads((out / "stack.json").read_text())


def largest_float_difference(a: pd.DataFrame, b: pd.DataFrame) -> float:
    """The largest relative difference of the fitted floats of two tables of one trajectory."""
    from adaptsamp.testing.reproducibility import ATOL, FLOAT_COLUMNS

    worst = 0.0
    for column in FLOAT_COLUMNS:
        x, y = a[column].to_numpy(float), b[column].to_numpy(float)
        worst = max(worst, float(np.nanmax(np.abs(x - y) / np.maximum(np.abs(x), ATOL))))
    return worst


def first_divergence(a: pd.DataFrame, b: pd.DataFrame) -> int | None:
    """The first sample whose robot or position differs, or None if the trajectories agree."""
    n = min(len(a), len(b))
    where = ["robot", "x", "y"]
    differ = np.nonzero((a[where].to_numpy()[:n] != b[where].to_numpy()[:n]).any(axis=1))[0]
    if len(differ):
        return int(a["sample"].iloc[differ[0]])
    return None if len(a) == len(b) else n + 1


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kernels", nargs="+", default=KERNELS, help="OpenBLAS kernel sets")
    p.add_argument("--config", type=Path, default=ROOT / "configs" / "quick.yaml")
    p.add_argument("--runs", action="append", help='one run, "SCENARIO VARIANT" (repeatable)')
    p.add_argument("--reference", type=Path, help="write the default set's tables here")
    p.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child:
        child(args.child, args.config, args.runs)
        return
    kernels = ["default"] + [k for k in args.kernels if k != "default"]
    with tempfile.TemporaryDirectory() as tmp:
        tables: dict[str, dict[str, pd.DataFrame]] = {}
        for kernel in kernels:
            stack = run_kernel(kernel, Path(tmp) / kernel, args.config, args.runs)
            print(f"{kernel}: {', '.join(stack['blas'])}; torch {stack['torch_cpu_capability']}")
            tables[kernel] = {
                f.stem: pd.read_parquet(f) for f in sorted((Path(tmp) / kernel).glob("*.parquet"))
            }
        base = tables["default"]
        print(f"\n{'run':24s} " + " ".join(f"{k:>12s}" for k in kernels[1:]))
        worst = 0.0
        for key, a in base.items():
            cells = []
            for kernel in kernels[1:]:
                b = tables[kernel][key]
                if a.equals(b):
                    cells.append("identical")
                elif (at := first_divergence(a, b)) is not None:
                    cells.append(f"path@{at}")
                else:
                    diff = largest_float_difference(a, b)
                    worst = max(worst, diff)
                    cells.append(f"{diff:.1e}")
            print(f"{key:24s} " + " ".join(f"{c:>12s}" for c in cells))
        print(
            "\nidentical: bit for bit; 1.2e-06: the same trajectory, the fitted floats' largest "
            "relative difference; path@N: the trajectory differs from sample N on"
        )
        print(f"largest float difference on a shared trajectory: {worst:.2e}")
        if args.reference:
            from adaptsamp.testing.reproducibility import EXACT_COLUMNS, FLOAT_COLUMNS

            kept = list(EXACT_COLUMNS + FLOAT_COLUMNS)
            frames = [t[kept].assign(key=k) for k, t in base.items()]
            pd.concat(frames, ignore_index=True).to_parquet(args.reference)
            print(f"wrote {args.reference}")


if __name__ == "__main__":
    main()
