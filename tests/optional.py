"""Optional parts of the suite: a test that needs one skips without it, with its reason.

CI installs every part (``.ci/run`` sets ``CI``), so there a missing part fails the
test instead: nothing is skipped for want of an install step.
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path
from types import ModuleType

import pytest


def missing(reason: str) -> None:
    """Skip the calling test for ``reason``; in CI, fail it."""
    if os.environ.get("CI"):
        pytest.fail(f"{reason}; CI installs it (.ci/run)", pytrace=False)
    pytest.skip(reason)


def needs_module(name: str, install: str) -> ModuleType:
    """Import ``name``, or skip (fail in CI) saying how to install it."""
    try:
        return importlib.import_module(name)
    except ImportError:
        missing(f"{name} is not installed ({install})")
        raise  # unreachable: missing() raises


def needs_file(path: Path, install: str) -> Path:
    """``path``, or skip (fail in CI) saying how to install it."""
    if not path.exists():
        missing(f"{path} is missing ({install})")
    return path


def needs_plugin(distribution: str) -> None:
    """The plugin package ``distribution`` (a folder of plugins/) is installed, or skip."""
    from importlib import metadata

    try:
        metadata.distribution(distribution)
    except metadata.PackageNotFoundError:
        missing(f"plugin package {distribution} is not installed (make plugins)")
