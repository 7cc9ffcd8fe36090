"""Fidelity command: ``adaptsamp fidelity DIR [DIR ...] [--n2 DIR2 ...] [--out table.md]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from adaptsamp.cli.command import EXIT_OK, command
from adaptsamp.config.errors import ConfigError


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "out",
        type=Path,
        nargs="+",
        metavar="DIR",
        help="study directory (the n = 3 study); several: their tables side by side",
    )
    p.add_argument(
        "--n2",
        type=Path,
        nargs="+",
        metavar="DIR2",
        help="the n = 2 repeat's study directory (finding 9); one per DIR, in their order",
    )
    p.add_argument(
        "--labels",
        nargs="+",
        metavar="LABEL",
        help="column names of several studies (default: the directories' names)",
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


def _labels(args: argparse.Namespace) -> list[str]:
    """One label per study: given, or the directories' names (which must differ)."""
    if args.labels is not None:
        if len(args.labels) != len(args.out):
            raise ConfigError(
                f"--labels: {len(args.labels)} labels for {len(args.out)} study directories"
            )
        labels = list(args.labels)
    else:
        labels = [path.name for path in args.out]
    repeated = sorted({label for label in labels if labels.count(label) > 1})
    if repeated:
        raise ConfigError(f"--labels: {repeated[0]!r} names two studies; give each its own")
    return labels


@command(
    "fidelity",
    "test the reference study's nine findings on a study's results (or several, side by side)",
    _arguments,
)
def fidelity(args: argparse.Namespace) -> int:
    """Print the findings table (one row per finding) and optionally write it."""
    from adaptsamp.fidelity.findings import evaluate, matrix, matrix_markdown, to_markdown
    from adaptsamp.study.results import load_results
    from adaptsamp.study.storage import write_text_atomic

    if args.table is not None:
        _check_table_path(args.table)
    repeats = args.n2 or []
    if repeats and len(repeats) != len(args.out):
        raise ConfigError(
            f"--n2: {len(repeats)} directories for {len(args.out)} studies; give one per DIR"
        )
    labels = _labels(args)
    tables = {}
    for i, (label, out) in enumerate(zip(labels, args.out, strict=True)):
        n2 = load_results(repeats[i]) if repeats else None
        tables[label] = evaluate(load_results(out), n2)
    if len(tables) == 1:
        text = to_markdown(next(iter(tables.values())))
    else:
        text = matrix_markdown(matrix(tables))
    if args.table is not None:
        write_text_atomic(text, args.table)
    print(text, end="")
    return EXIT_OK
