"""Fixtures of the report tests: small real studies, run once, and their reports."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from adaptsamp import run_study
from adaptsamp.report import Report, Study, open_study, write_report
from tests.conftest import small_study

#: Pure exploitation, pure exploration and the baseline.
VARIANTS = ["MaxMean", "MaxVar", "baseline"]
SOURCES = [[4, 7], [0, 14]]


def study_config(scenarios: list[str] | None = None, **field: Any) -> dict[str, Any]:
    """Every scenario x three variants x two sources x two trials, runs of ~10-20 samples."""
    cfg = small_study(scenarios or ["HT", "RW", "FVP", "DVP"], VARIANTS, battery=45.0)
    cfg["sweep"]["sources"] = SOURCES
    cfg["sweep"]["trials"] = 2
    if field:
        cfg["field"] = {"name": "wifi", **field}
    return cfg


@pytest.fixture(scope="session")
def study_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real study of 48 runs, on a local pool of two processes."""
    out = tmp_path_factory.mktemp("study")
    run_study(study_config(), out=out, jobs=2, progress=False)
    return out


@pytest.fixture(scope="session")
def n2_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The single-robot scenarios again with path-loss exponent 2 (24 runs)."""
    out = tmp_path_factory.mktemp("study_n2")
    cfg = study_config(["HT", "RW"], path_loss_exponent=2)
    cfg["name"] = "small-n2"
    run_study(cfg, out=out, jobs=2, progress=False)
    return out


@pytest.fixture(scope="session")
def study(study_dir: Path) -> Study:
    return open_study(study_dir)


@pytest.fixture(scope="session")
def report(study_dir: Path) -> Report:
    """The report of the study, written once."""
    return write_report([study_dir], progress=False)


@pytest.fixture(scope="session")
def comparison(study_dir: Path, n2_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Report:
    """The two studies compared, labelled n3 and n2."""
    out = tmp_path_factory.mktemp("compare") / "n3_vs_n2"
    return write_report([study_dir, n2_dir], ["n3", "n2"], out, progress=False)
