"""Name -> factory registries for every pluggable component (fields, scenarios, ...)."""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any, Generic, TypeVar

T = TypeVar("T")

ENTRY_POINT_PREFIX = "adaptsamp."


class UnknownNameError(KeyError):
    """Raised when a registry lookup names nothing registered."""

    def __init__(self, kind: str, name: str, known: list[str]) -> None:
        close = difflib.get_close_matches(name, known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        self.message = f"unknown {kind} {name!r}; known: {', '.join(sorted(known))}{hint}"
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.message


@dataclass(frozen=True)
class Entry(Generic[T]):
    """A registered factory and the default keyword arguments it is called with."""

    factory: Callable[..., T]
    defaults: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""


class Registry(Generic[T]):
    """A dict of name -> factory with default kwargs (Ax's benchmark registry style).

    Lookups copy the defaults and apply overrides, so a config never mutates the
    registry. Third-party packages add entries through the entry-point group
    ``adaptsamp.<kind>s`` (loaded lazily on the first lookup); code in the same
    process uses the :meth:`register` decorator.

    Args:
        kind: What the registry holds, singular (``"field"``); names the
            entry-point group and appears in error messages.
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, Entry[T]] = {}
        self._plugins_loaded = False

    @property
    def group(self) -> str:
        """The entry-point group third-party plugins register under."""
        return f"{ENTRY_POINT_PREFIX}{self.kind}s"

    def register(
        self, name: str, description: str = "", **defaults: Any
    ) -> Callable[[Callable[..., T]], Callable[..., T]]:
        """Decorator: register ``factory`` under ``name`` with default kwargs."""

        def decorate(factory: Callable[..., T]) -> Callable[..., T]:
            self.add(name, factory, description=description, **defaults)
            return factory

        return decorate

    def add(
        self,
        name: str,
        factory: Callable[..., T],
        description: str = "",
        **defaults: Any,
    ) -> None:
        """Register ``factory`` under ``name``; a name can be registered once."""
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = Entry(factory, dict(defaults), description)

    def _load_plugins(self) -> None:
        if self._plugins_loaded:
            return
        self._plugins_loaded = True
        for ep in metadata.entry_points(group=self.group):
            if ep.name not in self._entries:
                self._entries[ep.name] = Entry(ep.load())

    def entry(self, name: str) -> Entry[T]:
        """The entry registered under ``name``; unknown names list the known ones."""
        if name not in self._entries:
            self._load_plugins()
        try:
            return self._entries[name]
        except KeyError:
            raise UnknownNameError(self.kind, name, list(self._entries)) from None

    def build(self, name: str, /, **overrides: Any) -> T:
        """Call the factory of ``name`` with its defaults updated by ``overrides``."""
        entry = self.entry(name)
        kwargs = {**entry.defaults, **overrides}
        return entry.factory(**kwargs)

    def names(self) -> list[str]:
        """All registered names, plugins included."""
        self._load_plugins()
        return list(self._entries)

    def __contains__(self, name: object) -> bool:
        if not isinstance(name, str):
            return False
        if name not in self._entries:
            self._load_plugins()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())
