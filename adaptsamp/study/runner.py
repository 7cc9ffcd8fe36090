"""Running a whole study: resolve, expand, skip what is done, execute the rest, tabulate.

This is the one code path behind ``adaptsamp run`` and :func:`run_study`.
Resuming is the same call again: a run is done iff its files (table and maps) are complete, so
a study killed at any moment loses at most the runs in flight, and a rerun
computes exactly those (each run is bit-for-bit the same wherever it runs).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import BrokenExecutor, CancelledError, Executor, Future, as_completed
from pathlib import Path
from typing import Any

from tqdm import tqdm

from adaptsamp.study.config import StudyConfig
from adaptsamp.study.errors import ConfigError
from adaptsamp.study.executors import open_executor
from adaptsamp.study.loading import apply_overrides, load_study, parse_study
from adaptsamp.study.manifest import (
    MANIFEST,
    ManifestWriter,
    check_same_study,
    new_manifest,
    read_manifest,
    warn_if_versions_changed,
)
from adaptsamp.study.results import StudyResults, collect, write_tables
from adaptsamp.study.runs import RunSpec, check, expand
from adaptsamp.study.storage import MAPS_DIR, RUNS_DIR, clean_stale, run_done
from adaptsamp.study.worker import run_one

StudySource = StudyConfig | Mapping[str, Any] | str | Path
#: What a run done elsewhere whose file this process cannot see is told.
NOT_VISIBLE = (
    "not visible: a worker wrote the file where this process cannot see it; "
    "is --out on a filesystem every worker shares?"
)
#: What a run that never started because its executor broke down is told.
NOT_RUN = "not run: the executor broke down ({}); rerun the same command to resume"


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
    """Refuse a study directory that cannot be one (a file, or under a file).

    Raises:
        ConfigError: Naming the path.
    """
    for path in (out, *out.parents):
        if path.exists():
            if not path.is_dir():
                where = "" if path == out else f"{path} "
                raise ConfigError(f"--out {out}: {where}is a file, not a directory")
            return


def run_study(
    config: StudySource,
    out: str | Path,
    jobs: int | None = None,
    *,
    executor: str = "process",
    scheduler: str | None = None,
    overrides: Sequence[str] = (),
    progress: bool = True,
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
        progress: Show a progress bar on stderr.

    Returns:
        The results; runs that raised are in ``.failed``, with their errors.

    Raises:
        ConfigError: On bad input of any kind, before anything is written
            (messages name CLI options, ``--out`` for ``out`` and so on).
        KeyboardInterrupt: After the runs in flight have finished and the
            manifest is written; rerunning resumes.
    """
    study = resolve_study(config, overrides)
    runs = expand(study)
    check(runs)
    out = Path(out).expanduser().resolve()
    check_out(out)
    previous = read_manifest(out) if out.is_dir() else None
    check_same_study(out, previous, runs)
    warn_if_versions_changed(out, previous)
    invocation = {"executor": executor, "jobs": jobs, "scheduler": scheduler}
    with open_executor(executor, jobs, scheduler) as pool:
        # Nothing is written before here: every check above may still refuse.
        for files in (RUNS_DIR, MAPS_DIR):
            (out / files).mkdir(parents=True, exist_ok=True)
            clean_stale(out / files)
        writer = ManifestWriter(out / MANIFEST, new_manifest(study, runs, previous, invocation))
        todo = _not_done(out, runs, writer)
        writer.flush()
        bar = _bar(study.name, len(runs), len(runs) - len(todo), progress)
        _execute(pool, todo, out, writer, bar)
    _check_visible(out, writer)
    results = collect(out, writer.manifest)
    write_tables(results)
    return results


def _not_done(out: Path, runs: list[RunSpec], writer: ManifestWriter) -> list[RunSpec]:
    todo = []
    for spec in runs:
        if run_done(out, spec.run_id):
            writer.mark_done(spec.run_id)
        else:
            writer.entry(spec.run_id).clear()
            todo.append(spec)
    return todo


def _bar(name: str, total: int, done: int, enabled: bool) -> tqdm:
    return tqdm(
        total=total, initial=done, desc=name, unit="run", disable=not enabled, dynamic_ncols=True
    )


def _execute(
    pool: Executor, todo: list[RunSpec], out: Path, writer: ManifestWriter, bar: tqdm
) -> None:
    """Submit every run, record each outcome as it comes, stop cleanly on Ctrl-C."""
    futures: dict[Future, RunSpec] = {}
    failed = 0
    try:
        for spec in todo:
            futures[pool.submit(run_one, spec, str(out))] = spec
        for future in as_completed(futures):
            failed += _record(future, futures[future], writer)
            bar.update()
            if failed:
                bar.set_postfix_str(f"{failed} failed", refresh=False)
    except KeyboardInterrupt:
        _drain(futures, writer)
        raise
    finally:
        bar.close()
        writer.flush()


def _record(future: Future, spec: RunSpec, writer: ManifestWriter) -> int:
    """Record one finished future; 1 if its run failed."""
    try:
        outcome = future.result()
    except (BrokenExecutor, CancelledError) as err:
        # The run never got a fair chance; it stays pending for the rerun.
        writer.entry(spec.run_id).error = NOT_RUN.format(type(err).__name__)
        return 0
    except Exception as err:  # the executor lost the run (e.g. a Dask worker kept dying)
        entry = writer.entry(spec.run_id)
        entry.status, entry.error = "failed", f"{type(err).__name__}: {err}"
        return 1
    writer.record(outcome)
    return int(outcome.status == "failed")


def _check_visible(out: Path, writer: ManifestWriter) -> None:
    """Runs reported done must have their file here, or the tables would silently lack them."""
    lost = [r for r in writer.manifest.runs if r.status == "done" and not run_done(out, r.run_id)]
    for entry in lost:
        entry.clear()
        entry.error = NOT_VISIBLE
    if lost:
        writer.flush()


def _drain(futures: dict[Future, RunSpec], writer: ManifestWriter) -> None:
    """After an interrupt: drop the runs not started, record those in flight as they end."""
    running = [f for f in futures if not f.cancel()]
    for future in as_completed(running):
        _record(future, futures[future], writer)
