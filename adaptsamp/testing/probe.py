"""Run adaptsamp commands and imports one after another in one interpreter.

A plugin package's install test asks a throwaway environment several things
in each of its states (not installed, installed, uninstalled): what
``adaptsamp validate`` and ``adaptsamp list`` say, whether the package
imports, and a study's run. Each of them in a process of its own would start
Python and import torch again; ``python -m adaptsamp.testing.probe STEPS``
does them in one, through the same entry point as ``python -m adaptsamp``::

    python -m adaptsamp.testing.probe '[{"cli": ["list"]}, {"import": "adaptsamp_terrain"}]'

STEPS is a JSON list; each step is ``{"cli": [ARGS...]}`` (the command line's
exit code, stdout and stderr) or ``{"import": MODULE}`` (the module's file, or
null if it does not import). The results, one per step, are printed as one
JSON list on the last line of stdout.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import json
import sys
from typing import Any


def run_step(step: dict[str, Any]) -> dict[str, Any]:
    """What one step did (see the module's docstring)."""
    if "import" in step:
        try:
            module = importlib.import_module(step["import"])
        except ImportError:
            return {"file": None}
        return {"file": getattr(module, "__file__", None)}
    from adaptsamp.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(step["cli"]))
        except SystemExit as done:  # argparse's --help and usage errors
            code = done.code if isinstance(done.code, int) else 1
    return {"code": code, "stdout": out.getvalue(), "stderr": err.getvalue()}


def main(argv: list[str] | None = None) -> int:
    """Run the steps of ``argv[0]`` (a JSON list) and print their results."""
    steps = json.loads((sys.argv[1:] if argv is None else argv)[0])
    results = [run_step(step) for step in steps]
    print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
