"""Hyperpriors of the map's GP, shared by the BoTorch model and the fast path."""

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


@dataclass(frozen=True)
class Hyperparameters:
    """Hyperparameters of the standardised, input-normalised GP.

    Args:
        lengthscale: RBF lengthscale ``l`` in normalised input units.
        outputscale: Signal variance ``sigma_f^2`` in standardised units.
        noise: Gaussian noise variance in standardised units.
    """

    lengthscale: float
    outputscale: float
    noise: float

    @classmethod
    def initial(cls) -> Hyperparameters:
        """The values a freshly built BoTorch model starts from (a cold start)."""
        return cls(
            lengthscale=math.exp(LENGTHSCALE_LOC - LENGTHSCALE_SCALE**2),
            outputscale=math.log(2.0),  # softplus(0): ScaleKernel's raw default
            noise=math.exp(NOISE_LOC - NOISE_SCALE**2),
        )
