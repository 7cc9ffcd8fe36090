"""The map's kernels: one definition per family, that every backend takes its covariance from.

A kernel is a :class:`MapKernel` (:mod:`~adaptsamp.models.kernels.map_kernel`):
its GPyTorch module for BoTorch models, its closed form on distances (and the
gradient the fits need) for the fast path, and, for a product over axes, its 1-D
factors for the sparse backend's lattice. :data:`KERNELS` names them; a config
chooses one with ``model: {kernel: se}`` (the default), ``model: {kernel: {name:
matern, nu: 1.5}}``, per-axis lengthscales with ``ard: true``, the rational
quadratic, sums and products of kernels (``{name: sum, kernels: [se, matern]}``)
or the non-stationary Gibbs and attentive kernels, and every backend builds its map with it (or
refuses it at ``model.kernel``). Plugins add kernels (:class:`MapKernel`
subclasses) under the entry-point group ``adaptsamp.kernels``.

map_kernel (the concept) -> kernel_registry -> squared_exponential, matern,
scaled_distance (ARD, rational quadratic), combinations (sum, product), gibbs, attentive.
"""

from adaptsamp.models.kernels.attentive import Attentive, AttentiveKernel
from adaptsamp.models.kernels.combinations import KernelProduct, KernelSum
from adaptsamp.models.kernels.gibbs import Gibbs, GibbsKernel
from adaptsamp.models.kernels.kernel_registry import DEFAULT_KERNEL, KERNELS, KernelSpec
from adaptsamp.models.kernels.map_kernel import MapKernel, SquaredDistances
from adaptsamp.models.kernels.matern import Matern, Smoothness, matern_kernel
from adaptsamp.models.kernels.scaled_distance import (
    ARDMatern,
    ARDSquaredExponential,
    RationalQuadratic,
)
from adaptsamp.models.kernels.squared_exponential import (
    SE,
    SquaredExponential,
    se_kernel,
    squared_exponential,
)
from adaptsamp.options import Switch


def squared_exponential_family(ard: Switch = False) -> MapKernel:
    """The squared exponential (GPyTorch's ``RBFKernel``): infinitely smooth fields.

    Args:
        ard: One lengthscale per axis (automatic relevance determination) instead of one.
    """
    return ARDSquaredExponential() if ard else SE


def matern_family(nu: Smoothness = 2.5, ard: Switch = False) -> MapKernel:
    """The Matern kernel of smoothness ``nu`` (GPyTorch's ``MaternKernel``).

    Args:
        nu: Smoothness: 0.5 (exponential), 1.5 or 2.5.
        ard: One lengthscale per axis (automatic relevance determination) instead of one.
    """
    return ARDMatern(nu=nu) if ard else Matern(nu)


KERNELS.add(
    "se", squared_exponential_family, description="squared exponential (the study's kernel)"
)
KERNELS.add("matern", matern_family, description="Matern of smoothness nu (0.5, 1.5 or 2.5)")
KERNELS.add("matern12", matern_family, description="Matern, nu = 1/2 (exponential)", nu=0.5)
KERNELS.add("matern32", matern_family, description="Matern, nu = 3/2", nu=1.5)
KERNELS.add("matern52", matern_family, description="Matern, nu = 5/2", nu=2.5)
KERNELS.add(
    "rational_quadratic",
    RationalQuadratic,
    description="rational quadratic: a mixture of squared exponentials (alpha learned or fixed)",
)
KERNELS.add(
    "sum", KernelSum, description="the sum of two or more kernels, each with its own scales"
)
KERNELS.add("product", KernelProduct, description="the product of two or more kernels")
KERNELS.add("gibbs", Gibbs, description="Gibbs: a learned lengthscale field (non-stationary)")
KERNELS.add(
    "attentive",
    Attentive,
    description="attentive (AK): lengthscales mixed by a learned attention (non-stationary)",
)


def separable_kernels() -> list[str]:
    """The names of the kernels that are products over axes (the sparse lattice's), by their
    defaults; with ``ard: true`` the squared exponential is one, and so is a product of them."""
    out = []
    for e in KERNELS.entries():
        try:
            built = KERNELS.build(e.name)
        except Exception:  # a kernel that needs options (a sum's parts) has no default
            continue
        if built.separable:
            out.append(e.name)
    return out


__all__ = [
    "ARDMatern",
    "ARDSquaredExponential",
    "Attentive",
    "AttentiveKernel",
    "DEFAULT_KERNEL",
    "KERNELS",
    "SE",
    "Gibbs",
    "GibbsKernel",
    "KernelProduct",
    "KernelSpec",
    "KernelSum",
    "MapKernel",
    "Matern",
    "RationalQuadratic",
    "Smoothness",
    "SquaredDistances",
    "SquaredExponential",
    "matern_family",
    "matern_kernel",
    "se_kernel",
    "separable_kernels",
    "squared_exponential",
    "squared_exponential_family",
]
