"""Across BLAS kernels a run keeps its trajectory and its floats to the stated tolerance.

Two processes run the same quick runs, one with this machine's OpenBLAS kernels and
one with the generic ``Prescott`` set every x86-64 CPU runs: what the default suite
checks against its reference must hold between them, so a test that passes only on
the CPU it was written on shows up here.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from adaptsamp.testing.reproducibility import compare_tables

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "bench_kernels.py"
#: A single-robot run and a team run whose bits move with the kernels.
RUNS = ["RW MaxVar", "DVP Alpha0.25"]

pytestmark = pytest.mark.skipif(
    platform.machine() != "x86_64", reason="OpenBLAS kernel sets are named for x86-64 CPUs"
)


def _run(out: Path, kernel: str | None) -> tuple[dict[str, pd.DataFrame], dict]:
    env = dict(os.environ)
    if kernel is not None:
        env["OPENBLAS_CORETYPE"] = kernel
    cmd = [sys.executable, str(SCRIPT), "--child", str(out)]
    for key in RUNS:
        cmd += ["--runs", key]
    subprocess.run(cmd, env=env, check=True, timeout=600)
    tables = {key: pd.read_parquet(out / f"{key}.parquet") for key in RUNS}
    return tables, json.loads((out / "stack.json").read_text())


def test_runs_agree_across_blas_kernels(tmp_path):
    here, here_stack = _run(tmp_path / "here", None)
    generic, generic_stack = _run(tmp_path / "generic", "Prescott")
    if here_stack["blas"] == generic_stack["blas"]:
        pytest.skip(f"this machine already runs the generic kernels ({here_stack['blas']})")
    assert {key: compare_tables(here[key], generic[key]) for key in RUNS} == {
        key: [] for key in RUNS
    }
    # The kernels did change the bits, so the agreement above is not for want of a change.
    assert any(not here[key].equals(generic[key]) for key in RUNS)
