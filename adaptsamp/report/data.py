"""A study directory opened for figures: its manifest, run specs, tables, and one run's files."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd

from adaptsamp.report.scene import Scene, scene_of
from adaptsamp.study import ConfigError, RunSpec, StudyResults, expand, parse_study
from adaptsamp.study.manifest import MANIFEST, Manifest, RunEntry, read_manifest, run_lines
from adaptsamp.study.results import collect
from adaptsamp.study.storage import (
    MAPS_DIR,
    RUNS_DIR,
    maps_path,
    read_maps,
    read_run,
    run_done,
    run_path,
)

#: Shortest run-id prefix accepted for a run.
MIN_PREFIX = 4


class AmbiguousRun(ConfigError):
    """A run-id prefix that names no one run: too short, or matching several.

    Args:
        message: The problem, one line.
        matches: The runs the prefix matches, in study order.
    """

    def __init__(self, message: str, matches: list[RunEntry]) -> None:
        super().__init__(message)
        self.matches = matches

    def listing(self, most: int = 10) -> list[str]:
        """The matching runs, one line each (at most ``most``, then a count)."""
        lines = run_lines(self.matches[:most])
        if len(self.matches) > most:
            lines.append(f"... and {len(self.matches) - most} more (adaptsamp runs DIR PREFIX)")
        return lines


@dataclass(frozen=True)
class RunMaps:
    """The posterior maps kept for one run.

    Args:
        samples: `m` samples after which a map was kept, increasing.
        mean: `m x c` posterior means on the candidates.
        variance: `m x c` posterior variances on the candidates.
    """

    samples: np.ndarray
    mean: np.ndarray
    variance: np.ndarray

    def index_at(self, sample: int) -> int:
        """Index of the latest map kept at or before ``sample`` (the first if none is)."""
        return max(int(np.searchsorted(self.samples, sample, side="right")) - 1, 0)


@dataclass(frozen=True)
class RunData:
    """Everything the figures of one run draw.

    Args:
        entry: The run's manifest entry (scenario, variant, source, trial, ...).
        spec: Its resolved spec.
        rows: Its table, one row per sample.
        maps: Its posterior maps.
        scene: Truth, candidates, sources and partition, rebuilt from the spec.
    """

    entry: RunEntry
    spec: RunSpec
    rows: pd.DataFrame
    maps: RunMaps
    scene: Scene

    @property
    def run_id(self) -> str:
        """The run's id."""
        return self.entry.run_id

    @property
    def variant(self) -> str:
        """The variant's label as the run file records it (an opaque string)."""
        return str(self.rows["variant"].iloc[0])

    def clamp(self, sample: int | None) -> int:
        """``sample``, or the run's last one if None or beyond its end."""
        last = int(self.rows["sample"].iloc[-1])
        return last if sample is None else min(sample, last)

    def time_at(self, sample: int) -> float:
        """The run's time (s) right after ``sample``."""
        row = self.rows.iloc[int(np.searchsorted(self.rows["sample"], sample))]
        return float(row["time_s"])

    def team_at(self, sample: int) -> np.ndarray:
        """`r x 2` positions of the team right after ``sample``."""
        row = self.rows.iloc[int(np.searchsorted(self.rows["sample"], sample))]
        return np.column_stack([row["team_x"], row["team_y"]])

    def title(self) -> str:
        """``scenario, variant, source (x, y), trial t``."""
        e = self.entry
        source = "" if e.source is None else f", source ({e.source[0]:g}, {e.source[1]:g})"
        return f"{e.scenario}, {self.variant}{source}, trial {e.trial}"


@dataclass(frozen=True)
class Study:
    """A study directory opened for figures (cheap: the run files are read on demand).

    Args:
        out: The study directory.
        label: How figures and tables name it (its name unless told otherwise).
        manifest: Its manifest.
        specs: The spec of every run its config expands to, by run id.
    """

    out: Path
    label: str
    manifest: Manifest
    specs: dict[str, RunSpec] = field(repr=False)

    @cached_property
    def results(self) -> StudyResults:
        """Its complete runs' tables (read once, on first use)."""
        return collect(self.out, self.manifest)

    @cached_property
    def entries(self) -> dict[str, RunEntry]:
        """Manifest entries by run id."""
        return {r.run_id: r for r in self.manifest.runs}

    @property
    def steps(self) -> pd.DataFrame:
        """One row per sample of every complete run, in study order."""
        return self.results.steps

    @cached_property
    def complete(self) -> list[RunEntry]:
        """Runs with complete files, in study order (from the files' presence: no run is read)."""
        return [r for r in self.manifest.runs if run_done(self.out, r.run_id)]

    @cached_property
    def scenarios(self) -> list[str]:
        """Scenarios with complete runs, in study order."""
        return list(dict.fromkeys(r.scenario for r in self.complete))

    @cached_property
    def variants(self) -> list[str]:
        """Variant labels with complete runs, in study order."""
        return list(dict.fromkeys(self.steps["variant"])) if len(self.steps) else []

    @cached_property
    def missing(self) -> list[RunEntry]:
        """Runs without complete files (failed, not run yet, or files lost), in study order."""
        complete = {r.run_id for r in self.complete}
        return [r for r in self.manifest.runs if r.run_id not in complete]

    @cached_property
    def units(self) -> dict[str, str]:
        """The unit of each scenario's field (the unit its field declares), by scenario
        in study order; a scenario may have its own field (``scenarios.S.field``)."""
        firsts: dict[str, RunSpec] = {}
        for spec in self.specs.values():
            firsts.setdefault(spec.scenario, spec)
        return {scenario: scene_of(spec).unit for scenario, spec in firsts.items()}

    def unit_of(self, scenario: str) -> str:
        """The unit of the values of ``scenario``'s field (``""`` if it has none)."""
        return self.units.get(scenario, "")

    @property
    def unit(self) -> str | None:
        """The one unit of every scenario's field, or None if the scenarios' differ."""
        found = set(self.units.values())
        if len(found) > 1:
            return None
        return found.pop() if found else ""

    @cached_property
    def sources(self) -> list[tuple[float, float] | None]:
        """Source positions of the complete runs, in study order (None: a field without)."""
        final = self.final_rows()
        pairs = zip(final["source_x"], final["source_y"], strict=True)
        return list(
            dict.fromkeys(None if math.isnan(x) else (float(x), float(y)) for x, y in pairs)
        )

    @cached_property
    def trials(self) -> list[int]:
        """Trials of the complete runs, in increasing order."""
        return sorted({int(t) for t in self.final_rows()["trial"]})

    def final_rows(self) -> pd.DataFrame:
        """The last row of every complete run."""
        return self.steps.groupby("run_id", sort=False).tail(1)

    def representative(
        self,
        scenario: str,
        variant: str,
        source: tuple[float, float] | None = None,
        trial: int | None = None,
    ) -> str | None:
        """The run shown for (scenario, variant) in the map figures, or None if it has none.

        By default the first source and trial of the study, the same cell for
        every variant, so the variants are compared on the same truth and the
        same opening (common random numbers); a variant whose run of that cell
        is missing has none.
        """
        final = self.final_rows()
        runs = final[(final["scenario"] == scenario) & (final["variant"] == variant)]
        source = source if source is not None else self.sources[0]
        if source is None:
            runs = runs[runs["source_x"].isna()]
        else:
            near = np.isclose(runs["source_x"], source[0]) & np.isclose(runs["source_y"], source[1])
            runs = runs[near]
        runs = runs[runs["trial"] == (trial if trial is not None else self.trials[0])]
        return None if runs.empty else str(runs["run_id"].iloc[0])

    def resolve(self, ref: str) -> str:
        """The run id that ``ref`` (a run id or a unique prefix of one) names.

        A prefix must have :data:`MIN_PREFIX` characters at least, so a slip of
        the keyboard names no run by chance; a prefix that is too short or
        matches several runs is refused with the runs it matches listed.

        Raises:
            ConfigError: If no run, or more than one, matches.
        """
        if ref in self.entries:
            return ref
        matches = [r for r in self.entries if r.startswith(ref)] if ref else []
        if len(matches) == 1 and len(ref) >= MIN_PREFIX:
            return matches[0]
        if matches:
            why = (
                f"{len(matches)} runs of {self.out} start so"
                if len(ref) >= MIN_PREFIX
                else f"a prefix needs {MIN_PREFIX} characters at least; "
                f"{len(matches)} {'run starts' if len(matches) == 1 else 'runs start'} so"
            )
            raise AmbiguousRun(
                f"run {ref!r}: {why}; give more of its id", [self.entries[r] for r in matches]
            )
        raise ConfigError(
            f"run {ref!r}: no such run in {self.out} ({len(self.entries)} runs; "
            f"`adaptsamp runs {self.out}` lists them)"
        )

    def spec_of(self, entry: RunEntry) -> RunSpec | None:
        """The spec of a manifest entry: by its run id, or else by its cell (scenario,
        variant, source, trial) for runs written by a version of adaptsamp whose ids
        differ; the truth, candidates and cells a figure needs are the config's."""
        spec = self.specs.get(entry.run_id)
        if spec is not None:
            return spec
        return self._by_cell.get(_cell(entry.scenario, entry.variant, entry.source, entry.trial))

    @cached_property
    def _by_cell(self) -> dict[tuple, RunSpec]:
        return {
            _cell(s.scenario, s.info()["variant"], s.source, s.trial): s
            for s in self.specs.values()
        }

    def run(self, run_id: str) -> RunData:
        """Read one complete run's files and rebuild its scene.

        Raises:
            ConfigError: If the run is not complete or its spec is unknown.
        """
        entry = self.entries[run_id]
        if not run_done(self.out, run_id):
            state = entry.status if entry.status != "done" else "missing its files"
            raise ConfigError(f"run {run_id} of {self.out}: {state}, nothing to draw")
        spec = self.spec_of(entry)
        if spec is None:
            raise ConfigError(
                f"run {run_id}: the manifest's config no longer expands to it "
                "(written by another version of adaptsamp?)"
            )
        samples, mean, variance = read_maps(maps_path(self.out, run_id))
        return RunData(
            entry,
            spec,
            read_run(run_path(self.out, run_id)),
            RunMaps(samples, mean, variance),
            scene_of(spec),
        )


def _cell(scenario: str, variant: str, source, trial: int) -> tuple:
    where = None if source is None else tuple(round(float(v), 9) for v in source)
    return (scenario, variant, where, int(trial))


def open_study(out: str | Path, label: str | None = None) -> Study:
    """Open study directory ``out`` for figures.

    Raises:
        ConfigError: If ``out`` is not a study directory.
    """
    out = Path(out)
    if not out.is_dir():
        raise ConfigError(f"{out}: no such directory")
    manifest = read_manifest(out)
    if manifest is None:
        raise ConfigError(f"{out}: no {MANIFEST} here; not a study directory")
    try:
        specs = {s.run_id: s for s in expand(parse_study(manifest.config))}
    except ConfigError as err:
        raise ConfigError(
            f"{out / MANIFEST}: its config is not valid for this version of adaptsamp ({err})"
        ) from None
    return Study(out, label or manifest.study, manifest, specs)


def locate_run(ref: str, study: str | Path | None = None) -> tuple[Study, str]:
    """The study and run id of ``ref``: a run file (or maps file) path, or a run id.

    A run id (or unique prefix) is looked up in ``study`` (default: the
    current directory).

    Raises:
        ConfigError: If ``ref`` names no run.
    """
    path = Path(ref)
    if path.suffix == ".parquet":
        if not path.is_file():
            raise ConfigError(f"{ref}: no such run file")
        if path.parent.name not in (RUNS_DIR, MAPS_DIR):
            raise ConfigError(f"{ref}: not in the {RUNS_DIR}/ folder of a study directory")
        opened = open_study(path.parent.parent)
        return opened, opened.resolve(path.stem)
    opened = open_study(Path(study) if study is not None else Path.cwd())
    return opened, opened.resolve(ref)
