"""The plugins' tests need the plugins installed: say so at once instead of failing one by one."""

from importlib import metadata
from pathlib import Path

import pytest

HERE = Path(__file__).parent


def pytest_configure(config: pytest.Config) -> None:
    missing = []
    for project in sorted(HERE.glob("*/pyproject.toml")):
        try:
            metadata.distribution(project.parent.name)
        except metadata.PackageNotFoundError:
            missing.append(project.parent.name)
    if missing:
        raise pytest.UsageError(
            f"plugin packages not installed: {', '.join(missing)}; run `make install` "
            "(or pip install -e plugins/<name>)"
        )
