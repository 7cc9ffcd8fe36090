"""``adaptsamp list [KIND]``: every registered component, where it comes from, its options."""

from __future__ import annotations

import argparse
import difflib
import sys
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from adaptsamp.cli.command import EXIT_OK, EXIT_USAGE, command

if TYPE_CHECKING:
    from pydantic.fields import FieldInfo

    from adaptsamp.registry import Entry, Registry


def kinds() -> dict[str, Registry[Any]]:
    """Every kind of component, by the name ``adaptsamp list`` takes (loads them all)."""
    from adaptsamp.recorded import READERS
    from adaptsamp.study.executors import EXECUTORS
    from adaptsamp.study.registrations import COMPONENT_REGISTRIES

    return {**COMPONENT_REGISTRIES, EXECUTORS.kind: EXECUTORS, READERS.kind: READERS}


def kind_named(name: str, known: Mapping[str, object]) -> str | None:
    """The kind of ``known`` that ``name`` names: a kind as listed, its plural (``variants``),
    in any case, or with a hyphen for its underscore (``cost-models``); None for none."""
    text = name.strip().lower().replace("-", "_")
    for candidate in (text, text[:-1] if text.endswith("s") else text):
        if candidate in known:
            return candidate
    return None


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "kind",
        nargs="?",
        help="a kind of component, e.g. variant or field (default: every kind)",
    )


def render(schema: dict[str, Any]) -> str:
    """A JSON schema of one option in a few words: ``number > 0``, ``'e' | '10'``, ``[x, y]``."""
    if "anyOf" in schema:
        return " | ".join(render(s) for s in schema["anyOf"])
    if "enum" in schema:
        return " | ".join(repr(v) for v in schema["enum"])
    if "const" in schema:
        return repr(schema["const"])
    kind = schema.get("type")
    if kind == "array":
        if "prefixItems" in schema:
            return "[" + ", ".join(render(s) for s in schema["prefixItems"]) + "]"
        return f"list of {render(schema.get('items', {}))}"
    words = {
        "number": "number",
        "integer": "whole number",
        "boolean": "true | false",
        "null": "none",
    }
    text = words.get(str(kind), "text" if kind == "string" else "any")
    for key, sign in [
        ("exclusiveMinimum", ">"),
        ("minimum", ">="),
        ("exclusiveMaximum", "<"),
        ("maximum", "<="),
    ]:
        if key in schema:
            text += f" {sign} {schema[key]:g}"
    return text


def _option(name: str, info: FieldInfo, schema: dict[str, Any]) -> str:
    from adaptsamp.registry import Component, ComponentOf

    if info.is_required():
        default = "required"
    else:
        value = info.get_default(call_default_factory=True)
        default = f"default {value.to_config() if isinstance(value, Component) else value!r}"
    # An option naming a component of some kind (a wrapper's inner variant).
    kinds = [m.registry.kind for m in info.metadata if isinstance(m, ComponentOf)]
    words = f"a {kinds[0]} (a name, or a mapping with name and options)" if kinds else None
    text = f"      {name}: {words or render(schema)}, {default}"
    if info.description:
        text += f". {info.description}"
    return text


def describe(entry: Entry[Any]) -> list[str]:
    """Lines describing one component: name, source, description, options."""
    lines = [f"  {entry.name}  ({entry.source})  {entry.description}".rstrip()]
    try:
        schemas = entry.options.model_json_schema().get("properties", {})
    except Exception:  # an option of a type JSON schema cannot describe
        schemas = {}
    lines += [_option(k, f, schemas.get(k, {})) for k, f in entry.options.model_fields.items()]
    return lines


@command("list", "list registered components, their package and options", _arguments)
def list_components(args: argparse.Namespace) -> int:
    """Print every component of ``args.kind`` (or of every kind)."""
    KINDS = kinds()
    wanted = None if args.kind is None else kind_named(args.kind, KINDS)
    if args.kind is not None and wanted is None:
        known = ", ".join(KINDS)
        close = difflib.get_close_matches(args.kind.lower(), list(KINDS), n=1, cutoff=0.6)
        hint = f"did you mean {close[0]!r}? " if close else ""
        print(
            f"adaptsamp: error: unknown kind {args.kind!r}; {hint}known: {known}",
            file=sys.stderr,
        )
        return EXIT_USAGE
    for kind, registry in KINDS.items():
        if wanted not in (None, kind):
            continue
        print(f"{kind}s (entry-point group {registry.group}):")
        for entry in registry.entries():
            print("\n".join(describe(entry)))
        for name, problem in registry.problems().items():
            # A plugin that would shadow a built-in is ignored; the built-in is listed above.
            print(f"  {name}  {'IGNORED' if name in registry else 'NOT AVAILABLE'}: {problem}")
    return EXIT_OK
