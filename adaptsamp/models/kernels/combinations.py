"""Sums and products of kernels, each part with its own signal variance and lengthscales.

``{name: sum, kernels: [se, {name: matern, nu: 2.5}]}`` is ``k = sum_i k_i`` and
``{name: product, kernels: [...]}`` ``k = prod_i k_i``, every part a kernel of
:data:`~adaptsamp.models.kernels.KERNELS` with its own parameters: GPyTorch's
``AdditiveKernel`` and ``ProductKernel`` of the parts' ``ScaleKernel``\\ s. A sum
models a field of several scales (a smooth trend and rough detail); a product
one whose correlation falls off as both parts' do.

The parameters are the parts' in order, the first part's as they are
(``lengthscale``, ``outputscale``, ...) and part ``i``'s (from 2) prefixed
``k<i>.``; in a product, the signal variances after the first are
dimensionless factors (``k2.factor``: they multiply the first's, so only it is in
the field's units squared), each with the signal variance's Gamma prior, as
GPyTorch's ``ScaleKernel`` has. Their likelihood gradients are the parts':
``dK / d theta_i = dK_i / d theta_i`` in a sum and ``(prod_{j != i} K_j) dK_i /
d theta_i`` in a product.

A product of kernels that are products over axes is again one (the sparse
backend's lattice takes it); a sum is not.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Any

import numpy as np
from gpytorch.kernels import AdditiveKernel, Kernel, ProductKernel
from numpy.typing import NDArray
from pydantic import Field
from torch import Tensor

from adaptsamp.models.kernels.kernel_registry import KERNELS, KernelSpec
from adaptsamp.models.kernels.map_kernel import MapKernel, SquaredDistances
from adaptsamp.models.priors import Hyperparameters

Array = NDArray[np.float64]
#: A sum's or product's parts: two or more kernels.
KernelParts = Annotated[list[KernelSpec], Field(min_length=2)]


def _product_but(covariances: list[Array], skip: int) -> Array:
    """The elementwise product of every covariance but the ``skip``-th."""
    out = np.ones_like(covariances[0])
    for j, K in enumerate(covariances):
        if j != skip:
            out = out * K
    return out


def _renamed(name: str, index: int, factor: bool) -> str:
    """Part ``index``'s parameter ``name`` in the combination (``k2.lengthscale``)."""
    if factor:
        head, _, last = name.rpartition(".")
        if last == "outputscale":
            name = f"{head}.factor" if head else "factor"
    return name if index == 0 else f"k{index + 1}.{name}"


@dataclass(frozen=True)
class KernelCombination(MapKernel):
    """What a sum and a product share: their parts, each part's parameters and inputs.

    Args:
        kernels: The parts, two or more kernels (names or mappings with their options).
    """

    kernels: KernelParts
    parts: tuple[MapKernel, ...] = field(init=False, repr=False, compare=False)

    #: Whether the parts' signal variances after the first are factors (a product).
    factors = False

    def __post_init__(self) -> None:
        if len(self.kernels) < 2:
            raise ValueError(f"kernels: needs two or more kernels, got {len(self.kernels)}")
        parts = tuple(k if isinstance(k, MapKernel) else KERNELS.build(k) for k in self.kernels)
        object.__setattr__(self, "parts", parts)

    @property
    def per_axis(self) -> bool:  # type: ignore[override]
        """Whether any part takes per-axis squared differences (then all are given them)."""
        return any(p.per_axis for p in self.parts)

    @property
    def stationary(self) -> bool:  # type: ignore[override]
        """Whether every part is stationary."""
        return all(p.stationary for p in self.parts)

    @property
    def located(self) -> bool:  # type: ignore[override]
        """Whether, not stationary, every part has a closed form (in the distances or the
        points): then so has the combination."""
        return not self.stationary and all(p.stationary or p.located for p in self.parts)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The parts' parameters, the first part's as they are, part ``i``'s as ``k<i>.``."""
        return tuple(
            _renamed(name, i, self.factors and i > 0)
            for i, part in enumerate(self.parts)
            for name in part.parameter_names
        )

    def initial_hyperparameters(self, base: Hyperparameters) -> Hyperparameters:
        """Each part where it starts from ``base``'s lengthscale and signal variance (a part's
        own start, such as a network's seeded weights, included), or at ``base``'s values."""
        given = dict(base.extra)
        plain = Hyperparameters(base.lengthscale, base.outputscale, base.noise)
        values: list[float] = []
        for i, part in enumerate(self.parts):
            own = part.initial_hyperparameters(plain)
            for name, value in zip(part.parameter_names, own.kernel_values, strict=True):
                values.append(given.get(_renamed(name, i, self.factors and i > 0), value))
        return self.hyperparameters(values, base.noise)

    def split(self, hp: Hyperparameters) -> list[Hyperparameters]:
        """Each part's hyperparameters (its own names; the noise is ``hp``'s)."""
        values, out, start = hp.kernel_values, [], 0
        for part in self.parts:
            n = len(part.parameter_names)
            out.append(part.hyperparameters(values[start : start + n], hp.noise))
            start += n
        return out

    def _inputs(self, part: MapKernel, sqdist: SquaredDistances) -> SquaredDistances:
        """A part's squared distances: summed over the axes if it is isotropic."""
        return sqdist if part.per_axis or not self.per_axis else sqdist.sum(-1)

    def covariances(
        self, hp: Hyperparameters, sqdist: SquaredDistances, a: Any = None, b: Any = None
    ) -> list[Any]:
        """Each part's covariances (of the points ``a`` and ``b`` too, for a located part)."""
        return [
            part.covariance_between(h, self._inputs(part, sqdist), a, b)
            for part, h in zip(self.parts, self.split(hp), strict=True)
        ]

    def combined(self, covariances: list[Any]) -> Any:
        """The parts' ``covariances`` (numpy or torch, one shape) combined, first to last."""
        raise NotImplementedError(f"{type(self).__name__} gives combined")

    def covariance_between(
        self, hp: Hyperparameters, sqdist: SquaredDistances, a: Any, b: Any
    ) -> SquaredDistances:
        """The parts' covariances combined (:meth:`combined`)."""
        return self.combined(self.covariances(hp, sqdist, a, b))  # type: ignore[no-any-return]

    def covariance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """The parts' covariances combined (stationary parts: the distances are enough)."""
        return self.covariance_between(hp, sqdist, None, None)

    def log_parameter_gradients(
        self, hp: Hyperparameters, sqdist: Array, W: Array, K: Array
    ) -> Array:
        """Each part's gradients (stationary parts: the distances are enough)."""
        return self.gradients_between(hp, sqdist, W, K, None)

    def gradients_between(
        self, hp: Hyperparameters, sqdist: Array, W: Array, K: Array, points: Array | None
    ) -> Array:
        """Each part's gradients (:meth:`covariance_with_gradients`)."""
        return self.covariance_with_gradients(hp, sqdist, points)[1](W)

    def parts_with_gradients(
        self, hp: Hyperparameters, sqdist: Array, points: Array | None
    ) -> list[tuple[Array, Callable[[Array], Array]]]:
        """Each part's :meth:`~MapKernel.covariance_with_gradients`."""
        return [
            part.covariance_with_gradients(h, self._inputs(part, sqdist), points)
            for part, h in zip(self.parts, self.split(hp), strict=True)
        ]

    def module(self, use_priors: bool = True) -> Kernel:
        """GPyTorch's combination of the parts' modules (each a ``ScaleKernel``)."""
        return self.gpytorch_combination(*(p.module(use_priors) for p in self.parts))

    def gpytorch_combination(self, *modules: Kernel) -> Kernel:
        """``AdditiveKernel`` or ``ProductKernel`` of ``modules``."""
        raise NotImplementedError

    def base_module(self, **lengthscale: Any) -> Kernel:
        """Not one base kernel: :meth:`module` combines the parts'."""
        raise NotImplementedError(f"{type(self).__name__} combines its parts' modules")

    def load(self, module: Kernel, hp: Hyperparameters) -> None:
        """Each part's parameters into its module."""
        for part, sub, h in zip(self.parts, module.kernels, self.split(hp), strict=True):  # type: ignore[union-attr,arg-type]
            part.load(sub, h)

    def read(self, module: Kernel, noise: float) -> Hyperparameters:
        """The parts' parameters from their modules, in order."""
        values: list[float] = []
        for part, sub in zip(self.parts, module.kernels, strict=True):  # type: ignore[union-attr,arg-type]
            values.extend(part.read(sub, noise).kernel_values)
        return self.hyperparameters(values, noise)


@dataclass(frozen=True)
class KernelSum(KernelCombination):
    """The sum of two or more kernels (GPyTorch's ``AdditiveKernel`` of ``ScaleKernel``\\ s):
    a field of several scales.

    Args:
        kernels: The parts, two or more kernels (names or mappings with their options).
    """

    def gpytorch_combination(self, *modules: Kernel) -> Kernel:
        """``AdditiveKernel``."""
        return AdditiveKernel(*modules)

    def combined(self, covariances: list[Any]) -> Any:
        """``sum_i k_i``."""
        out = covariances[0]
        for k in covariances[1:]:
            out = out + k
        return out

    def prior_variance(self, hp: Hyperparameters) -> Any:
        """The parts' prior variances summed."""
        return sum(p.prior_variance(h) for p, h in zip(self.parts, self.split(hp), strict=True))

    def covariance_with_gradients(
        self, hp: Hyperparameters, sqdist: Array, points: Array | None
    ) -> tuple[Array, Callable[[Array], Array]]:
        """The parts' covariances summed; each part's gradients, on its own covariances."""
        parts = self.parts_with_gradients(hp, sqdist, points)
        K = self.combined([Kp for Kp, _ in parts])
        return K, lambda W: np.concatenate([gradients(W) for _, gradients in parts])


@dataclass(frozen=True)
class KernelProduct(KernelCombination):
    """The product of two or more kernels (GPyTorch's ``ProductKernel`` of ``ScaleKernel``\\ s);
    of kernels that are products over axes, one again (the sparse lattice takes it).

    Args:
        kernels: The parts, two or more kernels (names or mappings with their options).
    """

    factors = True

    @property
    def separable(self) -> bool:  # type: ignore[override]
        """Whether every part is a product over axes."""
        return all(p.separable for p in self.parts)

    def gpytorch_combination(self, *modules: Kernel) -> Kernel:
        """``ProductKernel``."""
        return ProductKernel(*modules)

    def combined(self, covariances: list[Any]) -> Any:
        """``prod_i k_i``."""
        out = covariances[0]
        for k in covariances[1:]:
            out = out * k
        return out

    def prior_variance(self, hp: Hyperparameters) -> Any:
        """The parts' prior variances multiplied."""
        out: Any = 1.0
        for p, h in zip(self.parts, self.split(hp), strict=True):
            out = out * p.prior_variance(h)
        return out

    def covariance_with_gradients(
        self, hp: Hyperparameters, sqdist: Array, points: Array | None
    ) -> tuple[Array, Callable[[Array], Array]]:
        """The parts' covariances multiplied; each part's gradients, with ``W`` weighted by
        the other parts' covariances."""
        parts = self.parts_with_gradients(hp, sqdist, points)
        Ks = [Kp for Kp, _ in parts]
        return self.combined(Ks), lambda W: np.concatenate(
            [gradients(W * _product_but(Ks, i)) for i, (_, gradients) in enumerate(parts)]
        )

    def axis_correlation(self, axis: int, a: Tensor, b: Tensor, hp: Hyperparameters) -> Tensor:
        """The parts' correlations along ``axis`` multiplied."""
        out = None
        for p, h in zip(self.parts, self.split(hp), strict=True):
            r = p.axis_correlation(axis, a, b, h)
            out = r if out is None else out * r
        assert out is not None
        return out
