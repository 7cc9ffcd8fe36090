"""The components a study's workers need: this process's registrations, shipped to them.

A worker process knows the components adaptsamp and the installed plugins
register; a component registered at run time in the calling process (by a
script, ``python -c``, a notebook) it knows only if it is sent. The runner
sends the registrations of the components a study uses with each run, by
reference (the factory's module and name), and the worker adds those it
lacks (adaptsamp's own and installed plugins' it has anyway: those that cannot
be sent, such as factories adaptsamp generates, are not). A registration the
workers cannot import (a class defined in ``python -c`` or a notebook, a
lambda) cannot travel: a study that uses one is refused before it starts,
with what to do instead.
"""

from __future__ import annotations

import pickle
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adaptsamp.acquisition import VARIANTS
from adaptsamp.config.errors import ConfigError
from adaptsamp.fields import FIELDS
from adaptsamp.graphs import GRAPHS
from adaptsamp.models import KERNELS, MAP_BACKENDS
from adaptsamp.partition import PARTITIONS
from adaptsamp.planners import PLANNERS
from adaptsamp.registry import BUILTIN, Component, Entry, Registry
from adaptsamp.robots import COST_MODELS, MOTION_MODELS
from adaptsamp.scenarios import OPENINGS, SCENARIOS

#: The registries a run's components come from, by kind.
COMPONENT_REGISTRIES: dict[str, Registry[Any]] = {
    r.kind: r
    for r in (
        FIELDS,
        VARIANTS,
        SCENARIOS,
        OPENINGS,
        PARTITIONS,
        MOTION_MODELS,
        COST_MODELS,
        MAP_BACKENDS,
        KERNELS,
        GRAPHS,
        PLANNERS,
    )
}


@dataclass(frozen=True)
class Registration:
    """One registry entry, as a worker re-creates it.

    Args:
        kind: The registry's kind (``"variant"``).
        name: The name it is registered under.
        factory: Its factory (sent by reference: its module and name).
        description: Its one line for listings.
        source: Who provides it.
        defaults: Its options' defaults (a preset's own included).
    """

    kind: str
    name: str
    factory: Any
    description: str
    source: str
    defaults: dict[str, Any]

    @classmethod
    def of(cls, kind: str, entry: Entry[Any]) -> Registration:
        """The registration of ``entry`` in the registry of ``kind``."""
        return cls(
            kind, entry.name, entry.factory, entry.description, entry.source, entry.defaults()
        )


#: Where a ``__main__`` came from that spawned workers cannot run again.
STDIN_SCRIPT = "a script read from standard input"
COMMAND_LINE = "the command line (python -c) or an interactive session"


def main_module_source() -> str | None:
    """Where this process's ``__main__`` came from, if workers cannot import it again.

    None for a script file (spawned workers re-import it) or ``python -m``;
    else :data:`STDIN_SCRIPT` or :data:`COMMAND_LINE`.
    """
    main = sys.modules.get("__main__")
    if main is None or getattr(main, "__spec__", None) is not None:
        return None
    path = getattr(main, "__file__", None)
    if path is None:
        return COMMAND_LINE
    if path == "<stdin>" or not Path(path).is_file():
        return STDIN_SCRIPT
    return None


def _portable(registration: Registration) -> str | None:
    """None if workers can re-create ``registration``; else why not."""
    module = getattr(registration.factory, "__module__", None)
    if module == "__main__":
        source = main_module_source()
        if source is not None:
            return f"it is defined in {source}"
    try:
        pickle.dumps(registration)
    except (pickle.PicklingError, AttributeError, TypeError) as err:
        return f"it cannot be sent to another process ({type(err).__name__}: {err})"
    return None


def registrations(used: Iterable[tuple[str, str]]) -> tuple[Registration, ...]:
    """The registrations of the components a study uses, as its workers re-create them.

    Args:
        used: ``(kind, name)`` of every component the study's runs use.

    Raises:
        ConfigError: Naming a component the workers cannot have, and what to do.
    """
    shipped = []
    for kind, name in sorted(set(used)):
        entry = COMPONENT_REGISTRIES[kind].entry(name)
        registration = Registration.of(kind, entry)
        why = _portable(registration)
        if why is not None and _registered_on_import(entry):
            continue  # the workers register it themselves (adaptsamp's own, or a plugin's)
        if why is not None:
            raise ConfigError(
                f"{kind} {name!r} cannot reach the worker processes: {why}. Define it in "
                "a module the workers can import (a file next to your script, or a "
                "package with an entry point), or run with executor='serial' "
                "(--executor serial)"
            )
        shipped.append(registration)
    return tuple(shipped)


def _registered_on_import(entry: Entry[Any]) -> bool:
    """Whether a worker has ``entry`` without being sent it: one of adaptsamp's own
    (registered when its modules are imported) or an installed plugin's."""
    if entry.plugin:
        return True
    module = getattr(entry.factory, "__module__", "") or ""
    return entry.source == BUILTIN and module.split(".")[0] == BUILTIN


def install(shipped: Iterable[Registration]) -> None:
    """In a worker: add the shipped registrations its registries lack."""
    for item in shipped:
        registry = COMPONENT_REGISTRIES[item.kind]
        if item.name not in registry:
            registry.add(item.name, item.factory, item.description, item.source, **item.defaults)


def used_components(specs: Iterable[Any]) -> set[tuple[str, str]]:
    """``(kind, name)`` of the components runs use.

    Args:
        specs: The runs (:class:`~adaptsamp.runs.RunSpec`).
    """
    used: set[tuple[str, str]] = set()
    for spec in specs:
        named: list[tuple[str, Component | None]] = [
            ("field", spec.field),
            ("variant", spec.variant),
            ("opening", spec.opening),
            ("partition", spec.partition),
            (MAP_BACKENDS.kind, spec.model.backend),
        ]
        for robot in spec.team:
            named += [("motion_model", robot.motion), ("cost_model", robot.cost)]
        used |= {(kind, c.name) for kind, c in named if c is not None}
    return used
