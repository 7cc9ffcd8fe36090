"""Figures with long labels: no text overlaps another or leaves the figure, every legend
entry is whole, and robots' paths stand out on every colour map.

The study's variants have labels as long as a user's (a wrapped variant with its
options), and the checks are measured on the drawn figure: the window extents
matplotlib's renderer gives every text.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib import colormaps
from matplotlib.axis import Axis
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.transforms import Bbox

from adaptsamp import run_study
from adaptsamp.report import layout, open_study, run_figure, style, write_report
from adaptsamp.report.localization_figure import localization_figure
from adaptsamp.report.maps import draw_run, scenario_figure
from adaptsamp.report.sources import sources_figure
from adaptsamp.report.timeseries import metrics_figure
from adaptsamp.report.writer import MapSelection, _map_runs
from tests.conftest import small_study

#: Labels as long as users write them.
LONG = [
    {"name": "weighted", "alpha": 0.1, "beta": 0.9},
    {"name": "MaxVarMaxMean", "threshold": 2.5, "label": "switch-at-2.5-after-the-sweep"},
    {"name": "UCB", "beta": 4.0},
    "MaxVar",
]


@pytest.fixture(scope="module")
def long_study(tmp_path_factory) -> Path:
    """RW and DVP, four variants with long labels, short runs."""
    cfg = small_study(["RW", "DVP"], LONG, battery=40.0)
    out = tmp_path_factory.mktemp("long_labels")
    run_study(cfg, out=out, jobs=1, progress=False)
    return out


def _drawn(fig: Figure) -> list[tuple[Text, Bbox, object]]:
    """Every text the figure draws, its extent in pixels and its owner (an Axis for a
    tick label)."""
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    out: list[tuple[Text, Bbox, object]] = []

    def add(text: Text, owner: object) -> None:
        if text.get_visible() and text.get_text().strip():
            out.append((text, text.get_window_extent(renderer), owner))

    for text in {*fig.texts, *([fig._suptitle] if fig._suptitle is not None else [])}:
        add(text, fig)
    legends = list(fig.legends)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        if ax.get_legend() is not None:
            legends.append(ax.get_legend())
        if not ax.axison:
            continue
        for title in (ax.title, ax._left_title, ax._right_title):
            add(title, ax)
        for axis in (ax.xaxis, ax.yaxis):
            add(axis.label, ax)
            low, high = sorted(axis.get_view_interval())
            for tick in axis._update_ticks():  # the ticks drawn: those in view
                if low - 1e-9 <= tick.get_loc() <= high + 1e-9:
                    add(tick.label1, axis)
                    add(tick.label2, axis)
        for text in ax.texts:
            add(text, ax)
    for legend in legends:
        for text in legend.get_texts():
            add(text, legend)
        title = legend.get_title()
        add(title, legend)
    return out


def layout_problems(fig: Figure) -> list[str]:
    """What is wrong with the figure's text: clipped by the figure or overlapping."""
    texts = _drawn(fig)
    box = fig.bbox
    problems = []
    for text, extent, _ in texts:
        if (
            extent.x0 < box.x0 - 1
            or extent.y0 < box.y0 - 1
            or extent.x1 > box.x1 + 1
            or extent.y1 > box.y1 + 1
        ):
            problems.append(f"{text.get_text()!r} leaves the figure: {extent} vs {box}")
    for i, (a, ea, oa) in enumerate(texts):
        for b, eb, ob in texts[i + 1 :]:
            rotated = a.get_rotation() % 180 or b.get_rotation() % 180
            if oa is ob and isinstance(oa, Axis) and rotated:
                continue  # the boxes of rotated tick labels overlap where their text does not
            shrunk = [Bbox.from_extents(e.x0 + 1, e.y0 + 1, e.x1 - 1, e.y1 - 1) for e in (ea, eb)]
            if shrunk[0].overlaps(shrunk[1]):
                problems.append(f"{a.get_text()!r} overlaps {b.get_text()!r}")
    return problems


def legend_labels(fig: Figure) -> list[str]:
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    return [t.get_text() for leg in legends for t in leg.get_texts()]


def joined(text: str) -> str:
    """Text as one line without spaces: a wrapped label compares equal to its label."""
    return "".join(text.split())


def test_the_checker_finds_overlapping_and_clipped_text():
    with style.figure(2.0, 1.0) as fig:
        axes = fig.subplots(1, 2)
        for ax in axes:
            ax.set_title("a title far too long for half of a small figure")
    problems = layout_problems(fig)
    assert any("overlaps" in p for p in problems)
    assert any("leaves the figure" in p for p in problems)


def test_wrap_breaks_a_label_between_its_parts_within_the_width():
    label = "TravelCost(inner=Alpha0.25, per_metre=0.2)"
    wrapped = layout.wrap(label, 0.7, 6)
    assert joined(wrapped) == joined(label)
    assert len(wrapped.split("\n")) >= 3
    for line in wrapped.split("\n"):
        assert layout.text_width_in(line, 6) <= 0.7
    # A name too wide alone breaks between its CamelCase words, a hyphenated one at a hyphen.
    for name, boundary in (("MaxVarMaxMean", str.isupper), ("switch-at-2.5-after", None)):
        parts = layout.wrap(name, 0.5, 6).split("\n")
        assert "".join(parts) == name and len(parts) > 1
        for before, after in zip(parts, parts[1:], strict=False):
            assert boundary(after[0]) if boundary else before.endswith("-"), parts
            assert layout.text_width_in(before, 6) <= 0.5
    # A word wider than the width is broken in it; nothing is lost.
    word = "x" * 60
    assert layout.wrap(word, 0.7, 6).replace("\n", "") == word
    assert layout.wrap("short", 0.7, 6) == "short"


@pytest.mark.slow
def test_maps_figure_of_long_labels_has_no_overlap_and_shows_the_truths_ticks(long_study):
    study = open_study(long_study)
    for scenario in ("RW", "DVP"):
        fig = scenario_figure(study, scenario, _map_runs(study, scenario, MapSelection()))
        assert layout_problems(fig) == []
        truth = fig.axes[0]
        assert truth.get_title().startswith("ground truth")
        assert [t.get_text() for t in truth.get_xticklabels() if t.get_text()]
        titles = [joined(ax.get_title()) for ax in fig.axes]
        for variant in study.variants:  # every label whole in its panel's title
            assert any(t.startswith(joined(variant)) for t in titles), (variant, titles)


def test_metrics_and_localization_legends_hold_every_label_whole(long_study):
    study = open_study(long_study)
    for fig in (
        metrics_figure([study], "DVP"),
        localization_figure([study], ["RW", "DVP"]),
        sources_figure([study], ["RW", "DVP"]),
    ):
        assert layout_problems(fig) == []
        assert [joined(label) for label in legend_labels(fig)] == [
            joined(v) for v in study.variants
        ]


@pytest.mark.slow
def test_a_comparisons_figures_hold_every_label(long_study, tmp_path):
    report = write_report(
        [long_study, long_study], ["first", "second study"], tmp_path / "r", progress=False
    )
    studies = report.studies
    for fig in (
        metrics_figure(studies, "DVP"),
        localization_figure(studies, ["RW", "DVP"]),
        sources_figure(studies, ["RW", "DVP"]),
    ):
        assert layout_problems(fig) == []
        labels = [joined(label) for label in legend_labels(fig)]
        assert "secondstudy" in labels


def test_the_run_figure_of_a_long_label_has_no_overlap(long_study):
    study = open_study(long_study)
    run = study.run(study.representative("DVP", study.variants[1]))
    assert layout_problems(run_figure(run)) == []


def test_sources_column_titles_fit_their_columns():
    from adaptsamp.report.sources import PANELS, TITLE_WIDTH_IN, _title

    for metric, _ in PANELS:
        for line in layout.wrap(_title(metric, "counts/s"), TITLE_WIDTH_IN, 8).split("\n"):
            assert layout.text_width_in(line, 8) <= TITLE_WIDTH_IN


@pytest.mark.parametrize("cmap", style.COLOUR_MAPS)
def test_every_path_colour_or_its_outline_stands_out_on_every_colour_map(cmap):
    colours = colormaps[cmap](np.linspace(0, 1, 256))[:, :3]
    for robot in style.ROBOT_COLOURS:
        worst = min(
            max(style.contrast(robot, c), style.contrast(style.PATH_OUTLINE, c)) for c in colours
        )
        assert worst >= style.MIN_CONTRAST, (cmap, robot, worst)


def test_the_contrast_is_wcags():
    assert style.contrast("white", "black") == pytest.approx(21.0)
    assert style.contrast("#777777", "#777777") == pytest.approx(1.0)
    # WCAG's own example: #767676 on white is 4.54:1.
    assert style.contrast("#767676", "white") == pytest.approx(4.54, abs=0.01)


def test_paths_are_drawn_with_the_outline(long_study):
    study = open_study(long_study)
    run = study.run(study.representative("DVP", "MaxVar"))
    with style.figure(3, 3) as fig:
        ax = fig.subplots()
        draw_run(ax, run, run.clamp(None))
    paths = [line for line in ax.lines if (line.get_gid() or "").startswith("path")]
    assert len(paths) == 3
    for line in paths:
        strokes = [e for e in line.get_path_effects() if hasattr(e, "_gc")]
        assert any(e._gc.get("foreground") == style.PATH_OUTLINE for e in strokes)
        assert style.luminance(line.get_color()) >= 0.4


def test_a_legend_label_wider_than_the_figure_is_wrapped_in_one_column():
    from matplotlib.lines import Line2D

    label = "weighted(alpha=0.1, beta=0.9) under a label as long as a sentence in a paper"
    handles = [Line2D([], [], label=label), Line2D([], [], label="MaxVar")]
    with style.figure(2.0, 2.0) as fig:
        fig.subplots()
        legend = layout.fit_legend(fig, handles, 4, loc="outside upper center")
    assert legend._ncols == 1
    assert layout_problems(fig) == []
    assert [joined(t.get_text()) for t in legend.get_texts()] == [joined(label), "MaxVar"]
