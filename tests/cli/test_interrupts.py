"""Ctrl-C in the command line's own hands: deferred past imports, and exit 130 whatever
the interrupt passed through (real child processes, real signals)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

# A module that, while it imports, receives Ctrl-C and then keeps working for 0.3 s.
SLOW_MODULE = """
import os, signal, time
os.kill(os.getpid(), signal.SIGINT)
start = time.monotonic()
while time.monotonic() - start < 0.3:
    pass
done = True
"""


def run_child(code: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    """Runs ``code`` as ``python -m child``, as ``python -m adaptsamp`` runs (CPython ends a
    module run so by SIGINT if it took an interrupt for unhandled)."""
    (tmp_path / "slow_module.py").write_text(SLOW_MODULE)
    (tmp_path / "child.py").write_text("import sys\n" + textwrap.dedent(code))
    return subprocess.run(
        [sys.executable, "-m", "child"], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )


def test_a_ctrl_c_inside_an_import_is_raised_when_the_import_is_done(tmp_path):
    # Raised inside the import, it would leave the module half-built (not in sys.modules).
    child = run_child(
        """
        import signal
        from adaptsamp.cli.command import interrupt_outside_imports
        signal.signal(signal.SIGINT, interrupt_outside_imports)
        try:
            import slow_module
            print("not reached")
        except KeyboardInterrupt:
            print("after the import:", sys.modules["slow_module"].done)
        """,
        tmp_path,
    )
    assert child.returncode == 0, child.stderr
    assert child.stdout == "after the import: True\n"


def run_command(handler_body: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    """Runs ``adaptsamp schema`` through the command line's ``main`` in a child whose
    schema command's handler is ``handler_body``."""
    handler = textwrap.indent(textwrap.dedent(handler_body), " " * 12)
    code = f"""
        from adaptsamp.cli import COMMANDS, _load_commands, main
        from adaptsamp.cli.command import Command

        def handler(args):
{handler}
            return 0

        _load_commands()
        schema = COMMANDS["schema"]
        COMMANDS["schema"] = Command("schema", schema.help, schema.arguments, handler)
        sys.exit(main(["schema"]))
        """
    return run_child(code, tmp_path)


def test_a_command_whose_ctrl_c_waited_for_an_import_exits_130_without_going_on(tmp_path):
    child = run_command(
        """
        import slow_module
        print("went on")
        """,
        tmp_path,
    )
    assert (child.returncode, child.stderr, child.stdout) == (130, "adaptsamp: interrupted\n", "")


def test_a_ctrl_c_that_passed_through_exec_of_a_string_exits_130(tmp_path):
    # CPython ends a process by SIGINT (-2) after a KeyboardInterrupt left exec'd code,
    # even when it was handled, unless adaptsamp clears that mark.
    child = run_command(
        """
        exec("import os, signal\\nos.kill(os.getpid(), signal.SIGINT)\\n"
             "for _ in range(10**8):\\n    pass")
        """,
        tmp_path,
    )
    assert (child.returncode, child.stderr) == (130, "adaptsamp: interrupted\n")


def test_without_clearing_the_mark_python_would_end_by_sigint(tmp_path):
    # What forget_handled_interrupt is for, shown on the bare interpreter.
    code = """
        from adaptsamp.cli.command import forget_handled_interrupt
        try:
            exec("raise KeyboardInterrupt")
        except KeyboardInterrupt:
            pass
        if {forget}:
            forget_handled_interrupt()
        sys.exit(130)
        """
    assert run_child(code.format(forget=False), tmp_path).returncode == -2
    assert run_child(code.format(forget=True), tmp_path).returncode == 130
