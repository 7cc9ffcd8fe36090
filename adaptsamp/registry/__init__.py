"""Name -> factory registries for every pluggable component, each with typed options.

A component (a field, a variant, a motion or cost model, a partition, an
opening, a map backend, ...) is registered under a name with a factory. The
factory's signature is its options' schema: every keyword parameter but the
ones the engine supplies (the registry's *context*, e.g. ``bounds``) is an
option, typed by its annotation (see :mod:`adaptsamp.options`) and defaulted by
its default. The registry turns that signature into a pydantic model, so a
config is validated, coerced and documented (``adaptsamp schema``,
``adaptsamp list``) from that one place.

A config names a component with a string (``MaxVar``) or a mapping
(``{name: UCB, beta: 4.0, label: UCB4}``); both become a :class:`Component`.
Third-party packages add entries through the entry-point group
``adaptsamp.<kind>s``; code in the same process uses :meth:`Registry.add` or
the :meth:`Registry.register` decorator.

component (what a config names) -> docstrings + signatures (a factory's options
model) -> entry (one registered factory) -> plugins (entry points) -> registry
(one kind's name -> entry) -> json_schema (registries inside a config's schema).
"""

from adaptsamp.registry.component import BUILTIN, RESERVED, Component, UnknownNameError
from adaptsamp.registry.docstrings import argument_docs
from adaptsamp.registry.entry import Entry
from adaptsamp.registry.json_schema import (
    ComponentOf,
    DynamicSchema,
    component_json_schema,
    patch_json_schema,
)
from adaptsamp.registry.plugins import ENTRY_POINT_PREFIX, PluginWarning
from adaptsamp.registry.registry import Registry
from adaptsamp.registry.signatures import OPTIONS_CONFIG, options_model

__all__ = [
    "BUILTIN",
    "ENTRY_POINT_PREFIX",
    "OPTIONS_CONFIG",
    "RESERVED",
    "Component",
    "ComponentOf",
    "DynamicSchema",
    "Entry",
    "PluginWarning",
    "Registry",
    "UnknownNameError",
    "argument_docs",
    "component_json_schema",
    "options_model",
    "patch_json_schema",
]
