"""Study: YAML config -> the list of runs -> executed runs -> their tables.

config (schema) -> loading (YAML, --set) -> errors (messages) -> runs (expand,
build, execute one) -> components (what the workers need) -> executors (where)
-> worker (one run -> its file) -> runner (the study, resumable, interruptible)
-> lock + manifest + storage (the directory) -> summary + results (tables).
"""

from adaptsamp.study.config import StudyConfig
from adaptsamp.study.errors import ConfigError, OutputError, StudyInterrupted, StudyWarning
from adaptsamp.study.executors import EXECUTORS
from adaptsamp.study.loading import load_study, parse_study
from adaptsamp.study.results import StudyResults, load_results
from adaptsamp.study.runner import run_study
from adaptsamp.study.runs import RunSpec, build, check, execute, expand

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
