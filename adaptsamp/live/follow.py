"""Following a session's state file: what another process tells shows on the page."""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from adaptsamp.live.feed import LiveFeed

if TYPE_CHECKING:
    from adaptsamp.session.session import Session


def _stamp(path: Path) -> tuple[int, int, int] | None:
    """What changes when the file is replaced: inode, size and modification time."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_ino, st.st_size, st.st_mtime_ns


class StateFollower:
    """Loads a state file again whenever it changes and publishes it to ``feed``.

    Each save replaces the file whole (atomically), so a load sees one state or
    the next, never half of one; a file that cannot be loaded (removed, or
    replaced by something else) leaves the page on its last good state, saying why.

    Args:
        path: The session's state file.
        feed: What the page shows.
        load: Loads a state file into a session (``adaptsamp.Session.load``).
        on_session: Called with each session loaded (an MCAP log's ``sync``, say).
    """

    def __init__(
        self,
        path: Path,
        feed: LiveFeed,
        load: Callable[[Path], Session],
        on_session: Callable[[Session], object] | None = None,
    ) -> None:
        self.path, self.feed, self._load, self._on_session = path, feed, load, on_session
        self._seen: tuple[int, int, int] | None | bool = False  # False: never looked
        self.session: Session | None = None

    def poll(self) -> bool:
        """Load the file if it changed since the last look; whether it did."""
        stamp = _stamp(self.path)
        if stamp == self._seen:
            return False
        self._seen = stamp
        try:
            session = self._load(self.path)
        except Exception as err:  # the page says why; the last good state stays on it
            self.feed.note(f"cannot read {self.path.name}: {err}")
            if self.session is None:
                raise
            return False
        self.session = session
        self.feed.note("")
        self.feed.update(session)
        if self._on_session is not None:
            self._on_session(session)
        return True

    def run(self, stop: threading.Event, every_s: float) -> None:
        """Look every ``every_s`` seconds until ``stop`` is set."""
        while not stop.wait(every_s):
            self.poll()
