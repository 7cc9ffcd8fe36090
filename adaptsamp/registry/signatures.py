"""A factory's signature as a pydantic model of its options: types, defaults, docs."""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable, Mapping
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, create_model

from adaptsamp.registry.docstrings import argument_docs

#: pydantic settings of every options model: unknown keys and non-finite numbers are errors.
OPTIONS_CONFIG = ConfigDict(extra="forbid", allow_inf_nan=False, arbitrary_types_allowed=True)


def signature_fields(
    factory: Callable[..., Any], context: tuple[str, ...], defaults: Mapping
) -> dict[str, Any]:
    """``name -> (type, Field)`` of a factory's keyword parameters but ``context``."""
    target = factory.__init__ if inspect.isclass(factory) else factory  # type: ignore[misc]
    try:
        hints = typing.get_type_hints(target, include_extras=True)
    except Exception:  # a hint that does not resolve (e.g. imported for type checking only)
        hints = {}
    docs = argument_docs(factory)
    fields: dict[str, Any] = {}
    for p in inspect.signature(factory).parameters.values():
        if p.name in context or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD, p.POSITIONAL_ONLY):
            continue
        default = defaults.get(p.name, p.default)
        info = Field(... if default is p.empty else default, description=docs.get(p.name))
        fields[p.name] = (hints.get(p.name, Any), info)
    return fields


def options_model(
    kind: str,
    name: str,
    factory: Callable[..., Any],
    context: tuple[str, ...],
    defaults: Mapping,
    shared: Callable[..., Any] | None = None,
) -> type[BaseModel]:
    """The pydantic model of a factory's options: its keyword parameters but ``context``,
    and those of ``shared`` (the options every component of the kind takes).

    Annotations give the types (unannotated parameters take any value), the
    signature's defaults the defaults, overridden by the registered ``defaults``.
    """
    fields = signature_fields(factory, context, defaults)
    if shared is not None:
        common = signature_fields(shared, (), defaults)
        clash = sorted(set(fields) & set(common))
        if clash:
            raise TypeError(
                f"{kind} {name!r}: option {clash[0]!r} is one every {kind} takes "
                f"({shared.__qualname__}); a {kind} cannot declare it again"
            )
        fields.update(common)
    unknown = set(defaults) - set(fields)
    if unknown:
        raise TypeError(f"{kind} {name!r}: defaults for unknown options {sorted(unknown)}")
    model: type[BaseModel] = create_model(  # type: ignore[call-overload]
        f"{kind}:{name}", __config__=OPTIONS_CONFIG, **fields
    )
    return model
