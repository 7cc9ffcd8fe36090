"""One registered factory: its options model, its validation and where it came from."""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Annotated, Any, Generic

from pydantic import BaseModel, TypeAdapter, ValidationError
from pydantic_core import PydanticCustomError

from adaptsamp.registry.component import BUILTIN, T, plain
from adaptsamp.registry.signatures import OPTIONS_CONFIG


@dataclass(frozen=True)
class Entry(Generic[T]):
    """A registered factory, the model of its options, and where it comes from.

    Args:
        name: The registry name.
        factory: Builds the component from its context and options.
        options: The pydantic model of its options (defaults included).
        description: One line for listings.
        source: The distribution that provides it (``adaptsamp`` for built-ins,
            a plugin's package name, or the module that registered it at run time).
        plugin: Whether it comes from an installed package's entry point.
    """

    name: str
    factory: Callable[..., T]
    options: type[BaseModel]
    description: str = ""
    source: str = BUILTIN
    plugin: bool = False

    @property
    def origin(self) -> str:
        """Where it comes from, for messages: `` of plugin package 'p'``, or nothing."""
        return f" of plugin package {self.source!r}" if self.plugin else ""

    def defaults(self) -> dict[str, Any]:
        """Every option that has a default, with it."""
        return {
            k: f.get_default(call_default_factory=True)
            for k, f in self.options.model_fields.items()
            if not f.is_required()
        }

    def validate(self, options: Mapping[str, Any], partial: bool = False) -> dict[str, Any]:
        """Every option, validated and coerced, defaults filled in.

        Args:
            options: The options a config gives.
            partial: Leave required options that are missing out instead of
                failing (they are supplied later, e.g. a field's ``source`` by the sweep).

        Raises:
            pydantic.ValidationError: With one error per bad option, located at its key.
        """
        if not partial:
            return dict(self.options.model_validate(dict(options)))
        errors: list[Any] = []
        out: dict[str, Any] = {}
        fields = self.options.model_fields
        for key, value in options.items():
            if key not in fields:
                errors.append({"type": "extra_forbidden", "loc": (key,), "input": value})
                continue
            try:
                out[key] = _adapter(self.options, key).validate_python(value)
            except ValidationError as err:
                errors.extend(_relocated(e, (key,)) for e in err.errors())
        if errors:
            raise ValidationError.from_exception_data(self.options.__name__, errors)
        return self.defaults() | out

    def minimal(self, resolved: Mapping[str, Any]) -> dict[str, Any]:
        """The options of ``resolved`` that differ from their defaults."""
        defaults = self.defaults()
        return {
            k: v for k, v in resolved.items() if k not in defaults or plain(defaults[k]) != plain(v)
        }


_ADAPTERS: dict[tuple[type[BaseModel], str], TypeAdapter[Any]] = {}


def _adapter(model: type[BaseModel], key: str) -> TypeAdapter[Any]:
    """A validator of one option of ``model`` alone (for partial validation)."""
    if (model, key) not in _ADAPTERS:
        info = model.model_fields[key]
        annotated: Any = Annotated[info.annotation, info]  # type: ignore[name-defined]
        _ADAPTERS[model, key] = TypeAdapter(annotated, config=OPTIONS_CONFIG)
    return _ADAPTERS[model, key]


def _relocated(error: Any, prefix: tuple[Any, ...]) -> Any:
    """A pydantic error as line-error details, its location under ``prefix``."""
    # A custom error keeps the type's name and the already formatted message.
    kind = PydanticCustomError(error["type"], error["msg"].replace("{", "{{").replace("}", "}}"))
    return {"type": kind, "loc": (*prefix, *error["loc"]), "input": error["input"]}


def one_line(err: BaseException) -> str:
    """An exception's message on one line (a plugin's own errors may span several)."""
    return " ".join(str(err).split()) or type(err).__name__


def with_close_keys(err: ValidationError, known: list[str]) -> ValidationError:
    """``err`` with each unknown option that is close to a known one saying which
    (``unknown key; did you mean 'speed'?``); its other errors as they were."""
    lines: list[Any] = []
    changed = False
    for e in err.errors():
        close = []
        if e["type"] == "extra_forbidden" and len(e["loc"]) == 1:
            close = difflib.get_close_matches(str(e["loc"][0]), known, n=1)
        if close:
            changed = True
            hint = f"unknown key; did you mean {close[0]!r}?"
            kind = PydanticCustomError("extra_forbidden", hint)
            lines.append({"type": kind, "loc": e["loc"], "input": e["input"]})
        else:
            lines.append(_relocated(e, ()))
    return ValidationError.from_exception_data(err.title, lines) if changed else err


def from_plugin(err: ValidationError, who: str) -> ValidationError:
    """``err`` with each message saying which plugin's options rejected the value
    (``who``: ``variant 'X' of plugin package 'p'``); nested plugins' errors keep theirs."""
    lines: list[Any] = []
    for e in err.errors():
        message = e["msg"] if "of plugin package" in e["msg"] else f"{e['msg']} ({who})"
        kind = PydanticCustomError(e["type"], message.replace("{", "{{").replace("}", "}}"))
        lines.append({"type": kind, "loc": e["loc"], "input": e["input"]})
    return ValidationError.from_exception_data(err.title, lines)
