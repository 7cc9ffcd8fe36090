"""The log-distance path loss as a prior mean: ``m(x) = P0 - 10 n log(max(|x - s|, d0) / d0)``.

The law of :class:`adaptsamp.fields.WiFiPathLoss` (field ``wifi``), with its
``log_base`` and ``reference_distance``: ``P0`` is the level at ``d0`` (the
field's ``RSS_d0``), ``n`` the path-loss exponent and ``s`` the access point.
All three are parameters of the GPyTorch module, learned by ``fit_gpytorch_mll``
with the kernel's hyperparameters; the GP models what the law leaves (walls,
shadowing). The source is bounded to the workspace, the exponent to [0, 10].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

import torch
from gpytorch.constraints import Interval as IntervalConstraint
from pydantic import BeforeValidator, Field
from torch import Tensor

from adaptsamp.models.means.mean_function import FieldMean, Frame, MeanFunction
from adaptsamp.options import Finite

#: ``e`` or ``10``, as the ``wifi`` field's ``log_base`` (a YAML ``10`` is read as ``"10"``).
LogBase = Annotated[Literal["e", "10"], BeforeValidator(lambda v: "10" if v == 10 else v)]
LOG_BASES = {"e": math.e, "10": 10.0}
#: The reference distance in metres: [1 mm, 1 km], as the ``wifi`` field's.
ReferenceDistance = Annotated[Finite, Field(ge=1e-3, le=1e3)]
#: The range the exponent is learned in (the ``wifi`` field's).
MAX_EXPONENT = 10.0
#: The exponent a fit starts from when the data cannot say (free space).
FREE_SPACE = 2.0
#: How far inside its bounds a bounded parameter starts (its transform is infinite on them).
_INSIDE = 1e-4


class PathLossMean(FieldMean):
    """The path-loss law as a GPyTorch mean module of a ``SingleTaskGP`` (see the module).

    Args:
        frame: Where the model's inputs and outcomes live.
        bounds: `2 x d` Tensor of the workspace bounds the source stays in (metres).
        source: `d` Tensor, the source a fit starts from (metres).
        reference_power: ``P0`` a fit starts from (the field's units).
        exponent: ``n`` a fit starts from, in [0, 10].
        log_base: ``math.e`` or 10.
        reference_distance: ``d0`` (metres).
    """

    def __init__(
        self,
        frame: Frame,
        bounds: Tensor,
        source: Tensor,
        reference_power: float,
        exponent: float,
        log_base: float,
        reference_distance: float,
    ) -> None:
        super().__init__()
        dt = torch.float64
        self.frame = frame
        self.log_base = float(log_base)
        self.reference_distance = float(reference_distance)
        lower = (bounds[0].to(dt) - frame.lower.to(dt)) / frame.extent
        upper = (bounds[1].to(dt) - frame.lower.to(dt)) / frame.extent
        d = int(bounds.shape[-1])
        self.register_parameter("raw_source", torch.nn.Parameter(torch.zeros(d, dtype=dt)))
        self.register_constraint("raw_source", IntervalConstraint(lower, upper))
        self.register_parameter("raw_exponent", torch.nn.Parameter(torch.zeros((), dtype=dt)))
        self.register_constraint("raw_exponent", IntervalConstraint(0.0, MAX_EXPONENT))
        # P0 in the model's units (standardised, or raw): its scale is the data's.
        self.register_parameter("raw_power", torch.nn.Parameter(torch.zeros((), dtype=dt)))
        self.set(source, reference_power, exponent)

    def set(self, source: Tensor, reference_power: float, exponent: float) -> None:
        """Put the parameters at ``source`` (`d`, metres), ``P0`` and ``n`` (field units),
        each just inside its bounds."""
        c = self.raw_source_constraint
        span = c.upper_bound - c.lower_bound
        normalised = (source.to(torch.float64) - self.frame.lower) / self.frame.extent
        normalised = torch.minimum(
            torch.maximum(normalised, c.lower_bound + _INSIDE * span),
            c.upper_bound - _INSIDE * span,
        )
        n = min(max(float(exponent), _INSIDE * MAX_EXPONENT), (1 - _INSIDE) * MAX_EXPONENT)
        with torch.no_grad():
            self.raw_source.copy_(c.inverse_transform(normalised))
            self.raw_exponent.copy_(
                self.raw_exponent_constraint.inverse_transform(torch.tensor(n, dtype=torch.float64))
            )
            self.raw_power.fill_((float(reference_power) - self.frame.y_mean) / self.frame.y_std)

    @property
    def source(self) -> Tensor:
        """`d` Tensor, the source ``s`` in metres."""
        normalised = self.raw_source_constraint.transform(self.raw_source)
        return self.frame.lower + self.frame.extent * normalised

    @property
    def exponent(self) -> Tensor:
        """The path-loss exponent ``n`` (a 0-d Tensor)."""
        return self.raw_exponent_constraint.transform(self.raw_exponent)

    @property
    def reference_power(self) -> Tensor:
        """``P0``, the level at ``d0`` in the field's units (a 0-d Tensor)."""
        return self.frame.y_mean + self.frame.y_std * self.raw_power

    def source_estimate(self) -> Tensor:
        """`d` Tensor: the learned source ``s`` (metres)."""
        return self.source.detach().clone()

    def forward(self, x: Tensor) -> Tensor:
        """The law at `batch x n x d` normalised inputs, in the model's units -> `batch x n`."""
        metres = self.frame.lower + self.frame.extent * x
        d0 = self.reference_distance
        # Clamped before the root: no gradient through |x - s| = 0.
        sqdist = ((metres - self.source) ** 2).sum(-1).clamp_min(d0**2)
        log_ratio = 0.5 * torch.log(sqdist / d0**2) / math.log(self.log_base)
        value = self.reference_power - 10.0 * self.exponent * log_ratio
        return (value - self.frame.y_mean) / self.frame.y_std


@dataclass(frozen=True)
class PathLoss(MeanFunction):
    """The log-distance path loss (mean function ``path_loss``): Wi-Fi's law, learned.

    Each fit starts with the source at the strongest measurement, and ``P0`` and
    ``n`` at their least squares for that source (``n`` at 2, free space, where the
    data cannot say).

    Args:
        log_base: ``"e"`` (the ``wifi`` field's default) or ``"10"`` (the radio model).
        reference_distance: ``d0`` in metres, in [1e-3, 1e3] (the law is flat inside it).
    """

    log_base: LogBase = "e"
    reference_distance: ReferenceDistance = 1.0

    def module(
        self, train_X: Tensor, train_Y: Tensor, bounds: Tensor, frame: Frame
    ) -> PathLossMean:
        """The law's module, started from the data (see the class)."""
        base, d0 = LOG_BASES[self.log_base], float(self.reference_distance)
        X, y = train_X.to(torch.float64), train_Y.to(torch.float64).reshape(-1)
        source = X[int(torch.argmax(y))]
        sqdist = ((X - source) ** 2).sum(-1).clamp_min(d0**2)
        g = -10.0 * 0.5 * torch.log(sqdist / d0**2) / math.log(base)
        power, exponent = _line_fit(g.tolist(), y.tolist())
        return PathLossMean(frame, bounds, source, power, exponent, base, d0)


def _line_fit(g: list[float], y: list[float]) -> tuple[float, float]:
    """``(P0, n)`` of the least-squares line ``y = P0 + n g``, ``n`` at :data:`FREE_SPACE`
    (and ``P0`` the mean of ``y - n g``) where the data cannot say or ``n`` leaves (0, 10).

    Sums by ``math.fsum`` (correctly rounded): the start, and so the fit, is the same bit
    for bit wherever the data lie in memory, as a LAPACK least squares' is not.
    """
    k = len(g)
    g_mean, y_mean = math.fsum(g) / k, math.fsum(y) / k
    spread = math.fsum((a - g_mean) ** 2 for a in g)
    if k > 1 and spread > 0:
        slope = math.fsum((a - g_mean) * (b - y_mean) for a, b in zip(g, y, strict=True)) / spread
        if 0 < slope < MAX_EXPONENT:
            return y_mean - slope * g_mean, slope
    return math.fsum(b - FREE_SPACE * a for a, b in zip(g, y, strict=True)) / k, FREE_SPACE
