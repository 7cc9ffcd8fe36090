"""What a figure needs of a run besides its files: the grid, truth, sources, cells.

None of it is stored with the run: it is rebuilt from the run's spec by the
same code that ran it, in :func:`scene_of`, the one place the report reaches
into a run's simulation.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import shapely
import torch

from adaptsamp.fields import Field
from adaptsamp.partition import Partition
from adaptsamp.study import RunSpec, build
from adaptsamp.workspace import Workspace


@dataclass(frozen=True)
class Grid:
    """A workspace and its candidate grid, as numpy arrays for plotting.

    Args:
        extent: ``(x_lo, x_hi, y_lo, y_hi)`` of the workspace in metres.
        candidates: `c x 2` candidate points, row-major on a grid (``y`` outer).
    """

    extent: tuple[float, float, float, float]
    candidates: np.ndarray

    @classmethod
    def of(cls, workspace: Workspace) -> Grid:
        """The grid of ``workspace``'s candidates."""
        (x_lo, y_lo), (x_hi, y_hi) = workspace.bounds.tolist()
        return cls((x_lo, x_hi, y_lo, y_hi), workspace.candidates().numpy())

    @property
    def grid_shape(self) -> tuple[int, int]:
        """`(ny, nx)`: rows and columns of the candidate grid."""
        nx = len(np.unique(self.candidates[:, 0]))
        ny = len(np.unique(self.candidates[:, 1]))
        if nx * ny != len(self.candidates):
            raise ValueError(f"{len(self.candidates)} candidates do not form a grid")
        return ny, nx

    def grid(self, values: np.ndarray) -> np.ndarray:
        """`ny x nx` view of `c` values on the candidates."""
        return np.asarray(values).reshape(self.grid_shape)

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """`ny x nx` x and y coordinates of the candidates."""
        return self.grid(self.candidates[:, 0]), self.grid(self.candidates[:, 1])


@dataclass(frozen=True)
class Scene(Grid):
    """The fixed setting of one run: its grid, truth, sources, robots and partition.

    Args:
        extent: ``(x_lo, x_hi, y_lo, y_hi)`` of the workspace in metres.
        candidates: `c x 2` candidate points, row-major on a grid (``y`` outer).
        truth: `c` noise-free field on the candidates.
        sources: `k x 2` source positions (`0 x 2` if the field has none).
        starts: `r x 2` start positions of the robots.
        partition: The run's partition of the workspace, or None.
        unit: The unit of the field's values (e.g. ``"dBm"``; empty if it has none).
        moving: The run's field if it moves (its truth and sources change with
            time: :meth:`at`), else None. ``truth`` and ``sources`` are then the
            field's at the start.
    """

    truth: np.ndarray
    sources: np.ndarray
    starts: np.ndarray
    partition: Partition | None
    unit: str = ""
    moving: Field | None = field(default=None, compare=False, repr=False)

    def at(self, time_s: float) -> Scene:
        """The scene ``time_s`` seconds into the run: for a moving field, its truth and
        sources at that time; a static field's scene is itself."""
        if self.moving is None:
            return self
        now = self.moving.at(time_s)
        candidates = torch.as_tensor(self.candidates, dtype=torch.float64)
        return replace(
            self,
            truth=now.evaluate_true(candidates).detach().numpy(),
            sources=now.sources.detach().numpy().reshape(-1, 2),
        )

    def cells(self, positions: np.ndarray) -> list[shapely.Polygon] | None:
        """The robots' cells for team positions `r x 2`, or None without a partition."""
        if self.partition is None:
            return None
        return self.partition.cells(torch.as_tensor(positions, dtype=torch.float64))


def scene_of(spec: RunSpec) -> Scene:
    """Rebuild the setting of run ``spec`` from its spec (no simulation is run)."""
    sim = build(spec)
    (x_lo, y_lo), (x_hi, y_hi) = sim.setup.workspace.bounds.tolist()
    return Scene(
        extent=(x_lo, x_hi, y_lo, y_hi),
        candidates=sim.candidates.numpy(),
        truth=sim.truth.detach().numpy(),
        sources=sim.sources.detach().numpy().reshape(-1, 2),
        starts=torch.stack([r.position for r in sim.robots]).numpy(),
        partition=sim.partition,
        unit=sim.setup.field.unit,
        moving=sim.setup.field if sim.setup.field.moving else None,
    )
