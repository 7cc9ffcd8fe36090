"""What a map's kernel gives every backend: one covariance, in each form a backend evaluates.

A :class:`MapKernel` is, by default, a stationary, isotropic kernel ``k(q, q') =
sigma_f^2 r(|q - q'| / l)`` of the map's three hyperparameters (lengthscale ``l``,
signal variance ``sigma_f^2``; the noise ``s^2`` is the likelihood's). A kernel with
more parameters (per-axis lengthscales, a rational quadratic's ``alpha``, the
parts of a sum or a product) names them in :attr:`MapKernel.parameter_names`;
:class:`~adaptsamp.models.priors.Hyperparameters` keeps the ones beyond the first
two in its ``extra``. A kernel of per-axis distances (:attr:`MapKernel.per_axis`)
takes `... x d` squared differences where an isotropic one takes their sum. A
kernel that is not stationary (:attr:`MapKernel.stationary` False) is a function of the
points themselves; one with a closed form in them (:attr:`MapKernel.located`, the Gibbs
kernel) takes the fast path too, through :meth:`MapKernel.covariance_between` and
:meth:`MapKernel.gradients_between`, which the fast path calls for every kernel (a
stationary kernel's are its forms on distances; its likelihood takes both at once from
:meth:`MapKernel.covariance_with_gradients`). It is written once, and each backend
takes the form it needs from it:

- :meth:`MapKernel.module`: the GPyTorch module BoTorch models compose
  (``ScaleKernel`` of the base kernel, with the hyperpriors and constraints of
  :mod:`adaptsamp.models.priors`);
- :meth:`MapKernel.covariance`: the closed form on squared distances (numpy
  arrays for the fast path's fits and posterior, tensors for its BoTorch model),
  and :meth:`MapKernel.log_lengthscale_gradient`, what the fits' analytic
  gradient needs of it;
- :meth:`MapKernel.axis_factor`: the 1-D factor of a kernel that is a product
  over axes (:attr:`MapKernel.separable`), from which the sparse backend's
  lattice builds its Kronecker products.

Tests hold :meth:`~MapKernel.covariance` to :meth:`~MapKernel.module`, and the
fast path's posterior and likelihood built on it to ``SingleTaskGP`` with the
same module, for each registered kernel.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import replace
from typing import Any, TypeVar

import numpy as np
import torch
from gpytorch.constraints import GreaterThan
from gpytorch.kernels import Kernel, ScaleKernel
from gpytorch.priors import GammaPrior, LogNormalPrior
from numpy.typing import NDArray
from torch import Tensor

from adaptsamp.models import priors as P
from adaptsamp.models.priors import Hyperparameters

Array = NDArray[np.float64]

#: Squared distances (or anything of their shape): a numpy array or a Tensor.
SquaredDistances = TypeVar("SquaredDistances", np.ndarray, Tensor)


def lengthscale_options(use_priors: bool) -> dict[str, Any]:
    """The base kernel's lengthscale prior (LogNormal, or none) and its lower bound."""
    prior = LogNormalPrior(P.LENGTHSCALE_LOC, P.LENGTHSCALE_SCALE) if use_priors else None
    return {
        "lengthscale_prior": prior,
        "lengthscale_constraint": GreaterThan(P.MIN_LENGTHSCALE, transform=None),
    }


def scaled(base: Kernel, use_priors: bool) -> ScaleKernel:
    """``base`` times the signal variance, with its Gamma prior (or none)."""
    prior = GammaPrior(P.OUTPUTSCALE_CONCENTRATION, P.OUTPUTSCALE_RATE) if use_priors else None
    return ScaleKernel(base, outputscale_prior=prior)


class MapKernel(ABC):
    """A stationary isotropic kernel of the map, in every form a backend evaluates it.

    Subclasses are registered in :data:`~adaptsamp.models.kernels.KERNELS`; their
    constructor's keyword parameters are the kernel's options in a config
    (``model: {kernel: {name: matern, nu: 1.5}}``).
    """

    #: Whether the kernel is a product over the input axes of :meth:`axis_factor`
    #: (what the sparse backend's Kronecker lattice needs).
    separable: bool = False
    #: Whether its squared distances come per axis (`... x d`) rather than summed.
    per_axis: bool = False
    #: Whether it is a function of ``q - q'`` with a closed form.
    stationary: bool = True
    #: Whether, not stationary, it has a closed form in the points themselves
    #: (:meth:`covariance_between`; what the fast path needs of such a kernel).
    located: bool = False

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Its positive parameters in order; the first two are ``lengthscale`` and
        ``outputscale`` (its first part's), the rest :attr:`Hyperparameters.extra`."""
        return ("lengthscale", "outputscale")

    def hyperparameters(self, values: Any, noise: Any) -> Hyperparameters:
        """``Hyperparameters`` of its parameters' ``values`` (in :attr:`parameter_names`' order).

        Args:
            values: The kernel's parameters, floats (or Tensors, for autograd).
            noise: The noise variance.
        """
        values = tuple(values)
        return Hyperparameters(
            values[0],
            values[1],
            noise,
            tuple(zip(self.parameter_names[2:], values[2:], strict=True)),
        )

    def initial_hyperparameters(self, base: Hyperparameters) -> Hyperparameters:
        """``base`` (where a fit starts, or fixed values) with every parameter of this kernel:
        the further lengthscales at ``base``'s, the further signal variances at its, ``alpha``
        at GPyTorch's start (``softplus(0)``)."""
        if len(self.parameter_names) == 2:
            return base
        start = {"lengthscale": base.lengthscale, "outputscale": base.outputscale}
        start["factor"] = base.outputscale
        start["alpha"] = float(np.log(2.0))
        start["stretch"] = 1.0
        given = dict(base.extra)
        values = [base.lengthscale, base.outputscale]
        for name in self.parameter_names[2:]:
            kind = name.rsplit(".", 1)[-1].split("_")[0]
            values.append(given.get(name, start[kind]))
        return self.hyperparameters(values, base.noise)

    def prior_variance(self, hp: Hyperparameters) -> Any:
        """``k(q, q)``, the prior variance at any point (a stationary kernel's)."""
        return hp.outputscale

    def reduce_axes(self, squared_differences: SquaredDistances) -> SquaredDistances:
        """What this kernel takes from `... x d` squared differences: their sum over the
        last axis (an isotropic kernel), or themselves (:attr:`per_axis`)."""
        return squared_differences if self.per_axis else squared_differences.sum(-1)

    def squared_distances(self, A: Tensor, B: Tensor) -> Tensor:
        """`... x a x b` squared distances of `... x a x d` ``A`` and `... x b x d` ``B``, as this
        kernel takes them (`... x a x b x d` per axis)."""
        if self.per_axis:
            return (A.unsqueeze(-2) - B.unsqueeze(-3)) ** 2
        return torch.cdist(A, B, compute_mode="donot_use_mm_for_euclid_dist").pow(2)

    def load(self, module: Kernel, hp: Hyperparameters) -> None:
        """Set :meth:`module`'s parameters to ``hp``'s (float64)."""
        module.base_kernel.lengthscale = torch.tensor(hp.lengthscale, dtype=torch.float64)  # type: ignore[union-attr]
        module.outputscale = torch.tensor(hp.outputscale, dtype=torch.float64)

    def in_outcome_units(self, hp: Hyperparameters, y_var: float) -> Hyperparameters:
        """``hp`` with its signal variances times ``y_var`` (outcomes no longer standardised);
        lengthscales and dimensionless parameters as they are."""
        extra = tuple(
            (name, value * y_var if P.parameter_kind(name).variance else value)
            for name, value in hp.extra
        )
        return replace(hp, outputscale=hp.outputscale * y_var, extra=extra)

    def read(self, module: Kernel, noise: float) -> Hyperparameters:
        """The hyperparameters of :meth:`module` (a fitted model's), with the ``noise`` given."""
        return Hyperparameters(
            lengthscale=float(module.base_kernel.lengthscale.item()),  # type: ignore[union-attr]
            outputscale=float(module.outputscale.item()),
            noise=noise,
        )

    def log_parameter_gradients(
        self, hp: Hyperparameters, sqdist: Array, W: Array, K: Array
    ) -> Array:
        """``sum_ij W_ij dK_ij / d log theta`` for each of :attr:`parameter_names`.

        What the fast path's likelihood gradient needs of the kernel (half of it,
        with ``W = alpha alpha^T - A^{-1}``). By default, an isotropic kernel's:
        :meth:`log_lengthscale_gradient` and ``sum W * K``.

        Args:
            hp: Hyperparameters in the units of the distances.
            sqdist: `m x m` squared distances (`m x m x d` :attr:`per_axis`).
            W: `m x m` weights.
            K: `m x m` covariances at ``hp``.
        """
        WK = W * K
        return np.array([self.log_lengthscale_gradient(hp, sqdist, WK), WK.sum()])

    def covariance_between(
        self, hp: Hyperparameters, sqdist: SquaredDistances, a: Any, b: Any
    ) -> SquaredDistances:
        """``k(a, b)`` given the points' squared distances: what the fast path evaluates.

        A stationary kernel takes only ``sqdist`` (:meth:`covariance`); a :attr:`located`
        one takes the points as well.

        Args:
            hp: Hyperparameters in the units of the distances.
            sqdist: Squared distances of ``a`` and ``b`` as this kernel takes them: `n x m`
                (`n x m x d` :attr:`per_axis`) for `n x d` ``a`` and `m x d` ``b``, `m` where
                one of them is a single `d` point; numpy arrays or Tensors (with batch
                dimensions in front).
            a: The first points, of ``sqdist``'s type.
            b: The second points.
        """
        return self.covariance(hp, sqdist)

    def gradients_between(
        self, hp: Hyperparameters, sqdist: Array, W: Array, K: Array, points: Array | None
    ) -> Array:
        """:meth:`log_parameter_gradients` at `m x d` ``points`` (a stationary kernel does not
        need the points, which may be None)."""
        return self.log_parameter_gradients(hp, sqdist, W, K)

    def covariance_with_gradients(
        self, hp: Hyperparameters, sqdist: Array, points: Array | None
    ) -> tuple[Array, Callable[[Array], Array]]:
        """What one evaluation of the fast path's likelihood needs, the work shared: the
        `m x m` covariance ``K`` of `m x d` ``points`` and a function of a symmetric `m x m`
        ``W`` giving :meth:`gradients_between` (`len(parameter_names)`). A kernel whose
        gradient needs what its covariance computed (a field, an attention) keeps it here.
        """
        K = self.covariance_between(hp, sqdist, points, points)
        return K, lambda W: self.gradients_between(hp, sqdist, W, K, points)

    @abstractmethod
    def base_module(self, **lengthscale: Any) -> Kernel:
        """The GPyTorch base kernel (unit signal variance).

        Args:
            lengthscale: The lengthscale's prior and constraint, for the base
                kernel's constructor.
        """

    def module(self, use_priors: bool = True) -> ScaleKernel:
        """The GPyTorch module of a BoTorch model: ``ScaleKernel(base)`` with the hyperpriors.

        Args:
            use_priors: Put the LogNormal lengthscale and Gamma outputscale priors on.
        """
        return scaled(self.base_module(**lengthscale_options(use_priors)), use_priors)

    @abstractmethod
    def covariance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """``k`` from squared distances ``|q - q'|^2`` of any shape.

        Args:
            hp: Hyperparameters in the units of the distances.
            sqdist: Squared distances, a numpy array or a Tensor.

        Returns:
            The covariances, of the type and shape of ``sqdist``.
        """

    def log_lengthscale_gradient(
        self, hp: Hyperparameters, sqdist: NDArray[np.float64], weighted: NDArray[np.float64]
    ) -> float:
        """``sum_ij W_ij dK_ij / d log l`` from ``weighted = W * K`` (elementwise), of an
        isotropic kernel (what the default :meth:`log_parameter_gradients` takes).

        Args:
            hp: Hyperparameters in the units of the distances.
            sqdist: `m x m` squared distances.
            weighted: `m x m` ``W * K`` at ``hp``.
        """
        raise NotImplementedError(f"{type(self).__name__} gives log_parameter_gradients")

    def axis_factor(self, a: Tensor, b: Tensor, lengthscale: Tensor | float) -> Tensor:
        """`len(a) x len(b)` correlations along one axis, of a :attr:`separable` kernel:
        ``k(p, q) = sigma_f^2 prod_axes axis_factor(p_axis, q_axis)``.

        Raises:
            NotImplementedError: If the kernel is not a product over axes.
        """
        raise NotImplementedError(f"{type(self).__name__} is not a product over axes")

    def axis_correlation(self, axis: int, a: Tensor, b: Tensor, hp: Hyperparameters) -> Tensor:
        """`len(a) x len(b)` correlations along input axis ``axis`` of a :attr:`separable`
        kernel at ``hp`` (the lattice's); ``k = prior_variance * prod_axes`` of them.

        Raises:
            NotImplementedError: If the kernel is not a product over axes.
        """
        return self.axis_factor(a, b, hp.lengthscale)
