"""What a run's table keeps across machines: its trajectory exactly, its floats to a tolerance.

A seed fixes a run bit for bit on one machine and environment. Across machines
the BLAS kernels differ (OpenBLAS picks its kernels by CPU: ``Haswell``,
``SkylakeX``, ``Prescott``, ...), so sums are taken in another order and the
last bits of every fitted hyperparameter move. Measured on the 28 runs of
``configs/quick.yaml`` under seven OpenBLAS kernel sets
(``benchmarks/bench_kernels.py``): 27 trajectories (positions, robots, sample
counts, the measured values) are identical everywhere and their floats agree to
6.1e-5 relative; one, HT MaxVar, meets an exact mirror-symmetric tie of the
posterior variance after its sweep and may go either way at sample 37.

:func:`compare_tables` checks a table against a reference in that sense;
:func:`numerical_stack` names what the bits of a float run depend on, so a
bit-exact check can say where it holds.
"""

from __future__ import annotations

import importlib
import platform
from collections.abc import Iterable
from typing import Any

import numpy as np
import pandas as pd

#: Columns that must be equal exactly wherever the trajectory is stable: where each
#: sample was taken, by whom, when, and what it measured.
EXACT_COLUMNS = (
    "robot",
    "sample",
    "time_s",
    "x",
    "y",
    "value",
    "valid",
    "distance",
    "robot_distance",
    "phase",
)
#: Columns computed from a fitted map: equal to :data:`RTOL` across machines.
FLOAT_COLUMNS = ("rmse", "variance", "lengthscale", "outputscale", "noise")
#: The relative tolerance of :data:`FLOAT_COLUMNS` across BLAS kernels: 16 times the largest
#: difference measured (6.1e-5, FVP MaxMean's outputscale under the Nehalem and Atom kernels).
RTOL = 1e-3
#: Below this, a float counts as zero (a variance of 1e-12 against 2e-12 is no difference).
ATOL = 1e-9


def compare_tables(
    expected: pd.DataFrame,
    actual: pd.DataFrame,
    rtol: float = RTOL,
    rows: int | None = None,
) -> list[str]:
    """How ``actual`` differs from ``expected`` beyond what machines may change.

    Args:
        expected: The reference run table (one row per sample).
        actual: The table to check, of the same run.
        rtol: Relative tolerance of the fitted floats (:data:`FLOAT_COLUMNS`).
        rows: Compare only the first ``rows`` samples (a trajectory stable up to a tie).

    Returns:
        One line per difference; empty when the tables agree.
    """
    if rows is not None:
        expected, actual = expected.iloc[:rows], actual.iloc[:rows]
    if len(expected) != len(actual):
        return [f"{len(actual)} samples, expected {len(expected)}"]
    problems = []
    for column in EXACT_COLUMNS:
        if column not in expected:
            continue
        a, b = expected[column].to_numpy(), actual[column].to_numpy()
        differ = np.nonzero(a != b)[0]
        if len(differ):
            i = int(differ[0])
            problems.append(
                f"{column} differs first at sample {i + 1}: {b[i]!r}, expected {a[i]!r}"
            )
    for column in FLOAT_COLUMNS:
        if column not in expected:
            continue
        a = expected[column].to_numpy(dtype=float)
        b = actual[column].to_numpy(dtype=float)
        close = np.isclose(b, a, rtol=rtol, atol=ATOL, equal_nan=True)
        if not close.all():
            i = int(np.nonzero(~close)[0][0])
            problems.append(
                f"{column} differs beyond rtol {rtol:g} first at sample {i + 1}: "
                f"{b[i]!r}, expected {a[i]!r}"
            )
    return problems


def numerical_stack() -> dict[str, Any]:
    """What the bits of a float run depend on here: versions, BLAS kernels, CPU features
    (torch's and numpy's SIMD dispatch).

    Two machines with the same stack compute the same bits; any difference may
    change the last bits of a run (never more than :func:`compare_tables` allows,
    but for ties).
    """
    import botorch
    import gpytorch
    import scipy
    import torch
    from threadpoolctl import threadpool_info

    blas = sorted(
        f"{info.get('internal_api')} {info.get('version')} {info.get('architecture')}"
        for info in threadpool_info()
        if info.get("user_api") == "blas"
    )
    return {
        "machine": platform.machine(),
        "cpu": _cpu_model(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "torch": torch.__version__,
        "botorch": botorch.__version__,
        "gpytorch": gpytorch.__version__,
        "blas": blas,
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "numpy_simd": numpy_simd_targets(),
    }


def numpy_simd_targets() -> list[str]:
    """The SIMD targets numpy dispatches to here, of those it was built for (``X86_V3``,
    ``X86_V4``, ``AVX512_ICL``, ...): its ``exp`` and ``log`` on AVX-512 round differently
    from its AVX2 ones. ``NPY_DISABLE_CPU_FEATURES`` turns targets off."""
    try:
        umath = importlib.import_module("numpy._core._multiarray_umath")
    except ImportError:  # numpy 1
        umath = importlib.import_module("numpy.core._multiarray_umath")

    features = umath.__cpu_features__
    return [target for target in umath.__cpu_dispatch__ if features.get(target)]


def _cpu_model() -> str:
    """The CPU's model name as Linux reports it (MKL inside torch picks kernels by it)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def stack_differences(recorded: dict[str, Any], here: dict[str, Any] | None = None) -> list[str]:
    """The entries of ``recorded`` (a :func:`numerical_stack`) that differ from this machine's."""
    here = numerical_stack() if here is None else here
    return [
        f"{key} {here.get(key)!r} (recorded {value!r})"
        for key, value in recorded.items()
        if here.get(key) != value
    ]


def run_key(scenario: str, variant: str) -> str:
    """The name of a run of a one-source, one-trial sweep: ``"HT MaxVar"``."""
    return f"{scenario} {variant}"


def split_runs(frame: pd.DataFrame, keys: Iterable[str] | None = None) -> dict[str, pd.DataFrame]:
    """A table of several runs (a ``key`` column) -> one table per run, in sample order."""
    wanted = None if keys is None else set(keys)
    return {
        str(key): part.drop(columns="key").reset_index(drop=True)
        for key, part in frame.groupby("key", sort=True)
        if wanted is None or key in wanted
    }
