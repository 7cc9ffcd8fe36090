"""Study: YAML config -> the list of runs -> executed runs -> their tables.

config (schema) -> loading (YAML, --set) -> errors (messages) -> runs (expand,
build, execute one) -> components (what the workers need) -> executors (where)
-> worker (one run -> its file) -> runner (the study, resumable, interruptible)
-> lock + manifest + storage (the directory) -> summary + results (tables).

The names below load on first use, so that importing a light module of the study
(its errors, its storage) does not load torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from adaptsamp.study.config import StudyConfig
    from adaptsamp.study.errors import ConfigError, OutputError, StudyInterrupted, StudyWarning
    from adaptsamp.study.executors import EXECUTORS
    from adaptsamp.study.loading import load_study, parse_study
    from adaptsamp.study.results import StudyResults, load_results
    from adaptsamp.study.runner import run_study
    from adaptsamp.study.runs import RunSpec, build, check, execute, expand

#: Each public name -> the module of the study that defines it.
_HOMES = {
    "EXECUTORS": "executors",
    "ConfigError": "errors",
    "OutputError": "errors",
    "RunSpec": "runs",
    "StudyConfig": "config",
    "StudyInterrupted": "errors",
    "StudyResults": "results",
    "StudyWarning": "errors",
    "build": "runs",
    "check": "runs",
    "execute": "runs",
    "expand": "runs",
    "load_results": "results",
    "load_study": "loading",
    "parse_study": "loading",
    "run_study": "runner",
}

__all__ = [
    "EXECUTORS",
    "ConfigError",
    "OutputError",
    "RunSpec",
    "StudyConfig",
    "StudyInterrupted",
    "StudyResults",
    "StudyWarning",
    "build",
    "check",
    "execute",
    "expand",
    "load_results",
    "load_study",
    "parse_study",
    "run_study",
]


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'adaptsamp.study' has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{home}"), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
