"""The open choices' defaults are the behaviour before they were options: the quick preset's
runs are what they were, and so are they with every choice set explicitly to its default.

Across machines that means the same trajectories and the fitted floats within
:data:`adaptsamp.testing.reproducibility.RTOL` of the reference tables
(``quick_reference.parquet``, written by ``benchmarks/bench_kernels.py --reference``);
on the numerical stack the digests were recorded on, the same bits (every column but
``run_id``).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from adaptsamp.runs import execute
from adaptsamp.study import expand, load_study
from adaptsamp.testing.reproducibility import (
    compare_tables,
    numerical_stack,
    split_runs,
    stack_differences,
)

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
_RECORDED = json.loads((Path(__file__).parent / "quick_digests.json").read_text())
#: ``"scenario variant" -> digest`` of the 28 run files of configs/quick.yaml (every column
#: but run_id), the same runs as the reference tables ...
DIGESTS: dict[str, str] = _RECORDED["digests"]
#: ... on this numerical stack (:func:`adaptsamp.testing.reproducibility.numerical_stack`).
STACK: dict = _RECORDED["stack"]
#: The same runs' tables: what every machine must reproduce to the tolerance.
REFERENCE = split_runs(pd.read_parquet(Path(__file__).parent / "quick_reference.parquet"))
#: Runs whose trajectory is stable only up to a sample: HT MaxVar's sweep leaves the
#: posterior variance mirror-symmetric about y = 7, an exact tie that the last bits
#: break either way at sample 37 (measured under seven OpenBLAS kernel sets).
TIES = {"HT MaxVar": 36}
#: Every choice at its default, written out.
EXPLICIT = [
    "acquisition={variance: f, ties: lowest_index, revisit: true}",
    "model.backend={name: fast, mean: data, units: standardised, hyperparameters: learned, "
    "start: botorch}",
    "scenarios.DVP.partition={generator: position}",
    "model.kernel=se",
]
#: The runs the default suite checks (the slow ones check all 28).
FEW = {"HT MaxVarMaxMean", "RW Alpha0.5", "FVP MaxMean", "DVP Alpha0.25", "DVP MaxVar"}


def digest(frame: pd.DataFrame) -> str:
    """SHA-256 of a run's table, every column but ``run_id``, values as stored."""
    h = hashlib.sha256()
    for name in frame.columns:
        if name == "run_id":
            continue
        column = frame[name]
        h.update(name.encode())
        if pd.api.types.is_numeric_dtype(column) or pd.api.types.is_bool_dtype(column):
            h.update(np.ascontiguousarray(column.to_numpy()).tobytes())
        else:  # strings and the team's lists
            values = [list(v) if isinstance(v, np.ndarray) else v for v in column]
            h.update(repr(values).encode())
    return h.hexdigest()


def _tables(overrides: list[str], only: set[str] | None) -> dict[str, pd.DataFrame]:
    out = {}
    for spec in expand(load_study(CONFIGS / "quick.yaml", overrides)):
        key = f"{spec.scenario} {spec.variant.title}"
        if only is None or key in only:
            # Through Parquet, as a study writes and reads its run files.
            buffer = io.BytesIO()
            execute(spec).to_parquet(buffer)
            out[key] = pd.read_parquet(io.BytesIO(buffer.getvalue()))
    return out


def _differences(tables: dict[str, pd.DataFrame]) -> dict[str, list[str]]:
    found = {
        key: compare_tables(REFERENCE[key], table, rows=TIES.get(key))
        for key, table in tables.items()
    }
    return {key: problems for key, problems in found.items() if problems}


def _needs_recorded_stack() -> None:
    differences = stack_differences(STACK)
    if differences:
        pytest.skip(f"bits pinned on another numerical stack: {'; '.join(differences)}")


@pytest.mark.parametrize("overrides", [[], EXPLICIT], ids=["implicit", "explicit"])
def test_defaults_leave_a_few_quick_runs_as_they_were(overrides):
    tables = _tables(overrides, FEW)
    assert sorted(tables) == sorted(FEW)
    assert _differences(tables) == {}


@pytest.mark.parametrize("overrides", [[], EXPLICIT], ids=["implicit", "explicit"])
def test_defaults_leave_a_few_quick_runs_bit_for_bit_where_they_were_recorded(overrides):
    _needs_recorded_stack()
    tables = _tables(overrides, FEW)
    assert {k: digest(t) for k, t in tables.items()} == {k: DIGESTS[k] for k in FEW}


def _recorded_stack_forced() -> dict[str, str]:
    """The environment that makes this machine compute on the recorded stack's kernels, if
    it has all of that stack's CPU features: the recorded OpenBLAS kernel set and torch
    capability, numpy's SIMD targets beyond the recorded ones turned off."""
    here = numerical_stack()
    if not set(STACK["numpy_simd"]) <= set(here["numpy_simd"]):
        pytest.skip(f"this CPU lacks the recorded SIMD targets {STACK['numpy_simd']}")
    extra = [t for t in here["numpy_simd"] if t not in STACK["numpy_simd"]]
    return {
        "OPENBLAS_CORETYPE": STACK["blas"][0].rsplit(" ", 1)[1],
        "ATEN_CPU_CAPABILITY": STACK["torch_cpu_capability"].lower(),
        "NPY_DISABLE_CPU_FEATURES": " ".join(extra),
    }


def test_the_recorded_bits_hold_on_a_cpu_with_more_features_under_the_recorded_kernels(
    tmp_path,
):
    # A CPU with more SIMD than the recording machine's (AVX-512) computes other bits by
    # default; told to use the recorded kernels, it must compute the recorded bits, and
    # the stack must then read as the recorded one (else it misses what the bits follow).
    few = sorted(FEW)
    cmd = [sys.executable, str(CONFIGS.parent / "benchmarks" / "bench_kernels.py")]
    cmd += ["--child", str(tmp_path)] + [arg for key in few for arg in ("--runs", key)]
    env = {**os.environ, **_recorded_stack_forced()}
    subprocess.run(cmd, env=env, check=True, timeout=600)
    forced = json.loads((tmp_path / "stack.json").read_text())
    differences = stack_differences(STACK, forced)
    if differences:
        pytest.skip(f"the recorded stack cannot be forced here: {'; '.join(differences)}")
    tables = {key: pd.read_parquet(tmp_path / f"{key}.parquet") for key in few}
    assert {k: digest(t) for k, t in tables.items()} == {k: DIGESTS[k] for k in few}


@pytest.mark.slow
@pytest.mark.parametrize("overrides", [[], EXPLICIT], ids=["implicit", "explicit"])
def test_defaults_leave_every_quick_run_as_it_was(overrides):
    tables = _tables(overrides, None)
    assert sorted(tables) == sorted(REFERENCE)
    assert _differences(tables) == {}
    if not stack_differences(STACK):
        assert {k: digest(t) for k, t in tables.items()} == DIGESTS


def test_the_reference_is_the_recorded_runs():
    # The tables the tolerance checks use are the runs the digests pin.
    assert sorted(REFERENCE) == sorted(DIGESTS)
    assert min(len(t) for t in REFERENCE.values()) > 0


def test_a_choice_that_changes_a_run_changes_its_digest_and_its_table():
    key = "HT MaxVarMaxMean"
    changed = _tables(["acquisition.variance=y"], {key})[key]
    assert digest(changed) != digest(_tables([], {key})[key])
    assert compare_tables(REFERENCE[key], changed) != []


def test_the_explicit_defaults_name_the_same_runs():
    implicit = [s.run_id for s in expand(load_study(CONFIGS / "quick.yaml"))]
    explicit = [s.run_id for s in expand(load_study(CONFIGS / "quick.yaml", EXPLICIT))]
    assert implicit == explicit
