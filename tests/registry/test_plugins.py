"""Broken plugins, end to end: real packages, pip-installed into a throwaway environment.

A plugin that fails to import, an entry point that is not the right kind of
object, a plugin whose options reject the config, two plugins registering one
name: each is one line naming the plugin and its package, exit 2, nothing
written; the built-ins keep working beside them.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from adaptsamp.testing import ThrowawayEnvironment

#: Throwaway plugin packages: distribution name -> (module source, entry points).
PACKAGES: dict[str, tuple[str, str]] = {
    "adaptsamp-broken-import": (
        """
        raise ImportError("needs libfoo, which is not installed")
        """,
        '[project.entry-points."adaptsamp.variants"]\nBroken = "adaptsamp_broken_import:Thing"\n'
        '[project.entry-points."adaptsamp.fields"]\nbroken_field = "adaptsamp_broken_import:F"\n',
    ),
    "adaptsamp-exits": (
        """
        import sys
        sys.exit("this module is a script")
        """,
        '[project.entry-points."adaptsamp.variants"]\nExits = "adaptsamp_exits:Thing"\n',
    ),
    "adaptsamp-wrong-kind": (
        """
        from adaptsamp.fields import Field

        NUMBER = 3

        class NotAVariant(Field):
            pass

        def made_wrong():
            return "a variant, honest"
        """,
        '[project.entry-points."adaptsamp.variants"]\n'
        'Number = "adaptsamp_wrong_kind:NUMBER"\n'
        'FieldAsVariant = "adaptsamp_wrong_kind:NotAVariant"\n'
        'MadeWrong = "adaptsamp_wrong_kind:made_wrong"\n'
        'Missing = "adaptsamp_wrong_kind:NoSuchThing"\n',
    ),
    "adaptsamp-picky": (
        """
        from botorch.acquisition.analytic import UpperConfidenceBound

        from adaptsamp.acquisition import Variant
        from adaptsamp.options import Positive


        class Picky(Variant):
            '''UCB that insists on its options.

            Args:
                beta: Exploration weight.
            '''

            def __init__(self, beta: Positive = 1.0) -> None:
                self.beta = beta

            def acquisition(self, decision):
                return UpperConfidenceBound(decision.model, beta=self.beta)
        """,
        '[project.entry-points."adaptsamp.variants"]\nPicky = "adaptsamp_picky:Picky"\n'
        'MaxVar = "adaptsamp_picky:Picky"\n',
    ),
    "adaptsamp-twin-a": (
        "from adaptsamp_picky import Picky as Twin\n",
        '[project.entry-points."adaptsamp.variants"]\nTwin = "adaptsamp_twin_a:Twin"\n',
    ),
    "adaptsamp-twin-b": (
        "from adaptsamp_picky import Picky as Twin\n",
        '[project.entry-points."adaptsamp.variants"]\nTwin = "adaptsamp_twin_b:Twin"\n',
    ),
}

PYPROJECT = """\
[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "{name}"
version = "0.1"

[tool.setuptools]
py-modules = ["{module}"]

{entry_points}"""


def write_package(root: Path, name: str, source: str, entry_points: str) -> Path:
    """A one-module package in ``root/name``."""
    folder = root / name
    folder.mkdir(parents=True)
    module = name.replace("-", "_")
    (folder / f"{module}.py").write_text(textwrap.dedent(source))
    (folder / "pyproject.toml").write_text(
        PYPROJECT.format(name=name, module=module, entry_points=entry_points)
    )
    return folder


@pytest.fixture(scope="module")
def env(tmp_path_factory: pytest.TempPathFactory) -> ThrowawayEnvironment:
    """A throwaway environment with every broken package installed (one pip call)."""
    root = tmp_path_factory.mktemp("plugins")
    folders = [write_package(root / "src", n, *spec) for n, spec in PACKAGES.items()]
    environment = ThrowawayEnvironment(root / "env")
    done = environment.pip("install", "--no-deps", "--no-build-isolation", *map(str, folders))
    assert done.returncode == 0, done.stderr
    return environment


@pytest.fixture
def config(tmp_path: Path):
    """Writes a small RW study with ``variants`` (and ``extra`` YAML lines) -> its path."""

    def write(variants: str, extra: str = "") -> Path:
        path = tmp_path / "study.yaml"
        path.write_text(
            "name: plugins\nscenarios: {RW: {team: {battery_s: 40}}}\n"
            f"sweep: {{scenarios: [RW], variants: {variants}, sources: [[4, 7]]}}\n{extra}"
        )
        return path

    return write


def fails_with(env: ThrowawayEnvironment, config: Path, tmp_path: Path, message: str) -> None:
    """``adaptsamp run`` exits 2 with the one line ``message``, writing nothing."""
    out = tmp_path / "out"
    done = env.adaptsamp("run", str(config), "--out", str(out), "--jobs", "1", "--quiet")
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines == [f"adaptsamp: error: {message}"], done.stderr
    assert not out.exists()


CANNOT_IMPORT = (
    "the plugin of package 'adaptsamp-broken-import' cannot be loaded from "
    "'adaptsamp_broken_import:{}' (ImportError: needs libfoo, which is not installed)"
)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("variants", "extra", "message"),
    [
        (
            "[MaxVar, Broken]",
            "",
            "sweep.variants[1]: variant 'Broken' is not available: "
            + CANNOT_IMPORT.format("Thing"),
        ),
        (
            "[MaxVar]",
            "field: {name: broken_field}\n",
            "field: field 'broken_field' is not available: " + CANNOT_IMPORT.format("F"),
        ),
        (
            "[Exits]",
            "",
            "sweep.variants[0]: variant 'Exits' is not available: the plugin of package "
            "'adaptsamp-exits' cannot be loaded from 'adaptsamp_exits:Thing' "
            "(SystemExit: this module is a script)",
        ),
        (
            "[Number]",
            "",
            "sweep.variants[0]: variant 'Number' is not available: the plugin of package "
            "'adaptsamp-wrong-kind' (adaptsamp_wrong_kind:NUMBER) is not a usable variant: "
            "3 is not a class or function",
        ),
        (
            "[FieldAsVariant]",
            "",
            "sweep.variants[0]: variant 'FieldAsVariant' is not available: the plugin of package "
            "'adaptsamp-wrong-kind' (adaptsamp_wrong_kind:NotAVariant) is not a usable variant: "
            "NotAVariant is not a Variant",
        ),
        (
            "[Missing]",
            "",
            "sweep.variants[0]: variant 'Missing' is not available: the plugin of package "
            "'adaptsamp-wrong-kind' cannot be loaded from 'adaptsamp_wrong_kind:NoSuchThing' "
            "(AttributeError: module 'adaptsamp_wrong_kind' has no attribute 'NoSuchThing')",
        ),
        (
            "[MadeWrong]",
            "",
            "sweep.variants (MadeWrong): variant 'MadeWrong' of plugin package "
            "'adaptsamp-wrong-kind' made a str, not a Variant",
        ),
        (
            "[{name: Picky, beta: -1}]",
            "",
            "sweep.variants[0].beta: must be > 0, got -1 "
            "(variant 'Picky' of plugin package 'adaptsamp-picky')",
        ),
        (
            "[{name: Picky, gamma: 1}]",
            "",
            "sweep.variants[0].gamma: unknown key (variant 'Picky' of plugin package "
            "'adaptsamp-picky')",
        ),
    ],
    ids=[
        "import-error",
        "import-error-field",
        "exits-on-import",
        "not-callable",
        "wrong-class",
        "missing-attribute",
        "builds-wrong-object",
        "options-rejected",
        "unknown-option",
    ],
)
def test_a_broken_plugin_is_one_line_naming_it_and_its_package(
    env, config, tmp_path, variants, extra, message
):
    fails_with(env, config(variants, extra), tmp_path, message)


@pytest.mark.slow
def test_two_plugins_registering_one_name(env, config, tmp_path):
    out = tmp_path / "out"
    done = env.adaptsamp("run", str(config("[Twin]")), "--out", str(out), "--quiet")
    assert done.returncode == 2 and not out.exists()
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("adaptsamp: error: sweep.variants[0]: variant 'Twin' is not available:")
    assert line.endswith("both register it")
    assert "'adaptsamp-twin-a'" in line and "'adaptsamp-twin-b'" in line


@pytest.mark.slow
def test_the_built_ins_keep_working(env, config, tmp_path):
    out = tmp_path / "out"
    # MaxVar is also claimed by adaptsamp-picky: the built-in keeps the name.
    done = env.adaptsamp("run", str(config("[MaxVar, UCB]")), "--out", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    assert (out / "summary.csv").is_file() and len(list((out / "runs").glob("*.parquet"))) == 2
    for line in done.stderr.strip().splitlines():  # at most warnings, each about one plugin
        assert line.startswith("adaptsamp: warning: ") and "of package '" in line, line


@pytest.mark.slow
def test_a_working_plugin_beside_the_broken_ones_runs(env, config, tmp_path):
    out = tmp_path / "out"
    done = env.adaptsamp("run", str(config("[{name: Picky, beta: 3}]")), "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "Picky(beta=3)" in done.stdout
    warnings = [line for line in done.stderr.splitlines() if line.startswith("adaptsamp: w")]
    # Every other broken variant plugin is reported once, by name and package.
    for name in ("Broken", "Exits", "Number", "FieldAsVariant", "Missing", "Twin", "MaxVar"):
        (line,) = [w for w in warnings if f"variant {name!r}:" in w]
        assert "package '" in line or "packages '" in line
    # Nothing else: no traceback, and the pool's workers do not report them again.
    assert "Traceback" not in done.stderr and "PluginWarning" not in done.stderr


@pytest.mark.slow
def test_list_and_schema_show_what_is_wrong_and_everything_else(env):
    listing = env.adaptsamp("list", "variant")
    assert listing.returncode == 0, listing.stderr
    out = listing.stdout
    assert "  MaxVar  (adaptsamp)" in out and "  Picky  (adaptsamp-picky)" in out
    assert "  Broken  NOT AVAILABLE: the plugin of package 'adaptsamp-broken-import'" in out
    assert "  Twin  NOT AVAILABLE: packages " in out
    assert "  MaxVar  IGNORED: the plugin of package 'adaptsamp-picky' is ignored" in out
    schema = env.adaptsamp("schema")
    assert schema.returncode == 0 and '"Picky"' in schema.stdout
