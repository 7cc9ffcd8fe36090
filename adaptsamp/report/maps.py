"""Map figures: ground truth, GP mean and GP variance on the candidates, with the robots'
paths, the source(s) and the partition's cells drawn over them.

A map is the candidate grid interpolated bilinearly between the candidates
(each candidate at a pixel centre; the axes show exactly the workspace), in
metres on equal-aspect axes. The truth and every GP mean of a figure share
one colour scale, and its GP variances another, logarithmic since a variance
spans orders of magnitude between sampled and unexplored areas; each scale
has a colour bar in the field's units.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D
from torch import Tensor

from adaptsamp.report import layout, style
from adaptsamp.report.data import RunData, Study
from adaptsamp.report.scene import Grid, Scene
from adaptsamp.workspace import Workspace

#: Size of the one-run map figure (truth, mean, variance), in inches.
RUN_SIZE_IN = (style.PAGE_WIDTH_IN, 3.9)
#: Width of one panel column of a scenario's map figure, and what its colour bars,
#: titles and axis labels add to the panels' width and height.
PANEL_WIDTH_IN = 0.7
MARGIN_WIDTH_IN = 1.6
MARGIN_HEIGHT_IN = 0.95
#: The variance scale spans at most this ratio (the smallest variances, near
#: repeated samples, would otherwise stretch it over many decades).
VARIANCE_DECADES = 4
#: How the cell boundaries are drawn: dark dashes with a light halo, visible on any map.
CELL_EFFECTS = [patheffects.withStroke(linewidth=1.9, foreground="white", alpha=0.8)]
#: How a robot's path is drawn: its light colour on a dark outline, visible on any map
#: (see ``style.ROBOT_COLOURS``).
PATH_EFFECTS = [patheffects.withStroke(linewidth=1.2, foreground=style.PATH_OUTLINE, alpha=0.8)]
#: Font size of the titles of a scenario's map panels, and the height of one of their lines.
PANEL_TITLE_PT = 6.0
TITLE_LINE_IN = PANEL_TITLE_PT * 1.5 / 72


@dataclass(frozen=True)
class Shown:
    """One run at one sample, as a map figure shows it.

    Args:
        run: The run.
        sample: The sample drawn (paths up to it, cells at it).
        index: Index of the map drawn in ``run.maps`` (the latest kept at or before it).
    """

    run: RunData
    sample: int
    index: int

    @classmethod
    def of(cls, run: RunData, at: int | None = None) -> Shown:
        """``run`` at sample ``at`` (its last sample by default, or beyond its end)."""
        sample = run.clamp(at)
        return cls(run, sample, run.maps.index_at(sample))

    @property
    def mean(self) -> np.ndarray:
        """`c` GP mean shown."""
        return self.run.maps.mean[self.index]

    @property
    def variance(self) -> np.ndarray:
        """`c` GP variance shown."""
        return self.run.maps.variance[self.index]

    @property
    def map_sample(self) -> int:
        """The sample after which the shown map was kept."""
        return int(self.run.maps.samples[self.index])

    @property
    def scene(self) -> Scene:
        """The run's scene when the shown map was kept: for a moving field, its truth and
        sources at that time (the map's and the field's time are one)."""
        scene = self.run.scene
        return scene if scene.moving is None else scene.at(self.run.time_at(self.map_sample))

    def caption(self) -> str:
        """``sample k`` (and the map's sample if the maps were thinned past it)."""
        kept = self.map_sample
        return f"sample {self.sample}" + ("" if kept == self.sample else f" (map of {kept})")


def truth_title(title: str, shown: Shown) -> str:
    """``title`` of a truth panel, with its time (``t = 120 s``) for a moving field."""
    if shown.run.scene.moving is None:
        return title
    return f"{title} (t = {shown.run.time_at(shown.map_sample):.0f} s)"


def field_norm(scene: Scene, shown: Sequence[Shown]) -> Normalize:
    """One colour scale for the truth and every GP mean shown (and, for a moving field,
    the truth at the time of each)."""
    truths = [s.scene.truth for s in shown if s.run.scene.moving is not None]
    values = [scene.truth, *truths, *(s.mean for s in shown)]
    return Normalize(float(min(v.min() for v in values)), float(max(v.max() for v in values)))


def variance_norm(shown: Sequence[Shown] | Sequence[np.ndarray]) -> LogNorm:
    """One logarithmic colour scale for every GP variance shown (each a :class:`Shown`
    or a `c` array; at most :data:`VARIANCE_DECADES` decades)."""
    variances = [s.variance if isinstance(s, Shown) else np.asarray(s) for s in shown]
    top = max(float(v.max()) for v in variances)
    low = min(float(v.min()) for v in variances)
    floor = float(np.finfo(np.float32).tiny)
    return LogNorm(max(low, top * 10.0**-VARIANCE_DECADES, floor), top)


def draw_field(ax: Axes, scene: Grid, values: np.ndarray, cmap: str, norm: Normalize) -> AxesImage:
    """`c` values on the candidate grid, over the workspace in metres (equal aspect)."""
    x, y = scene.mesh()
    x_lo, x_hi, y_lo, y_hi = scene.extent
    dx = (x[0, -1] - x[0, 0]) / max(x.shape[1] - 1, 1)
    dy = (y[-1, 0] - y[0, 0]) / max(y.shape[0] - 1, 1)
    image = ax.imshow(
        scene.grid(values),
        origin="lower",
        extent=(x[0, 0] - dx / 2, x[0, -1] + dx / 2, y[0, 0] - dy / 2, y[-1, 0] + dy / 2),
        interpolation="bilinear",
        interpolation_stage="data",
        cmap=cmap,
        norm=norm,
    )
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(y_lo, y_hi)
    ax.set_aspect("equal")
    for side in ("top", "right"):
        ax.spines[side].set_visible(True)
    return image


def paths(run: RunData, sample: int) -> list[np.ndarray]:
    """Per robot: `p x 2` its start and then each of its samples up to ``sample``."""
    rows = run.rows[run.rows["sample"] <= sample]
    return [
        np.vstack([start, rows.loc[rows["robot"] == i, ["x", "y"]].to_numpy()])
        for i, start in enumerate(run.scene.starts)
    ]


def draw_run(ax: Axes, run: RunData, sample: int, team: bool = False) -> None:
    """Every robot's path up to ``sample`` (samples dotted, start and end marked), the
    source(s) and, with a partition, the cells at ``sample``.

    With ``team``, each robot is drawn where it is right after ``sample`` (on
    its way to its next target) instead of at its last sample. Each artist's
    ``gid`` says what it is: ``path<i>``, ``samples<i>``, ``start<i>``,
    ``end<i>`` for robot ``i``, ``cell``, ``source``.
    """
    draw_cells(ax, run, sample)
    draw_sources(ax, run.scene if run.scene.moving is None else run.scene.at(run.time_at(sample)))
    positions = run.team_at(sample) if team else None
    for i, path in enumerate(paths(run, sample)):
        colour = style.ROBOT_COLOURS[i % len(style.ROBOT_COLOURS)]
        ax.plot(
            path[:, 0],
            path[:, 1],
            color=colour,
            linewidth=0.5,
            alpha=0.9,
            path_effects=PATH_EFFECTS,
            gid=f"path{i}",
        )
        ax.plot(
            path[1:, 0],
            path[1:, 1],
            "o",
            color=colour,
            markersize=1.5,
            markeredgecolor=style.PATH_OUTLINE,
            markeredgewidth=0.25,
            gid=f"samples{i}",
        )
        marker: dict[str, Any] = {"color": colour, "linestyle": "none", "clip_on": False}
        ax.plot(
            *path[0],
            "o",
            markersize=4,
            markerfacecolor="none",
            path_effects=PATH_EFFECTS,
            gid=f"start{i}",
            **marker,
        )
        end = path[-1] if positions is None else positions[i]
        if positions is not None or len(path) > 1:
            ax.plot(*end, "s", markersize=3.5, markeredgecolor="black", gid=f"end{i}", **marker)


def draw_cells(ax: Axes, run: RunData, sample: int) -> None:
    """The partition's cells at ``sample`` (none for a run without a partition)."""
    cells = run.scene.cells(run.team_at(sample))
    if not cells:
        return
    # Only the boundaries between cells: the workspace's own edge is the axes frame.
    edge = shapely.box(*np.array(run.scene.extent)[[0, 2, 1, 3]]).exterior.buffer(1e-9)
    for cell in cells:
        for part in shapely.get_parts(cell.exterior.difference(edge)):
            x, y = part.xy
            ax.plot(
                x,
                y,
                color="black",
                linewidth=0.8,
                linestyle=(0, (3, 2)),
                path_effects=CELL_EFFECTS,
                gid="cell",
            )


def draw_sources(ax: Axes, scene: Scene) -> None:
    """The source(s) as stars (under the robots' end markers)."""
    if len(scene.sources):
        ax.plot(
            scene.sources[:, 0],
            scene.sources[:, 1],
            "*",
            markersize=9,
            color=style.SOURCE_COLOUR,
            markeredgecolor="white",
            markeredgewidth=0.5,
            linestyle="none",
            clip_on=False,  # a source in a corner stays whole
            gid="source",
        )


def legend_handles(partitioned: bool) -> list[Line2D]:
    """The key to what :func:`draw_run` draws."""
    handles = [
        Line2D(
            [], [], color="0.3", linewidth=0.6, marker="o", markersize=1.3, label="path, samples"
        ),
        Line2D([], [], color="0.3", marker="o", markerfacecolor="none", linewidth=0, label="start"),
        Line2D([], [], color="0.3", marker="s", markeredgecolor="black", linewidth=0, label="end"),
        Line2D(
            [], [], color=style.SOURCE_COLOUR, marker="*", markersize=8, linewidth=0, label="source"
        ),
    ]
    if partitioned:
        handles.append(
            Line2D(
                [],
                [],
                color="black",
                linestyle=(0, (3, 2)),
                path_effects=CELL_EFFECTS,
                label="cells",
            )
        )
    return handles


def _axes_labels(ax: Axes, left: bool, bottom: bool) -> None:
    if left:
        ax.set_ylabel("y (m)")
    else:
        ax.tick_params(labelleft=False)
    if bottom:
        ax.set_xlabel("x (m)")
    else:
        ax.tick_params(labelbottom=False)


def run_figure(run: RunData, at: int | None = None) -> Figure:
    """One run: truth, GP mean and GP variance at sample ``at`` (default: its last)."""
    shown = Shown.of(run, at)
    scene, unit = shown.scene, run.scene.unit
    norm = field_norm(scene, [shown])
    with style.figure(*RUN_SIZE_IN) as fig:
        axes = fig.subplots(1, 3)
        panels = (
            (truth_title("ground truth", shown), scene.truth, style.FIELD_CMAP, norm),
            ("GP mean", shown.mean, style.FIELD_CMAP, norm),
            ("GP variance", shown.variance, style.VARIANCE_CMAP, variance_norm([shown])),
        )
        meshes = []
        for k, (ax, (title, values, cmap, nrm)) in enumerate(zip(axes, panels, strict=True)):
            meshes.append(draw_field(ax, scene, values, cmap, nrm))
            draw_run(ax, run, shown.sample) if k else draw_sources(ax, scene)
            ax.set_title(title)
            _axes_labels(ax, k == 0, True)
        fig.colorbar(meshes[1], ax=axes[:2], label=style.with_unit("field", unit), shrink=0.8)
        fig.colorbar(
            meshes[2],
            ax=axes[2],
            label=style.with_unit("variance", style.squared(unit)),
            shrink=0.8,
        )
        rmse = float(np.sqrt(np.mean((shown.mean - scene.truth) ** 2)))
        layout.suptitle(fig, f"{run.title()}; {shown.caption()}, RMSE {rmse:.2f} {unit}".strip())
        layout.fit_legend(
            fig, legend_handles(scene.partition is not None), 5, loc="outside lower center"
        )
    return fig


def map_figure(
    workspace: Workspace,
    mean: Tensor,
    variance: Tensor,
    points: Tensor | None = None,
    unit: str = "dBm",
    title: str | None = None,
) -> Figure:
    """A map without a simulated run (recorded data, a robot's session): GP mean and
    GP variance on the candidate grid, the measurements dotted.

    Drawn like the report's maps (:func:`draw_field`, the same colour maps and the
    logarithmic variance scale), one colour bar per panel in the values' unit. An
    area much wider than tall stacks the panels, colour bars below.

    Args:
        workspace: The area; its candidates, row by row, are the grid.
        mean: `c` GP means over ``workspace.candidates()``.
        variance: `c` GP variances.
        points: `n x 2` measurement positions to dot, or None.
        unit: Unit of the measured values (the variance is in its square).
        title: Figure title, or None.

    Returns:
        The figure (``style.save(fig, path)`` or ``fig.savefig(path)``).
    """
    grid = Grid.of(workspace)
    x_lo, x_hi, y_lo, y_hi = grid.extent
    width, height = x_hi - x_lo, y_hi - y_lo
    wide = width > 1.5 * height
    if wide:
        size = (style.PAGE_WIDTH_IN, 2 * max(style.PAGE_WIDTH_IN * height / width, 0.5) + 2.0)
    else:
        panel = min(3.0 / height, 3.0 / width)
        size = (2 * (width * panel + 1.4), height * panel + 1.2)
    mean_np, variance_np = mean.detach().numpy(), variance.detach().numpy()
    panels = (
        (
            "GP mean",
            mean_np,
            style.FIELD_CMAP,
            Normalize(float(mean_np.min()), float(mean_np.max())),
            unit,
        ),
        (
            "GP variance",
            variance_np,
            style.VARIANCE_CMAP,
            variance_norm([variance_np]),
            style.squared(unit),
        ),
    )
    many = points is not None and len(points) > 500
    with style.figure(*size) as fig:
        axes = fig.subplots(2, 1) if wide else fig.subplots(1, 2)
        for ax, (name, values, cmap, norm, units) in zip(axes, panels, strict=True):
            image = draw_field(ax, grid, values, cmap, norm)
            if points is not None and len(points):
                # Thousands of points would hide the map: then small translucent dots.
                ax.scatter(
                    points[:, 0].numpy(),
                    points[:, 1].numpy(),
                    s=0.4 if many else 6.0,
                    c="black" if many else "white",
                    alpha=0.35 if many else 1.0,
                    edgecolors="none" if many else "black",
                    linewidths=0.4,
                    gid="samples",
                )
            ax.set_title(name)
            _axes_labels(ax, True, True)
            fig.colorbar(
                image,
                ax=ax,
                label=style.with_unit(name, units),
                location="bottom" if wide else "right",
            )
        if title:
            layout.suptitle(fig, title)
    return fig


def scenario_size(variants: int, scene: Scene, title_lines: int = 3) -> tuple[float, float]:
    """Size in inches of a scenario's map figure for ``variants`` columns of runs whose
    titles take at most ``title_lines`` lines (three: a short label, ``n``, ``RMSE``)."""
    x_lo, x_hi, y_lo, y_hi = scene.extent
    panel_height = PANEL_WIDTH_IN * (y_hi - y_lo) / (x_hi - x_lo)
    width = PANEL_WIDTH_IN * (variants + 1) + MARGIN_WIDTH_IN
    extra = max(title_lines - 3, 0) * TITLE_LINE_IN
    return (round(width, 2), round(2 * panel_height + MARGIN_HEIGHT_IN + extra, 2))


def panel_title(label: str, *lines: str) -> str:
    """A map panel's title: ``label`` wrapped to the panel's width, then ``lines``."""
    return "\n".join([layout.wrap(label, PANEL_WIDTH_IN, PANEL_TITLE_PT), *lines])


def scenario_figure(
    study: Study, scenario: str, runs: Sequence[RunData | None], at: int | None = None
) -> Figure:
    """One representative run per variant: GP mean (top) and variance (bottom) beside the
    truth, with paths and cells. ``runs`` holds one run per variant of ``study`` (None
    for a variant without one); they share the truth (the same cell of the study)."""
    present = [r for r in runs if r is not None]
    shown = [None if r is None else Shown.of(r, at) for r in runs]
    drawn = [s for s in shown if s is not None]
    scene = drawn[0].scene  # a moving field's truth at the first variant's time
    unit = scene.unit
    fnorm, vnorm = field_norm(scene, drawn), variance_norm(drawn)
    titles = []
    for variant, s in zip(study.variants, shown, strict=True):
        if s is None:
            titles.append(panel_title(variant, "(no run)"))
        else:
            rmse = float(np.sqrt(np.mean((s.mean - s.scene.truth) ** 2)))
            titles.append(panel_title(variant, f"n={s.sample}", f"RMSE {rmse:.2f}"))
    size = scenario_size(len(runs), scene, max(layout.lines(t) for t in titles))
    with style.figure(*size) as fig:
        axes = fig.subplots(2, len(runs) + 1, squeeze=False)
        mesh = draw_field(axes[0, 0], scene, scene.truth, style.FIELD_CMAP, fnorm)
        draw_sources(axes[0, 0], scene)
        axes[0, 0].set_title(
            truth_title("ground truth", drawn[0]) + "\n(noise-free)", fontsize=PANEL_TITLE_PT
        )
        _axes_labels(axes[0, 0], True, True)
        axes[1, 0].axis("off")
        axes[1, 0].legend(
            handles=legend_handles(scene.partition is not None), loc="center", fontsize=6
        )
        vmesh = None
        for k, (s, title) in enumerate(zip(shown, titles, strict=True), start=1):
            top, bottom = axes[0, k], axes[1, k]
            top.set_title(title, fontsize=PANEL_TITLE_PT)
            if s is None:
                for ax in (top, bottom):
                    ax.axis("off")
                continue
            draw_field(top, scene, s.mean, style.FIELD_CMAP, fnorm)
            vmesh = draw_field(bottom, scene, s.variance, style.VARIANCE_CMAP, vnorm)
            for ax in (top, bottom):
                draw_run(ax, s.run, s.sample)
            _axes_labels(top, False, False)
            _axes_labels(bottom, k == 1, True)
        fig.colorbar(mesh, ax=axes[0, :], label=style.with_unit("mean", unit), shrink=0.9)
        if vmesh is not None:
            fig.colorbar(
                vmesh,
                ax=axes[1, :],
                label=style.with_unit("variance", style.squared(unit)),
                shrink=0.9,
            )
        first = present[0]
        layout.suptitle(fig, f"{study.label}: {scenario}, {_cell(first)}")
    return fig


def _cell(run: RunData) -> str:
    e = run.entry
    source = "" if e.source is None else f"source ({e.source[0]:g}, {e.source[1]:g}), "
    return f"{source}trial {e.trial}"
