"""The map's kernels: one definition per family, that every backend takes its covariance from.

A kernel is a :class:`MapKernel` (:mod:`~adaptsamp.models.kernels.map_kernel`):
its GPyTorch module for BoTorch models, its closed form on distances (and the
gradient the fits need) for the fast path, and, for a product over axes, its 1-D
factor for the sparse backend's lattice. :data:`KERNELS` names them; a config
chooses one with ``model: {kernel: se}`` (the default) or ``model: {kernel:
{name: matern, nu: 1.5}}``, and every backend builds its map with it. Plugins add
kernels (:class:`MapKernel` subclasses) under the entry-point group
``adaptsamp.kernels``.

map_kernel (the concept) -> squared_exponential, matern (the families).
"""

from adaptsamp.models.kernels.map_kernel import MapKernel, SquaredDistances
from adaptsamp.models.kernels.matern import Matern, Smoothness, matern_kernel
from adaptsamp.models.kernels.squared_exponential import (
    SE,
    SquaredExponential,
    se_kernel,
    squared_exponential,
)
from adaptsamp.registry import Registry

#: The map's kernels by name, each a :class:`MapKernel` factory whose options are its own.
KERNELS: Registry[MapKernel] = Registry("kernel", base=MapKernel)
KERNELS.add("se", SquaredExponential, description="squared exponential (the study's kernel)")
KERNELS.add("matern", Matern, description="Matern of smoothness nu (0.5, 1.5 or 2.5)")
KERNELS.add("matern12", Matern, description="Matern, nu = 1/2 (exponential)", nu=0.5)
KERNELS.add("matern32", Matern, description="Matern, nu = 3/2", nu=1.5)
KERNELS.add("matern52", Matern, description="Matern, nu = 5/2", nu=2.5)

#: The kernel of every backend unless ``model.kernel`` says otherwise.
DEFAULT_KERNEL = "se"


def separable_kernels() -> list[str]:
    """The names of the kernels that are products over axes (the sparse lattice's)."""
    return [
        e.name
        for e in KERNELS.entries()
        if isinstance(e.factory, type) and issubclass(e.factory, MapKernel) and e.factory.separable
    ]


__all__ = [
    "DEFAULT_KERNEL",
    "KERNELS",
    "SE",
    "MapKernel",
    "Matern",
    "Smoothness",
    "SquaredDistances",
    "SquaredExponential",
    "matern_kernel",
    "se_kernel",
    "separable_kernels",
    "squared_exponential",
]
