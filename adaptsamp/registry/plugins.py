"""Plugins: components other packages register through entry points, loaded on first use."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import replace
from importlib import metadata
from typing import TYPE_CHECKING, Any

from adaptsamp.registry.entry import one_line

if TYPE_CHECKING:
    from adaptsamp.registry.registry import Registry

ENTRY_POINT_PREFIX = "adaptsamp."


class PluginWarning(UserWarning):
    """A plugin could not be loaded; the components it does not provide keep working."""


def load_plugins(registry: Registry[Any], wanted: str | None = None) -> None:
    """Register every entry point of :attr:`group`, once; warn of those that fail.

    Args:
        wanted: The name being looked up: if its plugin is broken the lookup's
            error says so, so it is not also warned of.
    """
    if registry._plugins_loaded:
        return
    registry._plugins_loaded = True
    claimed: dict[str, str] = {}
    for ep in metadata.entry_points(group=registry.group):
        package = ep.dist.name if ep.dist is not None else "?"
        problem = _load_plugin(registry, ep, package, claimed)
        claimed.setdefault(ep.name, package)
        if problem is not None:
            registry._broken[ep.name] = problem
    for name, problem in registry._broken.items():
        if name != wanted:
            warnings.warn(
                f"{registry.kind} {name!r}: {problem}; the other components keep working",
                PluginWarning,
                stacklevel=4,
            )


def _load_plugin(
    registry: Registry[Any], ep: metadata.EntryPoint, package: str, claimed: Mapping[str, str]
) -> str | None:
    """Register one entry point; a description of what is wrong, if anything."""
    if ep.name in claimed:
        registry._entries.pop(ep.name, None)
        return f"packages {claimed[ep.name]!r} and {package!r} both register it"
    if ep.name in registry._entries:
        owner = registry._entries[ep.name].source
        return (
            f"the plugin of package {package!r} is ignored: the name is already taken by {owner!r}"
        )
    try:
        factory = ep.load()
    # Any failure inside a plugin's import is its own, even one that exits.
    except (Exception, SystemExit) as err:
        return (
            f"the plugin of package {package!r} cannot be loaded from {ep.value!r} "
            f"({type(err).__name__}: {one_line(err)})"
        )
    try:
        entry = registry._entry(ep.name, factory, "", package, {})
    except (TypeError, ValueError) as err:
        why = one_line(err).removeprefix(f"{registry.kind} {ep.name!r}: ")
        return (
            f"the plugin of package {package!r} ({ep.value}) is not a usable {registry.kind}: {why}"
        )
    registry._entries[ep.name] = replace(entry, plugin=True)
    return None
