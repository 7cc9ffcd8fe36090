"""Study: a config's runs, executed where the study says, into a directory of tables.

registrations (what the workers need) -> executors (where) -> worker (one run ->
its file) -> runner (the study, resumable, interruptible) -> lock + manifest +
storage (the directory) -> summary + results (tables). Reading and checking the
config is :mod:`adaptsamp.config`'s; expanding it into runs and building one,
:mod:`adaptsamp.runs`'.

The names below load on first use, so that importing a light module of the study
(its errors, its storage) does not load torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from adaptsamp.config.errors import ConfigError, OutputError, StudyInterrupted, StudyWarning
    from adaptsamp.config.loading import load_study, parse_study
    from adaptsamp.config.schema import StudyConfig
    from adaptsamp.runs import RunSpec, build, check, execute, expand
    from adaptsamp.study.executors import EXECUTORS
    from adaptsamp.study.results import StudyResults, load_results
    from adaptsamp.study.runner import run_study

#: Each public name -> the module that defines it.
_HOMES = {
    "EXECUTORS": "adaptsamp.study.executors",
    "ConfigError": "adaptsamp.config.errors",
    "OutputError": "adaptsamp.config.errors",
    "RunSpec": "adaptsamp.runs",
    "StudyConfig": "adaptsamp.config.schema",
    "StudyInterrupted": "adaptsamp.config.errors",
    "StudyResults": "adaptsamp.study.results",
    "StudyWarning": "adaptsamp.config.errors",
    "build": "adaptsamp.runs",
    "check": "adaptsamp.runs",
    "execute": "adaptsamp.runs",
    "expand": "adaptsamp.runs",
    "load_results": "adaptsamp.study.results",
    "load_study": "adaptsamp.config.loading",
    "parse_study": "adaptsamp.config.loading",
    "run_study": "adaptsamp.study.runner",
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
    return getattr(importlib.import_module(home), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
