"""A source that moves: the Wi-Fi access point drifting at a constant velocity.

A moving field is a field whose values change with the run's simulated time:
:meth:`Field.at <adaptsamp.fields.Field.at>` gives the static field as it is at
a time, and the run measures, and scores its map, against that field at the time
of each measurement. A :class:`Drift` is the source's path: from its start at a
constant velocity for ``duration_s`` seconds, then still at the end of the path.
The whole path must lie in the workspace.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

import torch
from torch import Tensor

from adaptsamp.fields.wifi import (
    Frequency,
    LogBase,
    NoiseVariance,
    PathLossExponent,
    ReferenceDistance,
    TxPower,
    WiFiPathLoss,
)
from adaptsamp.located import LocatedError
from adaptsamp.options import MAX_SPEED, Duration, Finite, Interval, Point

#: One component of a velocity in m/s, in [-MAX_SPEED, MAX_SPEED].
VelocityComponent = Annotated[Finite, Interval(ge=-MAX_SPEED, le=MAX_SPEED)]
#: A velocity ``(vx, vy)`` in m/s, each component in [-100, 100].
Velocity = tuple[VelocityComponent, VelocityComponent]


@dataclass(frozen=True)
class Drift:
    """A source's straight path: ``start + velocity * min(t, duration_s)``.

    Args:
        start: `d` Tensor, where the source is at time 0 (metres).
        velocity: `d` Tensor, its velocity in m/s.
        duration_s: How long it moves (seconds); it stays at the path's end after.
    """

    start: Tensor
    velocity: Tensor
    duration_s: float

    def position(self, time_s: float) -> Tensor:
        """`d` Tensor, the source's position ``time_s`` seconds into the run.

        Raises:
            ValueError: If ``time_s`` is not a finite number.
        """
        if not math.isfinite(time_s):
            raise ValueError(f"the time must be a finite number of seconds, got {time_s!r}")
        moved = min(max(float(time_s), 0.0), self.duration_s)
        return self.start + self.velocity * moved

    @property
    def end(self) -> Tensor:
        """`d` Tensor, where the path ends (at ``duration_s``)."""
        return self.position(self.duration_s)

    def refusal(self, bounds: Tensor) -> str | None:
        """Why this path leaves the `2 x d` workspace ``bounds``, or None if it stays in.

        The path is a segment and the workspace a box, so both ends in it suffice.
        """
        lo, hi = bounds.to(torch.float64)
        end = self.end
        if bool(((end >= lo) & (end <= hi)).all()):
            return None
        box = " x ".join(f"[{a:g}, {b:g}]" for a, b in zip(lo.tolist(), hi.tolist(), strict=True))
        start_text = ", ".join(f"{v:g}" for v in self.start.tolist())
        end_text = ", ".join(f"{v:g}" for v in end.tolist())
        return (
            f"the source drifts from ({start_text}) to ({end_text}) in duration_s = "
            f"{self.duration_s:g} s, outside the workspace {box}: lower the velocity or "
            "duration_s, or start the source elsewhere"
        )


class MovingWiFi(WiFiPathLoss):
    r"""The Wi-Fi path loss of an access point that drifts at a constant velocity.

    At time ``t`` (seconds into the run) the field is :class:`WiFiPathLoss` with
    the access point at ``source + velocity * min(t, duration_s)``: it moves for
    ``duration_s`` seconds, then stays where its path ends. The path must stay
    in the workspace. :meth:`evaluate_true`, :meth:`forward` and :attr:`sources`
    are the field at time 0; :meth:`at` gives it at any time.

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        source: Where the access point starts ``(x, y)``, in metres.
        velocity: Its velocity ``(vx, vy)`` in m/s, each component in [-100, 100].
        duration_s: How long it moves, in (0, 1e6] seconds (then it stays still).
        tx_power_dbm: Transmit power ``P_tx`` in dBm, in [-300, 300].
        frequency_hz: Carrier frequency ``f``, in [1e3, 1e12] Hz.
        path_loss_exponent: ``n``, in [0, 10].
        noise_variance: Measurement noise variance in dBm^2, in (0, 1e4].
        reference_distance: ``d0`` in metres, in [1e-3, 1e3].
        log_base: ``"e"`` or ``"10"``.

    Raises:
        LocatedError: At ``velocity``, if the source's path leaves the workspace.
    """

    moving = True

    def __init__(
        self,
        bounds: Tensor,
        source: Point,
        velocity: Velocity = (0.01, 0.01),
        duration_s: Duration = 500.0,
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
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise LocatedError(("duration_s",), "must be a finite number > 0", duration_s)
        speed = torch.as_tensor(velocity, dtype=torch.float64)
        if speed.shape != (2,) or not bool(torch.isfinite(speed).all()):
            raise LocatedError(("velocity",), "must be two finite numbers (vx, vy)", velocity)
        self.drift = Drift(self.source.clone(), speed, float(duration_s))
        refusal = self.drift.refusal(self.bounds)
        if refusal is not None:
            raise LocatedError(("velocity",), refusal, list(velocity))

    def at(self, time_s: float) -> WiFiPathLoss:
        """The static field ``time_s`` seconds into the run: the access point moved.

        Raises:
            ValueError: If ``time_s`` is not a finite number.
        """
        return WiFiPathLoss(
            self.bounds,
            tuple(self.drift.position(time_s).tolist()),  # type: ignore[arg-type]
            tx_power_dbm=self.tx_power_dbm,
            frequency_hz=self.frequency_hz,
            path_loss_exponent=self.path_loss_exponent,
            noise_variance=self.noise_variance,
            reference_distance=self.reference_distance,
            log_base=self.log_base,
        )


__all__ = ["Drift", "MovingWiFi", "Velocity"]
