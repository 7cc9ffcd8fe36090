"""Registries in a config's schema: a component field and its JSON schema."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from pydantic_core import core_schema

from adaptsamp.registry.component import Component, UnknownNameError
from adaptsamp.registry.registry import Registry


@dataclass(frozen=True)
class ComponentOf:
    """pydantic marker: a config field ``Annotated[Component, ComponentOf(REGISTRY)]`` takes
    a name or a mapping and validates its options against ``registry``.

    Args:
        registry: The registry of the component's kind.
        default: The name a mapping without ``name`` refers to (its options then
            override that component's defaults); None: a name is required.
        partial: Accept missing required options (they are supplied later).
    """

    registry: Registry[Any]
    default: str | None = None
    partial: bool = False

    def validate(self, spec: Any) -> Component:
        """The :class:`Component` a config's value names."""
        if isinstance(spec, Mapping) and "name" not in spec and self.default is not None:
            spec = {"name": self.default, **spec}
        try:
            return self.registry.component(spec, partial=self.partial)
        except UnknownNameError as err:  # pydantic reports ValueErrors at their location
            raise ValueError(str(err)) from None

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> core_schema.CoreSchema:
        return core_schema.no_info_plain_validator_function(
            self.validate,
            serialization=core_schema.plain_serializer_function_ser_schema(
                lambda c: c.to_config() if isinstance(c, Component) else c
            ),
        )

    def __get_pydantic_json_schema__(self, schema: Any, handler: Any) -> dict[str, Any]:
        return component_json_schema(self.registry)


#: Registries whose schema is being made: a component option of the same kind (a
#: variant wrapping a variant) refers to the kind instead of nesting it forever.
_RENDERING: set[str] = set()


def component_json_schema(registry: Registry[Any]) -> dict[str, Any]:
    """JSON schema of a component spec: each name, alone or with its options."""
    if registry.kind in _RENDERING:
        return {
            "anyOf": [
                {"enum": registry.names()},
                {"type": "object", "properties": {"name": {"enum": registry.names()}},
                 "required": ["name"]},
            ],
            "title": registry.kind,
            "description": f"a {registry.kind}: a name, or a mapping with its name and options",
        }  # fmt: skip
    _RENDERING.add(registry.kind)
    try:
        return _component_json_schema(registry)
    finally:
        _RENDERING.discard(registry.kind)


def _component_json_schema(registry: Registry[Any]) -> dict[str, Any]:
    variants: list[dict[str, Any]] = []
    for entry in registry.entries():
        try:
            opts = entry.options.model_json_schema()
        except Exception:  # an option of a type JSON schema cannot describe
            opts = {"properties": {}}
        props = {"name": {"const": entry.name}, "label": {"type": "string"}}
        props.update(opts.get("properties", {}))
        obj: dict[str, Any] = {
            "type": "object",
            "title": f"{registry.kind} {entry.name}",
            "description": f"{entry.description} (from {entry.source})",
            "properties": props,
            "required": ["name", *opts.get("required", [])],
            "additionalProperties": False,
        }
        if "$defs" in opts:
            obj["$defs"] = opts["$defs"]
        variants.append(obj)
        if not opts.get("required"):
            variants.append({"const": entry.name, "description": entry.description})
    return {"anyOf": variants, "title": registry.kind}


@dataclass(frozen=True)
class DynamicSchema:
    """pydantic marker: the field's JSON schema is made when the schema is asked for (so
    that it lists the components registered by then, plugins included).

    Args:
        make: Returns the schema.
    """

    make: Callable[[], dict[str, Any]]

    def __get_pydantic_json_schema__(self, schema: Any, handler: Any) -> dict[str, Any]:
        return self.make()


def patch_json_schema(registry: Registry[Any]) -> dict[str, Any]:
    """JSON schema of a change to a default component: a spec, or options without a name."""
    schema = component_json_schema(registry)
    schema["anyOf"].append(
        {"type": "object", "description": f"options of the default {registry.kind}, changed"}
    )
    schema["anyOf"].append({"type": "null"})
    return schema
