"""What runs in a worker: execute one run, write its file, return a small outcome.

This module is all a worker process needs, whatever the executor (local pool,
Dask cluster): :func:`run_one` is shipped by reference, writes the run's table
itself, and sends back only a few numbers, so results never travel through
the executor.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import sys
import threading
import time
import traceback
import warnings
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Literal

import torch

from adaptsamp.registry import PluginWarning
from adaptsamp.study.runs import RunSpec, simulate
from adaptsamp.study.storage import maps_path, run_path, write_atomic, write_maps_atomic

Status = Literal["pending", "done", "failed"]


@dataclass(frozen=True)
class RunOutcome:
    """What a worker reports about one run (the table itself is on disk).

    Args:
        run_id: The run.
        status: ``"done"`` (its file is written) or ``"failed"``.
        samples: Rows of its table (None if it failed).
        seconds: Wall time of the run in the worker.
        worker: ``host:pid`` of the process that ran it.
        max_rss_mb: Peak resident memory of that process so far, in MiB
            (None where the platform does not report it).
        error: ``Type: message`` of the exception, if it failed.
        traceback: The formatted traceback, if it failed.
    """

    run_id: str
    status: Status
    samples: int | None
    seconds: float
    worker: str
    max_rss_mb: float | None
    error: str | None = None
    traceback: str | None = None


def run_one(spec: RunSpec, out: str) -> RunOutcome:
    """Execute ``spec`` and write its maps and table atomically under the study directory ``out``.

    The maps go first, so a table under its final name has its maps beside it
    (the run is done only when both are). A run that raises is reported as
    failed rather than raised, so one bad run never stops the others; only a
    dying worker surfaces through the executor.
    """
    start = time.perf_counter()
    try:
        record = simulate(spec)
        frame = record.to_frame()
        write_maps_atomic(record.maps_table(), maps_path(Path(out), spec.run_id))
        write_atomic(frame, run_path(Path(out), spec.run_id))
    except Exception as err:  # a run's failure is data, recorded in the manifest
        return _outcome(spec, "failed", None, start, err)
    return _outcome(spec, "done", len(frame), start)


def _outcome(
    spec: RunSpec, status: Status, samples: int | None, start: float, err: Exception | None = None
) -> RunOutcome:
    return RunOutcome(
        run_id=spec.run_id,
        status=status,
        samples=samples,
        seconds=time.perf_counter() - start,
        worker=f"{socket.gethostname()}:{os.getpid()}",
        max_rss_mb=peak_rss_mb(),
        error=None if err is None else f"{type(err).__name__}: {err}",
        traceback=None if err is None else "".join(traceback.format_exception(err)),
    )


def peak_rss_mb() -> float | None:
    """Peak resident set size of this process in MiB, or None if unknown (Windows)."""
    try:
        import resource
    except ImportError:
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    # Linux reports KiB, macOS bytes.
    return peak / (1024 * 1024) if sys.platform == "darwin" else peak / 1024


def init_pool_worker(parent_alive: Connection) -> None:
    """Initializer of local pool workers: one torch thread, Ctrl-C left to the parent,
    and an exit when the parent dies.

    The parent decides what an interrupt means (stop submitting, let the runs
    in flight finish and be written). A pool worker holds both ends of its
    task queue, so it would wait forever for tasks from a parent killed with
    SIGKILL; a watchdog thread ends it instead when the parent's end of
    ``parent_alive`` closes (its run in flight is lost, as a killed study's
    runs in flight are).

    Args:
        parent_alive: The read end of a pipe whose only write end the parent
            holds; it reads EOF once the parent has exited, however it died.
    """
    torch.set_num_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # The parent has reported any plugin that does not load; each worker would again.
    warnings.simplefilter("ignore", PluginWarning)
    threading.Thread(target=_exit_with_parent, args=(parent_alive,), daemon=True).start()


def _exit_with_parent(parent_alive: Connection) -> None:
    with contextlib.suppress(EOFError, OSError):
        parent_alive.recv()  # nothing is ever sent: this returns only at EOF
    os._exit(1)
