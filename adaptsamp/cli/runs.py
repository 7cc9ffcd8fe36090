"""``adaptsamp runs DIR [PREFIX]``: a study's runs, one line each, to pick one for ``plot``."""

from __future__ import annotations

import argparse
from pathlib import Path

from adaptsamp.cli.command import EXIT_OK, command

# The manifest is read by the handler only: every command of the CLI loads this module.


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("out", type=Path, metavar="DIR", help="study directory")
    p.add_argument(
        "prefix", nargs="?", default="", metavar="PREFIX", help="only the run ids that start so"
    )
    p.add_argument("--scenario", help="only this scenario's runs")
    p.add_argument("--variant", help="only this variant's runs (its label, as in the tables)")


@command(
    "runs",
    "list a study's runs: id, status, samples, scenario, variant, source, trial",
    _arguments,
)
def runs(args: argparse.Namespace) -> int:
    """Print one line per run of the study (id, status, samples, scenario, variant, source,
    trial) in study order; a filter that matches no run is bad input."""
    from adaptsamp.study import ConfigError
    from adaptsamp.study.manifest import MANIFEST, read_manifest, run_lines

    out: Path = args.out
    if not out.is_dir():
        raise ConfigError(f"{out}: no such directory")
    manifest = read_manifest(out)
    if manifest is None:
        raise ConfigError(f"{out}: no {MANIFEST} here; not a study directory")
    chosen = [
        r
        for r in manifest.runs
        if r.run_id.startswith(args.prefix)
        and args.scenario in (None, r.scenario)
        and args.variant in (None, r.variant)
    ]
    if not chosen and (args.prefix or args.scenario or args.variant):
        asked = [
            f"{name} {value!r}"
            for name, value in (
                ("id prefix", args.prefix or None),
                ("scenario", args.scenario),
                ("variant", args.variant),
            )
            if value is not None
        ]
        raise ConfigError(
            f"{out}: none of its {len(manifest.runs)} runs has {' and '.join(asked)}"
            + _known(manifest.runs, args)
        )
    for line in run_lines(chosen):
        print(line)
    return EXIT_OK


def _known(entries, args: argparse.Namespace) -> str:
    """What the study has, for a scenario or variant it lacks."""
    for name, value in (("scenario", args.scenario), ("variant", args.variant)):
        have = list(dict.fromkeys(getattr(r, name) for r in entries))
        if value is not None and value not in have:
            return f" (its {name}s: {', '.join(have)})"
    return ""
