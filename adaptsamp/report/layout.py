"""Fitting text into a figure of fixed size: labels wrapped to a width, legends to the figure.

A variant's label is the user's (``TravelCost(inner=Alpha0.25, per_metre=0.2)``),
so no figure may assume it is short. Text is measured by the Agg renderer in
the report's fonts (not estimated from its length): a title is wrapped at the
width of its panel, between the parts of a label (after ``,``, ``(``, ``=``,
spaces), and a legend gets the most columns that fit in the figure's width,
its labels wrapped if even one column would not.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import matplotlib as mpl
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.legend import Legend

#: Where a label may break: after a comma, ``=``, ``/``, a space, a word's hyphen, or a
#: bracket that opens a component's options (``TravelCost(``; a unit's `` (dBm)`` breaks
#: before it instead).
_BREAK = re.compile(r"(?<=[,=/ ])|(?<=[A-Za-z]-)|(?<=[^ ][(\[])")
#: Where a word too wide for a line may break: between the words of a CamelCase name.
_CAMEL = re.compile(r"(?<=[a-z0-9])(?=[A-Z])")
#: Points per inch.
_PT = 72.0


@lru_cache(maxsize=4096)
def _width_pt(text: str, size: float, family: str) -> float:
    renderer = _renderer()
    prop = FontProperties(family=family, size=size)
    width, _, _ = renderer.get_text_width_height_descent(text, prop, ismath=False)
    return float(width)  # the renderer is at 72 dpi: pixels are points


@lru_cache(maxsize=1)
def _renderer() -> RendererAgg:
    return RendererAgg(1, 1, _PT)


def text_width_in(text: str, fontsize: float) -> float:
    """Width in inches of one line of ``text`` at ``fontsize`` points, in the current font."""
    family = str(mpl.rcParams["font.family"][0])
    widths = [_width_pt(line, float(fontsize), family) for line in text.split("\n")]
    return max(widths) / _PT


def wrap(text: str, width_in: float, fontsize: float) -> str:
    """``text`` broken into lines no wider than ``width_in`` inches where it can be.

    Lines are broken between the parts of a label (see the module); a part
    wider than the width alone is broken between its characters. Existing line
    breaks are kept.
    """
    return "\n".join(_wrap_line(line, width_in, fontsize) for line in text.split("\n"))


def _wrap_line(line: str, width_in: float, fontsize: float) -> str:
    lines: list[str] = []
    current = ""
    for part in (p for p in _BREAK.split(line) if p):
        if text_width_in(current + part, fontsize) <= width_in or not current:
            current += part
        else:
            lines.append(current.rstrip())
            current = part
        # A part too wide alone: broken between the words of a CamelCase name
        # (MaxVarMax|Mean), else between characters.
        while len(current) > 1 and text_width_in(current.rstrip(), fontsize) > width_in:
            cuts = [m.start() for m in _CAMEL.finditer(current)] or range(1, len(current))
            fitting = [k for k in cuts if text_width_in(current[:k], fontsize) <= width_in]
            cut = fitting[-1] if fitting else min(cuts)
            lines.append(current[:cut])
            current = current[cut:]
    lines.append(current.rstrip())
    return "\n".join(lines)


def lines(text: str) -> int:
    """How many lines ``text`` takes."""
    return text.count("\n") + 1


def fit_legend(
    fig: Figure,
    handles: Sequence[Artist],
    max_ncols: int,
    fontsize: float | None = None,
    **kwargs: Any,
) -> Legend:
    """A figure legend of ``handles`` with as many columns (at most ``max_ncols``) as fit in
    the figure's width; with labels wrapped to the figure's width if one column is too wide.

    Args:
        fig: The figure (its renderer measures the legend).
        handles: The legend's handles, each labelled.
        max_ncols: The most columns wanted.
        fontsize: The legend's font size (default: ``legend.fontsize``).
        kwargs: More options of :meth:`matplotlib.figure.Figure.legend` (``loc``).

    Returns:
        The legend, added to ``fig``.
    """
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    width = fig.get_figwidth() * fig.dpi
    size = fontsize if fontsize is not None else mpl.rcParams["legend.fontsize"]
    for ncols in range(max(min(max_ncols, len(handles)), 1), 0, -1):
        legend = fig.legend(handles=handles, ncols=ncols, fontsize=size, **kwargs)
        if legend.get_window_extent(renderer).width <= width or ncols == 1:
            break
        legend.remove()
    if legend.get_window_extent(renderer).width > width:
        # One column is too wide: wrap each label to what is left beside its handle.
        extra = legend.get_window_extent(renderer).width / fig.dpi - max(
            text_width_in(t.get_text(), float(t.get_fontsize())) for t in legend.get_texts()
        )
        room = max(fig.get_figwidth() - extra, 0.5)
        for text in legend.get_texts():
            text.set_text(wrap(text.get_text(), room, float(text.get_fontsize())))
    return legend


def title_size() -> float:
    """The font size in points of a figure's title (``figure.titlesize``)."""
    return float(FontProperties(size=mpl.rcParams["figure.titlesize"]).get_size_in_points())


def suptitle(fig: Figure, text: str) -> Any:
    """The figure's title, wrapped to the figure's width; the Text."""
    return fig.suptitle(wrap(text, 0.95 * fig.get_figwidth(), title_size()))
