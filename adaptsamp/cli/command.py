"""What every command of the command line shares: the command registry, exit codes, parser."""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any, NoReturn

from adaptsamp.config.literals import NEGATIVE, NotANumberError, finite_float

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130

#: Adds a command's arguments to its sub-parser.
Arguments = Callable[[argparse.ArgumentParser], None]
#: Runs a command on its parsed arguments; returns the exit code.
Handler = Callable[[argparse.Namespace], int]


@dataclass(frozen=True)
class Command:
    """One ``adaptsamp`` sub-command.

    Args:
        name: What the user types (``run``).
        help: One line for ``adaptsamp --help``.
        arguments: Adds its arguments to its sub-parser.
        handler: Runs it; returns the exit code.
    """

    name: str
    help: str
    arguments: Arguments
    handler: Handler


#: Every sub-command, in the order ``--help`` lists them. Each module of
#: :mod:`adaptsamp.cli` adds its own with :func:`command`.
COMMANDS: dict[str, Command] = {}


def command(name: str, help: str, arguments: Arguments) -> Callable[[Handler], Handler]:
    """Decorator: register ``handler`` as sub-command ``name``."""

    def register(handler: Handler) -> Handler:
        if name in COMMANDS:
            raise ValueError(f"command {name!r} is already registered")
        COMMANDS[name] = Command(name, help, arguments, handler)
        return handler

    return register


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, like every other bad input.

    A negative number is an argument, not an option, in any notation a number has
    (``-5.2e1``, ``-1e-9``; ``-inf``, to be refused as not finite): argparse's own
    test knows only ``-5`` and ``-5.2``, and Wi-Fi readings are negative dBm.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"adaptsamp: error: {message}\n")


def finite_number(text: str) -> float:
    """An argparse type: a finite number, written as a config writes one
    (:mod:`adaptsamp.config.literals`; NaN and inf are bad input)."""
    try:
        return finite_float(text)
    except NotANumberError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def no_arguments(p: argparse.ArgumentParser) -> None:
    """For commands that take none."""


def config_arguments(p: argparse.ArgumentParser) -> None:
    """A study config and its ``--set`` overrides."""
    p.add_argument("config", type=Path, help="study config (YAML)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key, e.g. --set sweep.trials=2 (repeatable; YAML values)",
    )


def _import_caller(frame: FrameType | None) -> FrameType | None:
    """The frame that started the import ``frame`` runs in (the outermost import's caller),
    or None if ``frame`` runs in no import."""
    caller = None
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib._bootstrap"):
            caller = frame.f_back
        frame = frame.f_back
    return caller


def interrupt_outside_imports(signum: int, frame: FrameType | None) -> None:
    """Ctrl-C's (and a scheduler's SIGTERM's) handler: ``KeyboardInterrupt``, raised where
    the main thread is, but not inside an import: there it is raised in the code that
    started the import, as soon as the import is done. An interrupt raised inside an import
    can leave a library half-built, so that the process ends on another error, or, raised
    inside a C++ extension's call back into Python (torch's, while it imports), abort the
    process. The wait uses a line tracer on that one frame, as a debugger's breakpoint
    does; under another tracer (a debugger, coverage) the interrupt is raised at once.
    """
    caller = _import_caller(frame)
    if caller is not None and sys.gettrace() is None:

        def at_the_caller(traced: FrameType, event: str, arg: Any) -> None:
            sys.settrace(None)
            traced.f_trace = None
            _raise_interrupt()

        caller.f_trace = at_the_caller
        sys.settrace(_trace_no_new_frame)  # tracing on for the caller; no other frame traced
        return
    _raise_interrupt()


def _trace_no_new_frame(frame: FrameType, event: str, arg: Any) -> None:
    """The global tracer while an interrupt waits: traces no frame it is called for."""
    return None


def _raise_interrupt() -> NoReturn:
    global _raised
    _raised += 1
    raise KeyboardInterrupt


_raised = 0  # the interrupts interrupt_outside_imports raised in this process


def interrupts_raised() -> int:
    """How many interrupts :func:`interrupt_outside_imports` has raised in this process."""
    return _raised


def forget_handled_interrupt() -> None:
    """Let a Ctrl-C that was handled end the process with the exit code it chose (130).

    CPython takes a ``KeyboardInterrupt`` that passed out of code run by ``exec`` of a
    string (``dataclasses`` and ``scipy.stats`` build functions so) for one that nobody
    handled, and ends the process by SIGINT (status -2) whatever ``sys.exit`` said; a
    successful ``exec`` of a string clears that mark.
    """
    exec("", {})


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """A batch scheduler's SIGTERM stops a study as cleanly as Ctrl-C does, and Ctrl-C
    stops it even if the process that started it had SIGINT ignored or blocked (both
    are inherited: Python then leaves Ctrl-C ignored)."""

    try:
        previous = signal.signal(signal.SIGTERM, interrupt_outside_imports)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    previous_int = signal.signal(signal.SIGINT, interrupt_outside_imports)
    mask = signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        signal.signal(signal.SIGINT, previous_int)
        signal.signal(signal.SIGTERM, previous)
