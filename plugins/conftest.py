"""The plugin packages' own tests run where their package is installed (``make plugins``).

Elsewhere a package's tests are left out with one line saying so; in CI, which installs
every plugin (``.ci/run``), a missing package fails the collection.
"""

from __future__ import annotations

import os
from importlib import metadata
from pathlib import Path

import pytest

HERE = Path(__file__).parent
collect_ignore = []
for folder in sorted(p.parent for p in HERE.glob("*/pyproject.toml")):
    try:
        metadata.distribution(folder.name)
    except metadata.PackageNotFoundError:
        if os.environ.get("CI"):
            raise pytest.UsageError(
                f"plugin package {folder.name} is not installed; CI installs every plugin"
            ) from None
        print(f"plugins/{folder.name}: not installed (make plugins), its tests left out")
        collect_ignore.append(str(folder))
