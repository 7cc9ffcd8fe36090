"""A simulated run's MCAP log, from its record: every row, the team, the maps kept, the paths."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from adaptsamp.mcap_log.writer import McapLog

if TYPE_CHECKING:
    from adaptsamp.engine import RunRecord

NS = 1_000_000_000


def seconds_ns(seconds: float) -> int:
    """Nanoseconds of ``seconds`` (a log's clock: seconds since the mission started)."""
    return round(seconds * NS)


def write_run_log(record: RunRecord, candidates: np.ndarray, path: str | Path) -> Path:
    """Write ``record`` as an MCAP log at ``path``.

    Each row is a sample message (every column of the run's table) at its
    simulated time, with the team's positions at that moment, the measuring
    robot's next target (where it measured next), and the posterior map when
    the run kept one after that sample; each robot's path (its measurement
    positions) closes the log.

    Args:
        record: The run's record, ``info`` set (its table's run-level columns).
        candidates: `c x 2` candidate positions (m) of the run's workspace.
        path: The ``.mcap`` file to write.

    Returns:
        ``path``, whole.

    Raises:
        LogWriteError: If it cannot be written (nothing is left behind).
    """
    frame = record.to_frame()
    maps = {m.sample: m for m in record.maps}
    rows: list[dict[str, Any]] = frame.to_dict("records")
    robots = frame["robot"].to_numpy()
    following = _next_of_same_robot(robots)
    with McapLog(path, candidates, "run", record.info) as log:
        for i, row in enumerate(rows):
            ns = seconds_ns(row["time_s"])
            log.sample(ns, row)
            for j, (x, y) in enumerate(zip(row["team_x"], row["team_y"], strict=True)):
                log.pose(ns, j, x, y)
            k = following[i]
            if k >= 0:
                log.target(ns, int(row["robot"]), rows[k]["x"], rows[k]["y"])
            kept = maps.get(int(row["sample"]))
            if kept is not None:
                log.grid(ns, kept.sample, kept.mean, kept.variance)
        end = seconds_ns(float(frame["time_s"].max())) if len(frame) else 0
        for robot in sorted(set(robots.tolist())):
            mine = frame[frame["robot"] == robot]
            log.path(end, int(robot), mine[["x", "y"]].to_numpy())
        log.close({name: str(dtype) for name, dtype in frame.dtypes.items()})
    return log.file


def _next_of_same_robot(robots: np.ndarray) -> np.ndarray:
    """For each row, the index of the same robot's next row, or -1."""
    following = np.full(len(robots), -1, dtype=np.int64)
    last: dict[int, int] = {}
    for i in range(len(robots) - 1, -1, -1):
        r = int(robots[i])
        following[i] = last.get(r, -1)
        last[r] = i
    return following
