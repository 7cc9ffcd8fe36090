"""The open choices' defaults are the behaviour before they were options: the quick preset's
run files are what they were, bit for bit (every column but ``run_id``), and so are they
with every choice set explicitly to its default."""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from adaptsamp.study import expand, load_study
from adaptsamp.study.runs import execute

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
#: ``"scenario variant" -> digest`` of the 28 run files of configs/quick.yaml, written by
#: the code before the choices were options (every column but run_id).
DIGESTS = json.loads((Path(__file__).parent / "quick_digests.json").read_text())
#: Every choice at its default, written out.
EXPLICIT = [
    "acquisition={variance: f, ties: lowest_index, revisit: true}",
    "model.backend={name: fast, mean: data, units: standardised, hyperparameters: learned, "
    "start: botorch}",
    "scenarios.DVP.partition={generator: position}",
]
#: The runs the default suite checks (the slow one checks all 28).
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


def _digests(overrides: list[str], only: set[str] | None) -> dict[str, str]:
    out = {}
    for spec in expand(load_study(CONFIGS / "quick.yaml", overrides)):
        key = f"{spec.scenario} {spec.variant.title}"
        if only is None or key in only:
            # Through Parquet, as a study writes and reads its run files.
            buffer = io.BytesIO()
            execute(spec).to_parquet(buffer)
            out[key] = digest(pd.read_parquet(io.BytesIO(buffer.getvalue())))
    return out


@pytest.mark.parametrize("overrides", [[], EXPLICIT], ids=["implicit", "explicit"])
def test_defaults_leave_a_few_quick_runs_as_they_were(overrides):
    assert _digests(overrides, FEW) == {k: DIGESTS[k] for k in FEW}


@pytest.mark.slow
@pytest.mark.parametrize("overrides", [[], EXPLICIT], ids=["implicit", "explicit"])
def test_defaults_leave_every_quick_run_as_it_was(overrides):
    assert _digests(overrides, None) == DIGESTS


def test_a_choice_that_changes_a_run_changes_its_digest():
    key = "HT MaxVarMaxMean"
    assert _digests(["acquisition.variance=y"], {key})[key] != DIGESTS[key]


def test_the_explicit_defaults_name_the_same_runs():
    implicit = [s.run_id for s in expand(load_study(CONFIGS / "quick.yaml"))]
    explicit = [s.run_id for s in expand(load_study(CONFIGS / "quick.yaml", EXPLICIT))]
    assert implicit == explicit
