"""Hyperpriors, box and starting values of the map's GP, shared by every implementation."""

from __future__ import annotations

import math
from dataclasses import dataclass

# BoTorch's defaults (Hvarfner et al. 2024) for a 2-d input, plus its classic
# Gamma(2, 0.15) prior on the output scale: the kernel here carries a
# ScaleKernel, which BoTorch's default SingleTaskGP no longer does.
LENGTHSCALE_LOC = math.sqrt(2) + 0.5 * math.log(2)
LENGTHSCALE_SCALE = math.sqrt(3)
OUTPUTSCALE_CONCENTRATION = 2.0
OUTPUTSCALE_RATE = 0.15
NOISE_LOC = -4.0
NOISE_SCALE = 1.0
MIN_LENGTHSCALE = 2.5e-2
MIN_NOISE = 1e-4

#: Box on (lengthscale, outputscale, noise) in the GP's units, for every optimiser.
#: The lower ends are BoTorch's constraints; the upper ends only keep pure-MLE
#: fits from drifting to overflow.
LENGTHSCALE_BOUNDS = (MIN_LENGTHSCALE, 1e2)
OUTPUTSCALE_BOUNDS = (1e-6, 1e4)
NOISE_BOUNDS = (MIN_NOISE, 1e2)


@dataclass(frozen=True)
class Hyperparameters:
    """The map's GP hyperparameters: kernel lengthscale, signal variance, noise variance.

    One type in two units. In the GP's own units (what the optimisers and the
    models hold) inputs are divided by the side of the workspace's normalising
    cube and outcomes standardised; in the field's units (what
    :meth:`~adaptsamp.models.FieldMap.hyperparameters` reports and the run
    tables record) the lengthscale is in metres and the variances in the
    field's raw units squared. :meth:`to_field_units` and
    :meth:`to_model_units` convert.

    Args:
        lengthscale: Lengthscale ``l``.
        outputscale: Signal variance ``sigma_f^2``.
        noise: Measurement noise variance ``s^2``.
    """

    lengthscale: float
    outputscale: float
    noise: float

    @classmethod
    def initial(cls) -> Hyperparameters:
        """The values a freshly built BoTorch model starts from (a cold start), GP units."""
        return cls(
            lengthscale=math.exp(LENGTHSCALE_LOC - LENGTHSCALE_SCALE**2),
            outputscale=math.log(2.0),  # softplus(0): ScaleKernel's raw default
            noise=math.exp(NOISE_LOC - NOISE_SCALE**2),
        )

    def to_field_units(self, extent: float, y_var: float) -> Hyperparameters:
        """From the GP's units to the field's.

        Args:
            extent: Side of the normalising cube (metres per input unit).
            y_var: Variance the outcomes were standardised by (raw units^2).
        """
        return Hyperparameters(
            self.lengthscale * extent, self.outputscale * y_var, self.noise * y_var
        )

    def to_model_units(self, extent: float, y_var: float) -> Hyperparameters:
        """From the field's units back to the GP's (the inverse of :meth:`to_field_units`)."""
        return Hyperparameters(
            self.lengthscale / extent, self.outputscale / y_var, self.noise / y_var
        )
