"""The command line: ``adaptsamp run | validate | summarize | schema``."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import NoReturn

import pandas as pd

from adaptsamp.study import ConfigError, StudyConfig, check, expand, load_study
from adaptsamp.study.executors import EXECUTORS
from adaptsamp.study.results import (
    LOCALIZATION_CSV,
    SUMMARY_CSV,
    StudyResults,
    load_results,
    write_tables,
)
from adaptsamp.study.runner import run_study

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, like every other bad input."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"adaptsamp: error: {message}\n")


def _config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", type=Path, help="study config (YAML)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key, e.g. --set sweep.trials=2 (repeatable; YAML values)",
    )


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="adaptsamp", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run a study (resumes one that is under way)")
    _config_args(run)
    run.add_argument("--out", type=Path, required=True, help="study output directory")
    run.add_argument(
        "--jobs", type=int, help="worker processes of the process executor (default: every core)"
    )
    run.add_argument(
        "--executor",
        default="process",
        help=f"where runs execute: {', '.join(EXECUTORS.names())} (default: process)",
    )
    run.add_argument("--scheduler", help="Dask scheduler address, tcp://host:port")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    _config_args(sub.add_parser("validate", help="check a config, count its runs"))
    summ = sub.add_parser("summarize", help="rebuild a study's tables from its run files")
    summ.add_argument("out", type=Path, help="study directory")
    sub.add_parser("schema", help="print the JSON schema of a study config")
    return p


def _validate(args: argparse.Namespace) -> int:
    study = load_study(args.config, args.overrides)
    runs = expand(study)
    check(runs)
    sweep = study.sweep
    shape = (
        f"{len(sweep.scenarios)} scenarios x {len(sweep.variants)} variants x "
        f"{len(sweep.sources or [None])} sources x {sweep.trials} trials"
    )
    print(f"{args.config}: valid; {len(runs)} runs ({shape})")
    return EXIT_OK


def _fmt(frame: pd.DataFrame) -> str:
    return frame.to_string(index=False, float_format=lambda v: f"{v:.3f}")


def _print_tables(results: StudyResults) -> None:
    if not results.summary.empty:
        print(_fmt(results.summary))
        wide = results.localization.pivot_table(
            index=["scenario", "variant"], columns="checkpoint", values="accuracy_pct", sort=False
        )
        print("\nlocalisation accuracy (% of runs)")
        print(wide.reset_index().to_string(index=False, float_format=lambda v: f"{v:.0f}"))
    print(f"\nwrote {results.out / SUMMARY_CSV} and {results.out / LOCALIZATION_CSV}")


def _report_unfinished(results: StudyResults) -> int:
    """One stderr line per run that raised, one for those not run; the exit code."""
    for run in results.failed:
        where = f"{run.scenario} {run.variant} source {run.source} trial {run.trial}"
        print(f"adaptsamp: run {run.run_id} ({where}) failed: {run.error}", file=sys.stderr)
    for error, count in Counter(r.error or "not run" for r in results.pending).items():
        print(f"adaptsamp: {count} runs pending, {error}", file=sys.stderr)
    return EXIT_OK if results.ok else EXIT_FAILED


def _run(args: argparse.Namespace) -> int:
    with _sigterm_as_interrupt():
        results = run_study(
            args.config,
            args.out,
            args.jobs,
            executor=args.executor,
            scheduler=args.scheduler,
            overrides=args.overrides,
            progress=not args.quiet,
        )
    _print_tables(results)
    return _report_unfinished(results)


def _summarize(args: argparse.Namespace) -> int:
    results = load_results(args.out)
    write_tables(results)
    have = results.steps["run_id"].nunique() if len(results.steps) else 0
    if have < len(results.manifest.runs):
        print(
            f"adaptsamp: {len(results.manifest.runs) - have} of {len(results.manifest.runs)} "
            "runs have no complete file; the tables cover the others",
            file=sys.stderr,
        )
    _print_tables(results)
    return EXIT_OK


def _schema(args: argparse.Namespace) -> int:
    print(json.dumps(StudyConfig.model_json_schema(), indent=2))
    return EXIT_OK


@contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """A batch scheduler's SIGTERM stops a study as cleanly as Ctrl-C does."""

    def interrupt(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "run": _run,
    "validate": _validate,
    "summarize": _summarize,
    "schema": _schema,
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; bad input exits 2 with one message and no traceback."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exit_:  # argparse: --help, or a usage error already printed
        return int(exit_.code or 0)
    try:
        return COMMANDS[args.command](args)
    except ConfigError as err:
        print(f"adaptsamp: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. `adaptsamp schema | head`: the reader has gone
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_FAILED
    except KeyboardInterrupt:
        print(
            "adaptsamp: interrupted; the runs in flight were finished and kept, "
            "rerun the same command to resume",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
