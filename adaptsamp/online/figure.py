"""The map figure: posterior mean and variance over the workspace, measurements dotted."""

from __future__ import annotations

from matplotlib.figure import Figure
from torch import Tensor

from adaptsamp.workspace import Workspace


def map_figure(
    workspace: Workspace,
    mean: Tensor,
    variance: Tensor,
    points: Tensor | None = None,
    unit: str = "dBm",
    title: str | None = None,
) -> Figure:
    """Two panels, posterior mean and variance on the candidate grid, in metres.

    Drawn on a bare :class:`~matplotlib.figure.Figure` (the Agg canvas; no
    pyplot state), equal aspect, one colour bar per panel labelled with its
    unit.

    Args:
        workspace: The area; its candidates, row by row, are the grid.
        mean: `c` Tensor of posterior means over ``workspace.candidates()``.
        variance: `c` Tensor of posterior variances.
        points: `n x 2` Tensor of measurement positions to dot, or None.
        unit: Unit of the measured values (the variance is in its square).
        title: Figure title, or None.

    Returns:
        The figure (save it with ``fig.savefig(path)``).
    """
    candidates = workspace.candidates()
    xs, ys = candidates[:, 0].unique(), candidates[:, 1].unique()
    half = workspace.spacing / 2
    extent = (
        float(xs[0]) - half,
        float(xs[-1]) + half,
        float(ys[0]) - half,
        float(ys[-1]) + half,
    )
    width, height = extent[1] - extent[0], extent[3] - extent[2]
    top = 0.5 if title else 0.2
    # Equal-aspect panels side by side with colour bars on the right; an area much
    # wider than tall stacks them, colour bars below, so that labels fit.
    wide = width > 1.5 * height
    if wide:
        panel_w = 8.0
        panel_h = max(panel_w * height / width, 0.6)
        fig = Figure(figsize=(panel_w + 0.8, 2 * (panel_h + 1.5) + top))
        axes = fig.subplots(2, 1)
    else:
        scale = min(4.5 / height, 5.0 / width)
        fig = Figure(figsize=(2 * (width * scale + 1.6), height * scale + 0.8 + top))
        axes = fig.subplots(1, 2)
    fig.set_layout_engine("compressed")
    panels = [
        (mean, "posterior mean", f"[{unit}]", "viridis"),
        (variance, "posterior variance", f"[{unit}²]", "magma"),
    ]
    many = points is not None and len(points) > 500
    for ax, (values, name, units, cmap) in zip(axes, panels, strict=True):
        grid = values.reshape(len(ys), len(xs)).numpy()
        image = ax.imshow(grid, origin="lower", extent=extent, cmap=cmap, interpolation="nearest")
        if points is not None and len(points):
            # Thousands of points would hide the map: then small translucent dots.
            ax.scatter(
                points[:, 0].numpy(),
                points[:, 1].numpy(),
                s=0.4 if many else 8.0,
                c="black" if many else "white",
                alpha=0.35 if many else 1.0,
                edgecolors="none" if many else "black",
                linewidths=0.5,
            )
        ax.set_aspect("equal")
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(name)
        fig.colorbar(image, ax=ax, label=f"{name} {units}", location="bottom" if wide else "right")
    if title:
        fig.suptitle(title)
    return fig
