"""One problem of bad input as data: where it is, what was found there, who refused it.

Every validator of the package says what is wrong with a value the same way: a
:class:`LocatedError` holds the value's key path, the message in the user's words,
the value found and, for a plugin's component, which plugin refused it (an
:class:`Origin`), much as one line of a pydantic ``ValidationError`` holds its
``loc``, ``msg``, ``input`` and ``type``. ``str(err)`` is the one line a user reads
(``model.backend.inducing: 200 inducing points for 150 candidates: ...``); the
config's :class:`~adaptsamp.config.errors.ConfigError` lists them, one line each.

Through a pydantic validation a plugin's origin rides in its line errors' context
(:data:`ORIGIN`), as pydantic's own errors carry their bounds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

#: The key of a pydantic line error's ``ctx`` that holds the :class:`Origin` of a plugin's
#: component whose options it rejected.
ORIGIN: Final = "origin"

#: Where a plugin's origin goes in a message that starts with these words: right after
#: them, before a hint (``unknown key (variant 'X' of ...); did you mean 'beta'?``).
_ORIGIN_AFTER = "unknown key"

#: A key path: the keys of mappings and the indices of lists, from the root.
KeyPath = tuple[str | int, ...]


class _Missing:
    """The value of a key that is not there (distinct from ``None``, a YAML ``null``)."""

    def __repr__(self) -> str:
        return "MISSING"

    def __reduce__(self) -> str:
        return "MISSING"  # one object, pickled by name


#: The value of a :class:`LocatedError` at a key that is missing (or that names no value).
MISSING: Final = _Missing()


@dataclass(frozen=True)
class Origin:
    """The plugin's component whose options refused a value.

    Args:
        kind: The component's kind (``variant``), its registry's.
        name: Its registered name (``TravelCost``).
        package: The distribution that provides it (``adaptsamp-acquisitions``).
    """

    kind: str
    name: str
    package: str

    def __str__(self) -> str:
        return f"{self.kind} {self.name!r} of plugin package {self.package!r}"


def dotted(path: Sequence[int | str], prefix: str = "") -> str:
    """``scenarios.RW.team.starts[0]`` from its parts (after ``prefix``, if any)."""
    text = prefix
    for item in path:
        text += f"[{item}]" if isinstance(item, int) else ("." if text else "") + str(item)
    return text


class LocatedError(ValueError):
    """One problem of bad input: its key path, what is wrong, the value found, who said so.

    Args:
        path: The key path of the value, from the root of what was validated
            (``("model", "backend", "inducing")``); empty if the message names its
            own place (a file, a command-line flag).
        message: What is wrong, in the user's words, without the path or the origin
            (``must be > 0, got -1``).
        value: The value found at ``path`` (:data:`MISSING` if there is none).
        origin: The plugin's component that refused it, or None for adaptsamp's own.
        kind: The kind of problem, in pydantic's terms (``extra_forbidden``,
            ``missing``, ``greater_than``) or a validator's own.
        component: The component at ``path`` the problem is in, by its name or
            title, where the path alone does not say which (``field (wifi): ...``).
    """

    def __init__(
        self,
        path: Sequence[str | int],
        message: str,
        value: Any = MISSING,
        origin: Origin | None = None,
        *,
        kind: str = "value_error",
        component: str | None = None,
    ) -> None:
        self.path: KeyPath = tuple(path)
        self.message = message
        self.value = value
        self.origin = origin
        self.kind = kind
        self.component = component
        super().__init__(self.line())

    @property
    def text(self) -> str:
        """What is wrong with the origin said once, after the user's words."""
        if self.origin is None:
            return self.message
        said = f" ({self.origin})"
        if self.message.startswith(_ORIGIN_AFTER):
            cut = len(_ORIGIN_AFTER)
            return self.message[:cut] + said + self.message[cut:]
        return self.message + said

    def line(self, prefix: str = "") -> str:
        """The one line a user reads: ``key.path: what is wrong`` (under ``prefix``)."""
        where = dotted(self.path, prefix)
        if self.component is not None:
            where = f"{where} ({self.component})"
        return f"{where}: {self.text}" if where else self.text

    def at(self, path: Sequence[str | int]) -> LocatedError:
        """The same problem at another key path (one of the config as the user gave it)."""
        return LocatedError(
            path,
            self.message,
            self.value,
            self.origin,
            kind=self.kind,
            component=self.component,
        )

    def under(self, *prefix: str | int) -> LocatedError:
        """The same problem with its path under ``prefix`` (the key of what was validated)."""
        return self.at((*prefix, *self.path))

    def __str__(self) -> str:
        return self.line()

    def __reduce__(self) -> tuple[Any, ...]:
        # Rebuilt from its data, whatever a subclass's constructor takes (a worker's
        # error crosses a process boundary pickled).
        return (_restore, (type(self), self.__dict__.copy()))


def _restore(cls: type[LocatedError], state: dict[str, Any]) -> LocatedError:
    err = cls.__new__(cls)
    err.__dict__.update(state)
    err.args = (err.line(),)
    return err
