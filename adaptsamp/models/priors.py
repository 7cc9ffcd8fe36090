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
#: Box on a rational quadratic's ``alpha`` (GPyTorch's is positive; no prior, as GPyTorch's).
ALPHA_BOUNDS = (1e-3, 1e3)
#: The Normal prior's standard deviation on each weight of a kernel's network (the Gibbs
#: kernel's lengthscale field, the attentive kernel's attention), which the map's
#: hyperparameters carry as ``exp(weight)``: for the Gibbs kernel, a field that varies by a
#: factor ``e`` is plausible a priori, a hundredfold is not.
WEIGHT_PRIOR_SCALE = 1.0
#: Box on ``exp(weight)`` (six prior standard deviations either way of a weight 0).
WEIGHT_BOUNDS = (math.exp(-6.0), math.exp(6.0))


@dataclass(frozen=True)
class ParameterKind:
    """What a kernel parameter is: its unit, its box and whether a hyperprior is on it.

    Args:
        length: In metres in the field's units (a lengthscale), else dimensionless.
        variance: In the field's units squared (a signal variance).
        bounds: The box of every optimiser, in the GP's units.
        prior: ``lengthscale`` (LogNormal), ``outputscale`` (Gamma), ``weight`` (Normal on
            its log, the weight GPyTorch learns) or None.
    """

    length: bool
    variance: bool
    bounds: tuple[float, float]
    prior: str | None


#: A kernel parameter's kind by the last part of its name (``k2.lengthscale_2``: ``lengthscale``):
#: a lengthscale, a signal variance, a factor of a product (a ScaleKernel's outputscale that
#: multiplies another's: dimensionless), a rational quadratic's ``alpha``, a stretch of a
#: lengthscale field (``exp`` of one of the Gibbs kernel's weights) or an attention
#: parameter (``exp`` of one of the attentive kernel's network's): dimensionless.
PARAMETER_KINDS = {
    "lengthscale": ParameterKind(True, False, LENGTHSCALE_BOUNDS, "lengthscale"),
    "outputscale": ParameterKind(False, True, OUTPUTSCALE_BOUNDS, "outputscale"),
    "factor": ParameterKind(False, False, OUTPUTSCALE_BOUNDS, "outputscale"),
    "alpha": ParameterKind(False, False, ALPHA_BOUNDS, None),
    "stretch": ParameterKind(False, False, WEIGHT_BOUNDS, "weight"),
    "attention": ParameterKind(False, False, WEIGHT_BOUNDS, "weight"),
}


def parameter_kind(name: str) -> ParameterKind:
    """The kind of a kernel parameter named ``name`` (``lengthscale_2``, ``k2.factor``, ...).

    Raises:
        KeyError: For a name of no kind.
    """
    return PARAMETER_KINDS[name.rsplit(".", 1)[-1].split("_")[0]]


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

    A kernel with more parameters than a lengthscale and a signal variance (per-axis
    lengthscales, a rational quadratic's ``alpha``, the parts of a sum or a product)
    keeps the others in :attr:`extra`, named as the kernel names them
    (:attr:`MapKernel.parameter_names <adaptsamp.models.kernels.MapKernel.parameter_names>`);
    ``lengthscale`` and ``outputscale`` are then its first part's (along the first axis).

    Args:
        lengthscale: Lengthscale ``l``.
        outputscale: Signal variance ``sigma_f^2``.
        noise: Measurement noise variance ``s^2``.
        extra: The kernel's further parameters as ``(name, value)`` pairs, in its order.
    """

    lengthscale: float
    outputscale: float
    noise: float
    extra: tuple[tuple[str, float], ...] = ()

    @property
    def kernel_values(self) -> tuple[float, ...]:
        """The kernel's parameters in its order: lengthscale, outputscale, then :attr:`extra`."""
        return (self.lengthscale, self.outputscale, *(v for _, v in self.extra))

    @property
    def extra_names(self) -> tuple[str, ...]:
        """The names of :attr:`extra`."""
        return tuple(n for n, _ in self.extra)

    def _scaled(self, length: float, variance: float) -> tuple[tuple[str, float], ...]:
        out = []
        for name, value in self.extra:
            kind = parameter_kind(name)
            out.append(
                (
                    name,
                    value * length if kind.length else value * variance if kind.variance else value,
                )
            )
        return tuple(out)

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
            self.lengthscale * extent,
            self.outputscale * y_var,
            self.noise * y_var,
            self._scaled(extent, y_var),
        )

    def to_model_units(self, extent: float, y_var: float) -> Hyperparameters:
        """From the field's units back to the GP's (the inverse of :meth:`to_field_units`)."""
        return Hyperparameters(
            self.lengthscale / extent,
            self.outputscale / y_var,
            self.noise / y_var,
            self._scaled(1 / extent, 1 / y_var),
        )
