"""The manifest of a study directory: resolved config, package versions, each run's status.

``manifest.json`` is written atomically when a study starts and as its runs
finish, so it is a faithful, at most a second old, account of a study that
was killed. The run files stay the truth about what is done: a resumed study
re-reads them (and each one's record), and the manifest follows; a deleted
manifest is rebuilt from them, its runs' outcomes and its creation time taken
from their records; so is an unreadable one (garbage, cut short), which is first
set aside beside it (:func:`set_aside`) rather than lost.
"""

from __future__ import annotations

import json
import platform
import time
import warnings
from collections.abc import Collection, Iterable
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError, computed_field

from adaptsamp.config.errors import ConfigError, StudyWarning
from adaptsamp.config.schema import Point, StudyConfig
from adaptsamp.runs import RunSpec
from adaptsamp.study.storage import RunFile, write_text_atomic
from adaptsamp.study.worker import RunOutcome, Status

MANIFEST = "manifest.json"
MANIFEST_VERSION = 1
#: Packages whose versions can change a run's numbers.
VERSIONED = (
    "adaptsamp",
    "torch",
    "botorch",
    "gpytorch",
    "numpy",
    "scipy",
    "shapely",
    "pandas",
    "pyarrow",
    "pydantic",
    "distributed",
)
#: What a worker reports about a run, beyond its status.
RESULT_FIELDS = ("samples", "seconds", "worker", "max_rss_mb", "error", "traceback", "sha256")
#: What a run file's record holds of its run's outcome.
RECORDED_FIELDS = ("seconds", "worker", "max_rss_mb")
#: At most one manifest write per this many seconds while runs finish.
WRITE_INTERVAL_S = 1.0


class RunEntry(BaseModel):
    """One run of the study: what it is, and what became of it."""

    model_config = ConfigDict(extra="forbid")
    run_id: str
    scenario: str
    variant: str
    source: Point | None
    trial: int
    seed: int
    status: Status = "pending"
    samples: int | None = None
    seconds: float | None = None
    worker: str | None = None
    max_rss_mb: float | None = None
    error: str | None = None
    traceback: str | None = None
    sha256: str | None = None

    @classmethod
    def of(cls, spec: RunSpec) -> RunEntry:
        """A pending entry for ``spec``."""
        return cls(
            run_id=spec.run_id,
            scenario=spec.scenario,
            variant=spec.label,
            source=spec.source,
            trial=spec.trial,
            seed=spec.seed,
        )

    def clear(self) -> None:
        """Back to pending, forgetting an earlier outcome (its file is gone or was never)."""
        for key in RESULT_FIELDS:
            setattr(self, key, None)
        self.status = "pending"

    def apply(self, outcome: RunOutcome) -> None:
        """Take the status and numbers a worker reported."""
        self.status = outcome.status
        for key in RESULT_FIELDS:
            setattr(self, key, getattr(outcome, key))

    def found(self, file: RunFile) -> None:
        """Done, as its file (checked whole) and its record say.

        What the record lacks (it was lost) is kept from this entry if it
        describes the same file.
        """
        same = self.status == "done" and self.sha256 == file.sha256
        self.status, self.error, self.traceback = "done", None, None
        for key in RECORDED_FIELDS:
            if key in file.record or not same:
                setattr(self, key, file.record.get(key))
        self.samples, self.sha256 = file.rows, file.sha256


class Manifest(BaseModel):
    """The contents of ``manifest.json``."""

    model_config = ConfigDict(extra="ignore")
    manifest_version: int = MANIFEST_VERSION
    study: str
    created: str
    updated: str
    config: dict[str, Any]
    versions: dict[str, str]
    invocation: dict[str, Any]
    rebuilt: str | None = None
    runs: list[RunEntry]

    @computed_field  # type: ignore[prop-decorator]
    @property
    def counts(self) -> dict[str, int]:
        """How many runs have each status (and in all)."""
        counts = {"total": len(self.runs), "done": 0, "failed": 0, "pending": 0}
        for run in self.runs:
            counts[run.status] += 1
        return counts

    def with_status(self, status: Status) -> list[RunEntry]:
        """The runs that have ``status``, in study order."""
        return [r for r in self.runs if r.status == status]


def now() -> str:
    """The time, to the second, in UTC (ISO 8601)."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def package_versions() -> dict[str, str]:
    """Versions of Python and of the packages a run's numbers depend on."""
    found = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return found


class BadManifestError(ConfigError):
    """A ``manifest.json`` that exists but does not read as a manifest."""


def read_manifest(out: Path) -> Manifest | None:
    """The manifest of study directory ``out``, or None if it has none.

    Raises:
        BadManifestError: If the file exists but is not a manifest.
    """
    path = out / MANIFEST
    if path.is_symlink() or not path.is_file():
        return None
    try:
        return Manifest.model_validate(json.loads(path.read_text(encoding="utf-8")))
    except (OSError, ValueError, ValidationError, RecursionError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise BadManifestError(f"{path}: not a readable manifest ({first[:200]})") from None


def set_aside(out: Path) -> Path:
    """Rename an unreadable ``out/manifest.json`` to a name of its own beside it; that name.

    Raises:
        OSError: If it cannot be renamed.
    """
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    aside = out / f"{MANIFEST}.bad-{stamp}"
    n = 1
    while aside.exists() or aside.is_symlink():
        n += 1
        aside = out / f"{MANIFEST}.bad-{stamp}-{n}"
    (out / MANIFEST).rename(aside)
    return aside


def warn_if_versions_changed(out: Path, previous: Manifest | None) -> None:
    """Warn when a study is resumed with other package versions than it was begun with.

    Its finished runs are kept (a run's id changes with the algorithm version,
    not with a library's), so the warning says which versions differ.
    """
    if previous is None:
        return
    now = package_versions()
    changed = [
        f"{name} {was} -> {now.get(name, 'absent')}"
        for name, was in previous.versions.items()
        if now.get(name) != was
    ]
    if changed:
        warnings.warn(
            f"--out {out}: resuming a study begun with other package versions "
            f"({'; '.join(changed)}); its finished runs are kept",
            StudyWarning,
            stacklevel=2,
        )


def check_same_study(
    out: Path, previous: Manifest | None, runs: list[RunSpec], on_disk: Collection[str] = ()
) -> None:
    """Refuse to replace a study's manifest by one that drops some of its runs.

    A study that keeps every run of the one in ``out`` (the same study, or one
    extended with more trials, sources or variants) reuses its run files.

    Args:
        out: The study directory.
        previous: Its manifest, if it has one.
        runs: The runs of the study about to start.
        on_disk: Run ids of the run files in ``out`` (what a directory whose
            manifest was lost holds).

    Raises:
        ConfigError: If ``out`` holds a study with runs that this one lacks.
    """
    ids = {r.run_id for r in runs}
    if previous is not None:
        old = {r.run_id for r in previous.runs}
        lost = old - ids
        if lost:
            raise ConfigError(
                f"--out {out}: holds another study ({previous.study!r}; {len(lost)} of its "
                f"{len(old)} runs are not in this one); use another --out to keep both"
            )
    stray = set(on_disk) - ids
    if stray:
        raise ConfigError(
            f"--out {out}: holds {len(stray)} run files of another study (its manifest.json "
            "is gone); use another --out to keep both"
        )


def new_manifest(
    study: StudyConfig,
    runs: list[RunSpec],
    previous: Manifest | None,
    invocation: dict[str, Any],
    created: str | None = None,
) -> Manifest:
    """The manifest of a starting invocation: every run pending, earlier results kept.

    Args:
        study: The study.
        runs: Its runs.
        previous: The manifest found in the directory, if any.
        invocation: How this invocation runs them (executor, jobs, scheduler).
        created: When the study began, if known without ``previous`` (from its
            run files' records, when its manifest was lost).
    """
    kept = {r.run_id: r for r in previous.runs} if previous else {}
    entries = []
    for spec in runs:
        entry = RunEntry.of(spec)
        old = kept.get(spec.run_id)
        if old is not None and old.status == "done":
            entry = old.model_copy()
        entries.append(entry)
    stamp = now()
    return Manifest(
        study=study.name,
        created=previous.created if previous else (created or stamp),
        rebuilt=previous.rebuilt if previous else (stamp if created else None),
        updated=stamp,
        config=study.model_dump(mode="json"),
        versions=package_versions(),
        invocation=invocation,
        runs=entries,
    )


class ManifestWriter:
    """Keeps a study's manifest up to date on disk while its runs finish.

    Args:
        path: Where the manifest lives (``DIR/manifest.json``).
        manifest: The manifest to keep; entries are updated in place.
        interval_s: Minimum seconds between writes (the final :meth:`flush`
            always writes).
    """

    def __init__(self, path: Path, manifest: Manifest, interval_s: float = WRITE_INTERVAL_S):
        self.path = path
        self.manifest = manifest
        self.interval_s = interval_s
        self._entries = {r.run_id: r for r in manifest.runs}
        self._written = float("-inf")

    def entry(self, run_id: str) -> RunEntry:
        """The entry of ``run_id``."""
        return self._entries[run_id]

    def mark_done(self, file: RunFile) -> None:
        """Record a run whose file is already whole (kept from an earlier invocation)."""
        self._entries[file.run_id].found(file)

    def record(self, outcome: RunOutcome) -> None:
        """Take a worker's outcome; write the manifest if the last write is old enough."""
        self._entries[outcome.run_id].apply(outcome)
        if time.monotonic() - self._written >= self.interval_s:
            self.flush()

    def flush(self) -> None:
        """Write the manifest now."""
        self.manifest.updated = now()
        write_text_atomic(self.manifest.model_dump_json(indent=1) + "\n", self.path)
        self._written = time.monotonic()


def run_lines(entries: Iterable[RunEntry]) -> list[str]:
    """One aligned line per run: id, status, samples, scenario, variant, source, trial."""
    rows = [
        (
            e.run_id,
            e.status,
            "" if e.samples is None else str(e.samples),
            e.scenario,
            e.variant,
            "none" if e.source is None else f"({e.source[0]:g}, {e.source[1]:g})",
            str(e.trial),
        )
        for e in entries
    ]
    if not rows:
        return []
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    right = {2}  # numbers right-aligned
    return [
        "  ".join(
            cell.rjust(w) if k in right else cell.ljust(w)
            for k, (cell, w) in enumerate(zip(row, widths, strict=True))
        ).rstrip()
        for row in rows
    ]
