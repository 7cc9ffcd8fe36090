"""A live session's MCAP log: what each call changed, written as the mission goes."""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np

from adaptsamp.mcap_log.run_log import seconds_ns
from adaptsamp.mcap_log.writer import McapLog

if TYPE_CHECKING:
    from adaptsamp.engine.team_session import TeamSession as Session

#: The sample rows' columns of a session's log, and their types.
COLUMNS = {
    "robot": "int64",
    "sample": "int64",
    "time_s": "float64",
    "x": "float64",
    "y": "float64",
    "value": "float64",
    "valid": "bool",
}


class SessionLog:
    """Logs a session (an :class:`adaptsamp.Session`, or the engine's) to an MCAP file.

    Call :meth:`sync` after the calls to log: it writes every call made since
    the last sync, each measurement as a sample with the robot's pose, the map
    as it is now, and the target of each robot whose last call was an ``ask``
    (so a sync after every ``ask`` and every ``tell`` logs every target; one now
    and then logs the pending ones); :meth:`close` adds the paths and renames
    the file into place.

    Example:
        >>> with SessionLog(session, "mission.mcap") as log:
        ...     target = session.ask(0)
        ...     log.sync()
        ...     session.tell(0, *target.tolist(), value=-52.3)
        ...     log.sync()

    Args:
        session: The session to log (its calls so far are logged by the first sync).
        path: The ``.mcap`` file to write.
        info: Plain data kept in the log's layout (scenario, variant, ...).
    """

    def __init__(
        self, session: Session, path: str | Path, info: dict[str, Any] | None = None
    ) -> None:
        self.session = session
        own = {
            k: getattr(session, k)
            for k in ("scenario_name", "variant_title")
            if hasattr(session, k)
        }
        self.log = McapLog(path, session.candidates.numpy(), "session", {**own, **(info or {})})
        self._logged = 0
        self._samples = 0
        self._paths: dict[int, list[tuple[float, float]]] = {}
        self._last_ns = 0

    def sync(self, session: Session | None = None) -> int:
        """Log the calls made since the last sync; the number of measurements logged.

        Args:
            session: The same mission's session as now loaded anew (from its state
                file, with every call so far), to follow from here on.
        """
        if session is not None:
            self.session = session
        session = self.session
        new = session.events[self._logged :]
        if not new:
            return 0
        told = 0
        asked: dict[int, int] = {}
        for event in new:
            kind, robot = event[0], int(event[1])
            if kind in ("tell", "lost"):
                x, y = float(event[2]), float(event[3])
                value = float(event[4]) if kind == "tell" else float("nan")
                ns = seconds_ns(float(event[-1]))
                self._samples += 1
                row = {
                    "robot": robot,
                    "sample": self._samples,
                    "time_s": float(event[-1]),
                    "x": x,
                    "y": y,
                    "value": value,
                    "valid": kind == "tell",
                }
                self.log.sample(ns, row)
                self.log.pose(ns, robot, x, y)
                self._paths.setdefault(robot, []).append((x, y))
                self._last_ns = max(self._last_ns, ns)
                told += 1
                asked.pop(robot, None)
            elif kind in ("ask", "done"):
                asked[robot] = seconds_ns(float(event[2]))
        self._logged = len(session.events)
        if told and session.num_samples:
            mean, variance = session.map()
            self.log.grid(self._last_ns, self._samples, mean.numpy(), variance.numpy())
        for robot, ns in asked.items():
            heading = session.robots[robot].heading_to
            if heading is not None:
                self.log.target(ns, robot, float(heading[0]), float(heading[1]))
        return told

    def close(self) -> Path:
        """Log what is left, then each robot's path; finish the file.

        Raises:
            LogWriteError: If it cannot be written (nothing is left behind).
        """
        if not self.log.closed:
            self.sync()
            for robot, points in sorted(self._paths.items()):
                self.log.path(self._last_ns, robot, np.asarray(points))
            self.log.close(COLUMNS)
        return self.log.file

    def __enter__(self) -> SessionLog:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        # A mission cut short is still a log of what happened: keep it whole.
        self.close()
