"""Map backends: the registry of FieldMap implementations a run can build its map with.

A backend is a factory called as ``factory(bounds=..., candidates=...,
settings=..., **options)``: `2 x d` workspace bounds, `c x d` candidates, the
:class:`~adaptsamp.models.ModelSettings` every backend shares, and the
backend's own options, declared once as typed keyword parameters of its
signature (with the types of :mod:`adaptsamp.options` and their defaults),
which is what a config's ``model.backend`` options are checked against.
Plugins add backends under the entry-point group ``adaptsamp.map_backends``.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from typing import Any

from adaptsamp.models.base import FieldMap
from adaptsamp.models.map import GPMap
from adaptsamp.models.reference import BoTorchLoopMap
from adaptsamp.registry import Registry

#: Builds a run's map; called with the keywords ``bounds``, ``candidates`` and ``settings``.
MapFactory = Callable[..., FieldMap]

#: Parameters of every backend factory that are not options.
SHARED_PARAMETERS = ("bounds", "candidates", "settings")

MAP_BACKENDS: Registry[FieldMap] = Registry("map_backend")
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
DEFAULT_BACKEND = "fast"


_NAMED = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)


def backend_options(name: str) -> dict[str, inspect.Parameter]:
    """The options of backend ``name``: its factory's named parameters but the shared ones."""
    params = inspect.signature(MAP_BACKENDS.entry(name).factory).parameters
    return {k: p for k, p in params.items() if k not in SHARED_PARAMETERS and p.kind in _NAMED}


def _takes_any_keyword(name: str) -> bool:
    params = inspect.signature(MAP_BACKENDS.entry(name).factory).parameters.values()
    return any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params)


def backend_factory(name: str = DEFAULT_BACKEND, /, **options: Any) -> MapFactory:
    """The factory of backend ``name`` with its options bound, for the engine to call.

    Args:
        name: A registered backend.
        options: Its options (the registered defaults, then these).

    Returns:
        ``(bounds=, candidates=, settings=) -> FieldMap``.

    Raises:
        UnknownNameError: If no backend has that name (the known ones are listed).
        TypeError: If an option is not one of the backend's (they are listed).
    """
    entry = MAP_BACKENDS.entry(name)
    bound = {**entry.defaults, **options}
    known = backend_options(name)
    unknown = sorted(set(bound) - set(known))
    if unknown and not _takes_any_keyword(name):
        raise TypeError(
            f"map backend {name!r} has no option {', '.join(map(repr, unknown))}; "
            f"its options: {', '.join(known) or 'none'}"
        )
    return functools.partial(entry.factory, **bound)
