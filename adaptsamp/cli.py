"""The command line: ``adaptsamp run | validate`` on a study config."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from adaptsamp.study import ConfigError, check, execute, expand, load_study
from adaptsamp.study.storage import run_path, write_atomic
from adaptsamp.study.summary import summarize

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="adaptsamp", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a study config")
    run.add_argument("config", type=Path)
    run.add_argument("--out", type=Path, required=True, help="study output directory")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    run.add_argument("--quiet", action="store_true")
    val = sub.add_parser("validate", help="check a config without running it")
    val.add_argument("config", type=Path)
    val.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    return p


def _validate(args: argparse.Namespace) -> int:
    study = load_study(args.config, args.overrides)
    runs = expand(study)
    check(runs)
    print(f"{args.config}: valid; {len(runs)} runs")
    return EXIT_OK


def _run(args: argparse.Namespace) -> int:
    study = load_study(args.config, args.overrides)
    runs = expand(study)
    check(runs)
    frames = []
    for i, spec in enumerate(runs, 1):
        path = run_path(args.out, spec.run_id)
        frame = pd.read_parquet(path) if path.exists() else execute(spec)
        if not path.exists():
            write_atomic(frame, path)
        frames.append(frame)
        if not args.quiet:
            print(f"[{i}/{len(runs)}] {spec.scenario} {spec.variant}", file=sys.stderr)
    table = summarize(pd.concat(frames, ignore_index=True))
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    return EXIT_OK


COMMANDS = {"run": _run, "validate": _validate}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; bad input exits 2 with one message and no traceback."""
    args = _parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except ConfigError as err:
        print(f"adaptsamp: error: {err}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
