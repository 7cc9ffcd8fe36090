"""Study: YAML config -> the list of runs -> executed runs and their tables."""

from adaptsamp.study.config import StudyConfig
from adaptsamp.study.errors import ConfigError
from adaptsamp.study.loading import load_study, parse_study
from adaptsamp.study.runs import RunSpec, build, check, execute, expand

__all__ = [
    "ConfigError",
    "RunSpec",
    "StudyConfig",
    "build",
    "check",
    "execute",
    "expand",
    "load_study",
    "parse_study",
]
