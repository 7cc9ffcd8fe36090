"""What the live page shows, kept up to date by the process that drives a session.

The publishing side (the run's or the session's thread) turns a session into
plain JSON once per update: the map, the robots, and the samples told since the
last update (append-only, so each page is sent only the ones it lacks). The
server's threads only read what was published, under a lock, and wait on a
condition for the next update: nothing they do touches the session.
"""

from __future__ import annotations

import json
import math
import threading
from typing import TYPE_CHECKING, Any

import numpy as np

from adaptsamp.mcap_log.grid import Lattice

if TYPE_CHECKING:
    from adaptsamp.engine.team_session import TeamSession as Session

#: Decimals the map's values are sent with (a float32 map holds about 7 digits).
DECIMALS = 4


def _number(value: float) -> float | None:
    return value if math.isfinite(value) else None


class LiveFeed:
    """The latest state of a mission, and the samples so far, for the live page.

    Args:
        title: The page's heading (what is being mapped).
    """

    def __init__(self, title: str = "adaptsamp") -> None:
        self._lock = threading.Condition()
        self.version = 0
        self.epoch = 0
        self._title = title
        self._state = "null"
        self._samples: list[str] = []
        self._events = 0
        self._status = ""
        self._grid: tuple[int, dict[str, Any]] | None = None
        self.closed = False

    # Publishing ----------------------------------------------------------------
    def reset(self, title: str | None = None) -> None:
        """Start a new mission (a new run): pages drop what they showed."""
        with self._lock:
            self.epoch += 1
            self._samples = []
            self._events = 0
            self._state = "null"
            if title is not None:
                self._title = title
            self._bump()

    def update(self, session: Session, title: str | None = None, unit: str | None = None) -> None:
        """Publish ``session``'s state: its map, robots and the samples told since the last.

        A session whose calls are not a continuation of those published (another
        mission, or fewer calls) starts a new one, as :meth:`reset`.

        Args:
            session: The mission's session (the same object, or it loaded anew).
            title: The page's heading, if it changes.
            unit: The measurements' unit (default: the session's, else none).
        """
        events = session.events
        if len(events) < self._events:
            self.reset(title)
        new = [_sample(e) for e in events[self._events :] if e[0] in ("tell", "lost")]
        state = json.dumps(self._state_of(session, title, unit), allow_nan=False)
        with self._lock:
            self._samples.extend(json.dumps(s, allow_nan=False) for s in new)
            self._events = len(events)
            self._state = state
            if title is not None:
                self._title = title
            self._bump()

    def note(self, status: str) -> None:
        """Show ``status`` on the page (a state file that could not be read, say)."""
        with self._lock:
            self._status = status
            self._bump()

    def close(self) -> None:
        """Wake every waiting page for the last time: the feed ends."""
        with self._lock:
            self.closed = True
            self._bump()

    def _bump(self) -> None:
        self.version += 1
        self._lock.notify_all()

    def _state_of(self, session: Session, title: str | None, unit: str | None) -> dict[str, Any]:
        mission: dict[str, Any] = {
            "title": title or self._title,
            "unit": unit or getattr(session, "unit", ""),
            "bounds": session.workspace.bounds.tolist(),
            "grid": self._grid_of(session),
            "samples": session.num_samples,
            "measurements": session.measurements,
            "map": None,
            "robots": [
                {
                    "robot": r.index,
                    "position": [float(v) for v in r.position.tolist()],
                    "target": None
                    if r.heading_to is None
                    else [float(v) for v in r.heading_to.tolist()],
                    "done": bool(r.done),
                }
                for r in session.robots
            ],
        }
        if session.num_samples:
            mean, variance = session.map()
            mission["map"] = {
                "mean": np.round(mean.numpy().astype(np.float64), DECIMALS).tolist(),
                "variance": np.round(variance.numpy().astype(np.float64), DECIMALS + 2).tolist(),
            }
        return mission

    def _grid_of(self, session: Session) -> dict[str, Any]:
        """Where each candidate's value goes on the page's grid (computed once a workspace)."""
        candidates = session.candidates
        if self._grid is None or self._grid[0] != id(candidates):
            lattice = Lattice.of(candidates.numpy())
            grid = {
                "origin": lattice.origin,
                "cell": lattice.cell,
                "columns": lattice.columns,
                "rows": lattice.rows,
                "cells": lattice.cells.tolist(),
            }
            self._grid = (id(candidates), grid)
        return self._grid[1]

    # Reading (the server's threads) ---------------------------------------------
    def wait(self, version: int, timeout: float) -> int:
        """The version after ``version``, or ``version`` again if none came within ``timeout`` s."""
        with self._lock:
            self._lock.wait_for(lambda: self.version != version or self.closed, timeout)
            return self.version

    def message(self, epoch: int, sent: int) -> tuple[str, int, int]:
        """The page's next message, for a page of ``epoch`` that has ``sent`` samples.

        Returns:
            ``(JSON text, epoch, samples sent)``: the state, and the samples the
            page lacks (all of them, ``reset`` true, if the mission changed).
        """
        with self._lock:
            reset = epoch != self.epoch
            first = 0 if reset else sent
            body = (
                f'{{"version":{self.version},"reset":{"true" if reset else "false"},'
                f'"title":{json.dumps(self._title)},"status":{json.dumps(self.status)},'
                f'"state":{self._state},"first":{first},'
                f'"samples":[{",".join(self._samples[first:])}]}}'
            )
            return body, self.epoch, len(self._samples)

    @property
    def status(self) -> str:
        """What the page says of the feed besides its state (empty when all is well)."""
        return self._status


def _sample(event: tuple[Any, ...]) -> list[Any]:
    """``[robot, x, y, value or null, time]`` of a ``tell`` or ``lost`` call."""
    value = float(event[4]) if event[0] == "tell" else math.nan
    return [int(event[1]), float(event[2]), float(event[3]), _number(value), float(event[-1])]
