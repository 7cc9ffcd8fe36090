"""The command line: ``adaptsamp <command>``; each module here registers its commands.

Bad input of any command exits 2 with one line per problem and no traceback; so
does a study directory that cannot be used (read-only, full, held by another study).

Only the command that runs builds its arguments, and the modules import torch, pandas
and the study's code inside their commands: ``adaptsamp --help`` and most
``adaptsamp <command> --help`` load none of them.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import signal
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from adaptsamp.cli.command import (
    COMMANDS,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    Parser,
    forget_handled_interrupt,
    interrupt_outside_imports,
    interrupts_raised,
)

__all__ = ["COMMANDS", "main"]

DESCRIPTION = "adaptive information sampling with mobile robots on Gaussian-process maps"


def _load_commands() -> None:
    # Every module of this package but base registers its commands when imported.
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name != "base":
            importlib.import_module(f"{__name__}.{info.name}")


def _parser(argv: Sequence[str]) -> Parser:
    """Every command with its help line; the arguments of the one ``argv`` names alone."""
    _load_commands()
    named = next((word for word in argv if not word.startswith("-")), None)
    p = Parser(prog="adaptsamp", description=DESCRIPTION)
    p.add_argument("--version", action="version", version=f"adaptsamp {_version()}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for cmd in COMMANDS.values():
        parser = sub.add_parser(cmd.name, help=cmd.help)
        if cmd.name == named:
            cmd.arguments(parser)
    return p


def _version() -> str:
    """The installed package's version (from its metadata: nothing is imported)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("adaptsamp")
    except PackageNotFoundError:  # run from a source tree that is not installed
        return "unknown (not installed)"


#: Plugins that did not load, reported when the command ends (see :func:`main`).
_plugin_warnings: list[str] = []


def _show_warning(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
    """adaptsamp's own warnings as one ``adaptsamp: warning:`` line; others as Python shows them."""
    from adaptsamp.config.errors import StudyWarning
    from adaptsamp.registry import PluginWarning

    if issubclass(category, PluginWarning):
        _plugin_warnings.append(f"adaptsamp: warning: {message}")
    elif issubclass(category, StudyWarning):
        print(f"adaptsamp: warning: {message}", file=sys.stderr)
    else:
        _python_show_warning(message, category, *args, **kwargs)


_python_show_warning = warnings.showwarning


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; bad input exits 2 with one line per problem and no traceback.

    Plugins that failed to load are reported once each when the command ends,
    unless it ends on bad input: then its lines say all (a broken plugin the
    config names is one of them).
    """
    warnings.showwarning = _show_warning
    _plugin_warnings.clear()
    previous = _catch_interrupts()
    try:
        code = _run(argv)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
        for line in dict.fromkeys(_plugin_warnings):
            print(line, file=sys.stderr)
        _plugin_warnings.clear()
    if code == EXIT_INTERRUPTED:
        forget_handled_interrupt()
    return code


def _catch_interrupts() -> Any:
    """Ctrl-C raises ``KeyboardInterrupt`` outside imports while the command runs
    (:func:`~adaptsamp.cli.command.interrupt_outside_imports`) -> the handler it replaced,
    or None where it leaves SIGINT alone (ignored, as inherited by a background job, or not
    the main thread)."""
    try:
        current = signal.getsignal(signal.SIGINT)
        if current is signal.SIG_IGN:
            return None
        return signal.signal(signal.SIGINT, interrupt_outside_imports)
    except ValueError:
        return None


def _run(argv: Sequence[str] | None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    seen = interrupts_raised()
    try:
        args = _parser(argv).parse_args(argv)
    except SystemExit as exit_:  # argparse: --help, or a usage error already printed
        return int(exit_.code or 0)
    except KeyboardInterrupt:
        return _interrupted()
    from adaptsamp.config.errors import ConfigError, OutputError, StudyInterrupted

    try:
        return COMMANDS[args.command].handler(args)
    except StudyInterrupted as stop:
        print(
            f"adaptsamp: interrupted; of the runs in flight {stop.finished} finished and "
            f"were kept, {stop.abandoned} abandoned; rerun the same command to resume",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        return _interrupted()
    except Exception as err:
        # After a Ctrl-C, whatever ends the command is the interrupt: a library may have
        # wrapped the KeyboardInterrupt in an error of its own (pydantic's serialiser does).
        if interrupts_raised() != seen:
            return _interrupted()
        if isinstance(err, ConfigError):
            _plugin_warnings.clear()
            for message in err.messages:
                print(f"adaptsamp: error: {message}", file=sys.stderr)
            return EXIT_USAGE
        if isinstance(err, OutputError):  # an unusable study directory: nothing half-written
            print(f"adaptsamp: error: {err}", file=sys.stderr)
            return EXIT_USAGE
        if isinstance(err, BrokenPipeError):  # `adaptsamp schema | head`: the reader has gone
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_FAILED
        raise


def _interrupted() -> int:
    """Says that the command was interrupted -> its exit code."""
    print("adaptsamp: interrupted", file=sys.stderr)
    return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
