"""The map's modelling choices the study leaves open: prior mean, units, hyperparameters, start.

Every backend that offers them declares them in its signature with the types
below and builds one :class:`MapChoices`, which does what each choice means
for the data the GP sees (:meth:`MapChoices.standardize`), the
hyperparameters it holds (:meth:`MapChoices.fixed`, :meth:`MapChoices.initial`)
and, for BoTorch models, the outcome transform and prior mean
(:meth:`MapChoices.botorch_model`):

- ``mean``: the GP's prior mean. ``data``: the mean of the measurements
  (BoTorch's ``Standardize``); ``constant``: a constant learned with the
  hyperparameters (its likelihood optimum, profiled out of the fit);
  ``zero``: 0 in the field's raw units (dBm), where the reference code base
  puts it -- which makes the field's arbitrary offset (the transmit power)
  matter; or a mean function of :data:`~adaptsamp.models.means.MEANS`
  (``path_loss``), whose parameters a BoTorch fit learns with the
  hyperparameters (BoTorch models only, :meth:`MapChoices.mean_function`).
- ``units``: where the hyperparameters live. ``standardised``: outcomes over
  their standard deviation (the hyperpriors are written for these);
  ``raw``: the field's own units.
- ``hyperparameters``: ``learned`` (by maximum likelihood, with the hyperpriors
  if ``model.priors``), ``libgp`` (fixed at the reference code base's values,
  :data:`LIBGP`), or fixed at given values ``{lengthscale, outputscale,
  noise}`` in metres and raw units^2. Fixed hyperparameters are never
  refitted; the units then make no difference to the map.
- ``start``: where the optimiser starts a cold fit: ``botorch`` (a freshly built
  BoTorch model's values, :meth:`Hyperparameters.initial`) or ``libgp``
  (:data:`LIBGP`, in the GP's units).

The kernel (``model.kernel``, every backend's) comes with them, as a
:class:`~adaptsamp.models.kernels.MapKernel`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
from botorch.models import SingleTaskGP
from pydantic import (
    ConfigDict,
    TypeAdapter,
    ValidatorFunctionWrapHandler,
    WithJsonSchema,
    WrapValidator,
)
from pydantic_core import PydanticCustomError
from scipy.linalg import cho_factor, cho_solve
from torch import Tensor
from typing_extensions import TypedDict

from adaptsamp.located import MISSING, LocatedError
from adaptsamp.models.exact.likelihood import Standardized
from adaptsamp.models.exact.replicated_data import ReplicatedData
from adaptsamp.models.kernels import SE, MapKernel
from adaptsamp.models.kernels.scaled_distance import AXES, SECOND_LENGTHSCALE
from adaptsamp.models.means import MEANS, Frame, MeanFunction
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.models.single_task import build_gp, normalising_cube, set_hyperparameters
from adaptsamp.options import Distance, PositiveMagnitude
from adaptsamp.registry import Component, ComponentOf, UnknownNameError, component_json_schema

#: The GP's prior mean: the data's mean, a learned constant, or 0 in raw units.
PriorMean = Literal["data", "constant", "zero"]
#: The prior means the map's choices hold themselves (any other is a mean function).
PRIOR_MEANS: tuple[PriorMean, ...] = ("data", "constant", "zero")


@dataclass(frozen=True)
class MeanOf(ComponentOf):
    """pydantic marker of a ``mean`` option: a name of :data:`PRIOR_MEANS` as it is, or a
    mean function of :data:`~adaptsamp.models.means.MEANS` as a
    :class:`~adaptsamp.registry.Component` (its options validated)."""

    def validate(self, spec: Any) -> Any:
        """The name of a prior mean, or the mean function's :class:`Component`."""
        if isinstance(spec, str) and spec in PRIOR_MEANS:
            return spec
        try:
            return self.registry.component(spec)
        except UnknownNameError:
            names = ", ".join(repr(n) for n in self.registry.names())
            shown = repr(spec)
            raise PydanticCustomError(
                "mean",
                f"must be 'data', 'constant', 'zero' or a mean function ({names}), got {shown}",
            ) from None

    def __get_pydantic_json_schema__(self, schema: Any, handler: Any) -> dict[str, Any]:
        return {
            "anyOf": [{"enum": list(PRIOR_MEANS)}, component_json_schema(self.registry)],
            "description": "a prior mean: data, constant, zero, or a mean function",
        }


#: A prior mean (``data``, ``constant``, ``zero``) or a mean function (``path_loss``).
MeanChoice = Annotated[PriorMean | Component, MeanOf(MEANS)]

#: The units the hyperparameters are learned in.
Units = Literal["standardised", "raw"]
#: Where a cold fit starts: BoTorch's fresh model, or the reference code base's values.
Start = Literal["botorch", "libgp"]


class FixedHyperparameters(TypedDict):
    """Hyperparameters fixed at given values, in metres and the field's raw units^2.

    Args:
        lengthscale: The kernel's lengthscale (m), in (0, 1e7]; for a kernel with one
            lengthscale per axis (``ard: true``) a list of one per axis ``[x, y]``, or one
            for both.
        outputscale: The signal variance (raw units^2, dBm^2 for Wi-Fi), in (0, 1e12].
        noise: The noise variance of one measurement (raw units^2), in (0, 1e12].
    """

    __pydantic_config__ = ConfigDict(extra="forbid")  # type: ignore[misc]
    lengthscale: Distance | list[Distance]
    outputscale: PositiveMagnitude
    noise: PositiveMagnitude


#: The names a ``hyperparameters`` option may give instead of values.
HYPERPARAMETER_NAMES = ("learned", "libgp")


def _named_or_fixed(value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
    """A name of :data:`HYPERPARAMETER_NAMES` as it is, or a mapping of fixed values."""
    if isinstance(value, str) and value in HYPERPARAMETER_NAMES:
        return value
    if not isinstance(value, Mapping):
        raise PydanticCustomError(
            "hyperparameters",
            f"must be 'learned', 'libgp' or fixed values (a mapping of lengthscale, "
            f"outputscale and noise), got {value!r}".replace("{", "{{").replace("}", "}}"),
        )
    return handler(value)


#: ``learned``, the ``libgp`` preset, or fixed values (one error per bad key of a mapping).
if TYPE_CHECKING:  # a name or fixed values, to readers and mypy
    HyperparameterChoice = FixedHyperparameters | str
else:  # validated as the mapping alone, so a bad mapping's errors name its own keys
    HyperparameterChoice = Annotated[
        FixedHyperparameters,
        WrapValidator(_named_or_fixed),
        WithJsonSchema(
            {
                "anyOf": [
                    {"enum": list(HYPERPARAMETER_NAMES)},
                    TypeAdapter(FixedHyperparameters).json_schema(),
                ]
            }
        ),
    ]

#: The reference code base's (libgp's) starting values: log-hyperparameters (0.5, 0.5, 0.1)
#: for log lengthscale, log signal std and log noise std, on raw measurements.
LIBGP = Hyperparameters(
    lengthscale=math.exp(0.5), outputscale=math.exp(2 * 0.5), noise=math.exp(2 * 0.1)
)


class ChoiceError(LocatedError):
    """Options a backend cannot combine, located at the one to change (``str(err)`` is
    ``start: what is wrong``).

    Args:
        option: The option to change, as the backend's signature names it (or its key path
            inside it, ``("hyperparameters", "lengthscale")``).
        message: What is wrong with it.
        value: The option's value.
    """

    def __init__(self, option: str | tuple[str, ...], message: str, value: Any = MISSING) -> None:
        path = (option,) if isinstance(option, str) else option
        super().__init__(path, message, value)
        self.option = path[0]


@dataclass(frozen=True)
class MapChoices:
    """The open modelling choices of one map (see the module's docs for each).

    Args:
        mean: ``data``, ``constant``, ``zero``, or a mean function (a name or
            :class:`~adaptsamp.registry.Component` of :data:`~adaptsamp.models.means.MEANS`).
        units: ``standardised`` or ``raw``.
        hyperparameters: ``learned``, ``libgp`` or fixed values (metres, raw units^2).
        start: ``botorch`` or ``libgp``.
        kernel: The GP's kernel.

    Raises:
        ChoiceError: For a ``start`` with fixed hyperparameters (nothing is fitted).
    """

    mean: PriorMean | Component | str = "data"
    units: Units = "standardised"
    hyperparameters: HyperparameterChoice = "learned"
    start: Start = "botorch"
    kernel: MapKernel = SE

    def __post_init__(self) -> None:
        if isinstance(self.mean, str) and self.mean not in PRIOR_MEANS:
            object.__setattr__(self, "mean", MEANS.component(self.mean))
        if self.is_fixed and self.start != "botorch":
            raise ChoiceError(
                "start", "has no effect with fixed hyperparameters (none is fitted)", self.start
            )
        if self.is_fixed:
            self._check_fixed_for_kernel()

    def _check_fixed_for_kernel(self) -> None:
        """Fixed values give a lengthscale (or one per axis), a signal variance and the noise:
        refuse them for a kernel with other parameters, and a list for one lengthscale."""
        further = [n for n in self.kernel.parameter_names[2:] if n != SECOND_LENGTHSCALE]
        if further:
            raise ChoiceError(
                "hyperparameters",
                "fixed values give a lengthscale, a signal variance and the noise; this kernel "
                f"also has {', '.join(further)}: learn them (hyperparameters: learned)",
            )
        lengthscale = None if isinstance(self.hyperparameters, str) else self.hyperparameters
        if lengthscale is None or not isinstance(lengthscale["lengthscale"], list):
            return
        values = lengthscale["lengthscale"]
        if SECOND_LENGTHSCALE not in self.kernel.parameter_names:
            raise ChoiceError(
                ("hyperparameters", "lengthscale"),
                "a list of lengthscales (one per axis) needs a kernel with ard: true",
                values,
            )
        if len(values) != AXES:
            raise ChoiceError(
                ("hyperparameters", "lengthscale"),
                f"needs one lengthscale per axis ({AXES}), got {len(values)}",
                values,
            )

    @property
    def mean_function(self) -> MeanFunction | None:
        """The mean function :attr:`mean` names, built; None for a prior mean of its own."""
        return MEANS.build(self.mean) if isinstance(self.mean, Component) else None

    def refuse_mean_function(self, backend: str) -> None:
        """Refuse a mean function on a backend that fits none (only BoTorch models learn
        its parameters).

        Raises:
            ChoiceError: At ``mean``, saying which backend takes it.
        """
        if isinstance(self.mean, Component):
            name = self.mean.name
            raise ChoiceError(
                "mean",
                f"the mean function {name!r} is learned by the botorch backend only "
                f"(set model.backend.name: botorch); the {backend} backend's mean is "
                f"one of {', '.join(PRIOR_MEANS)}",
                self.mean.to_config(),
            )

    @property
    def is_fixed(self) -> bool:
        """Whether the hyperparameters are fixed (never refitted)."""
        return self.hyperparameters != "learned"

    @property
    def standardises(self) -> bool:
        """Whether outcomes are divided by their standard deviation (fixed ones never are:
        the map is the same in either units, and its hyperparameters stay put)."""
        return self.units == "standardised" and not self.is_fixed

    # The data the GP sees ------------------------------------------------------------
    def standardize(self, data: ReplicatedData) -> Standardized:
        """``data`` in the GP's units: centred on the prior mean's base (the data mean,
        or 0 for ``zero``) and divided by the std if :attr:`standardises`."""
        centre = 0.0 if self.mean == "zero" else None
        return Standardized.from_data(data, centre, None if self.standardises else 1.0)

    def with_mean(self, hp: Hyperparameters, data: Standardized) -> Standardized:
        """``data`` with the prior mean at ``hp`` taken out: for ``constant``, shifted by
        the constant that maximises the likelihood (generalised least squares); else as is.

        Raises:
            numpy.linalg.LinAlgError: If the kernel matrix is not positive definite.
        """
        if self.mean != "constant" or len(data.means) == 0:
            return data
        A = self.kernel.covariance_between(hp, data.sqdist, data.points, data.points)
        A[np.diag_indices_from(A)] += hp.noise * data.inverse_counts
        factor = cho_factor(A, lower=True, check_finite=False)
        ones = np.ones_like(data.means)
        weights = cho_solve(factor, ones, check_finite=False)
        constant = float(weights @ data.means / (weights @ ones))
        y_mean = data.y_mean + data.y_std * constant
        return replace(data, means=data.means - constant, y_mean=y_mean)

    # Hyperparameters -------------------------------------------------------------------
    def fixed(self, extent: float) -> Hyperparameters | None:
        """The fixed hyperparameters in the GP's units (inputs over ``extent``, raw
        outcomes), or None if they are learned."""
        if not self.is_fixed:
            return None
        if isinstance(self.hyperparameters, str):
            raw = LIBGP
        else:
            values = self.hyperparameters
            lengthscale = values["lengthscale"]
            if isinstance(lengthscale, list):  # one per axis (checked in __post_init__)
                raw = Hyperparameters(
                    lengthscale=lengthscale[0],
                    outputscale=values["outputscale"],
                    noise=values["noise"],
                    extra=((SECOND_LENGTHSCALE, lengthscale[1]),),
                )
            else:
                raw = Hyperparameters(
                    lengthscale=lengthscale,
                    outputscale=values["outputscale"],
                    noise=values["noise"],
                )
        return self.kernel.initial_hyperparameters(raw).to_model_units(extent, 1.0)

    def initial(self, extent: float, y_std: float) -> Hyperparameters:
        """Where a cold fit starts, in the GP's units (outcomes over ``y_std``), with every
        parameter of the kernel."""
        if self.start == "libgp":
            base = LIBGP.to_model_units(extent, y_std**2)
        else:
            base = Hyperparameters.initial()
        return self.kernel.initial_hyperparameters(base)

    # BoTorch models ----------------------------------------------------------------------
    def botorch_model(
        self, train_X: Tensor, train_Y: Tensor, bounds: Tensor, use_priors: bool
    ) -> SingleTaskGP:
        """A fresh :func:`~adaptsamp.models.single_task.build_gp` model with these choices: its
        outcome transform (``Standardize`` or none) and prior mean (zero, a learned
        ``ConstantMean``, or a constant fixed at the data mean or at 0 raw), at the
        fixed hyperparameters or where a fit starts."""
        gp = build_gp(
            train_X,
            train_Y,
            bounds,
            use_priors=use_priors,
            mean="zero" if self._botorch_zero_mean() else "constant",
            kernel=self.kernel,
            standardize=self.standardises,
        )
        function = self.mean_function
        if function is not None:
            lower, side = normalising_cube(bounds)
            y_mean, y_std = self.y_mean(gp), self.y_std(gp)
            frame = Frame(lower.to(train_X.dtype), side, y_mean, y_std)
            gp.mean_module = function.module(train_X, train_Y, bounds, frame)
        fixed_mean = self._botorch_fixed_mean(gp, train_Y)
        if fixed_mean is not None:
            gp.mean_module.constant.data.fill_(fixed_mean)
            gp.mean_module.raw_constant.requires_grad_(False)
        _, extent = normalising_cube(bounds)
        fixed = self.fixed(extent)
        if fixed is not None:  # a fit learns the constant mean alone, if it is learned
            gp.covar_module.requires_grad_(False)
            gp.likelihood.requires_grad_(False)
        set_hyperparameters(
            gp, fixed if fixed is not None else self.initial(extent, self.y_std(gp)), self.kernel
        )
        return gp

    @property
    def fits(self) -> bool:
        """Whether a refit learns anything: the hyperparameters, a constant mean or a mean
        function's parameters."""
        return not self.is_fixed or self.mean == "constant" or isinstance(self.mean, Component)

    def _botorch_zero_mean(self) -> bool:
        """Whether the model's prior mean is exactly zero in its own units."""
        if self.mean == "data":
            return self.standardises
        return self.mean == "zero" and not self.standardises

    def _botorch_fixed_mean(self, gp: SingleTaskGP, train_Y: Tensor) -> float | None:
        """The constant a ``ConstantMean`` is frozen at, in the model's units, or None."""
        if self.mean == "data" and not self.standardises:
            return float(train_Y.mean())
        if self.mean == "zero" and self.standardises:
            tf: Any = gp.outcome_transform
            return float(-tf.means.squeeze() / tf.stdvs.squeeze())
        return None

    def y_mean(self, gp: SingleTaskGP) -> float:
        """The mean a BoTorch model's outcomes are centred on (0 without a transform)."""
        if not self.standardises:
            return 0.0
        means: Tensor = gp.outcome_transform.means  # type: ignore[union-attr,assignment]
        return float(means.squeeze())

    def y_std(self, gp: SingleTaskGP) -> float:
        """The std a BoTorch model's outcomes are divided by (1 without a transform)."""
        if not self.standardises:
            return 1.0
        stdvs: Tensor = gp.outcome_transform.stdvs  # type: ignore[union-attr,assignment]
        return float(stdvs.squeeze())
