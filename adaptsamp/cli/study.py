"""Study commands: ``adaptsamp run | validate | summarize | schema``."""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING

from adaptsamp.cli.command import (
    EXIT_FAILED,
    EXIT_OK,
    command,
    config_arguments,
    no_arguments,
    sigterm_as_interrupt,
)
from adaptsamp.cli.live import live_arguments, live_runs

if TYPE_CHECKING:  # the study's code (torch, pandas) loads in the commands that use it
    import pandas as pd

    from adaptsamp.study.results import StudyResults


def _run_arguments(p: argparse.ArgumentParser) -> None:
    from adaptsamp.study.executors import EXECUTORS
    from adaptsamp.study.runner import GRACE_S

    config_arguments(p)
    p.add_argument("--out", type=Path, required=True, help="study output directory")
    p.add_argument(
        "--jobs", type=int, help="worker processes of the process executor (default: every core)"
    )
    p.add_argument(
        "--executor",
        default="process",
        help=f"where runs execute: {', '.join(EXECUTORS.names())} (default: process)",
    )
    p.add_argument("--scheduler", help="Dask scheduler address, tcp://host:port")
    p.add_argument(
        "--grace",
        type=float,
        default=GRACE_S,
        metavar="SECONDS",
        help="after Ctrl-C or SIGTERM, how long the runs in flight may take to finish before "
        f"they are abandoned (default: {GRACE_S:g})",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    live_arguments(p)


def undefined() -> str:
    """How the tables print a value that is not defined (the std of a cell of one run, the
    RMSE of a run of no sample): an en dash, or ``-`` where the terminal cannot show it."""
    try:
        "\u2013".encode(sys.stdout.encoding or "ascii")
    except (UnicodeEncodeError, LookupError):
        return "-"
    return "\u2013"


def _fmt(frame: pd.DataFrame) -> str:
    return frame.to_string(index=False, float_format=lambda v: f"{v:.3f}", na_rep=undefined())


def _percentages(frame: pd.DataFrame) -> str:
    return frame.reset_index().to_string(
        index=False, float_format=lambda v: f"{v:.0f}", na_rep=undefined()
    )


def print_tables(results: StudyResults) -> None:
    """The summary and localisation tables of a study, on stdout.

    A study of several sources also gets the percentage of runs that found
    all of them at each checkpoint, and each source at the last sample.
    """
    if not results.summary.empty:
        print(_fmt(results.summary))
        table, key = results.localization, ["scenario", "variant"]
        for column, title in (
            ("accuracy_pct", "localisation accuracy (% of runs)"),
            ("all_found_pct", "all sources found (% of runs)"),
        ):
            if column in table:
                wide = table.pivot_table(index=key, columns="checkpoint", values=column, sort=False)
                print(f"\n{title}")
                print(_percentages(wide))
        per_source = [c for c in table.columns if c.startswith("found_")]
        if per_source:
            last = table[table["checkpoint"] == "last"].set_index(key)[per_source]
            print("\neach source found at the last sample (% of runs)")
            print(_percentages(last))
    from adaptsamp.study.results import LOCALIZATION_CSV, SUMMARY_CSV

    print(f"\nwrote {results.out / SUMMARY_CSV} and {results.out / LOCALIZATION_CSV}")


#: The longest a failed run's error is printed (its whole text is in the manifest).
ERROR_CHARS = 200


def _one_line(error: str, manifest: str) -> str:
    """A run's error on one line of at most :data:`ERROR_CHARS` (a tensor's values in a
    message run to hundreds of lines), saying where its whole text is."""
    line = " ".join(error.split())
    if len(line) <= ERROR_CHARS and "\n" not in error.strip():
        return line
    return f"{line[:ERROR_CHARS].rstrip()}... (its whole text and traceback: {manifest})"


def _report_unfinished(results: StudyResults) -> int:
    """One stderr line per run that raised, one per reason runs did not finish; the exit code.

    Any run not done makes the exit code non-zero: no silent success.
    """
    from adaptsamp.study.manifest import MANIFEST

    for run in results.failed:
        where = f"{run.scenario} {run.variant} source {run.source} trial {run.trial}"
        error = _one_line(run.error or "", f"{results.out / MANIFEST}")
        print(f"adaptsamp: run {run.run_id} ({where}) failed: {error}", file=sys.stderr)
    for error, count in Counter(r.error or "not run" for r in results.pending).items():
        print(f"adaptsamp: {count} runs pending, {error}", file=sys.stderr)
    empty = sum(1 for r in results.manifest.with_status("done") if r.samples == 0)
    if empty:
        print(
            f"adaptsamp: note: {empty} runs took no sample (their battery cannot pay for "
            "the first leg and measurement); the tables count them with 0 samples",
            file=sys.stderr,
        )
    return EXIT_OK if results.ok else EXIT_FAILED


@command("run", "run a study (resumes one that is under way)", _run_arguments)
def run(args: argparse.Namespace) -> int:
    """Run a study and print its tables; non-zero unless every run is done."""
    from adaptsamp.study.runner import run_study

    with sigterm_as_interrupt(), live_runs(args):
        results = run_study(
            args.config,
            args.out,
            args.jobs,
            executor=args.executor,
            scheduler=args.scheduler,
            overrides=args.overrides,
            progress=not args.quiet,
            grace_s=args.grace,
        )
    print_tables(results)
    return _report_unfinished(results)


@command("validate", "check a config, count its runs", config_arguments)
def validate(args: argparse.Namespace) -> int:
    """Check a config and every component's options; count its runs."""
    from adaptsamp.study import check, expand, load_study

    study = load_study(args.config, args.overrides)
    runs = expand(study)
    check(runs, study)
    sweep = study.sweep
    shape = (
        f"{len(sweep.scenarios)} scenarios x {len(sweep.variants)} variants x "
        f"{len(sweep.sources or [None])} sources x {sweep.trials} trials"
    )
    print(f"{args.config}: valid; {len(runs)} runs ({shape})")
    return EXIT_OK


def _summarize_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("out", type=Path, help="study directory")


@command("summarize", "rebuild a study's tables from its run files", _summarize_arguments)
def summarize(args: argparse.Namespace) -> int:
    """Rebuild ``summary.csv`` and ``localization.csv`` from the run files.

    Only whole run files of their own run are summarised; a bad one is named.
    Non-zero unless the tables cover every run of the study.
    """
    from adaptsamp.study.results import load_results, write_tables

    results = load_results(args.out)
    write_tables(results)
    total = len(results.manifest.runs)
    missing = total - len(results.manifest.with_status("done"))
    if missing:
        print(
            f"adaptsamp: {missing} of {total} runs have no good run file; the tables cover "
            "the others (rerun the study to finish them)",
            file=sys.stderr,
        )
    print_tables(results)
    return EXIT_FAILED if missing else EXIT_OK


@command("schema", "print the JSON schema of a study config", no_arguments)
def schema(args: argparse.Namespace) -> int:
    """Print the JSON schema of a study config."""
    from adaptsamp.config.schema import StudyConfig

    print(json.dumps(StudyConfig.model_json_schema(), indent=2))
    return EXIT_OK
