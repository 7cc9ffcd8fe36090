"""The Gibbs kernel: a squared exponential whose lengthscale varies over the workspace.

``k(q, q') = sigma_f^2 (2 l(q) l(q') / (l(q)^2 + l(q')^2))^(d/2) exp(-|q - q'|^2 /
(l(q)^2 + l(q')^2))`` (Gibbs 1997; Rasmussen and Williams, eq. 4.32), positive
semi-definite for any positive lengthscale field ``l``. Here the field is a small
network of radial basis functions on the unit square the GP's inputs are normalised
to, ``l(q) = l_0 exp(sum_j w_j phi_j(q))``, ``phi_j(q) = exp(-|q - c_j|^2 / (2 h^2))``
on a ``centres x centres`` grid of centres ``c_j`` ``h`` apart: ``l_0`` is the
lengthscale (with the map's lengthscale prior and bound), the weights ``w`` are
learned with it under a Normal(0, 1) prior (a field that varies by a factor ``e``
is a priori plausible, a hundredfold is not). With every weight 0 the field is
constant and the kernel is the squared exponential of lengthscale ``l_0``: a fit
starts there.

The map's hyperparameters carry the weights as *stretches* ``exp(w_j)`` (``stretch_1``,
...: positive, so that every fit works in their logs, which are the weights). The
kernel has a closed form in the points (:attr:`~MapKernel.located`), and its gradient in
every parameter (below), so the fast backend fits and predicts with it exactly as
``SingleTaskGP`` with :class:`GibbsKernel` does; the botorch backend fits the module with
``fit_gpytorch_mll``. It is not a product over axes: the sparse lattice cannot take it.

The gradient the fast path's fit needs: with ``T_ij = l_i^2 + l_j^2`` and
``a_ij = d log K_ij / d log l_i = (d/2)(1 - 2 l_i^2 / T_ij) + 2 |q_i - q_j|^2 l_i^2 /
T_ij^2``, ``d log K_ij / d log l_0 = 2 |q_i - q_j|^2 / T_ij`` and, for symmetric ``W``,
``sum_ij W_ij dK_ij / d w_k = 2 sum_i phi_k(q_i) sum_j W_ij K_ij a_ij``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Annotated, Any

import numpy as np
import torch
from gpytorch.kernels import Kernel
from gpytorch.priors import NormalPrior
from numpy.typing import NDArray
from pydantic import Field
from torch import Tensor

from adaptsamp.models import priors as P
from adaptsamp.models.kernels.map_kernel import (
    MapKernel,
    SquaredDistances,
    lengthscale_options,
    scaled,
)
from adaptsamp.models.priors import Hyperparameters

Array = NDArray[np.float64]
#: Centres of the lengthscale field per axis a config may ask for.
Centres = Annotated[int, Field(strict=True, ge=2, le=12)]


def field_centres(centres: int) -> Array:
    """`centres^2 x 2` centres of the field's radial basis functions on the unit square."""
    axis = np.linspace(0.0, 1.0, centres)
    gx, gy = np.meshgrid(axis, axis, indexing="ij")
    return np.stack([gx.reshape(-1), gy.reshape(-1)], -1)


def field_features(points: Any, centres: Any, per_axis: int) -> Any:
    """`... x J` radial basis functions ``phi_j`` of the field at `... x d` normalised
    ``points``, from its `J x d` ``centres`` (:func:`field_centres` of ``per_axis``, of the
    points' type: numpy or torch)."""
    exp = torch.exp if isinstance(points, Tensor) else np.exp
    sq = ((points[..., None, :] - centres) ** 2).sum(-1)
    return exp(-0.5 * sq * (per_axis - 1) ** 2)


class GibbsKernel(Kernel):
    """GPyTorch's side of :class:`Gibbs`: the kernel with its lengthscale field, inputs on
    the unit square (unit signal variance; a ``ScaleKernel`` adds it).

    Args:
        centres: Centres of the field's radial basis functions per axis.
        weights_prior: A prior on the field's weights, or None.
        kwargs: Passed on to GPyTorch's ``Kernel`` (the lengthscale's prior and constraint).
    """

    has_lengthscale = True
    is_stationary = False

    def __init__(self, centres: int = 4, weights_prior: Any = None, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.per_axis = centres
        self.register_buffer("centres", torch.from_numpy(field_centres(centres)))
        self.register_parameter("raw_weights", torch.nn.Parameter(torch.zeros(centres**2)))
        if weights_prior is not None:
            self.register_prior("weights_prior", weights_prior, "raw_weights")

    def lengthscale_field(self, x: Tensor) -> Tensor:
        """``l(x)`` at `... x n x d` points: `... x n`."""
        phi = field_features(x, self.centres, self.per_axis)  # ... x n x J
        return self.lengthscale.reshape(()) * torch.exp(phi @ self.raw_weights)

    def forward(self, x1: Tensor, x2: Tensor, diag: bool = False, **params: Any) -> Tensor:
        """The correlations of `... x n x d` ``x1`` and `... x m x d` ``x2``."""
        l1, l2 = self.lengthscale_field(x1), self.lengthscale_field(x2)
        if diag:
            sq = ((x1 - x2) ** 2).sum(-1)
            total = l1**2 + l2**2
            prefactor = (2 * l1 * l2 / total) ** (x1.shape[-1] / 2)
            return prefactor * torch.exp(-sq / total)
        total = l1.unsqueeze(-1) ** 2 + l2.unsqueeze(-2) ** 2
        # From the differences, not GPyTorch's |x|^2 + |x'|^2 - 2 x.x': k(x, x') is then
        # k(x', x) to the last bit, and exact where points nearly coincide.
        sq = ((x1.unsqueeze(-2) - x2.unsqueeze(-3)) ** 2).sum(-1)
        prefactor = (2 * l1.unsqueeze(-1) * l2.unsqueeze(-2) / total) ** (x1.shape[-1] / 2)
        return prefactor * torch.exp(-sq / total)


@dataclass(frozen=True)
class Gibbs(MapKernel):
    """The Gibbs kernel: a squared exponential with a learned lengthscale field ``l(q) = l_0
    exp(network(q))`` over the workspace (non-stationary; the fast and botorch backends').

    Args:
        centres: The field's radial basis functions per axis, in [2, 12] (``centres^2``
            weights are learned).
    """

    centres: Centres = 4
    stationary = False
    located = True

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """``lengthscale`` (``l_0``), ``outputscale``, then ``stretch_1`` ... ``stretch_J``
        (``exp`` of each weight)."""
        return ("lengthscale", "outputscale", *self.stretch_names)

    @cached_property
    def stretch_names(self) -> tuple[str, ...]:
        """The names of the field's stretches, one per centre."""
        return tuple(f"stretch_{j + 1}" for j in range(self.centres**2))

    @cached_property
    def _centres(self) -> Array:
        return field_centres(self.centres)

    def features(self, points: Any) -> Any:
        """`... x J` radial basis functions ``phi_j`` at `... x d` normalised ``points`` (numpy
        or torch; :func:`field_features`)."""
        centres: Any = self._centres
        if isinstance(points, Tensor):
            centres = torch.as_tensor(centres, dtype=points.dtype)
        return field_features(points, centres, self.centres)

    def weights(self, hp: Hyperparameters, like: Any) -> Any:
        """The `J` weights ``log stretch_j`` of ``hp``, of ``like``'s type."""
        values = [v for _, v in hp.extra]
        if isinstance(like, Tensor):
            return torch.log(torch.tensor(values, dtype=like.dtype))
        return np.log(values)

    def lengthscales(self, hp: Hyperparameters, points: Any) -> Any:
        """``l(q)`` at `... x d` normalised ``points``: `...`."""
        return self._field(hp, self.features(points))

    def _field(self, hp: Hyperparameters, phi: Any) -> Any:
        """``l_0 exp(phi w)`` of the `... x J` features ``phi``: `...`."""
        exp = torch.exp if isinstance(phi, Tensor) else np.exp
        return hp.lengthscale * exp(phi @ self.weights(hp, phi))

    def covariance_between(
        self, hp: Hyperparameters, sqdist: SquaredDistances, a: Any, b: Any
    ) -> SquaredDistances:
        """``k(a, b)`` from the lengthscale field at `n x d` ``a`` and `m x d` ``b`` (either a
        single `d` point) and their squared distances."""
        la, lb = self.lengthscales(hp, a), self.lengthscales(hp, b)
        if a.ndim >= 2 and b.ndim >= 2:
            la, lb = la[..., :, None], lb[..., None, :]
        return self._covariance(hp, sqdist, la, lb, la**2 + lb**2, a.shape[-1])

    def _covariance(
        self, hp: Hyperparameters, sqdist: Any, la: Any, lb: Any, total: Any, d: int
    ) -> Any:
        """``sigma_f^2 (2 l_a l_b / T)^(d/2) exp(-s / T)`` of the fields ``la`` and ``lb``."""
        exp = torch.exp if isinstance(sqdist, Tensor) else np.exp
        prefactor = (2 * la * lb / total) ** (d / 2)
        return hp.outputscale * prefactor * exp(-sqdist / total)

    def covariance_with_gradients(
        self, hp: Hyperparameters, sqdist: Array, points: Array | None
    ) -> tuple[Array, Callable[[Array], Array]]:
        """``K`` and the gradients in ``l_0``, ``sigma_f^2`` and each stretch (the module
        docstring's closed forms; ``W`` symmetric), from one evaluation of the field.

        Raises:
            ValueError: Without the points.
        """
        if points is None:
            raise ValueError("the Gibbs kernel's gradient needs the points")
        phi = self.features(points)  # m x J
        lengths = self._field(hp, phi)
        l2 = lengths**2
        total = l2[:, None] + l2[None, :]
        d = points.shape[-1]
        K = self._covariance(hp, sqdist, lengths[:, None], lengths[None, :], total, d)

        def gradients(W: Array) -> Array:
            WK = W * K
            scaled_sq = sqdist / total
            first = 0.5 * d * (1.0 - 2.0 * l2[:, None] / total)
            first += 2.0 * scaled_sq * l2[:, None] / total
            by_weight = 2.0 * phi.T @ (WK * first).sum(1)
            return np.concatenate([[2.0 * np.vdot(WK, scaled_sq), WK.sum()], by_weight])

        return K, gradients

    def gradients_between(
        self, hp: Hyperparameters, sqdist: Array, W: Array, K: Array, points: Array | None
    ) -> Array:
        """``sum_ij W_ij dK_ij / d log theta`` for ``l_0``, ``sigma_f^2`` and each stretch
        (:meth:`covariance_with_gradients`)."""
        return self.covariance_with_gradients(hp, sqdist, points)[1](W)

    def covariance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """Not a function of distances alone: :meth:`covariance_between` takes the points."""
        raise NotImplementedError("the Gibbs kernel needs the points: covariance_between")

    def log_parameter_gradients(self, hp: Hyperparameters, sqdist: Any, W: Any, K: Any) -> Any:
        """Not a function of distances alone: :meth:`gradients_between` takes the points."""
        raise NotImplementedError("the Gibbs kernel needs the points: gradients_between")

    def base_module(self, **lengthscale: Any) -> Kernel:
        """:class:`GibbsKernel` without a prior on its weights."""
        return GibbsKernel(self.centres, **lengthscale)

    def module(self, use_priors: bool = True) -> Kernel:
        """``ScaleKernel(GibbsKernel)``, with the weights' Normal prior if ``use_priors``."""
        prior = NormalPrior(0.0, P.WEIGHT_PRIOR_SCALE) if use_priors else None
        base = GibbsKernel(self.centres, weights_prior=prior, **lengthscale_options(use_priors))
        return scaled(base, use_priors)

    def load(self, module: Kernel, hp: Hyperparameters) -> None:
        """``l_0``, the signal variance and the weights (the stretches' logs)."""
        super().load(module, hp)
        weights = torch.tensor([math.log(v) for _, v in hp.extra], dtype=torch.float64)
        with torch.no_grad():
            module.base_kernel.raw_weights.copy_(weights)  # type: ignore[union-attr]

    def read(self, module: Kernel, noise: float) -> Hyperparameters:
        """``l_0``, the signal variance and the stretches ``exp(w_j)`` of a fitted module."""
        weights = module.base_kernel.raw_weights.detach()  # type: ignore[union-attr]
        stretches = [math.exp(float(w)) for w in weights]
        base = super().read(module, noise)
        return self.hyperparameters([base.lengthscale, base.outputscale, *stretches], noise)
