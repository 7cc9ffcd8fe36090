"""Fixtures of the report tests: the studies (``tests/conftest.py``) opened, and their reports."""

from __future__ import annotations

from pathlib import Path

import pytest

from adaptsamp.report import Report, Study, open_study, write_report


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
