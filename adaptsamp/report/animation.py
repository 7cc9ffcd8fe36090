"""A run as an animated GIF: the GP mean and variance evolving sample by sample, the robots
moving along their paths, and the cells of a dynamic partition changing.

Frames are drawn by updating the artists of one figure laid out once,
rendered by Agg, reduced as they come to the 256-colour palette of the first
frame (a GIF holds no more; the first frame's colour bars hold every colour
of the maps, and one palette keeps colours from flickering), and written by
Pillow. Colour scales are fixed over the whole run, so a colour means the
same value in every frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm, Normalize
from PIL import Image

from adaptsamp.report import layout, maps, style
from adaptsamp.report.data import RunData
from adaptsamp.report.scene import Scene
from adaptsamp.study import ConfigError
from adaptsamp.study.storage import write_file_atomic

#: Resolution of the frames (a GIF of hundreds of frames must stay small).
DPI = 90
SIZE_IN = maps.RUN_SIZE_IN
#: Frames per second.
FPS = 8.0


def frame_samples(run: RunData, every: int = 1) -> list[int]:
    """The samples drawn: each kept map's whose sample is a multiple of ``every``, and the last.

    Raises:
        ConfigError: If ``every`` is not a positive whole number.
    """
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ConfigError(f"--every: must be a whole number >= 1, got {every!r}")
    kept = [int(s) for s in run.maps.samples]
    chosen = [s for s in kept if s % every == 0]
    if not chosen or chosen[-1] != kept[-1]:
        chosen.append(kept[-1])
    return chosen


def animate_run(run: RunData, out: str | Path, every: int = 1, fps: float = FPS) -> int:
    """Write the GIF of ``run`` to ``out`` (atomically); the number of frames.

    Raises:
        ConfigError: A bad ``every`` or ``fps``.
    """
    if not (isinstance(fps, (int, float)) and np.isfinite(fps) and fps > 0):
        raise ConfigError(f"--fps: must be a finite number > 0, got {fps!r}")
    samples = frame_samples(run, every)
    frames = list(_frames(run, samples))

    def write(tmp: str) -> None:
        frames[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=round(1000 / fps),
            loop=0,
            optimize=False,
            disposal=1,
        )

    write_file_atomic(Path(out), write)
    return len(frames)


def _frame_scene(run: RunData, index: int) -> Scene:
    """The run's scene when its map ``index`` was kept (a moving field's truth of then)."""
    scene = run.scene
    return scene if scene.moving is None else scene.at(run.time_at(int(run.maps.samples[index])))


def _norms(run: RunData, samples: list[int]) -> tuple[Normalize, LogNorm]:
    m = run.maps
    truths = [run.scene.truth]
    if run.scene.moving is not None:
        truths += [_frame_scene(run, m.index_at(sample)).truth for sample in samples]
    low = min(float(m.mean.min()), *(float(t.min()) for t in truths))
    high = max(float(m.mean.max()), *(float(t.max()) for t in truths))
    top = float(m.variance.max())
    floor = max(float(m.variance.min()), top * 10.0**-maps.VARIANCE_DECADES, 1e-30)
    return Normalize(low, high), LogNorm(floor, top)


def _frames(run: RunData, samples: list[int]):
    """Yield one palette image per sample of ``samples``."""
    scene, unit = run.scene, run.scene.unit
    fnorm, vnorm = _norms(run, samples)
    first = run.maps.index_at(samples[0])
    with style.figure(*SIZE_IN) as fig:
        fig.set_dpi(DPI)
        axes = fig.subplots(1, 3)
        truth = maps.draw_field(axes[0], scene, scene.truth, style.FIELD_CMAP, fnorm)
        maps.draw_sources(axes[0], scene)
        stars = [a for a in axes[0].lines if a.get_gid() == "source"]
        mean = maps.draw_field(axes[1], scene, run.maps.mean[first], style.FIELD_CMAP, fnorm)
        var = maps.draw_field(axes[2], scene, run.maps.variance[first], style.VARIANCE_CMAP, vnorm)
        for ax, title in zip(axes, ("ground truth", "GP mean", "GP variance"), strict=True):
            ax.set_title(title)
            ax.set_xlabel("x (m)")
        axes[0].set_ylabel("y (m)")
        fig.colorbar(mean, ax=axes[:2], label=style.with_unit("field", unit), shrink=0.8)
        fig.colorbar(
            var, ax=axes[2], label=style.with_unit("variance", style.squared(unit)), shrink=0.8
        )
        fig.legend(
            handles=maps.legend_handles(scene.partition is not None),
            loc="outside lower center",
            ncols=5,
        )
        # The title's first lines name the run, the last one the frame's state: the
        # layout is fixed after the first frame, so every frame's title has as many lines.
        name = layout.wrap(run.title(), 0.95 * SIZE_IN[0], layout.title_size())
        heading = fig.suptitle(f"{name}\n ")
        fig.canvas.draw()
        fig.set_layout_engine("none")  # keep the first layout: no jitter between frames
        palette: Image.Image | None = None
        dynamic: list = []
        for sample in samples:
            index = run.maps.index_at(sample)
            now = _frame_scene(run, index)  # the field at the map's time, if it moves
            if scene.moving is not None:
                truth.set_data(scene.grid(now.truth))
                for star in stars:
                    star.set_data(now.sources[:, 0], now.sources[:, 1])
            mean.set_data(scene.grid(run.maps.mean[index]))
            var.set_data(scene.grid(run.maps.variance[index]))
            for artist in dynamic:
                artist.remove()
            before = {id(a) for ax in axes[1:] for a in ax.lines}
            for ax in axes[1:]:
                maps.draw_run(ax, run, sample, team=True)
            dynamic = [a for ax in axes[1:] for a in ax.lines if id(a) not in before]
            rmse = float(np.sqrt(np.mean((run.maps.mean[index] - now.truth) ** 2)))
            time_s = float(run.rows.loc[run.rows["sample"] == sample, "time_s"].iloc[0])
            state = f"sample {sample}, t = {time_s:.0f} s, RMSE {rmse:.2f} {unit}".strip()
            heading.set_text(f"{name}\n{state}")
            fig.canvas.draw()
            size = fig.canvas.get_width_height()
            rgba = fig.canvas.buffer_rgba()  # type: ignore[attr-defined]  # the Agg canvas
            rgb = Image.frombuffer("RGBA", size, rgba).convert("RGB")
            if palette is None:
                palette = rgb.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
                yield palette
            else:
                yield rgb.quantize(palette=palette, dither=Image.Dither.NONE)
