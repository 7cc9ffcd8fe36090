"""Kernels of the scaled distance ``s^2 = sum_a (q_a - q'_a)^2 / l_a^2``: per-axis lengthscales
(ARD) and the rational quadratic.

``k(q, q') = sigma_f^2 g(s^2)`` with one lengthscale for every axis (isotropic) or
one per axis (``ard: true``, GPyTorch's ``ard_num_dims``). The profiles:

- squared exponential: ``g = exp(-s^2 / 2)``;
- Matern of smoothness ``nu``, ``z = sqrt(2 nu s^2)``: ``g = p(z) exp(-z)``
  (:mod:`~adaptsamp.models.kernels.matern`);
- rational quadratic: ``g = (1 + s^2 / (2 alpha))^(-alpha)``, a scale mixture of
  squared exponentials (GPyTorch's ``RQKernel``); ``alpha`` learned or fixed.

These kernels take per-axis squared differences (`... x d`): the fast path's
likelihood gradient needs each axis' share of ``s^2``. With ``dK / d log l_a =
K w(s^2) (q_a - q'_a)^2 / l_a^2``, ``w`` is 1 (squared exponential), ``1 / (1 +
s^2 / (2 alpha))`` (rational quadratic) and ``S(z) / s^2`` (Matern, ``S`` the
isotropic ``d log k / d log l`` of :mod:`~adaptsamp.models.kernels.matern`).

The squared exponential with per-axis lengthscales is still a product over axes,
which the sparse backend's lattice takes.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from gpytorch.kernels import Kernel, MaternKernel, RBFKernel, RQKernel
from numpy.typing import NDArray
from torch import Tensor

from adaptsamp.models.kernels.map_kernel import MapKernel, SquaredDistances
from adaptsamp.models.kernels.matern import Matern, Smoothness
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.options import PositiveWeight, Switch

Array = NDArray[np.float64]
#: The map's input axes (it is planar): an ARD kernel has one lengthscale for each.
AXES = 2
#: The second axis' lengthscale of an ARD kernel, after ``lengthscale`` (the first's).
SECOND_LENGTHSCALE = "lengthscale_2"


def _xp(x: Any) -> Any:
    """``torch`` for a Tensor, else ``numpy``."""
    return torch if isinstance(x, Tensor) else np


@dataclass(frozen=True)
class ScaledDistanceKernel(MapKernel):
    """``sigma_f^2 g(s^2)`` of the scaled squared distance, isotropic or with per-axis
    lengthscales; a subclass gives the profile ``g`` and its weight ``w``.

    Args:
        ard: One lengthscale per axis (automatic relevance determination) instead of one.
    """

    ard: bool = False
    per_axis = True

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """``lengthscale``, ``outputscale``, ``lengthscale_2`` (ARD), then the profile's own."""
        axes = (SECOND_LENGTHSCALE,) if self.ard else ()
        return ("lengthscale", "outputscale", *axes, *self.shape_names)

    @property
    def shape_names(self) -> tuple[str, ...]:
        """The profile's own parameters (after the lengthscales)."""
        return ()

    def lengthscales(self, hp: Hyperparameters) -> tuple[Any, ...]:
        """The lengthscale of each axis."""
        if not self.ard:
            return (hp.lengthscale,) * AXES
        return (hp.lengthscale, dict(hp.extra)[SECOND_LENGTHSCALE])

    def scaled(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """``s^2`` from `... x d` squared differences."""
        ls = self.lengthscales(hp)
        out = sqdist[..., 0] / ls[0] ** 2
        for a in range(1, sqdist.shape[-1]):
            out = out + sqdist[..., a] / ls[a] ** 2
        return out

    @abstractmethod
    def profile(self, hp: Hyperparameters, s2: SquaredDistances) -> SquaredDistances:
        """``g(s^2)``, numpy or torch."""

    @abstractmethod
    def weight(self, hp: Hyperparameters, s2: Array) -> Array:
        """``w(s^2)``: ``d log g / d log l_a = w(s^2) (q_a - q'_a)^2 / l_a^2``."""

    def shape_gradients(self, hp: Hyperparameters, s2: Array, WK: Array) -> list[float]:
        """``sum W dK / d log theta`` of the profile's own parameters."""
        return []

    def covariance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """``sigma_f^2 g(s^2)`` from `... x d` squared differences."""
        return hp.outputscale * self.profile(hp, self.scaled(hp, sqdist))

    def log_parameter_gradients(
        self, hp: Hyperparameters, sqdist: Array, W: Array, K: Array
    ) -> Array:
        """The lengthscales' (each axis' share of ``s^2``), the signal variance's and the
        profile's own."""
        s2 = self.scaled(hp, sqdist)
        WK = W * K
        wWK = WK * self.weight(hp, s2)
        ls = self.lengthscales(hp)
        axes = [float(np.vdot(wWK, sqdist[..., a])) / ls[a] ** 2 for a in range(AXES)]
        lengths = axes if self.ard else [sum(axes)]
        grads = [lengths[0], float(WK.sum()), *lengths[1:], *self.shape_gradients(hp, s2, WK)]
        return np.array(grads)

    @abstractmethod
    def gpytorch_base(self, **options: Any) -> Kernel:
        """GPyTorch's base kernel of this profile, with its lengthscale ``options``."""

    def base_module(self, **lengthscale: Any) -> Kernel:
        """The GPyTorch base kernel, with ``ard_num_dims`` if :attr:`ard`."""
        if self.ard:
            lengthscale = {**lengthscale, "ard_num_dims": AXES}
        return self.gpytorch_base(**lengthscale)

    def load(self, module: Kernel, hp: Hyperparameters) -> None:
        """The lengthscale(s) and signal variance (the profile's own in :meth:`load_shape`)."""
        dt = torch.float64
        base: Any = module.base_kernel
        if self.ard:
            base.lengthscale = torch.tensor([[float(v) for v in self.lengthscales(hp)]], dtype=dt)
        else:
            base.lengthscale = torch.tensor(hp.lengthscale, dtype=dt)
        module.outputscale = torch.tensor(hp.outputscale, dtype=dt)
        self.load_shape(base, hp)

    def load_shape(self, base: Kernel, hp: Hyperparameters) -> None:
        """Set the profile's own parameters on GPyTorch's base kernel."""

    def read(self, module: Kernel, noise: float) -> Hyperparameters:
        """Lengthscale(s), signal variance and the profile's own parameters of ``module``."""
        base: Any = module.base_kernel
        ls = [float(v) for v in base.lengthscale.detach().reshape(-1)]
        values = [ls[0], float(module.outputscale.item()), *ls[1:], *self.read_shape(base)]
        return self.hyperparameters(values, noise)

    def read_shape(self, base: Kernel) -> list[float]:
        """The profile's own learned parameters from GPyTorch's base kernel."""
        return []


@dataclass(frozen=True)
class ARDSquaredExponential(ScaledDistanceKernel):
    """The squared exponential with one lengthscale per axis (GPyTorch's ``RBFKernel``
    with ``ard_num_dims``): a product over axes, which the sparse lattice takes."""

    ard: bool = True
    separable = True

    def profile(self, hp: Hyperparameters, s2: SquaredDistances) -> SquaredDistances:
        """``exp(-s^2 / 2)``."""
        return _xp(s2).exp(-0.5 * s2)

    def weight(self, hp: Hyperparameters, s2: Array) -> Array:
        """1."""
        return np.ones_like(s2)

    def gpytorch_base(self, **options: Any) -> Kernel:
        """``RBFKernel``."""
        return RBFKernel(**options)

    def axis_correlation(self, axis: int, a: Tensor, b: Tensor, hp: Hyperparameters) -> Tensor:
        """``exp(-(a_i - b_j)^2 / (2 l_axis^2))``."""
        ls = self.lengthscales(hp)[axis]
        return torch.exp(-0.5 * (a[:, None] - b[None, :]) ** 2 / ls**2)


@dataclass(frozen=True)
class ARDMatern(ScaledDistanceKernel):
    """The Matern kernel of smoothness ``nu`` with one lengthscale per axis (GPyTorch's
    ``MaternKernel`` with ``ard_num_dims``).

    Args:
        nu: Smoothness: 0.5, 1.5 or 2.5.
        ard: One lengthscale per axis.
    """

    nu: Smoothness = 2.5
    ard: bool = True

    def __post_init__(self) -> None:
        Matern(self.nu)  # the same check of nu

    def profile(self, hp: Hyperparameters, s2: SquaredDistances) -> SquaredDistances:
        """``p(z) exp(-z)``, ``z = sqrt(2 nu s^2)``."""
        xp = _xp(s2)
        z = xp.sqrt(s2 * (2 * self.nu))
        poly = Matern(self.nu)._polynomial(z)
        return poly * xp.exp(-z)

    def weight(self, hp: Hyperparameters, s2: Array) -> Array:
        """``S(z) / s^2``: ``sqrt(2 nu) / sqrt(s^2)``, ``3 / (1 + z)``, ``5 (1 + z) / (3 + 3 z +
        z^2)`` (0 at ``s^2 = 0``, where every axis' share is 0)."""
        z = np.sqrt(s2 * (2 * self.nu))
        if self.nu == 0.5:
            return np.where(s2 > 0, 1.0 / np.sqrt(np.maximum(s2, 1e-300)), 0.0)
        if self.nu == 1.5:
            return 3.0 / (1.0 + z)
        return 5.0 * (1.0 + z) / (3.0 + 3.0 * z + z * z)

    def gpytorch_base(self, **options: Any) -> Kernel:
        """``MaternKernel(nu)``."""
        return MaternKernel(nu=self.nu, **options)


#: The name of a learned ``alpha``.
ALPHA = "alpha"


@dataclass(frozen=True)
class RationalQuadratic(ScaledDistanceKernel):
    """The rational quadratic ``sigma_f^2 (1 + s^2 / (2 alpha))^(-alpha)`` (GPyTorch's
    ``RQKernel``): a mixture of squared exponentials of every lengthscale, ``alpha``
    weighting the long ones (large ``alpha``: the squared exponential).

    Args:
        alpha: The shape, in (0, 1e6]; None: learned with the other hyperparameters (no
            prior, as GPyTorch's; starting at ``softplus(0)``).
        ard: One lengthscale per axis (automatic relevance determination).
    """

    alpha: PositiveWeight | None = None
    ard: Switch = False

    def __post_init__(self) -> None:
        if self.alpha is not None and not (math.isfinite(self.alpha) and self.alpha > 0):
            raise ValueError(f"alpha must be a finite number > 0 or None, got {self.alpha!r}")

    @property
    def shape_names(self) -> tuple[str, ...]:
        """``alpha``, if learned."""
        return () if self.alpha is not None else (ALPHA,)

    def shape(self, hp: Hyperparameters) -> Any:
        """``alpha``: fixed, or the learned value in ``hp``."""
        return self.alpha if self.alpha is not None else dict(hp.extra)[ALPHA]

    def profile(self, hp: Hyperparameters, s2: SquaredDistances) -> SquaredDistances:
        """``(1 + s^2 / (2 alpha))^(-alpha)``."""
        alpha = self.shape(hp)
        return (1.0 + s2 / (2 * alpha)) ** (-alpha)

    def weight(self, hp: Hyperparameters, s2: Array) -> Array:
        """``1 / (1 + s^2 / (2 alpha))``."""
        return 1.0 / (1.0 + s2 / (2 * self.shape(hp)))

    def shape_gradients(self, hp: Hyperparameters, s2: Array, WK: Array) -> list[float]:
        """``d log g / d log alpha = alpha (u / (1 + u) - log(1 + u))``, ``u = s^2 / (2 alpha)``."""
        if self.alpha is not None:
            return []
        alpha = self.shape(hp)
        u = s2 / (2 * alpha)
        return [float(np.vdot(WK, alpha * (u / (1.0 + u) - np.log1p(u))))]

    def gpytorch_base(self, **options: Any) -> Kernel:
        """``RQKernel``; a fixed ``alpha`` is set and not learned."""
        base = RQKernel(**options)
        if self.alpha is not None:
            base.alpha = torch.tensor(float(self.alpha))
            base.raw_alpha.requires_grad_(False)
        return base

    def load_shape(self, base: Kernel, hp: Hyperparameters) -> None:
        """``alpha``."""
        base.alpha = torch.tensor(float(self.shape(hp)), dtype=torch.float64)  # type: ignore[union-attr]

    def read_shape(self, base: Kernel) -> list[float]:
        """A learned ``alpha``."""
        return [] if self.alpha is not None else [float(base.alpha.item())]  # type: ignore[union-attr]
