"""Wi-Fi signal strength from one access point: log-distance path loss (docs/method.md §2)."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import torch
from pydantic import BeforeValidator
from torch import Tensor

from adaptsamp.fields.field import Field
from adaptsamp.options import Finite, Interval, NonNegative, Point, Positive

SPEED_OF_LIGHT = 299_792_458.0  # m/s
LOG_BASES = {"e": math.e, "10": 10.0}
#: ``e`` or ``10`` (a YAML ``10`` is read as the string ``"10"``).
LogBase = Annotated[Literal["e", "10"], BeforeValidator(lambda v: "10" if v == 10 else v)]
#: A transmit power in dBm: [-100, 100] (a 10 fW beacon to a 10 MW transmitter).
TxPower = Annotated[Finite, Interval(ge=-300.0, le=300.0)]
#: A carrier frequency in Hz: [1 kHz, 1 THz].
Frequency = Annotated[Finite, Interval(ge=1e3, le=1e12)]
#: A path-loss exponent: [0, 10] (free space is 2, indoor clutter up to 6).
PathLossExponent = Annotated[NonNegative, Interval(le=10.0)]
#: A measurement's noise variance in dBm^2: (0, 1e4] (a standard deviation up to 100 dB).
NoiseVariance = Annotated[Positive, Interval(le=1e4)]
#: The reference distance in metres: [1 mm, 1 km].
ReferenceDistance = Annotated[Finite, Interval(ge=1e-3, le=1e3)]


class WiFiPathLoss(Field):
    r"""RSS(q) = RSS_d0 - 10 n log(d / d0) + noise, with d = max(|q - s|, d0).

    ``RSS_d0 = P_tx + 20 log10(lambda / (4 pi d0))`` is the free-space level at
    the reference distance, ``lambda = c / f``. The model is only defined from
    ``d0`` on, so distances are clamped there (the field is flat inside ``d0``).

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        source: Access point position ``(x, y)`` in metres.
        tx_power_dbm: Transmit power ``P_tx`` in dBm (a constant shift), in [-300, 300]
            (wide enough for a shift that puts the whole field above 0 dBm).
        frequency_hz: Carrier frequency ``f``, in [1e3, 1e12] Hz.
        path_loss_exponent: ``n`` (3 in the main study, 2 in the repeat), in [0, 10].
        noise_variance: Measurement noise variance in dBm^2, in (0, 1e4].
        reference_distance: ``d0`` in metres, in [1e-3, 1e3].
        log_base: ``"e"`` (as the study writes it) or ``"10"`` (the radio model).
    """

    source: Tensor
    unit = "dBm"

    def __init__(
        self,
        bounds: Tensor,
        source: Point,
        tx_power_dbm: TxPower = 20.0,
        frequency_hz: Frequency = 2.4e9,
        path_loss_exponent: PathLossExponent = 3.0,
        noise_variance: NoiseVariance = 0.65,
        reference_distance: ReferenceDistance = 1.0,
        log_base: LogBase = "e",
    ) -> None:
        if noise_variance <= 0:
            raise ValueError(f"noise_variance must be > 0, got {noise_variance}")
        super().__init__(bounds, noise_variance)
        if log_base not in LOG_BASES:
            raise ValueError(f"log_base must be one of {sorted(LOG_BASES)}, got {log_base!r}")
        if reference_distance <= 0:
            raise ValueError(f"reference_distance must be > 0, got {reference_distance}")
        if frequency_hz <= 0:
            raise ValueError(f"frequency_hz must be > 0, got {frequency_hz}")
        self.register_buffer("source", torch.as_tensor(source, dtype=torch.float64))
        self.tx_power_dbm = float(tx_power_dbm)
        self.frequency_hz = float(frequency_hz)
        self.path_loss_exponent = float(path_loss_exponent)
        self.reference_distance = float(reference_distance)
        self.log_base = log_base

    @property
    def wavelength(self) -> float:
        """Carrier wavelength ``lambda = c / f`` in metres."""
        return SPEED_OF_LIGHT / self.frequency_hz

    @property
    def rss_d0(self) -> float:
        """Free-space received power at the reference distance, in dBm."""
        ratio = self.wavelength / (4 * math.pi * self.reference_distance)
        return self.tx_power_dbm + 20 * math.log10(ratio)

    def evaluate_true(self, X: Tensor) -> Tensor:
        """Noise-free RSS in dBm at `batch_shape x 2` locations -> `batch_shape`."""
        d = (X - self.source).norm(dim=-1).clamp_min(self.reference_distance)
        log_ratio = torch.log(d / self.reference_distance) / math.log(LOG_BASES[self.log_base])
        return self.rss_d0 - 10 * self.path_loss_exponent * log_ratio

    @property
    def sources(self) -> Tensor:  # type: ignore[override]
        """`1 x 2` Tensor holding the access point."""
        return self.source.unsqueeze(0)
