"""A robot's planning session from the shell: ``adaptsamp session new | ask | tell | map | show``.

One process per call, the state in a file (:mod:`adaptsamp.session.session`):
each call that changes it loads it under a lock and writes it back atomically,
so concurrent calls never lose a measurement, and a call refused (bad input,
a bad state file) leaves the file as it was. ``ask`` and ``tell`` print one
JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from adaptsamp.cli.command import EXIT_OK, command, config_arguments, finite_number
from adaptsamp.config.errors import ConfigError

# The session (torch, the map) loads in the actions that use it: `session --help` needs none.


def _state(p: argparse.ArgumentParser) -> None:
    p.add_argument("state", type=Path, help="the session's state file")


def _robot(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", type=int, default=0, help="the robot's index in the team (0)")


def _arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", required=True, parser_class=type(p))
    new = sub.add_parser("new", help="start a session from a study config")
    config_arguments(new)
    new.add_argument("--state", type=Path, required=True, help="the state file to create")
    new.add_argument("--scenario", help="the scenario (default: the sweep's only one)")
    new.add_argument("--variant", help="the variant (default: the sweep's only one)")
    new.add_argument("--seed", type=int, help="seed of the robots' random streams")
    new.add_argument("--force", action="store_true", help="replace an existing state file")
    ask = sub.add_parser("ask", help="the robot's next waypoint (JSON on stdout)")
    _state(ask)
    _robot(ask)
    tell = sub.add_parser("tell", help="a measurement the robot took")
    _state(tell)
    for name in ("x", "y"):
        tell.add_argument(name, type=finite_number, help=f"{name} where it measured (m)")
    tell.add_argument("value", type=finite_number, help="the measured value")
    _robot(tell)
    tell.add_argument(
        "--time",
        type=finite_number,
        metavar="S",
        help="seconds since the session started (default: when its motion model says it "
        "arrived and measured)",
    )
    draw = sub.add_parser("map", help="draw the map (GP mean and variance) to a PNG file")
    _state(draw)
    draw.add_argument("--out", type=Path, required=True, help="the PNG file to write")
    show = sub.add_parser("show", help="the session's state (JSON on stdout)")
    _state(show)


@contextmanager
def _refused() -> Iterator[None]:
    """A call the session refuses, as the CLI's bad input (exit 2, one line)."""
    from adaptsamp.engine import SessionError

    try:
        yield
    except SessionError as err:
        raise ConfigError(str(err)) from None


def _print(data: dict[str, Any]) -> None:
    print(json.dumps(data))


@command("session", "plan a robot's samples, one call at a time (ask/tell)", _arguments)
def session_command(args: argparse.Namespace) -> int:
    """Run one session action."""
    with _refused():
        return HANDLERS[args.action](args)


def _new(args: argparse.Namespace) -> int:
    from adaptsamp.session.session import Session

    state: Path = args.state
    if state.exists() and not args.force:
        raise ConfigError(
            f"--state {state}: exists; a new session would lose its measurements (--force "
            "replaces it)"
        )
    session = Session.from_config(
        args.config, args.scenario, args.variant, args.seed, args.overrides
    )
    session.save(state)
    _print(
        {
            "state": str(state),
            "scenario": session.scenario_name,
            "variant": session.variant_title,
            "robots": len(session.robots),
            "candidates": len(session.candidates),
        }
    )
    return EXIT_OK


def _ask(args: argparse.Namespace) -> int:
    from adaptsamp.session.session import editing

    with editing(args.state) as session:
        target = session.ask(args.robot)
        robot = session.robots[args.robot]
        answer = {
            "robot": args.robot,
            "x": None if target is None else float(target[0]),
            "y": None if target is None else float(target[1]),
            "done": target is None,
            "phase": session.phase(args.robot),
            "time": session.clock[args.robot],
            "samples": robot.samples,
        }
    _print(answer)
    return EXIT_OK


def _tell(args: argparse.Namespace) -> int:
    from adaptsamp.session.session import editing

    with editing(args.state) as session:
        fit_ok = session.tell(args.robot, args.x, args.y, args.value, args.time)
        answer = {
            "robot": args.robot,
            "samples": session.num_samples,
            "time": session.clock[args.robot],
            "fit_ok": fit_ok,
        }
    _print(answer)
    return EXIT_OK


def _map(args: argparse.Namespace) -> int:
    from adaptsamp.report import map_figure, style
    from adaptsamp.session.session import Session
    from adaptsamp.study.storage import write_bytes_atomic

    out: Path = args.out
    if out.is_dir():
        raise ConfigError(f"--out {out}: is a directory; give the PNG file to write")
    session = Session.load(args.state)
    mean, variance = session.map()
    figure = map_figure(
        session.workspace,
        mean,
        variance,
        session.points(),
        unit=session.unit,
        title=f"{session.scenario_name}, {session.variant_title}: "
        f"{session.num_samples} measurement{'' if session.num_samples == 1 else 's'}",
    )
    write_bytes_atomic(style.render(figure, "png"), out)
    print(f"wrote {out}")
    return EXIT_OK


def _show(args: argparse.Namespace) -> int:
    from adaptsamp.session.session import Session

    session = Session.load(args.state)
    _print(
        {
            "scenario": session.scenario_name,
            "variant": session.variant_title,
            **session.summary(),
        }
    )
    return EXIT_OK


HANDLERS = {"new": _new, "ask": _ask, "tell": _tell, "map": _map, "show": _show}
