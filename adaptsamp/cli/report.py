"""Report commands: ``adaptsamp report | plot | animate``: a study's figures and pages."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path

from adaptsamp.cli.command import EXIT_OK, EXIT_USAGE, command
from adaptsamp.config.errors import ConfigError

# adaptsamp.report (matplotlib, Pillow) is imported by these commands' handlers only:
# every command of the CLI loads this module, and `adaptsamp run` needs none of it.

#: Missing runs listed one per line on stderr; beyond, a count.
LISTED = 10


def _whole(low: int) -> Callable[[str], int]:
    """An argument type: a whole number >= ``low``."""

    def parse(value: str) -> int:
        try:
            number = int(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {value!r}") from None
        if number < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {number}")
        return number

    return parse


_positive, _non_negative = _whole(1), _whole(0)


def _finite(value: str) -> float:
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {value!r}") from None
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {value!r}")
    return number


def _fps(value: str) -> float:
    number = _finite(value)
    if number <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {value}")
    return number


def _at_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--at",
        type=_positive,
        metavar="SAMPLE",
        help="draw the maps, paths and cells at this sample (default: each run's last)",
    )


def _report_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "dirs",
        nargs="+",
        type=Path,
        metavar="DIR",
        help="a study directory, or two to compare side by side",
    )
    p.add_argument(
        "--labels",
        nargs="+",
        metavar="LABEL",
        help="names of the studies in figures and tables (one per DIR)",
    )
    p.add_argument(
        "--out",
        type=Path,
        help="report directory (default: DIR/report, or A/compare_<a>_<b> for two)",
    )
    _at_argument(p)
    p.add_argument(
        "--source",
        nargs=2,
        type=_finite,
        metavar=("X", "Y"),
        help="source position of the runs shown in the map figures (default: the first)",
    )
    p.add_argument(
        "--trial",
        type=_non_negative,
        help="trial of the runs shown in the map figures (default: the first)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")


@command("report", "write a study's figures, tables, report.html and report.md", _report_arguments)
def report(args: argparse.Namespace) -> int:
    """Write the report of one study, or compare two; print the path of report.html."""
    from adaptsamp.report import MapSelection, write_report

    selection = MapSelection(
        source=None if args.source is None else (args.source[0], args.source[1]),
        trial=args.trial,
        at=args.at,
    )
    written = write_report(args.dirs, args.labels, args.out, selection, progress=not args.quiet)
    for study in written.studies:
        _warn_missing(study)
    print(written.html)
    return EXIT_OK


def _warn_missing(study) -> None:
    missing = study.missing
    if not missing:
        return
    total = len(study.manifest.runs)
    print(
        f"adaptsamp: {study.label}: the report covers {total - len(missing)} of {total} runs; "
        f"{len(missing)} have no complete files:",
        file=sys.stderr,
    )
    for run in missing[:LISTED]:
        state = run.status if run.status != "done" else "files missing"
        error = f": {run.error}" if run.error else ""
        print(
            f"  {run.run_id} {run.scenario} {run.variant} source {run.source} trial "
            f"{run.trial} ({state}{error})",
            file=sys.stderr,
        )
    if len(missing) > LISTED:
        print(f"  ... and {len(missing) - LISTED} more (listed in report.html)", file=sys.stderr)


def _run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "run",
        metavar="RUN",
        help="a run file (DIR/runs/<id>.parquet), or a run id (or a unique prefix)",
    )
    p.add_argument(
        "--study",
        type=Path,
        metavar="DIR",
        help="the study directory of a run id (default: the current directory)",
    )


def _locate(args: argparse.Namespace):
    """The study and run id ``args.run`` names; a prefix of several runs is refused with
    them listed (stderr), as bad input."""
    from adaptsamp.report import locate_run
    from adaptsamp.report.data import AmbiguousRun

    try:
        return locate_run(args.run, args.study)
    except AmbiguousRun as err:
        print(f"adaptsamp: error: {err}:", file=sys.stderr)
        for line in err.listing(LISTED):
            print(f"  {line}", file=sys.stderr)
        raise _Listed from None


class _Listed(Exception):
    """The error was printed with its listing: exit 2 without another line."""


def _plot_arguments(p: argparse.ArgumentParser) -> None:
    _run_arguments(p)
    p.add_argument("--out", type=Path, help="the PNG (or .svg) to write (default: <run id>.png)")
    _at_argument(p)


def _check_out_file(out: Path, suffixes: tuple[str, ...]) -> None:
    from adaptsamp.report.writer import check_out

    if out.suffix.lower() not in suffixes:
        raise ConfigError(f"--out {out}: must end with {' or '.join(suffixes)}")
    check_out(out, directory=False)


@command("plot", "draw one run: truth, GP mean and variance, paths, cells", _plot_arguments)
def plot(args: argparse.Namespace) -> int:
    """Write the map figure of one run; print its path."""
    from adaptsamp.report import run_figure, style
    from adaptsamp.study.storage import write_bytes_atomic

    try:
        study, run_id = _locate(args)
    except _Listed:
        return EXIT_USAGE
    out = args.out if args.out is not None else Path(f"{run_id}.png")
    _check_out_file(out, (".png", ".svg"))
    run = study.run(run_id)
    last = run.clamp(None)
    if args.at is not None and args.at > last:
        raise ConfigError(
            f"--at: run {run_id} has {last} samples; give a sample from 1 to {last} "
            "(or none for its last)"
        )
    fig = run_figure(run, args.at)
    data = style.render(fig, out.suffix.lower().lstrip("."))
    write_bytes_atomic(data, out)
    print(out)
    return EXIT_OK


def _animate_arguments(p: argparse.ArgumentParser) -> None:
    _run_arguments(p)
    p.add_argument("--out", type=Path, required=True, help="the GIF to write (run.gif)")
    p.add_argument(
        "--every",
        type=_positive,
        default=1,
        metavar="K",
        help="a frame every K samples (and the last); default 1",
    )
    p.add_argument("--fps", type=_fps, default=8.0, help="frames per second (default 8)")


@command("animate", "animate one run sample by sample as a GIF", _animate_arguments)
def animate(args: argparse.Namespace) -> int:
    """Write the GIF of one run; print its path and frame count."""
    from adaptsamp.report import animate_run

    try:
        study, run_id = _locate(args)
    except _Listed:
        return EXIT_USAGE
    _check_out_file(args.out, (".gif",))
    frames = animate_run(study.run(run_id), args.out, args.every, args.fps)
    print(f"{args.out} ({frames} frames)")
    return EXIT_OK
