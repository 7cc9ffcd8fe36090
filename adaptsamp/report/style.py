"""Figure conventions: the Agg backend, paper-column sizes, a colour-blind-safe palette, units.

Every figure of the report is drawn through this module, so they share one
look: fonts legible at a paper's column width (8 pt at 3.5 in), metres on
equal-aspect axes, perceptually uniform colour maps with their units on the
colour bar, and the Okabe-Ito palette (distinguishable with any colour-vision
deficiency) paired with line styles, so a greyscale print still tells the
lines apart.
"""

from __future__ import annotations

import io
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: Width of one column of a two-column paper, and of the whole page, in inches.
COLUMN_WIDTH_IN = 3.5
PAGE_WIDTH_IN = 7.16
#: Resolution of the PNG files.
DPI = 200
#: Okabe & Ito's palette; yellow last, as it reads poorly on white.
PALETTE = (
    "#0072B2",  # blue
    "#E69F00",  # orange
    "#009E73",  # bluish green
    "#D55E00",  # vermillion
    "#CC79A7",  # reddish purple
    "#56B4E9",  # sky blue
    "#000000",  # black
    "#F0E442",  # yellow
)
LINESTYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
#: Colour maps: the field (and the GP mean) and the GP variance.
FIELD_CMAP = "viridis"
VARIANCE_CMAP = "magma"
#: Every colour map a figure draws a map in.
COLOUR_MAPS = (FIELD_CMAP, VARIANCE_CMAP)
#: Colours of the robots' paths over a map. Each is drawn with a dark outline
#: (:data:`PATH_OUTLINE`): the colours are light (relative luminance >= 0.4), so
#: at every point of every colour map either the colour or its outline stands out
#: (a contrast of at least :data:`MIN_CONTRAST`, WCAG's for graphics).
ROBOT_COLOURS = ("#FFFFFF", "#FFA500", "#00FFFF", "#FF8CFF", "#B8FF3D", "#FFD700")
PATH_OUTLINE = "#000000"
MIN_CONTRAST = 3.0
SOURCE_COLOUR = "#D55E00"

RC: Any = {
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "legend.frameon": False,
    "lines.linewidth": 1.2,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": False,
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "svg.fonttype": "none",  # text stays text in the SVG files
    "svg.hashsalt": "adaptsamp",  # the same SVG bytes for the same figure
    "path.simplify": True,
}


def luminance(colour: Any) -> float:
    """WCAG's relative luminance of a colour (0 black to 1 white)."""
    rgb = np.asarray(mpl.colors.to_rgb(colour), dtype=float)
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    return float(linear @ np.array([0.2126, 0.7152, 0.0722]))


def contrast(a: Any, b: Any) -> float:
    """WCAG's contrast ratio of two colours (1 to 21)."""
    high, low = sorted((luminance(a), luminance(b)), reverse=True)
    return (high + 0.05) / (low + 0.05)


def squared(unit: str) -> str:
    """The unit of a variance of values in ``unit``: ``dBm`` -> ``dBm²``, and a compound
    unit in brackets, ``g/m³`` -> ``(g/m³)²``, ``100 m`` -> ``(100 m)²``."""
    if not unit:
        return ""
    simple = unit.removeprefix("\u00b0").isalpha()  # letters only (and °C)
    return f"{unit}\u00b2" if simple else f"({unit})\u00b2"


def with_unit(label: str, unit: str) -> str:
    """``label (unit)``, or the bare label for a field without a unit."""
    return f"{label} ({unit})" if unit else label


@dataclass(frozen=True)
class LineStyle:
    """How one variant (or one study of a comparison) is drawn."""

    color: str
    linestyle: str
    marker: str


def variant_styles(variants: Sequence[str]) -> dict[str, LineStyle]:
    """A distinct colour, line style and marker per variant, in the order given.

    Variants are opaque labels: their style depends only on their position, so
    the same study draws the same variant alike in every figure.
    """
    colours = PALETTE[:-1]  # without yellow: seven colours, then the line style changes
    return {
        v: LineStyle(
            colours[i % len(colours)],
            LINESTYLES[(i // len(colours)) % len(LINESTYLES)],
            MARKERS[i % len(MARKERS)],
        )
        for i, v in enumerate(variants)
    }


#: Line styles of the studies of a comparison (first, second).
STUDY_LINESTYLES: tuple[Any, ...] = ("-", "--")


@contextmanager
def figure(width_in: float, height_in: float) -> Iterator[Figure]:
    """A new figure of the given size, drawn in the report's style inside the block.

    The figure is rendered by the Agg canvas directly, not through pyplot: no
    display is needed, no global backend is switched and nothing leaks between
    figures. Its size is fixed (no tight bounding box), so a PNG is exactly
    ``round(width_in * DPI) x round(height_in * DPI)`` pixels.
    """
    with mpl.rc_context(RC):
        fig = Figure(figsize=(width_in, height_in), layout="constrained")
        FigureCanvasAgg(fig)
        yield fig


def pixel_size(width_in: float, height_in: float) -> tuple[int, int]:
    """`(width, height)` in pixels of a PNG of a figure of that size."""
    return round(width_in * DPI), round(height_in * DPI)


def render(fig: Figure, fmt: str = "png") -> bytes:
    """The figure as PNG or SVG bytes (the same bytes for the same figure)."""
    buffer = io.BytesIO()
    metadata = {"Software": None} if fmt == "png" else {"Date": None, "Creator": None}
    with mpl.rc_context(RC):
        fig.savefig(buffer, format=fmt, dpi=DPI, metadata=metadata)
    return buffer.getvalue()


def save(fig: Figure, path: Path, formats: Sequence[str] = ("png",)) -> list[Path]:
    """Write the figure as ``path`` with each suffix of ``formats``; the paths written."""
    written = []
    for fmt in formats:
        target = path.with_suffix(f".{fmt}")
        target.write_bytes(render(fig, fmt))
        written.append(target)
    return written
