"""The registry of the map's kernels, which every kernel family is added to and a sum or
a product of kernels names its parts in."""

from __future__ import annotations

from typing import Annotated

from adaptsamp.models.kernels.map_kernel import MapKernel
from adaptsamp.registry import Component, ComponentOf, Registry

#: The map's kernels by name, each a :class:`MapKernel` factory whose options are its own.
KERNELS: Registry[MapKernel] = Registry("kernel", base=MapKernel)

#: The kernel of every backend unless ``model.kernel`` says otherwise.
DEFAULT_KERNEL = "se"

#: A kernel as a config names it: ``se``, ``matern52`` or ``{name: matern, nu: 1.5}``.
KernelSpec = Annotated[Component, ComponentOf(KERNELS, default=DEFAULT_KERNEL)]
