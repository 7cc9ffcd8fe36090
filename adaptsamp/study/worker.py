"""What runs in a worker: execute one run, write its file, return a small outcome.

This module is all a worker process needs, whatever the executor (local pool,
Dask cluster): :func:`run_one` is shipped by reference, with the calling
process's component registrations, writes the run's table and its record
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
from typing import Any, Literal

import torch

from adaptsamp.registry import PluginWarning
from adaptsamp.runs import RunSpec, simulate
from adaptsamp.study.registrations import Registration, install
from adaptsamp.study.storage import write_run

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
        sha256: Checksum of its file, if done.
    """

    run_id: str
    status: Status
    samples: int | None
    seconds: float
    worker: str
    max_rss_mb: float | None
    error: str | None = None
    traceback: str | None = None
    sha256: str | None = None


def run_one(
    spec: RunSpec,
    out: str,
    components: tuple[Registration, ...] = (),
    created: str | None = None,
) -> RunOutcome:
    """Execute ``spec`` and write its maps, record and table atomically under study directory
    ``out`` (the table last: it is there only if the others are).

    A run that raises is reported as failed rather than raised, so one bad run
    never stops the others; only a dying worker surfaces through the executor.

    Args:
        spec: The run.
        out: The study directory.
        components: The calling process's registrations, added where missing.
        created: When the study began (kept in the run's record, so that a lost
            manifest can be rebuilt with it).
    """
    start = time.perf_counter()
    try:
        install(components)
        record = simulate(spec)
        record.check_finite()  # nothing non-finite reaches the files unflagged
        frame = record.to_frame()
        seconds = time.perf_counter() - start
        report: dict[str, Any] = {
            "seconds": seconds,
            "worker": _worker(),
            "max_rss_mb": peak_rss_mb(),
        }
        extra = {"created": created} if created else {}
        written = write_run(
            frame, Path(out), spec.run_id, {**report, **extra}, maps=record.maps_table()
        )
    except Exception as err:  # a run's failure is data, recorded in the manifest
        return RunOutcome(
            run_id=spec.run_id,
            status="failed",
            samples=None,
            seconds=time.perf_counter() - start,
            worker=_worker(),
            max_rss_mb=peak_rss_mb(),
            error=f"{type(err).__name__}: {err}",
            traceback="".join(traceback.format_exception(err)),
        )
    return RunOutcome(spec.run_id, "done", written.rows, **report, sha256=written.sha256)


def _worker() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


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

    The parent decides what an interrupt means (stop submitting, give the runs
    in flight a grace period to finish and be written, then end the workers).
    SIGTERM keeps its default, so the pool can end its workers when one of
    them dies. A pool worker holds both ends of its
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
