"""What every command of the command line shares: the command registry, exit codes, parser."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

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
    """An argument parser whose errors are one line, like every other bad input."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"adaptsamp: error: {message}\n")


def finite_number(text: str) -> float:
    """An argparse type: a finite number (NaN and inf are bad input)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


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
