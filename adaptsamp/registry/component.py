"""A component as a config names it: a registered name, its options and its label."""

from __future__ import annotations

import difflib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

T = TypeVar("T")

#: Keys of a component mapping that are not options.
RESERVED = ("name", "label")
#: The package that ships the built-in components.
BUILTIN = "adaptsamp"


class UnknownNameError(KeyError):
    """Raised when a registry lookup names nothing registered."""

    def __init__(self, kind: str, name: str, known: list[str], why: str | None = None) -> None:
        if why is not None:
            self.message = f"{kind} {name!r} is not available: {why}"
        else:
            close = difflib.get_close_matches(name, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            self.message = f"unknown {kind} {name!r}; known: {', '.join(sorted(known))}{hint}"
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.message


@dataclass(frozen=True)
class Component:
    """A registered component as a config names it.

    Args:
        name: Its registry name.
        options: Its options that differ from their defaults (validated), so
            that an option added later with a default changes nothing.
        label: How results call it; None for :attr:`title`'s default.
    """

    name: str
    options: Mapping[str, Any] = field(default_factory=dict)
    label: str | None = None

    def __hash__(self) -> int:
        return hash((self.name, json.dumps(plain(dict(self.options)), sort_keys=True), self.label))

    @property
    def title(self) -> str:
        """The label, or the name with its non-default options: ``UCB(beta=4)``."""
        if self.label is not None:
            return self.label
        if not self.options:
            return self.name
        inner = ", ".join(f"{k}={_short(v)}" for k, v in sorted(self.options.items()))
        return f"{self.name}({inner})"

    def to_config(self) -> str | dict[str, Any]:
        """The plain form a config would write: the name alone, or a mapping."""
        if not self.options and self.label is None:
            return self.name
        out: dict[str, Any] = {"name": self.name, **plain(dict(self.options))}
        if self.label is not None:
            out["label"] = self.label
        return out


def _short(value: Any) -> str:
    if isinstance(value, Component):
        return value.title
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_short(v) for v in value) + "]"
    return str(value)


def plain(value: Any) -> Any:
    """Tuples as lists and nested components as mappings: what JSON and YAML hold."""
    if isinstance(value, Component):
        return value.to_config()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    return value
