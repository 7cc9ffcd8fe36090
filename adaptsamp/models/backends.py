"""Map backends: the registry of FieldMap implementations a run can build its map with.

A backend is a factory called as ``factory(bounds=..., candidates=...,
settings=..., **options)``: `2 x d` workspace bounds, `c x d` candidates, the
:class:`~adaptsamp.models.ModelSettings` every backend shares, and the
backend's own options, declared once as typed keyword parameters of its
signature (with the types of :mod:`adaptsamp.options` and their defaults);
the registry derives their options model from it. Plugins add backends under
the entry-point group ``adaptsamp.map_backends``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from typing import Any

from adaptsamp.models.auto_map import AutoMap
from adaptsamp.models.botorch_loop import BoTorchLoopMap
from adaptsamp.models.exact.exact_map import GPMap
from adaptsamp.models.interface import FieldMap
from adaptsamp.models.kernels import MapKernel
from adaptsamp.models.space_time import SpaceTimeMap
from adaptsamp.models.sparse.sparse_map import SparseGPMap
from adaptsamp.registry import Component, Registry

#: Builds a run's map; called with the keywords ``bounds``, ``candidates`` and ``settings``.
MapFactory = Callable[..., FieldMap]

MAP_BACKENDS: Registry[FieldMap] = Registry(
    "map_backend", context=("bounds", "candidates", "settings"), base=FieldMap
)
MAP_BACKENDS.add(
    "fast",
    GPMap,
    description="exact GP on the distinct points, warm-started fits (the default)",
)
MAP_BACKENDS.add(
    "botorch",
    BoTorchLoopMap,
    description="SingleTaskGP on every measurement, fit_gpytorch_mll at every refit",
)
MAP_BACKENDS.add(
    "sparse",
    SparseGPMap,
    description="sparse GP (SGPR) on a lattice of inducing points: O(M^2) a sample",
)
MAP_BACKENDS.add(
    "auto",
    AutoMap,
    description="fast (exact) up to `threshold` distinct points, then sparse",
)
MAP_BACKENDS.add(
    "spatiotemporal",
    SpaceTimeMap,
    description="SingleTaskGP on (x, y, t): the map's kernel times a temporal one, "
    "predicting at the latest time (a field that changes)",
)
DEFAULT_BACKEND = "fast"


def backend_factory(
    spec: Component | str | Mapping[str, Any] = DEFAULT_BACKEND, /, **options: Any
) -> MapFactory:
    """The factory of a backend with its options validated and bound, for the engine to call.

    Args:
        spec: A backend's name, a config's mapping (``{name: fast, rival_margin: 0}``)
            or a :class:`~adaptsamp.registry.Component`.
        options: Options on top of ``spec``'s.

    Returns:
        ``(bounds=, candidates=, settings=) -> FieldMap``.

    Raises:
        UnknownNameError: If no backend has that name (the known ones are listed).
        pydantic.ValidationError: For an unknown or bad option, located at its key.
    """
    if isinstance(spec, Component):
        spec = spec.to_config()
    base = {"name": spec} if isinstance(spec, str) else dict(spec)
    component = MAP_BACKENDS.component({**base, **options})
    entry = MAP_BACKENDS.entry(component.name)
    return functools.partial(entry.factory, **entry.validate(component.options))


def kernel_refusal(spec: Component | str | Mapping[str, Any], kernel: MapKernel) -> str | None:
    """Why the backend ``spec`` names cannot build its map with ``kernel``, or None if it can
    (:meth:`FieldMap.kernel_refusal <adaptsamp.models.FieldMap.kernel_refusal>`).

    Raises:
        UnknownNameError: If no backend has that name.
    """
    if isinstance(spec, Component):
        name = spec.name
    else:
        name = spec if isinstance(spec, str) else str(spec.get("name", DEFAULT_BACKEND))
    factory = MAP_BACKENDS.entry(name).factory
    if isinstance(factory, type) and issubclass(factory, FieldMap):
        return factory.kernel_refusal(kernel)
    return None
