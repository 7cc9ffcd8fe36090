"""Shared fixtures: the study's workspace, candidates, a small study config, and small real
studies run once (for the report and its commands)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest
import torch
import yaml
from hypothesis import settings
from threadpoolctl import threadpool_limits

from adaptsamp import run_study
from adaptsamp.study.executors import THREAD_ENV
from adaptsamp.workspace import Workspace

# Under pytest-xdist (`make test`) each worker takes a core: its torch and BLAS pools, and
# the processes its tests start, run on one thread. Two workers' threads on two cores spin
# more than they compute (a test of six BoTorch fits took 25 s in the suite, 2 s alone).
if "PYTEST_XDIST_WORKER" in os.environ:
    os.environ.update(dict.fromkeys(THREAD_ENV, "1"))
    torch.set_num_threads(1)
    _WORKER_THREADS = threadpool_limits(1)

# The property tests draw the same examples on every run (derived from each test), so
# that the suite passes or fails the same way every time and on every machine;
# HYPOTHESIS_PROFILE=explore draws new ones each run, to look for new failures.
settings.register_profile("repeatable", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))


@pytest.fixture(autouse=True, scope="session")
def _private_state_home(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Sessions seal their snapshots with a key under ``XDG_STATE_HOME``: the tests' own."""
    mp = pytest.MonkeyPatch()
    mp.setenv("XDG_STATE_HOME", str(tmp_path_factory.mktemp("state_home")))
    yield
    mp.undo()


@pytest.fixture
def workspace() -> Workspace:
    return Workspace()


@pytest.fixture
def candidates(workspace: Workspace) -> torch.Tensor:
    return workspace.candidates()


def short_team(
    starts: list[list[float]], speed: float, sample_time: float, battery: float
) -> dict[str, Any]:
    return {
        "starts": starts,
        "speed": speed,
        "battery_s": battery,
        "sample_time_s": sample_time,
    }


def small_study(
    scenarios: list[str], variants: list[str], battery: float = 60.0, **extra: Any
) -> dict[str, Any]:
    """A study whose runs are short (a small battery), for end-to-end tests."""
    teams = {
        "HT": short_team([[4.5, 0.0]], 3.6, 2.15, battery),
        "RW": short_team([[4.5, 0.0]], 3.6, 2.15, battery),
        "FVP": short_team([[3, 2], [3, 10], [7, 7]], 0.8, 3.2, battery),
        "DVP": short_team([[3, 2], [3, 10], [7, 7]], 0.8, 3.2, battery),
    }
    opts = {"HT": {"opening": {"rows": 3, "cols": 3}}, "RW": {"opening": {"samples": 5}}}
    cfg: dict[str, Any] = {
        "name": "small",
        "seed": 7,
        "scenarios": {s: {"team": teams[s], **opts.get(s, {})} for s in scenarios},
        "sweep": {
            "scenarios": scenarios,
            "variants": variants,
            "sources": [[4, 7]],
            "trials": 1,
        },
    }
    cfg.update(extra)
    return cfg


@pytest.fixture
def write_config(tmp_path: Path):
    def write(cfg: dict[str, Any], name: str = "study.yaml") -> Path:
        path = tmp_path / name
        path.write_text(yaml.safe_dump(cfg))
        return path

    return write


#: Variants of the report studies: pure exploitation, pure exploration, the baseline.
REPORT_VARIANTS = ["MaxMean", "MaxVar", "baseline"]
REPORT_SOURCES = [[4, 7], [0, 14]]


def report_study_config(scenarios: list[str] | None = None, **field: Any) -> dict[str, Any]:
    """Every scenario x three variants x two sources x two trials, runs of ~10-20 samples."""
    cfg = small_study(scenarios or ["HT", "RW", "FVP", "DVP"], REPORT_VARIANTS, battery=45.0)
    cfg["sweep"]["sources"] = REPORT_SOURCES
    cfg["sweep"]["trials"] = 2
    if field:
        cfg["field"] = {"name": "wifi", **field}
    return cfg


@pytest.fixture(scope="session")
def study_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real study of 48 runs, on a local pool of two processes."""
    out = tmp_path_factory.mktemp("study")
    run_study(report_study_config(), out=out, jobs=2, progress=False)
    return out


@pytest.fixture(scope="session")
def n2_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The single-robot scenarios again with path-loss exponent 2 (24 runs)."""
    out = tmp_path_factory.mktemp("study_n2")
    cfg = report_study_config(["HT", "RW"], path_loss_exponent=2)
    cfg["name"] = "small-n2"
    run_study(cfg, out=out, jobs=2, progress=False)
    return out
