"""MCAP logs of missions: written by a simulated run or a live session, read back.

A log holds JSON messages on channels Foxglove draws (``foxglove.PoseInFrame``
poses and targets, ``foxglove.PosesInFrame`` paths, a ``foxglove.Grid`` map of
the posterior mean and variance) and every sample's row under adaptsamp's own
schema. Reading them back is the recorded data's (:mod:`adaptsamp.recorded.mcap_files`:
``read_log`` gives the rows as they were; its ``.mcap`` reader also reads ROS 2 bags
stored as MCAP).
"""

from adaptsamp.mcap_log.run_log import write_run_log
from adaptsamp.mcap_log.session_log import SessionLog
from adaptsamp.mcap_log.writer import LogWriteError, McapLog

__all__ = [
    "LogWriteError",
    "McapLog",
    "SessionLog",
    "write_run_log",
]
