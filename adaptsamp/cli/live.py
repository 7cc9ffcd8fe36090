"""The live map from the shell: ``adaptsamp session serve STATE`` and ``adaptsamp run ... --live``.

Both serve one page on localhost (:mod:`adaptsamp.live`) until the command
ends; ``serve`` ends on Ctrl-C or SIGTERM (exit 130), with its MCAP log, if it
keeps one, written whole.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from adaptsamp.cli.command import EXIT_OK, finite_number, sigterm_as_interrupt
from adaptsamp.config.errors import ConfigError

if TYPE_CHECKING:  # the live page's code loads in the commands that serve it
    from adaptsamp.live import LiveFeed, LiveServer

#: The live page's port unless told (0 takes a free one).
PORT = 8765
#: Seconds between looks at a served state file.
POLL_S = 0.1


def _port(text: str) -> int:
    try:
        port = int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"a port is 0 to 65535, not {port}")
    return port


def _where(p: argparse.ArgumentParser | argparse._ArgumentGroup, prefix: str = "") -> None:
    p.add_argument(
        f"--{prefix}host",
        default="127.0.0.1",
        help="the address the live page listens on (127.0.0.1: this machine only)",
    )
    p.add_argument(
        f"--{prefix}port",
        type=_port,
        default=PORT,
        help=f"the live page's port ({PORT}; 0 takes a free one, printed)",
    )


def serve_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``session serve``."""
    p.add_argument("state", type=Path, help="the session's state file")
    _where(p)
    p.add_argument(
        "--mcap", type=Path, metavar="FILE", help="also log the session to this MCAP file"
    )
    p.add_argument(
        "--poll",
        type=finite_number,
        default=POLL_S,
        metavar="S",
        help=f"seconds between looks at the state file (default {POLL_S})",
    )


def live_arguments(p: argparse.ArgumentParser) -> None:
    """The live page's arguments of ``run``."""
    group = p.add_argument_group("live map")
    group.add_argument(
        "--live",
        action="store_true",
        help="show each run on a live page as it goes (runs them in this process, one at a time)",
    )
    _where(group, "live-")


def _server(feed: LiveFeed, host: str, port: int, option: str) -> LiveServer:
    from adaptsamp.live import LiveServer, LiveServerError

    try:
        return LiveServer(feed, host, port)
    except LiveServerError as err:
        raise ConfigError(f"{option} {port}: {err}") from None


def serve(args: argparse.Namespace) -> int:
    """Serve the live page of a state file until Ctrl-C; exit 130 then."""
    import threading

    from adaptsamp.live import LiveFeed
    from adaptsamp.live.follow import StateFollower
    from adaptsamp.session.session import Session

    if not args.poll > 0:
        raise ConfigError(f"--poll: must be > 0 seconds, got {args.poll:g}")
    state: Path = args.state
    if args.mcap is not None and args.mcap.is_dir():
        raise ConfigError(f"--mcap {args.mcap}: is a directory; give the .mcap file to write")
    feed = LiveFeed(state.name)
    log = None
    follower = StateFollower(state, feed, Session.load, lambda s: log.sync(s) if log else None)
    follower.poll()  # a state that cannot be loaded is bad input (exit 2), said by its loader
    session = follower.session
    assert session is not None
    feed.update(session, f"{session.scenario_name}, {session.variant_title}: {state.name}")
    if args.mcap is not None:
        from adaptsamp.mcap_log import SessionLog

        log = SessionLog(session, args.mcap, {"state": str(state)})
        log.sync()
    server = _server(feed, args.host, args.port, "--port")
    print(f"serving the live map of {state} at {server.url} (Ctrl-C stops)", flush=True)
    stop = threading.Event()
    try:
        with sigterm_as_interrupt():
            follower.run(stop, args.poll)
    finally:
        stop.set()
        feed.close()
        server.stop()
        if log is not None:
            print(f"wrote {log.close()}", file=sys.stderr, flush=True)
    return EXIT_OK


@contextmanager
def live_runs(args: argparse.Namespace) -> Iterator[None]:
    """Inside the block, the runs of this process show on a live page (``run --live``).

    ``--live`` runs the study in this process, one run at a time (the serial
    executor), so the page sees each sample.
    """
    if not args.live:
        yield
        return
    if args.executor not in ("process", "serial"):
        raise ConfigError(
            f"--executor {args.executor}: --live shows runs in this process; leave --executor out"
        )
    if args.jobs is not None:
        raise ConfigError("--jobs: --live runs one run at a time in this process; leave it out")
    args.executor = "serial"
    from adaptsamp.live import LiveFeed
    from adaptsamp.live.runs import showing_runs

    feed = LiveFeed("adaptsamp run")
    server = _server(feed, args.live_host, args.live_port, "--live-port")
    print(f"adaptsamp: live map at {server.url}", file=sys.stderr, flush=True)
    try:
        with showing_runs(feed):
            yield
    finally:
        feed.close()
        server.stop()
