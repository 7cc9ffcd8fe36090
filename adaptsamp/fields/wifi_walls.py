"""Wi-Fi behind walls: the log-distance path loss less a fixed loss per wall crossed."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Annotated

import numpy as np
import shapely
import torch
from pydantic import ConfigDict, TypeAdapter, WithJsonSchema
from torch import Tensor
from typing_extensions import TypedDict

from adaptsamp.fields.wifi import (
    Frequency,
    LogBase,
    NoiseVariance,
    PathLossExponent,
    ReferenceDistance,
    TxPower,
    WiFiPathLoss,
)
from adaptsamp.options import Interval, NonNegative, Point

#: The loss of one wall in dB: [0, 200] (drywall 3 to 5, brick 8 to 12, concrete 15 to 25).
WallLoss = Annotated[NonNegative, Interval(le=200.0)]

#: One wall: a segment ``from`` -> ``to`` in metres and the loss of crossing it.
Wall = TypedDict("Wall", {"from": Point, "to": Point, "loss_db": WallLoss})
Wall.__pydantic_config__ = ConfigDict(extra="forbid")  # type: ignore[attr-defined]
#: A wall in a field's options, its schema inline (a component's schema keeps no definitions).
WallSpec = Annotated[Wall, WithJsonSchema(TypeAdapter(Wall).json_schema())]


class WiFiWalls(WiFiPathLoss):
    r"""RSS(q) = RSS_d0 - 10 n log(d / d0) - the walls crossed + noise (field ``wifi_walls``).

    The path loss of :class:`~adaptsamp.fields.WiFiPathLoss` with attenuating
    walls: each wall the straight line from the source to ``q`` crosses (touches
    included, tested with Shapely) takes its ``loss_db`` off, once.

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        source: Access point position ``(x, y)`` in metres.
        walls: The walls, each ``{from: [x, y], to: [x, y], loss_db: 5}``: a segment
            inside the workspace, of non-zero length, not through the source, with its
            loss in [0, 200] dB.
        tx_power_dbm: Transmit power ``P_tx`` in dBm, in [-300, 300].
        frequency_hz: Carrier frequency ``f``, in [1e3, 1e12] Hz.
        path_loss_exponent: ``n``, in [0, 10].
        noise_variance: Measurement noise variance in dBm^2, in (0, 1e4].
        reference_distance: ``d0`` in metres, in [1e-3, 1e3].
        log_base: ``"e"`` or ``"10"``, as the ``wifi`` field's.

    Raises:
        ValueError: For a wall outside the workspace, of zero length, not finite or
            through the source, naming it (``walls[k]: ...``).
    """

    def __init__(
        self,
        bounds: Tensor,
        source: Point,
        walls: Sequence[WallSpec] = (),
        tx_power_dbm: TxPower = 20.0,
        frequency_hz: Frequency = 2.4e9,
        path_loss_exponent: PathLossExponent = 3.0,
        noise_variance: NoiseVariance = 0.65,
        reference_distance: ReferenceDistance = 1.0,
        log_base: LogBase = "e",
    ) -> None:
        super().__init__(
            bounds,
            source,
            tx_power_dbm,
            frequency_hz,
            path_loss_exponent,
            noise_variance,
            reference_distance,
            log_base,
        )
        lo, hi = (v.tolist() for v in self.bounds)
        segments, losses = [], []
        for k, wall in enumerate(walls):
            ends = np.array([wall["from"], wall["to"]], dtype=np.float64)
            loss = float(wall["loss_db"])
            where = f"walls[{k}]"
            if not np.isfinite(ends).all():
                raise ValueError(f"{where}: its ends {ends.tolist()} are not finite points")
            if not (math.isfinite(loss) and loss >= 0):
                raise ValueError(f"{where}.loss_db: must be a finite number >= 0, got {loss}")
            for key, end in zip(("from", "to"), ends, strict=True):
                if not all(lo[i] <= end[i] <= hi[i] for i in range(2)):
                    raise ValueError(f"{where}.{key}: {end.tolist()} is outside the workspace")
            if np.array_equal(ends[0], ends[1]):
                raise ValueError(f"{where}: from and to are the same point (a wall of zero length)")
            segment = shapely.LineString(ends)
            if segment.intersects(shapely.Point(self.source.tolist())):
                raise ValueError(f"{where}: passes through the source {self.source.tolist()}")
            segments.append(segment)
            losses.append(loss)
        self.walls = segments
        self.wall_losses = losses

    def walls_crossed(self, X: Tensor) -> Tensor:
        """`batch_shape` long Tensor: how many walls the line from the source to each of
        the `batch_shape x 2` points ``X`` crosses."""
        return self._crossings(X).sum(-1)

    def wall_loss(self, X: Tensor) -> Tensor:
        """`batch_shape` Tensor: the dB the walls take off at `batch_shape x 2` points ``X``."""
        losses = torch.tensor(self.wall_losses, dtype=torch.float64)
        return (self._crossings(X).to(torch.float64) * losses).sum(-1)

    def _crossings(self, X: Tensor) -> Tensor:
        """`batch_shape x w` bool Tensor: which walls each line from the source crosses."""
        points = X.detach().to(torch.float64).reshape(-1, 2).numpy()
        crossed = np.zeros((points.shape[0], len(self.walls)), dtype=bool)
        if self.walls:
            starts = np.broadcast_to(self.source.numpy(), points.shape)
            lines = shapely.linestrings(np.stack([starts, points], axis=1))
            for j, wall in enumerate(self.walls):
                crossed[:, j] = shapely.intersects(lines, wall)
        return torch.from_numpy(crossed).reshape(*X.shape[:-1], len(self.walls))

    def evaluate_true(self, X: Tensor) -> Tensor:
        """Noise-free RSS in dBm at `batch_shape x 2` locations -> `batch_shape`."""
        return super().evaluate_true(X) - self.wall_loss(X)
