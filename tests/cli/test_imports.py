"""The command line loads what a command needs: its help never loads torch, pandas or pydantic.

Measured by what a fresh interpreter holds in ``sys.modules`` after the call (a budget
of modules, not of seconds, so it holds on a loaded machine as on a quiet one).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

QUICK = Path(__file__).resolve().parents[2] / "configs" / "quick.yaml"
#: What a help text must not load: the numerical stack, the tables, the schema library.
HEAVY = {"torch", "botorch", "gpytorch", "numpy", "pandas", "pyarrow", "pydantic", "matplotlib"}
#: Commands whose help is a parser alone (``run``, ``list``, ``map`` and ``replay`` show
#: defaults read from the study's code, so their help loads it).
LIGHT_HELP = [
    [],
    ["validate"],
    ["summarize"],
    ["schema"],
    ["session"],
    ["session", "ask"],
    ["session", "tell"],
    ["report"],
    ["plot"],
    ["animate"],
    ["fidelity"],
    ["runs"],
]

PROBE = """
import contextlib, io, json, sys
from adaptsamp.cli import main
with contextlib.redirect_stdout(io.StringIO()) as out:
    code = main(sys.argv[1:])
print(json.dumps({"code": code, "modules": sorted(sys.modules), "printed": len(out.getvalue())}))
"""


def _loaded(argv: list[str]) -> dict:
    result = subprocess.run(
        [sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def _packages(loaded: dict) -> set[str]:
    return {m.split(".")[0] for m in loaded["modules"]}


@pytest.mark.parametrize("command", LIGHT_HELP, ids=lambda c: " ".join(c) or "adaptsamp")
def test_help_loads_no_heavy_module(command):
    loaded = _loaded([*command, "--help"])
    assert loaded["code"] == 0
    assert loaded["printed"] > 0  # the help was printed
    assert _packages(loaded) & HEAVY == set()


def test_version_loads_no_heavy_module():
    loaded = _loaded(["--version"])
    assert loaded["code"] == 0
    assert _packages(loaded) & HEAVY == set()


def test_validate_loads_neither_the_tables_nor_the_report_nor_the_cluster_nor_the_solvers():
    loaded = _loaded(["validate", str(QUICK)])
    assert loaded["code"] == 0
    assert "torch" in _packages(loaded)  # the probe sees what a command does load
    unneeded = {
        "pandas",
        "pyarrow",
        "matplotlib",
        "dask",
        "distributed",
        "rosbags",
        "ortools",
        "cma",
    }
    assert unneeded & _packages(loaded) == set()
    assert not [m for m in loaded["modules"] if m.startswith("adaptsamp.report")]
