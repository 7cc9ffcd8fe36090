"""A throwaway Python environment for testing that a plugin package installs and uninstalls.

A plugin's test wants ``pip install`` of its folder to make its components
appear by name and ``pip uninstall`` to make them go, without touching the
environment the tests run in, and without installing torch and the rest
again. :class:`ThrowawayEnvironment` is a fresh venv that sees every package
of the running environment, except the distributions it is told to hide (the
plugin under test, which ``make test`` installs here too)::

    env = ThrowawayEnvironment(tmp_path, hide=["adaptsamp-terrain"])
    env.install("plugins/adaptsamp-terrain")
    env.adaptsamp("validate", "configs/terrain.yaml")
    env.uninstall("adaptsamp-terrain")

The running environment's site-packages are mirrored by symbolic links (less
the hidden distributions' files) into a directory the venv adds as a site
directory, so their ``.pth`` files, editable installs included, work as
they do here. Whatever pip installs goes into the venv's own site-packages,
first on the path, and leaves with the venv.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import urllib.parse
import urllib.request
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from adaptsamp.registry import ENTRY_POINT_PREFIX


def hidden_entries(names: Iterable[str]) -> set[Path]:
    """The top-level site-packages entries of the installed distributions ``names``.

    A distribution that is not installed has none.
    """
    entries: set[Path] = set()
    for name in names:
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            continue
        for file in dist.files or ():
            located = Path(str(dist.locate_file(file)))
            top = located.parents[len(file.parts) - 2] if len(file.parts) > 1 else located
            entries.add(top.resolve())
    return entries


class ThrowawayEnvironment:
    """A venv under ``root`` that sees this environment's packages but ``hide``.

    Args:
        root: An empty directory to build it in (a test's ``tmp_path``).
        hide: Distribution names (``adaptsamp-terrain``) to leave out.
        timeout: Seconds any one command may take before it is stopped.
    """

    def __init__(self, root: Path, hide: Iterable[str] = (), timeout: float = 300.0) -> None:
        self.root = Path(root)
        self.timeout = timeout
        self.venv = self.root / "venv"
        subprocess.run(
            [sys.executable, "-m", "venv", "--without-pip", str(self.venv)],
            check=True,
            capture_output=True,
            timeout=timeout,
        )
        mirror = self.root / "parent-site"
        mirror.mkdir()
        skip = hidden_entries(hide)
        for site in dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib")):
            for entry in sorted(Path(site).iterdir()):
                target = mirror / entry.name
                hidden = entry.resolve() in skip or entry.name == "__pycache__"
                if not hidden and not target.exists():
                    target.symlink_to(entry)
        own_site = self._own_site()
        (own_site / "_parent_site.pth").write_text(
            f"import site; site.addsitedir({str(mirror)!r})\n"
        )

    def _own_site(self) -> Path:
        out = subprocess.run(
            [
                str(self.python_path),
                "-c",
                "import sysconfig; print(sysconfig.get_paths()['purelib'])",
            ],
            check=True,
            capture_output=True,
            text=True,
            timeout=self.timeout,
        )
        return Path(out.stdout.strip())

    @property
    def python_path(self) -> Path:
        """The venv's interpreter."""
        return self.venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")

    def python(self, *args: str, cwd: str | Path | None = None) -> subprocess.CompletedProcess[str]:
        """Run the venv's ``python ARGS``; output captured as text, never raises on failure."""
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
        return subprocess.run(
            [str(self.python_path), *args],
            capture_output=True,
            text=True,
            cwd=cwd,
            env=env,
            timeout=self.timeout,
        )

    def pip(self, *args: str) -> subprocess.CompletedProcess[str]:
        """``python -m pip ARGS`` in the venv (this environment's pip, installing into the venv)."""
        return self.python("-m", "pip", "--disable-pip-version-check", "--no-input", *args)

    def adaptsamp(
        self, *args: str, cwd: str | Path | None = None
    ) -> subprocess.CompletedProcess[str]:
        """``python -m adaptsamp ARGS`` in the venv."""
        return self.python("-m", "adaptsamp", *args, cwd=cwd)

    def probe(self, *steps: dict[str, Any]) -> list[dict[str, Any]]:
        """Run ``steps`` (adaptsamp commands, imports) in one interpreter of the venv.

        See :mod:`adaptsamp.testing.probe`; one result per step.

        Raises:
            RuntimeError: With its output, if the interpreter fails.
        """
        done = self.python("-m", "adaptsamp.testing.probe", json.dumps(list(steps)))
        self._check(done)
        results: list[dict[str, Any]] = json.loads(done.stdout.splitlines()[-1])
        return results

    def install(self, folder: str | Path) -> None:
        """``pip install`` the package in ``folder`` into the venv (no dependencies).

        The folder is copied first, so the build leaves nothing in it.

        Raises:
            RuntimeError: With pip's output, if the install fails.
        """
        source = Path(folder)
        copy = self.root / "sources" / source.name
        ignore = shutil.ignore_patterns("build", "dist", "*.egg-info", "__pycache__")
        shutil.copytree(source, copy, ignore=ignore)
        self._check(self.pip("install", "--no-deps", "--no-build-isolation", str(copy)))

    def uninstall(self, name: str) -> None:
        """``pip uninstall`` the distribution ``name`` from the venv.

        Raises:
            RuntimeError: With pip's output, if it fails.
        """
        self._check(self.pip("uninstall", "--yes", name))

    @staticmethod
    def _check(done: subprocess.CompletedProcess[str]) -> None:
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(done.args)} failed:\n{done.stdout}\n{done.stderr}")


@dataclass(frozen=True)
class PluginPackage:
    """A plugin package as the running environment has it installed (``make install``).

    Args:
        distribution: Its distribution name (``adaptsamp-terrain``).
        folder: The folder it was installed from (holding its ``pyproject.toml``).
        module: Its top-level module (``adaptsamp_terrain``).
        components: ``(kind, name)`` of every component it registers (``("field", "dem")``),
            from its entry points.
    """

    distribution: str
    folder: Path
    module: str
    components: tuple[tuple[str, str], ...]

    @classmethod
    def installed(cls, distribution: str) -> PluginPackage:
        """The package ``distribution`` from its metadata here.

        Raises:
            LookupError: If it is not installed here from a folder.
        """
        try:
            dist = metadata.distribution(distribution)
        except metadata.PackageNotFoundError:
            raise LookupError(f"{distribution} is not installed here (make install)") from None
        url = json.loads(dist.read_text("direct_url.json") or "{}").get("url", "")
        if not url.startswith("file://"):
            raise LookupError(f"{distribution} is not installed from a folder here")
        folder = Path(urllib.request.url2pathname(urllib.parse.urlparse(url).path))
        components = tuple(
            sorted(
                (ep.group[len(ENTRY_POINT_PREFIX) : -1], ep.name)
                for ep in dist.entry_points
                if ep.group.startswith(ENTRY_POINT_PREFIX)
            )
        )
        return cls(distribution, folder, distribution.replace("-", "_"), components)

    def unknown(self) -> list[str]:
        """What a config naming one of its components is told without it."""
        return [f"unknown {kind} {name!r}" for kind, name in self.components]


class PluginPackageTestCase:
    """Mix into ``unittest.TestCase``: installing a plugin package makes its components
    known by name, a study config using them runs, and uninstalling removes them.

    All of it happens in a :class:`ThrowawayEnvironment` that hides the package,
    so the environment the tests run in is left as it was: ``pip install`` of
    its folder, ``adaptsamp list`` showing each of its entry points' components
    and ``adaptsamp validate`` of its config refusing one of them by name
    before the install and after the uninstall, and ``adaptsamp run`` of the
    config in between. The package's name is all it needs::

        class TestTerrainPackage(PluginPackageTestCase, unittest.TestCase):
            distribution = "adaptsamp-terrain"
            overrides = ("sweep.variants=[Alpha0.5, baseline]",)  # a short study

    The folder and the components come from the package's installed metadata,
    the config is ``configs/<name less "adaptsamp-">.yaml`` beside the folder's
    ``plugins/`` (set :attr:`config` for another); override :meth:`check_study`
    to check what the run wrote. The commands of each state share one
    interpreter (:mod:`adaptsamp.testing.probe`).
    """

    #: Its distribution name (``adaptsamp-terrain``).
    distribution: str
    #: A study config that uses its components (None: the one named as above).
    config: Path | None = None
    #: ``--set`` overrides for the run (e.g. fewer variants, to keep it short).
    overrides: tuple[str, ...] = ()

    assertEqual: Any
    assertIn: Any
    assertNotIn: Any
    assertTrue: Any
    assertIsNone: Any

    def check_study(self, out: Path, stdout: str) -> None:
        """What the run wrote in ``out`` (and printed); by default the usual tables exist."""
        for name in ("manifest.json", "summary.csv", "localization.csv"):
            self.assertTrue((out / name).is_file(), name)
        self.assertTrue(any((out / "runs").glob("*.parquet")), "no run files")

    def study_config(self, package: PluginPackage) -> Path:
        """The config the test validates and runs."""
        if self.config is not None:
            return Path(self.config)
        short = package.distribution.removeprefix("adaptsamp-")
        return package.folder.parents[1] / "configs" / f"{short}.yaml"

    def test_install_run_uninstall(self) -> None:
        package = PluginPackage.installed(self.distribution)
        self.assertTrue(package.components, f"{self.distribution} registers no component")
        config = str(self.study_config(package))
        absent: list[dict[str, Any]] = [
            {"cli": ["validate", config]},
            {"cli": ["list"]},
            {"import": package.module},
        ]
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp)
            env = ThrowawayEnvironment(root / "env", hide=[self.distribution])
            self._assert_absent(package, env.probe(*absent))
            env.install(package.folder)
            out = root / "study"
            sets = [arg for o in self.overrides for arg in ("--set", o)]
            run = ["run", config, "--out", str(out), "--jobs", "1", "--quiet", *sets]
            listing, where, ran = env.probe(
                {"cli": ["list"]}, {"import": package.module}, {"cli": run}
            )
            self._assert_listed(package, listing, True)
            self.assertTrue(str(where["file"]).startswith(str(env.venv)), where)
            self.assertEqual(ran["code"], 0, ran["stderr"])
            self.check_study(out, ran["stdout"])
            env.uninstall(self.distribution)
            self._assert_absent(package, env.probe(*absent))

    def _assert_absent(self, package: PluginPackage, results: list[dict[str, Any]]) -> None:
        validate, listing, where = results
        self.assertEqual(validate["code"], 2, validate["stderr"])
        named = [m for m in package.unknown() if m in validate["stderr"]]
        self.assertTrue(named, f"no message names one of {package.unknown()}: {validate}")
        self._assert_listed(package, listing, False)
        self.assertIsNone(where["file"], where)

    def _assert_listed(
        self, package: PluginPackage, listing: dict[str, Any], installed: bool
    ) -> None:
        self.assertEqual(listing["code"], 0, listing["stderr"])
        for _, name in package.components:
            line = f"  {name}  ({self.distribution})"
            if installed:
                self.assertIn(line, listing["stdout"])
            else:
                self.assertNotIn(line, listing["stdout"])
