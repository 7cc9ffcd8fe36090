"""The errors bad input raises: every problem listed, one line each, in the user's words.

A message names the full key path in the config (``scenarios.RW.team.speed``),
says what is wrong as the user would (``must be > 0``) and shows the value
found, cut if long. pydantic's vocabulary never reaches the user: its
locations (``constrained-float``, ``function-after[...]``, ``tagged-union[...]``)
are dropped and its messages (``Input should be greater than 0``) rephrased.
"""

from __future__ import annotations

import difflib
import math
import re
import types
import typing
from collections.abc import Iterable, Sequence
from functools import cache
from typing import Any

if typing.TYPE_CHECKING:  # pydantic loads with the first message: the CLI's --help needs none
    from pydantic import BaseModel, ValidationError


@cache
def _pydantic_kinds() -> frozenset[str]:
    """pydantic's own error kinds; any other kind is a validator's, its message its own words."""
    from pydantic_core import core_schema

    return frozenset(typing.get_args(core_schema.ErrorType))


_BOUND_IN_MESSAGE = re.compile(r"(?:than|to) (-?[0-9.eE+-]+|inf|-inf)$")
#: What the registry adds to a message of a plugin's options: which plugin rejected the value.
_FROM_PLUGIN = re.compile(r" \((\w+ '[^']*' of plugin package '[^']*')\)$")

#: The longest value a message quotes before cutting it.
MAX_VALUE_CHARS = 60
#: The most problems one error lists (the rest are counted).
MAX_MESSAGES = 100


class ConfigError(ValueError):
    """Bad input: ``str(err)`` is one line per problem, each naming its key.

    Args:
        *messages: One problem each (line breaks inside one are flattened).
    """

    def __init__(self, *messages: str) -> None:
        self.messages = [" ".join(str(m).split()) for m in messages] or ["invalid input"]
        super().__init__("\n".join(self.messages))


class StudyWarning(UserWarning):
    """Something about a study the user should know, that does not stop it."""


class OutputError(Exception):
    """The study directory cannot be used or written (read-only, full, locked).

    ``str(err)`` is one line naming the path; nothing was left half-written.
    """


class StudyInterrupted(KeyboardInterrupt):
    """A study stopped by an interrupt, once its manifest says what became of each run.

    Args:
        finished: Runs in flight that finished within the grace period (kept).
        abandoned: Runs in flight that did not (pending again).
    """

    def __init__(self, finished: int = 0, abandoned: int = 0) -> None:
        super().__init__(finished, abandoned)
        self.finished, self.abandoned = finished, abandoned


# Error kinds that say the value has the wrong shape: under a union, one branch's
# shape mismatch is noise when another branch went deeper into the value.
_SHAPES = {
    "bool_parsing": "true or false",
    "bool_type": "true or false",
    "dataclass_type": "a mapping",
    "dict_type": "a mapping",
    "float_parsing": "a number",
    "float_type": "a number",
    "int_from_float": "a whole number",
    "int_parsing": "a whole number",
    "int_type": "a whole number",
    "list_type": "a list",
    "model_attributes_type": "a mapping",
    "model_type": "a mapping",
    "none_required": "null",
    "set_type": "a list",
    "string_type": "a string",
    "tuple_type": "a list",
}
_BOUNDS = {
    "greater_than": ">",
    "greater_than_equal": ">=",
    "less_than": "<",
    "less_than_equal": "<=",
}
_MULTIPLE = {"multiple_of": "a multiple of {multiple_of}"}


def show(value: Any) -> str:
    """A value as the user wrote it in YAML (``'three'``, ``.nan``, ``[4, 7]``), cut if long."""
    text = _show(value)
    return text if len(text) <= MAX_VALUE_CHARS else text[: MAX_VALUE_CHARS - 3] + "..."


def _show(value: Any, budget: int = MAX_VALUE_CHARS) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, int):
        text = str(value) if value.bit_length() < 200 else f"{str(value)[:20]}..."
        return text
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_items(value, budget)) + "]"
    if isinstance(value, dict):
        pairs = (f"{k}: {_show(v, budget)}" for k, v in value.items())
        return "{" + ", ".join(_cut(pairs, budget)) + "}"
    return repr(value if isinstance(value, str) else str(value))[: budget + 2]


def _items(values: Sequence[Any], budget: int) -> list[str]:
    return _cut((_show(v, budget) for v in values), budget)


def _cut(parts: Iterable[str], budget: int) -> list[str]:
    out, used = [], 0
    for part in parts:
        if used > budget:
            out.append("...")
            break
        out.append(part)
        used += len(part) + 2
    return out


# Locations --------------------------------------------------------------------
def _walk(loc: Sequence[int | str], data: Any, kind: str) -> tuple[list[int | str], Any, bool]:
    """The user's key path in ``loc``, the value there, and whether that value exists.

    pydantic's locations mix the user's keys with the names of the schema's
    inner validators (union branches, function validators); walking the input
    data keeps exactly the items that are keys or indices of it.
    """
    path: list[int | str] = []
    node, found = data, True
    for i, item in enumerate(loc):
        if (
            isinstance(node, dict)
            and item in node
            or isinstance(node, (list, tuple))
            and isinstance(item, int)
            and 0 <= item < len(node)
        ):
            path.append(item)
            node = node[item]  # type: ignore[index]  # checked above: a key or an index
        elif kind == "missing" and i == len(loc) - 1:
            path.append(item)
            found = False
    return path, node, found


def _jargon(item: int | str) -> bool:
    # Without the input data: pydantic's inner names hold '-' or '[' or are type names.
    if isinstance(item, int):
        return False
    return "[" in item or "-" in item or item in {"int", "float", "str", "bool", "none"}


def dotted(path: Sequence[int | str], prefix: str = "") -> str:
    """``scenarios.RW.team.starts[0]`` from its parts (after ``prefix``, if any)."""
    text = prefix
    for item in path:
        text += f"[{item}]" if isinstance(item, int) else ("." if text else "") + str(item)
    return text


# Known keys, for "did you mean" -----------------------------------------------
def _members(annotation: Any) -> list[Any]:
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _members(typing.get_args(annotation)[0])
    if origin is typing.Union or isinstance(annotation, types.UnionType):
        return [m for arg in typing.get_args(annotation) for m in _members(arg)]
    return [annotation]


def _child(annotation: Any, item: int | str) -> list[Any]:
    from pydantic import BaseModel

    found = []
    for member in _members(annotation):
        origin, args = typing.get_origin(member), typing.get_args(member)
        if isinstance(member, type) and issubclass(member, BaseModel):
            field = member.model_fields.get(str(item))
            if field is not None:
                found.append(field.annotation)
        elif origin is dict and len(args) == 2:
            found.append(args[1])
        elif origin in (list, tuple, set) and args and isinstance(item, int):
            found.append(args[min(item, len(args) - 1)] if origin is tuple else args[0])
    return found


def known_keys(model: type[BaseModel], path: Sequence[int | str]) -> list[str]:
    """The keys the schema allows in the mapping at ``path`` (empty if unknown)."""
    from pydantic import BaseModel

    annotations: list[Any] = [model]
    for item in path:
        annotations = [c for a in annotations for c in _child(a, item)]
    keys: set[str] = set()
    for annotation in annotations:
        for member in _members(annotation):
            if isinstance(member, type) and issubclass(member, BaseModel):
                keys.update(member.model_fields)
    return sorted(keys)


def _unknown_key(key: int | str, known: list[str]) -> str:
    if not known:
        return "unknown key"
    close = difflib.get_close_matches(str(key), known, n=1)
    if close:
        return f"unknown key; did you mean {close[0]!r}?"
    return f"unknown key; known keys: {', '.join(known)}"


# Messages ---------------------------------------------------------------------
def _strip_value_error(msg: str) -> str:
    for prefix in ("Value error, ", "Assertion failed, "):
        if msg.startswith(prefix):
            return msg[len(prefix) :]
    return msg


def phrase(error: dict[str, Any]) -> str:
    """What is wrong with one value, in the user's words, from one pydantic error
    (``must be >= 0, got -1``): for messages that name their option themselves."""
    plugin = _FROM_PLUGIN.search(str(error["msg"]))
    if plugin is not None:  # the plugin's origin said once, after the user's words
        error = {**error, "msg": str(error["msg"])[: plugin.start()]}
        return f"{_phrase(error, error.get('input'))} ({plugin.group(1)})"
    return _phrase(error, error.get("input"))


def _phrase(error: dict[str, Any], value: Any) -> str:
    """What is wrong, in the user's words, from one pydantic error."""
    kind, ctx = error["type"], error.get("ctx") or {}
    got = f", got {show(value)}"
    if kind not in _pydantic_kinds():
        return _strip_value_error(str(error["msg"]))
    if kind in _BOUNDS:
        return f"must be {_BOUNDS[kind]} {_bound(ctx, str(error['msg']))}{got}"
    if kind == "finite_number":
        return f"must be a finite number{got}"
    if kind in _SHAPES:
        return f"must be {_SHAPES[kind]}{got}"
    if kind in ("literal_error", "enum"):
        return f"must be {ctx.get('expected') or _expected(str(error['msg']))}{got}"
    if kind in ("too_short", "too_long"):
        which = "at least" if kind == "too_short" else "at most"
        limit = ctx.get("min_length" if kind == "too_short" else "max_length")
        items = "item" if limit == 1 else "items"
        return f"must have {which} {limit} {items}{got}"
    if kind in ("string_too_short", "string_too_long"):
        which = "at least" if kind == "string_too_short" else "at most"
        limit = ctx.get("min_length" if kind == "string_too_short" else "max_length")
        return f"must have {which} {limit} characters{got}"
    if kind in _MULTIPLE:
        return f"must be {_MULTIPLE[kind].format(**ctx)}{got}"
    if kind == "union_tag_invalid":
        tags = ctx.get("expected_tags", "")
        return f"unknown {ctx.get('discriminator', 'name')} {show(ctx.get('tag'))}; known: {tags}"
    if kind == "union_tag_not_found":
        return f"needs the key {ctx.get('discriminator', 'name')}"
    msg = _strip_value_error(str(error["msg"]))
    if kind in ("value_error", "assertion_error"):
        return msg
    return (msg[:1].lower() + msg[1:]).removeprefix("input ") + got


def _expected(msg: str) -> str:
    """The allowed values of a choice error re-raised without its context, from its message."""
    return msg.removeprefix("Input should be ").strip() or "one of the allowed values"


def _bound(ctx: dict[str, Any], msg: str) -> str:
    """The limit of a bound error, from its context or (re-raised without one) its message."""
    if ctx:
        bound = next(iter(ctx.values()))
    else:
        found = _BOUND_IN_MESSAGE.search(msg)
        if found is None:
            return "the limit"
        bound = float(found.group(1))
    if isinstance(bound, float) and bound.is_integer():
        bound = int(bound)
    return show(bound)


class Problem:
    """One located problem: its key path in the config, its pydantic kind, what is wrong.

    Args:
        path: The user's key path (keys and list indices).
        kind: The error's kind (``extra_forbidden``, ``missing``, a validator's own).
        text: What is wrong, in the user's words.
        shape: The shape expected, for a shape mismatch (merged across union branches).
    """

    def __init__(self, path: list[int | str], kind: str, text: str, shape: str | None):
        self.path, self.kind, self.text, self.shape = path, kind, text, shape


def _problem(
    error: dict[str, Any], data: Any, model: type[BaseModel] | None, use_data: bool
) -> Problem:
    kind, loc = error["type"], tuple(error["loc"])
    plugin = _FROM_PLUGIN.search(str(error["msg"]))
    origin = ""
    if plugin is not None:  # said once, after the user's words
        origin = f" ({plugin.group(1)})"
        error = {**error, "msg": str(error["msg"])[: plugin.start()]}
    if kind not in _pydantic_kinds() and all(not _jargon(item) for item in loc):
        # A validator's own error is located at the config's keys, some perhaps absent
        # from the data (a default team's start): keep its location as it is.
        path, found = list(loc), kind != "missing"
    elif use_data:
        path, _, found = _walk(loc, data, kind)
    else:
        path, found = [item for item in loc if not _jargon(item)], kind != "missing"
    value = error.get("input")
    if kind == "extra_forbidden":
        known = known_keys(model, path[:-1]) if model is not None else []
        text = _unknown_key(path[-1] if path else "?", known)
        if not known and str(error["msg"]).startswith("unknown key"):
            text = str(error["msg"])  # a component's options: the registry knows its keys
        return Problem(path, kind, text.replace("unknown key", f"unknown key{origin}", 1), None)
    if kind == "missing" and not found:
        if path and isinstance(path[-1], int) and isinstance(value, (list, tuple)):
            items = f"{len(value)} item{'' if len(value) == 1 else 's'}"
            return Problem(path, kind, f"missing: the list has {items}, got {show(value)}", None)
        return Problem(path, kind, f"required, but missing{origin}", None)
    return Problem(path, kind, _phrase(error, value) + origin, _SHAPES.get(kind))


def _merge(problems: list[Problem]) -> list[Problem]:
    """One message per key path: union branches that failed alike become one.

    A shape mismatch (``must be a list``) is dropped where the value matched
    another branch's shape and failed deeper in it, or failed a constraint
    at the same path; the shapes of branches that all mismatched are joined
    (``must be a number or a list``).
    """
    deeper = {tuple(p.path[:i]) for p in problems for i in range(len(p.path))}
    merged: dict[tuple[int | str, ...], list[Problem]] = {}
    for problem in problems:
        merged.setdefault(tuple(problem.path), []).append(problem)
    out = []
    for key, group in merged.items():
        constraints = [p for p in group if p.shape is None]
        if constraints or key in deeper:
            seen: set[str] = set()
            for p in constraints:
                if p.text not in seen:
                    seen.add(p.text)
                    out.append(p)
            continue
        shapes = list(dict.fromkeys(p.shape for p in group if p.shape))
        first = group[0]
        got = first.text[first.text.rfind(", got ") :]
        out.append(Problem(first.path, first.kind, f"must be {' or '.join(shapes)}{got}", None))
    # Unknown keys first: a misspelt key often explains a missing one.
    return sorted(out, key=lambda p: p.kind != "extra_forbidden")


def from_validation_error(
    err: ValidationError,
    prefix: str = "",
    data: Any = None,
    model: type[BaseModel] | None = None,
) -> ConfigError:
    """Every problem of a pydantic error, one line each: ``key.path: what is wrong``.

    Args:
        err: The validation error.
        prefix: Key path of the validated value inside the config, if not the root.
        data: The validated input; with it, locations are read exactly (without
            it, pydantic's inner names are recognised by their form).
        model: The model validated, to suggest known keys for unknown ones.
    """
    return config_error(problems(err, data, model), prefix)


def problems(
    err: ValidationError, data: Any = None, model: type[BaseModel] | None = None
) -> list[Problem]:
    """Every problem of a pydantic error, located at the user's key path (see
    :func:`from_validation_error`), unknown keys first."""
    use_data = data is not None
    return _merge([_problem(dict(e), data, model, use_data) for e in err.errors()])


def config_error(found: Sequence[Problem], prefix: str = "") -> ConfigError:
    """The :class:`ConfigError` of located problems: ``key.path: what is wrong``, one line
    each (at most :data:`MAX_MESSAGES`)."""
    messages = []
    for problem in found[:MAX_MESSAGES]:
        where = dotted(problem.path, prefix)
        messages.append(f"{where}: {problem.text}" if where else problem.text)
    if len(found) > MAX_MESSAGES:
        messages.append(f"... and {len(found) - MAX_MESSAGES} more problems")
    return ConfigError(*messages)
