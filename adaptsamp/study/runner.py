"""Running a whole study: resolve, expand, skip what is done, execute the rest, tabulate.

This is the one code path behind ``adaptsamp run`` and :func:`run_study`.
Resuming is the same call again: a run is done iff its files (table and maps)
are whole and its own (checked against its record), so a study killed at any moment loses at
most the runs in flight, and a rerun computes exactly those (each run is
bit-for-bit the same wherever it runs). A file found bad is reported by name
and run again.

One study at a time holds a directory (:mod:`adaptsamp.study.lock`). An
interrupt (Ctrl-C, SIGTERM from the CLI) stops submitting runs, gives those
in flight ``grace_s`` seconds to finish and be recorded, then abandons the
rest (the manifest says which); a second interrupt abandons them at once.
"""

from __future__ import annotations

import math
import time
import warnings
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import BrokenExecutor, CancelledError, Executor, Future
from pathlib import Path
from queue import Empty, SimpleQueue
from typing import Any

from tqdm import tqdm

from adaptsamp.config.errors import ConfigError, OutputError, StudyInterrupted, StudyWarning
from adaptsamp.config.loading import apply_overrides, load_study, parse_study
from adaptsamp.config.schema import StudyConfig
from adaptsamp.runs import RunSpec, check, expand
from adaptsamp.study.executors import open_executor
from adaptsamp.study.lock import StudyLock
from adaptsamp.study.manifest import (
    MANIFEST,
    BadManifestError,
    Manifest,
    ManifestWriter,
    check_same_study,
    new_manifest,
    read_manifest,
    set_aside,
    warn_if_versions_changed,
)
from adaptsamp.study.registrations import registrations, used_components
from adaptsamp.study.results import StudyResults, collect, write_tables
from adaptsamp.study.storage import (
    MAPS_DIR,
    RUNS_DIR,
    BadRunFile,
    clean_stale,
    inspect_run,
    read_records,
    remove_run,
    run_done,
    run_path,
)
from adaptsamp.study.worker import run_one

StudySource = StudyConfig | Mapping[str, Any] | str | Path
#: What a run done elsewhere whose file this process cannot see is told.
NOT_VISIBLE = (
    "not visible: a worker wrote the file where this process cannot see it; "
    "is --out on a filesystem every worker shares?"
)
#: What a run that never started because its executor broke down is told.
NOT_RUN = "not run: the executor broke down ({}); rerun the same command to resume"
#: What a run in flight when the study was interrupted, and not finished in time, is told.
ABANDONED = "abandoned: in flight when the study was interrupted; rerun the same command"
#: Seconds the runs in flight get to finish after an interrupt.
GRACE_S = 10.0
#: Seconds between checks for an interrupt while waiting on runs.
POLL_S = 0.5


def resolve_study(config: StudySource, overrides: Sequence[str] = ()) -> StudyConfig:
    """A validated study from a config object, a mapping or a YAML path, plus overrides."""
    if isinstance(config, (str, Path)):
        return load_study(config, list(overrides))
    if isinstance(config, StudyConfig):
        if not overrides:
            return config
        config = config.model_dump(mode="json")
    return parse_study(apply_overrides(dict(config), list(overrides)))


def check_out(out: Path) -> None:
    """Refuse a study directory that cannot be one (a file, or under a file), or whose own
    directories (``runs``, ``maps``) are symbolic links or not directories: a study writes,
    cleans up and deletes in them, so they must be the study's own.

    Raises:
        ConfigError: Naming the path.
    """
    for path in (out, *out.parents):
        if path.exists():
            if not path.is_dir():
                where = "" if path == out else f"{path} "
                raise ConfigError(f"--out {out}: {where}is a file, not a directory")
            break
    problem = own_directories_problem(out)
    if problem is not None:
        raise ConfigError(problem)


def own_directories_problem(out: Path) -> str | None:
    """What is wrong with the study's own directories under ``out``, or None."""
    for name in (RUNS_DIR, MAPS_DIR):
        path = out / name
        if path.is_symlink():
            return (
                f"--out {out}: {path} is a symbolic link; a study writes and deletes files "
                "in its own directories only (remove the link, or use another --out)"
            )
        if path.exists() and not path.is_dir():
            return f"--out {out}: {path} is not a directory (remove it, or use another --out)"
    return None


def _check_grace(grace_s: float) -> None:
    if isinstance(grace_s, bool) or not isinstance(grace_s, (int, float)):
        raise ConfigError(f"--grace: must be a number of seconds >= 0, got {grace_s!r}")
    if not (math.isfinite(grace_s) and grace_s >= 0):
        raise ConfigError(f"--grace: must be a number of seconds >= 0, got {grace_s!r}")


def run_study(
    config: StudySource,
    out: str | Path,
    jobs: int | None = None,
    *,
    executor: str = "process",
    scheduler: str | None = None,
    overrides: Sequence[str] = (),
    progress: bool = True,
    grace_s: float = GRACE_S,
) -> StudyResults:
    """Run every run of a study that is not done yet, then write its tables.

    Args:
        config: A :class:`StudyConfig`, a mapping in the YAML schema, or the
            path of a YAML file.
        out: The study directory (created; reused to resume).
        jobs: Worker processes of the local pool (default: every core).
        executor: A name in :data:`adaptsamp.study.executors.EXECUTORS`
            (``process``, ``serial``, ``dask``).
        scheduler: The Dask scheduler address, for ``executor="dask"``.
        overrides: ``key.path=value`` settings applied to the config.
        progress: Show a progress bar on stderr (it counts the runs done).
        grace_s: After an interrupt, seconds the runs in flight get to finish.

    Returns:
        The results; runs that raised are in ``.failed``, runs that did not run
        (the executor broke down, an interrupt) in ``.pending``; ``.ok`` only
        if every run is done.

    Raises:
        ConfigError: On bad input of any kind, before anything is written
            (messages name CLI options, ``--out`` for ``out`` and so on).
        OutputError: If ``out`` cannot be written, or another study holds it.
        StudyInterrupted: After the runs in flight have finished or been
            abandoned and the manifest is written; rerunning resumes.
    """
    study = resolve_study(config, overrides)
    runs = expand(study)
    check(runs, study)
    _check_grace(grace_s)
    out = Path(out).expanduser().resolve()
    check_out(out)
    if out.is_dir():  # refused before anything is written; checked again under the lock
        try:
            previous = read_manifest(out)
        except BadManifestError:  # set aside and rebuilt under the lock
            previous = None
        check_same_study(out, previous, runs, _on_disk(out))
        warn_if_versions_changed(out, previous)
    used = used_components(runs)
    invocation = {"executor": executor, "jobs": jobs, "scheduler": scheduler}
    with open_executor(executor, jobs, scheduler) as pool:
        shipped = () if getattr(pool, "shares_process", False) else registrations(used)
        # Nothing is written before here: every check above may still refuse.
        with StudyLock(out):
            writer, todo = _start(out, study, runs, invocation)
            bar = _bar(study.name, len(runs), len(runs) - len(todo), progress)
            submit = _submitter(pool, out, shipped, writer.manifest.created)
            abandon = getattr(pool, "abandon", None)
            _execute(submit, todo, writer, bar, grace_s, _Abandon(out, abandon))
            _reconcile(out, writer)
            results = collect(out, writer.manifest)
            write_tables(results)
    return results


def _on_disk(out: Path) -> set[str]:
    return {p.stem for p in (out / RUNS_DIR).glob("*.parquet")}


def _start(
    out: Path, study: StudyConfig, runs: list[RunSpec], invocation: dict[str, Any]
) -> tuple[ManifestWriter, list[RunSpec]]:
    """Under the lock: clean up, (re)build the manifest, find the runs still to do."""
    problem = own_directories_problem(out)  # again: it may have changed before the lock
    if problem is not None:
        raise OutputError(problem)
    try:
        for files in (RUNS_DIR, MAPS_DIR):
            (out / files).mkdir(exist_ok=True)
    except OSError as err:
        raise OutputError(f"--out {out}: cannot write there ({err.strerror or err})") from None
    for directory in (out, out / RUNS_DIR, out / MAPS_DIR):
        clean_stale(directory)
    previous, why = _previous_manifest(out)
    check_same_study(out, previous, runs, _on_disk(out))
    created = None
    if previous is None:
        records = read_records(out)
        if records or why:
            warnings.warn(
                f"--out {out}: {why or f'no {MANIFEST}'}; rebuilding it from "
                f"{len(records)} run files",
                StudyWarning,
                stacklevel=3,
            )
            created = min((r["created"] for r in records if "created" in r), default=None)
    writer = ManifestWriter(
        out / MANIFEST, new_manifest(study, runs, previous, invocation, created)
    )
    todo = _not_done(out, runs, writer)
    writer.flush()
    return writer, todo


def _previous_manifest(out: Path) -> tuple[Manifest | None, str]:
    """The study's manifest, or None; an unreadable one is set aside (and the reason given)."""
    try:
        return read_manifest(out), ""
    except BadManifestError as bad:
        try:
            aside = set_aside(out)
        except OSError as err:
            raise OutputError(f"{bad}; cannot set it aside ({err.strerror or err})") from None
        return None, f"{MANIFEST} is unreadable, kept aside as {aside.name}"


def _not_done(out: Path, runs: list[RunSpec], writer: ManifestWriter) -> list[RunSpec]:
    """The runs without a whole file of their own; bad files are reported and removed."""
    todo = []
    for spec in runs:
        entry = writer.entry(spec.run_id)
        expected = entry.sha256 if entry.status == "done" else None
        try:
            found = inspect_run(out, spec.run_id, expected)
        except BadRunFile as bad:
            path = run_path(out, spec.run_id)
            warnings.warn(f"{path}: {bad}; running it again", StudyWarning, stacklevel=3)
            remove_run(out, spec.run_id)
            found = None
        if found is None:
            entry.clear()
            todo.append(spec)
        else:
            writer.mark_done(found)
    return todo


def _bar(name: str, total: int, done: int, enabled: bool) -> tqdm:
    return tqdm(
        total=total, initial=done, desc=name, unit="run", disable=not enabled, dynamic_ncols=True
    )


def _submitter(
    pool: Executor, out: Path, shipped: tuple[Any, ...], created: str
) -> Callable[[RunSpec], Future]:
    def submit(spec: RunSpec) -> Future:
        return pool.submit(run_one, spec, str(out), shipped, created)

    return submit


class _Tally:
    """The outcomes recorded so far, and the futures already recorded."""

    def __init__(self, writer: ManifestWriter, bar: tqdm) -> None:
        self.writer, self.bar = writer, bar
        self.counts: Counter[str] = Counter()
        self.recorded: set[Future] = set()

    def record(self, future: Future, spec: RunSpec, stopping: bool = False) -> None:
        status = _record(future, spec, self.writer, stopping)
        self.recorded.add(future)
        self.counts[status] += 1
        if status == "done":
            self.bar.update()
        else:
            text = ", ".join(f"{n} {s}" for s, n in self.counts.items() if s != "done")
            self.bar.set_postfix_str(text.replace("pending", "not run"), refresh=False)


class _Abandon:
    """Ends the runs still in flight, then says which of them finished all the same.

    Args:
        out: The study directory.
        end: The executor's ``abandon()``, if it has one.
    """

    def __init__(self, out: Path, end: Callable[[], None] | None) -> None:
        self.out, self.end = out, end

    def __call__(self, specs: list[RunSpec], writer: ManifestWriter) -> int:
        """Abandon ``specs``; how many had written their file before they were ended."""
        if self.end is not None:
            self.end()
        finished = 0
        for spec in specs:
            try:
                found = inspect_run(self.out, spec.run_id) if self.end is not None else None
            except BadRunFile:
                found = None
            if found is not None:  # it landed in the last moment: done after all
                writer.mark_done(found)
                finished += 1
            else:
                writer.entry(spec.run_id).error = ABANDONED
        return finished


def _execute(
    submit: Callable[[RunSpec], Future],
    todo: list[RunSpec],
    writer: ManifestWriter,
    bar: tqdm,
    grace_s: float,
    abandon: _Abandon,
) -> None:
    """Submit every run, record each outcome as it comes, stop cleanly on an interrupt."""
    futures: dict[Future, RunSpec] = {}
    finished: SimpleQueue[Future] = SimpleQueue()
    tally = _Tally(writer, bar)
    current: RunSpec | None = None
    try:
        for spec in todo:
            current = spec  # an in-process executor runs it inside submit
            future = submit(spec)
            current = None
            futures[future] = spec
            future.add_done_callback(finished.put)
            _drain(finished, futures, tally, block=False)
        while len(tally.recorded) < len(futures):
            _drain(finished, futures, tally, block=True)
    except KeyboardInterrupt:
        raise _stop(futures, finished, tally, current, grace_s, abandon) from None
    finally:
        bar.close()
        writer.flush()


def _drain(
    finished: SimpleQueue[Future], futures: dict[Future, RunSpec], tally: _Tally, block: bool
) -> None:
    """Record the futures that have finished (waiting up to POLL_S for one if ``block``)."""
    try:
        future = finished.get(timeout=POLL_S) if block else finished.get_nowait()
    except Empty:
        return
    while True:
        if future in futures and future not in tally.recorded and not future.cancelled():
            tally.record(future, futures[future])
        try:
            future = finished.get_nowait()
        except Empty:
            return


def _stop(
    futures: dict[Future, RunSpec],
    finished: SimpleQueue[Future],
    tally: _Tally,
    current: RunSpec | None,
    grace_s: float,
    abandon: _Abandon,
) -> StudyInterrupted:
    """After an interrupt: drop the runs not started, give those in flight ``grace_s``."""
    in_flight = [f for f in futures if f not in tally.recorded and not f.cancel()]
    before = tally.counts["done"] + tally.counts["failed"]
    deadline = time.monotonic() + grace_s
    try:
        _drain(finished, futures, tally, block=False)
        while any(f not in tally.recorded for f in in_flight):
            remaining_s = deadline - time.monotonic()
            if remaining_s <= 0:
                break
            try:
                future = finished.get(timeout=min(remaining_s, POLL_S))
            except Empty:
                continue
            if future in futures and future not in tally.recorded and not future.cancelled():
                tally.record(future, futures[future], stopping=True)
    except KeyboardInterrupt:  # a second interrupt: abandon them now
        pass
    unfinished = [futures[f] for f in in_flight if f not in tally.recorded]
    if current is not None:
        unfinished.append(current)
    landed = abandon(unfinished, tally.writer) if unfinished else 0
    kept = tally.counts["done"] + tally.counts["failed"] - before + landed
    return StudyInterrupted(kept, len(unfinished) - landed)


def _record(future: Future, spec: RunSpec, writer: ManifestWriter, stopping: bool = False) -> str:
    """Record one finished future; the run's status (``stopping``: after an interrupt)."""
    try:
        outcome = future.result()
    except (BrokenExecutor, CancelledError) as err:
        # The run never got a fair chance; it stays pending for the rerun. After an
        # interrupt, a pool broken by the same signal (sent to the group) abandoned it.
        entry = writer.entry(spec.run_id)
        entry.error = ABANDONED if stopping else NOT_RUN.format(type(err).__name__)
        return "pending"
    except Exception as err:  # the executor lost the run (e.g. a Dask worker kept dying)
        entry = writer.entry(spec.run_id)
        entry.status, entry.error = "failed", f"{type(err).__name__}: {err}"
        return "failed"
    writer.record(outcome)
    return outcome.status


def _reconcile(out: Path, writer: ManifestWriter) -> None:
    """Hold the manifest to the run files before the tables are made of them.

    A run reported done must have its file here, or the tables would silently
    lack it; a run not reported (its worker died after writing it, say) whose
    whole file is here is done, as its record says.
    """
    changed = False
    for entry in writer.manifest.runs:
        if entry.status == "done" and not run_done(out, entry.run_id):
            entry.clear()
            entry.error = NOT_VISIBLE
            changed = True
        elif entry.status == "pending":
            try:
                found = inspect_run(out, entry.run_id)
            except BadRunFile:
                continue  # left for the next invocation to report and run again
            if found is not None:
                writer.mark_done(found)
                changed = True
    if changed:
        writer.flush()
