"""Writing a study's report: every figure, the tables, ``report.html`` and ``report.md``.

The report is built in a temporary directory beside its destination and
renamed into place once whole, so ``DIR/report/`` is never a partial report
(the old one, then the new one), even if the writer is killed; leftovers of a
killed writer are removed by the next.
"""

from __future__ import annotations

import math
import os
import re
import secrets
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from matplotlib.figure import Figure
from tqdm import tqdm

from adaptsamp.report import formatted_tables, localization_figure, maps, sources, style, timeseries
from adaptsamp.report.data import Study, open_study
from adaptsamp.report.pages import Image, Page, Table, render_html, render_markdown
from adaptsamp.study import ConfigError

REPORT_DIR = "report"
HTML = "report.html"
MARKDOWN = "report.md"
LOCALIZATION_NOTE = (
    "Percentage of runs whose highest posterior mean lies within 1 m of the source, after "
    "10, 25, ... samples, after half of the run's samples and after its last; a run shorter "
    "than a checkpoint is read at its last sample (its map no longer changes)."
)


@dataclass(frozen=True)
class MapSelection:
    """Which run of each (scenario, variant) the map figures show, and at which sample.

    Args:
        source: The source position of the runs shown (default: the study's first).
        trial: Their trial (default: the first).
        at: The sample drawn (default: each run's last; beyond a run's end, its last).
    """

    source: tuple[float, float] | None = None
    trial: int | None = None
    at: int | None = None


@dataclass(frozen=True)
class Report:
    """What :func:`write_report` wrote.

    Args:
        out: The report directory.
        files: Every file in it, in the order written.
        studies: The studies it reports.
        seconds: Wall seconds of each step: ``read <label>``, each figure (drawn
            and rendered) by file stem, ``pages``.
    """

    out: Path
    files: list[Path]
    studies: list[Study]
    seconds: dict[str, float]

    @property
    def html(self) -> Path:
        """The self-contained page."""
        return self.out / HTML


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "x"


def open_studies(dirs: Sequence[str | Path], labels: Sequence[str] | None = None) -> list[Study]:
    """Open the one study to report, or the two to compare, and check they can be.

    Raises:
        ConfigError: No study, no complete run, wrong labels, or two studies
            without a scenario in common.
    """
    if not 1 <= len(dirs) <= 2:
        raise ConfigError(f"report: give one study directory, or two to compare (got {len(dirs)})")
    if labels is not None and len(labels) != len(dirs):
        raise ConfigError(f"--labels: {len(labels)} labels for {len(dirs)} studies")
    studies = [open_study(d, None if labels is None else labels[i]) for i, d in enumerate(dirs)]
    if labels is None and len(studies) == 2 and studies[0].label == studies[1].label:
        studies = [open_study(d, Path(d).resolve().name) for d in dirs]
    if len(studies) == 2 and studies[0].label == studies[1].label:
        raise ConfigError(f"--labels: both studies are labelled {studies[0].label!r}")
    for study in studies:
        if not study.complete:
            raise ConfigError(
                f"{study.out}: none of its {len(study.manifest.runs)} runs is complete; "
                "nothing to report (run the study first)"
            )
    if len(studies) == 2 and not shared_scenarios(studies):
        a, b = studies
        raise ConfigError(
            f"cannot compare {a.label!r} and {b.label!r}: no scenario in common "
            f"({', '.join(a.scenarios)} vs {', '.join(b.scenarios)})"
        )
    if len(studies) == 2:
        check_units(studies)
    return studies


def check_units(studies: Sequence[Study]) -> None:
    """Refuse to compare studies whose fields' values are in different units.

    A comparison draws both studies' RMSE and variances on one axis and
    subtracts them in its table of differences: in different units (dBm
    against g/m³) neither means anything, so it is refused rather than drawn.

    Raises:
        ConfigError: Naming each shared scenario whose units differ.
    """
    a, b = studies
    differ = [
        f"{s}: {_unit_words(a.unit_of(s))} in {a.label!r}, {_unit_words(b.unit_of(s))} in "
        f"{b.label!r}"
        for s in shared_scenarios(studies)
        if a.unit_of(s) != b.unit_of(s)
    ]
    if differ:
        raise ConfigError(
            f"cannot compare {a.label!r} and {b.label!r}: their fields' values are in "
            f"different units ({'; '.join(differ)}); an RMSE or a variance in one unit is no "
            "measure of one in another: report each study on its own"
        )


def _unit_words(unit: str) -> str:
    return unit if unit else "no unit"


def shared_scenarios(studies: Sequence[Study]) -> list[str]:
    """The scenarios every study has, in the first one's order."""
    return [s for s in studies[0].scenarios if all(s in t.scenarios for t in studies[1:])]


def check_selection(studies: Sequence[Study], selection: MapSelection) -> None:
    """Refuse a selection that names no run.

    Raises:
        ConfigError: A bad ``--at``, ``--trial`` or ``--source``.
    """
    if selection.at is not None and selection.at < 1:
        raise ConfigError(f"--at: must be a sample >= 1, got {selection.at}")
    if selection.trial is not None and selection.trial < 0:
        raise ConfigError(f"--trial: must be >= 0, got {selection.trial}")
    if selection.source is not None and not all(math.isfinite(v) for v in selection.source):
        raise ConfigError(f"--source: must be two finite numbers, got {list(selection.source)}")
    if selection.at is not None:
        longest = max(int(s.final_rows()["sample"].max()) for s in studies)
        if selection.at > longest:
            raise ConfigError(
                f"--at: sample {selection.at} is past the end of every run (the longest has "
                f"{longest} samples); a run that ends before --at is drawn at its last"
            )
    for study in studies:
        if selection.source is not None and not any(
            s is not None
            and all(math.isclose(a, b) for a, b in zip(s, selection.source, strict=True))
            for s in study.sources
        ):
            listed = "; ".join("none" if s is None else f"{s[0]:g} {s[1]:g}" for s in study.sources)
            raise ConfigError(
                f"--source: {study.label} has no run with the source at "
                f"{selection.source[0]:g} {selection.source[1]:g}; its sources: {listed}"
            )
        if selection.trial is not None and selection.trial not in study.trials:
            raise ConfigError(
                f"--trial: {study.label} has no trial {selection.trial}; "
                f"its trials: {', '.join(map(str, study.trials))}"
            )


def _map_runs(study: Study, scenario: str, selection: MapSelection) -> list:
    ids = [
        study.representative(scenario, v, selection.source, selection.trial) for v in study.variants
    ]
    return [None if i is None else study.run(i) for i in ids]


def _tasks(
    studies: Sequence[Study], selection: MapSelection
) -> list[tuple[str, str, tuple[str, ...], Callable[[], Figure | None]]]:
    """(file stem, caption, formats, figure) of every figure of the report, in order."""
    scenarios = shared_scenarios(studies)
    labels = " vs ".join(s.label for s in studies)
    tasks: list[tuple[str, str, tuple[str, ...], Callable[[], Figure | None]]] = []
    for scenario in scenarios:
        tasks.append(
            (
                f"metrics_{_safe(scenario)}",
                f"{scenario}: RMSE, mean variance and distance against time ({labels}); "
                "mean over runs, band of one std",
                ("png", "svg"),
                partial(timeseries.metrics_figure, studies, scenario),
            )
        )
    for scenario in scenarios:
        for study in studies:
            stem = f"maps_{_safe(scenario)}" + (
                "" if len(studies) == 1 else f"_{_safe(study.label)}"
            )

            def draw(study=study, scenario=scenario) -> Figure | None:
                runs = _map_runs(study, scenario, selection)
                if all(r is None for r in runs):
                    return None
                return maps.scenario_figure(study, scenario, runs, selection.at)

            tasks.append(
                (
                    stem,
                    f"{scenario} ({study.label}): ground truth, GP mean and GP variance of one "
                    "run per variant, with the robots' paths",
                    ("png",),
                    draw,
                )
            )
    tasks.append(
        (
            "localization",
            f"Localisation accuracy against the checkpoints ({labels})",
            ("png",),
            lambda: localization_figure.localization_figure(studies, scenarios),
        )
    )
    tasks.append(
        (
            "sources",
            f"Final metrics by source position ({labels}); mean \u00b1 std over runs",
            ("png",),
            lambda: sources.sources_figure(studies, scenarios),
        )
    )
    return tasks


def _tables(studies: Sequence[Study]) -> list[Table]:
    out = []
    for study in studies:
        name = "" if len(studies) == 1 else f" ({study.label})"
        key = "" if len(studies) == 1 else f"-{_safe(study.label)}"
        out += [
            Table(
                f"summary{key}",
                f"Summary{name}",
                formatted_tables.summary_table(study),
                "Final values of each run, mean \u00b1 std (ddof 1) over the runs of a "
                "(scenario, variant).",
            ),
            Table(
                f"localization{key}",
                f"Localisation accuracy (%){name}",
                formatted_tables.localization_table(study),
                LOCALIZATION_NOTE,
            ),
            Table(
                f"sources{key}",
                f"By source position{name}",
                formatted_tables.source_table(study),
                "Final values per source, mean \u00b1 std over its runs; localised: % of runs "
                "localised at their last sample.",
            ),
        ]
    if len(studies) == 2:
        a, b = studies
        out.insert(  # a comparison is read from its differences first
            0,
            Table(
                "differences",
                f"Differences: {b.label} - {a.label}",
                formatted_tables.difference_table(studies),
                "Means of the final values in each study and their difference, per "
                "(scenario, variant) both studies have.",
            ),
        )
    return out


def default_out(studies: Sequence[Study]) -> Path:
    """``DIR/report`` for one study; ``A/compare_<a>_<b>`` for two."""
    first = studies[0].out
    if len(studies) == 1:
        return first / REPORT_DIR
    return first / f"compare_{_safe(studies[0].label)}_{_safe(studies[1].label)}"


def check_out(out: Path, directory: bool = True) -> None:
    """Refuse an ``--out`` that cannot be written: a file where a directory is wanted (or a
    directory where a file is), or a path under a file.

    Raises:
        ConfigError: Naming ``--out``.
    """
    if directory and out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: is a file, not a directory")
    if not directory and out.is_dir():
        raise ConfigError(f"--out {out}: is a directory")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(f"--out {out}: {parent} is a file, not a directory")
            break


def write_report(
    dirs: Sequence[str | Path],
    labels: Sequence[str] | None = None,
    out: str | Path | None = None,
    selection: MapSelection = MapSelection(),
    progress: bool = True,
) -> Report:
    """Write the report of one study, or the comparison of two, and return where.

    Args:
        dirs: One study directory, or two to compare side by side.
        labels: How to name the studies in figures and tables (default:
            their names, or their directories' if the names are equal).
        out: The report directory (default: :func:`default_out`); replaced whole.
        selection: Which runs the map figures show.
        progress: Show a progress bar on stderr.

    Raises:
        ConfigError: On bad input, before anything is written.
    """
    studies = open_studies(dirs, labels)
    check_selection(studies, selection)
    target = Path(out) if out is not None else default_out(studies)
    check_out(target)
    tasks = _tasks(studies, selection)
    bar = tqdm(
        total=len(studies) + len(tasks) + 1,
        desc="report",
        unit="step",
        disable=not progress,
        dynamic_ncols=True,
    )
    seconds: dict[str, float] = {}
    with bar:
        for study in studies:
            bar.set_postfix_str(f"reading {study.label}")
            start = time.perf_counter()
            _ = study.results  # read the run files once, here, so the bar shows it
            seconds[f"read {study.label}"] = time.perf_counter() - start
            bar.update()
        target.parent.mkdir(parents=True, exist_ok=True)
        for stale in target.parent.glob(f".{target.name}.*.tmp"):
            shutil.rmtree(stale, ignore_errors=True)
        tmp = target.parent / f".{target.name}.{secrets.token_hex(4)}.tmp"
        tmp.mkdir()
        try:
            files, images = [], []
            for stem, title, formats, draw in tasks:
                bar.set_postfix_str(stem)
                start = time.perf_counter()
                fig = draw()
                if fig is not None:
                    for fmt in formats:
                        data = style.render(fig, fmt)
                        (tmp / f"{stem}.{fmt}").write_bytes(data)
                        files.append(target / f"{stem}.{fmt}")
                        if fmt == "png":
                            images.append(Image(f"{stem}.png", title, data))
                seconds[stem] = time.perf_counter() - start
                bar.update()
            bar.set_postfix_str("pages")
            start = time.perf_counter()
            page = Page(_title(studies), studies, _tables(studies), images)
            (tmp / HTML).write_text(render_html(page), encoding="utf-8")
            (tmp / MARKDOWN).write_text(render_markdown(page), encoding="utf-8")
            files += [target / HTML, target / MARKDOWN]
            _replace_dir(tmp, target)
            seconds["pages"] = time.perf_counter() - start
            bar.update()
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    return Report(target, files, list(studies), seconds)


def _title(studies: Sequence[Study]) -> str:
    if len(studies) == 1:
        return f"Study report: {studies[0].label}"
    return f"Study comparison: {studies[0].label} vs {studies[1].label}"


def _replace_dir(tmp: Path, target: Path) -> None:
    """Put the finished ``tmp`` in place of ``target`` (a directory, or nothing)."""
    old = None
    if target.exists():
        old = target.parent / f".{target.name}.{secrets.token_hex(4)}.old.tmp"
        os.replace(target, old)
    os.replace(tmp, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
