"""A study's results as DataFrames, read back from its directory (run files + manifest)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from adaptsamp.study.errors import ConfigError
from adaptsamp.study.manifest import MANIFEST, Manifest, RunEntry, read_manifest
from adaptsamp.study.storage import read_run, run_done, run_path, write_csv_atomic
from adaptsamp.study.summary import localization, summarize

SUMMARY_CSV = "summary.csv"
LOCALIZATION_CSV = "localization.csv"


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
    """

    out: Path
    manifest: Manifest
    steps: pd.DataFrame
    summary: pd.DataFrame
    localization: pd.DataFrame

    @property
    def failed(self) -> list[RunEntry]:
        """Runs that raised (their error is in the entry)."""
        return self.manifest.with_status("failed")

    @property
    def pending(self) -> list[RunEntry]:
        """Runs that did not run (the executor broke down before them)."""
        return self.manifest.with_status("pending")

    @property
    def ok(self) -> bool:
        """Whether every run of the study is done."""
        return not self.failed and not self.pending


def collect(out: Path, manifest: Manifest) -> StudyResults:
    """Read the run files of ``manifest``'s complete runs and build the tables."""
    frames = [read_run(run_path(out, r.run_id)) for r in manifest.runs if run_done(out, r.run_id)]
    steps = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return StudyResults(out, manifest, steps, summarize(steps), localization(steps))


def write_tables(results: StudyResults) -> None:
    """Write ``summary.csv`` and ``localization.csv`` into the study directory."""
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
