"""Screening a recording into a survey: the workspace, and the measurements fit to use."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import Tensor

from adaptsamp.models.interface import MAX_MEASUREMENT
from adaptsamp.options import Point, Positive
from adaptsamp.recorded.recording import OptionError, Recording, RecordingError, validated
from adaptsamp.workspace import DTYPE, Workspace

#: The largest candidate grid a survey builds (the map keeps `c x m` distances).
MAX_CANDIDATES = 50_000

# Why a record is left out, in the order they are tested (a record counts once).
NON_FINITE_POSITION = "non-finite position"
NON_FINITE_VALUE = "non-finite value"
HUGE_VALUE = f"value beyond +-{MAX_MEASUREMENT:g}"
NON_FINITE_TIME = "non-finite time"
OUTSIDE = "outside the workspace"


@dataclass(frozen=True)
class Survey:
    """The usable measurements of a recording, in the order they were taken.

    Args:
        recording: What the reader found.
        workspace: The area mapped and its candidates.
        points: `n x 2` Tensor of measurement positions (m).
        values: `n` Tensor of measured values.
        times: `n` Tensor of times (s), or None if the recording has none.
        robots: `n` Tensor of robot indices.
        rejected: Records left out, counted by reason (a reader's drops included).
        workspace_from: Per axis (``"x"``, ``"y"``), ``"data"`` (the usable
            positions' extent) or ``"given"``.
    """

    recording: Recording
    workspace: Workspace
    points: Tensor
    values: Tensor
    times: Tensor | None
    robots: Tensor
    rejected: dict[str, int]
    workspace_from: dict[str, str]

    @property
    def used(self) -> int:
        """Measurements used."""
        return int(self.values.shape[0])

    def summary(self) -> dict[str, Any]:
        """The data summary: file, records read, used and rejected (by reason), workspace."""
        ws = self.workspace
        return {
            "file": self.recording.source,
            "format": self.recording.format,
            **({"reader": self.recording.settings} if self.recording.settings else {}),
            "records": self.recording.records,
            "used": self.used,
            "rejected": dict(self.rejected),
            "workspace": {
                "x": list(ws.x),
                "y": list(ws.y),
                "spacing": ws.spacing,
                "candidates": int(ws.candidates().shape[0]),
                "from": self.workspace_from,
            },
            "value": {
                "min": float(self.values.min()),
                "max": float(self.values.max()),
                "mean": float(self.values.mean()),
            },
        }

    def describe(self) -> str:
        """One line: records read, used, and rejected by reason."""
        total = self.recording.records
        line = f"{total} records, {self.used} used"
        rejected = sum(self.rejected.values())
        if rejected:
            why = ", ".join(f"{n} {reason}" for reason, n in self.rejected.items())
            line += f", {rejected} left out ({why})"
        return line


def _limits(name: str, given: Point | None, data: np.ndarray) -> tuple[float, float]:
    if given is None:
        return float(data.min()), float(data.max())
    lo, hi = float(given[0]), float(given[1])
    if not lo < hi:
        raise OptionError(name, f"must be LOW HIGH with LOW < HIGH, got {lo:g} {hi:g}")
    return lo, hi


def _count(n: int) -> str:
    return f"{n:,}" if n < 10**15 else f"{float(n):.3g}"


def _check_grid(workspace: Workspace) -> None:
    nx = int(round((workspace.x[1] - workspace.x[0]) / workspace.spacing)) + 1
    ny = int(round((workspace.y[1] - workspace.y[0]) / workspace.spacing)) + 1
    if nx * ny > MAX_CANDIDATES:
        finest = math.sqrt((workspace.x[1] - workspace.x[0]) * (workspace.y[1] - workspace.y[0]))
        finest /= math.sqrt(MAX_CANDIDATES)
        raise OptionError(
            "spacing",
            f"{workspace.spacing:g} m gives {_count(nx)} x {_count(ny)} = {_count(nx * ny)} "
            "candidates over "
            f"{workspace.x[1] - workspace.x[0]:g} x {workspace.y[1] - workspace.y[0]:g} m; "
            f"at most {MAX_CANDIDATES:,} (a spacing of about {finest:.3g} m or more)",
        )


@validated
def survey(
    recording: Recording,
    /,
    spacing: Positive = 1.0,
    x: Point | None = None,
    y: Point | None = None,
) -> Survey:
    """Screen ``recording``: count and leave out what cannot be used, fix the workspace.

    A record is left out, and counted under the first reason that applies,
    for a non-finite position, value or time, a value too large for a map
    (beyond :data:`~adaptsamp.models.interface.MAX_MEASUREMENT`), or a position
    outside the workspace. The measurements kept are ordered by time (stable: file order
    among equal times, and throughout when there are no times).

    Args:
        recording: What a reader found.
        spacing: Candidate grid spacing in metres.
        x: ``(low, high)`` of the workspace in metres; default: the usable
            positions' bounding box.
        y: ``(low, high)`` likewise.

    Raises:
        RecordingError: If no measurement is usable, or the usable ones span
            no area; :class:`OptionError` for a bad option.
    """
    pts, vals, times = recording.points, recording.values, recording.times
    reasons = [
        (NON_FINITE_POSITION, ~np.isfinite(pts).all(axis=1)),
        (NON_FINITE_VALUE, ~np.isfinite(vals)),
        # A map sums the squares of its values: a value it cannot take is left out too.
        (HUGE_VALUE, np.isfinite(vals) & (np.abs(vals) > MAX_MEASUREMENT)),
    ]
    if times is not None:
        reasons.append((NON_FINITE_TIME, ~np.isfinite(times)))
    rejected: dict[str, int] = dict(recording.dropped)
    bad = np.zeros(vals.shape[0], dtype=bool)
    for reason, mask in reasons:
        new = mask & ~bad
        if new.any():
            rejected[reason] = int(new.sum())
        bad |= mask
    if bad.all():
        why = ", ".join(f"{n} {r}" for r, n in rejected.items())
        raise RecordingError(
            f"{recording.source}: no usable measurement among {recording.records} ({why})"
        )
    good = pts[~bad]
    x_lim, y_lim = _limits("x", x, good[:, 0]), _limits("y", y, good[:, 1])
    if x_lim[0] == x_lim[1] and y_lim[0] == y_lim[1]:
        raise RecordingError(
            f"{recording.source}: every usable measurement is at ({x_lim[0]:g}, {y_lim[0]:g}); "
            "a map needs an area: give --x and --y"
        )
    for name, (lo, hi) in (("x", x_lim), ("y", y_lim)):
        if not math.isfinite(hi - lo):
            raise OptionError(name, f"{lo:g} to {hi:g} is wider than a float spans")
    workspace = Workspace(x_lim, y_lim, spacing)
    _check_grid(workspace)
    inside = workspace.contains(torch.from_numpy(pts).nan_to_num()).numpy()
    outside = ~inside & ~bad
    if outside.any():
        rejected[OUTSIDE] = int(outside.sum())
    keep = np.flatnonzero(~bad & inside)
    if keep.size == 0:
        raise RecordingError(
            f"{recording.source}: all {good.shape[0]} usable positions are outside the workspace "
            f"x {x_lim[0]:g} to {x_lim[1]:g}, y {y_lim[0]:g} to {y_lim[1]:g}"
        )
    if times is not None:
        keep = keep[np.argsort(times[keep], kind="stable")]
    return Survey(
        recording=recording,
        workspace=workspace,
        points=torch.as_tensor(pts[keep], dtype=DTYPE),
        values=torch.as_tensor(vals[keep], dtype=DTYPE),
        times=None if times is None else torch.as_tensor(times[keep], dtype=DTYPE),
        robots=torch.as_tensor(recording.robots[keep]),
        rejected=rejected,
        workspace_from={
            "x": "data" if x is None else "given",
            "y": "data" if y is None else "given",
        },
    )
