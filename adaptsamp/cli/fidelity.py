"""Fidelity command: ``adaptsamp fidelity DIR [--n2 DIR2] [--out table.md]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from adaptsamp.cli.base import EXIT_OK, command
from adaptsamp.study.errors import ConfigError
from adaptsamp.study.findings import evaluate, to_markdown
from adaptsamp.study.results import load_results
from adaptsamp.study.storage import write_text_atomic


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("out", type=Path, metavar="DIR", help="study directory (the n = 3 study)")
    p.add_argument(
        "--n2", type=Path, metavar="DIR2", help="the n = 2 repeat's study directory (finding 9)"
    )
    p.add_argument(
        "--out",
        dest="table",
        type=Path,
        metavar="TABLE",
        help="also write the table to this Markdown file",
    )


def _check_table_path(path: Path) -> None:
    if path.is_dir():
        raise ConfigError(f"--out {path}: is a directory, not a file")
    if not path.parent.is_dir():
        raise ConfigError(f"--out {path}: its directory {path.parent} does not exist")


@command(
    "fidelity",
    "test the reference study's nine findings on a study's results",
    _arguments,
)
def fidelity(args: argparse.Namespace) -> int:
    """Print the findings table (one row per finding) and optionally write it."""
    if args.table is not None:
        _check_table_path(args.table)
    results = load_results(args.out)
    n2 = load_results(args.n2) if args.n2 is not None else None
    text = to_markdown(evaluate(results, n2))
    if args.table is not None:
        write_text_atomic(text, args.table)
    print(text, end="")
    return EXIT_OK
