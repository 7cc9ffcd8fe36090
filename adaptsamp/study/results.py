"""A study's results as DataFrames, read back from its directory (run files + manifest).

Only run files found whole and their own (:func:`~adaptsamp.study.storage.inspect_run`)
are read; a bad one is left out, reported by name, and its run counted pending.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from adaptsamp.config.errors import ConfigError, StudyWarning
from adaptsamp.study.manifest import MANIFEST, Manifest, RunEntry, read_manifest
from adaptsamp.study.storage import (
    BadRunFile,
    inspect_run,
    read_run,
    run_path,
    write_csv_atomic,
)
from adaptsamp.study.summary import CHECKPOINTS, RUN_COLUMNS, localization, summarize

SUMMARY_CSV = "summary.csv"
LOCALIZATION_CSV = "localization.csv"
#: What a done run whose file is missing or bad is told (it counts as pending).
NO_FILE = "its run file is missing; rerun the study to run it again"
BAD_FILE = "its run file is bad ({}); rerun the study to run it again"


@dataclass(frozen=True)
class StudyResults:
    """The outcome of a study.

    Args:
        out: The study directory.
        manifest: Its manifest (config, versions, each run's status).
        steps: One row per sample of every complete run, in study order.
        summary: Per (scenario, variant): final samples, RMSE, variance,
            distance, mean and std (:func:`adaptsamp.study.summary.summarize`).
        localization: Per (scenario, variant, checkpoint): percentage of runs
            localised (:func:`adaptsamp.study.summary.localization`).
        bad_files: Run files left out, by run id: why each is not its run's.
    """

    out: Path
    manifest: Manifest
    steps: pd.DataFrame
    summary: pd.DataFrame
    localization: pd.DataFrame
    bad_files: dict[str, str] = field(default_factory=dict)

    @property
    def failed(self) -> list[RunEntry]:
        """Runs that raised (their error is in the entry)."""
        return self.manifest.with_status("failed")

    @property
    def pending(self) -> list[RunEntry]:
        """Runs that did not finish: not run yet, interrupted, not run because the
        executor broke down, or whose file is missing or bad (the entry's error says)."""
        return self.manifest.with_status("pending")

    @property
    def ok(self) -> bool:
        """Whether every run of the study is done."""
        return not self.failed and not self.pending


def collect(out: Path, manifest: Manifest) -> StudyResults:
    """Read the run files of ``manifest``'s done runs and build the tables.

    A done run whose file is missing or bad is left out of the tables, and
    pending, with the reason, in the results' copy of ``manifest``.
    """
    manifest = manifest.model_copy(deep=True)
    frames, done, bad = [], [], {}
    for entry in manifest.with_status("done"):
        try:
            found = inspect_run(out, entry.run_id, entry.sha256)
        except BadRunFile as err:
            path = run_path(out, entry.run_id)
            warnings.warn(f"{path}: {err}; left out of the tables", StudyWarning, stacklevel=2)
            bad[entry.run_id] = str(err)
            found = None
        if found is None:
            reason = bad.get(entry.run_id)
            entry.clear()
            entry.error = BAD_FILE.format(reason) if reason else NO_FILE
            continue
        frame = read_run(run_path(out, entry.run_id))
        if len(frame):  # a run of no samples has no rows, but counts (see summary)
            frames.append(frame)
        done.append(entry)
    steps = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    runs = pd.DataFrame([[r.run_id, r.scenario, r.variant] for r in done], columns=RUN_COLUMNS)
    return StudyResults(
        out,
        manifest,
        steps,
        summarize(steps, runs),
        localization(steps, CHECKPOINTS, runs),
        bad,
    )


def write_tables(results: StudyResults) -> None:
    """Write ``summary.csv`` and ``localization.csv`` into the study directory.

    Raises:
        OutputError: If the directory cannot be written (nothing is left half-written).
    """
    write_csv_atomic(results.summary, results.out / SUMMARY_CSV)
    write_csv_atomic(results.localization, results.out / LOCALIZATION_CSV)


def load_results(out: str | Path) -> StudyResults:
    """The results of the study in directory ``out``, from its run files.

    Raises:
        ConfigError: If ``out`` holds no study.
    """
    out = Path(out)
    manifest = read_manifest(out)
    if manifest is None:
        raise ConfigError(f"{out}: no {MANIFEST} here; not a study directory")
    return collect(out, manifest)
