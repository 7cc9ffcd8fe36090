"""Reading a study from YAML, with command-line ``--set key.path=value`` overrides."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from adaptsamp.study.config import StudyConfig
from adaptsamp.study.errors import ConfigError, from_validation_error


def read_yaml(path: str | Path) -> dict[str, Any]:
    """The mapping in a YAML file; a missing file or a syntax error is a ConfigError."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError(f"{path}: cannot read ({err.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err)
        raise ConfigError(f"{path}: YAML syntax error{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a study config must be a mapping of keys")
    return data


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Set ``key.path=value`` overrides (values parsed as YAML) into a copy of ``data``."""
    out = _deepcopy(data)
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set {item!r}: expected key.path=value")
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError:
            raise ConfigError(f"--set {item!r}: the value is not valid YAML") from None
        node = out
        parts = key.split(".")
        for part in parts[:-1]:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ConfigError(f"--set {key}: {part!r} is not a mapping")
            node = child
        node[parts[-1]] = value
    return out


def _deepcopy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _deepcopy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_deepcopy(v) for v in data]
    return data


def parse_study(data: dict[str, Any]) -> StudyConfig:
    """Validate a mapping as a :class:`StudyConfig`; errors name the key."""
    try:
        return StudyConfig.model_validate(data)
    except ValidationError as err:
        raise from_validation_error(err) from None


def load_study(path: str | Path, overrides: list[str] | None = None) -> StudyConfig:
    """Read, override and validate a study config file."""
    return parse_study(apply_overrides(read_yaml(path), overrides or []))
