"""Reading a study from YAML, with command-line ``--set key.path=value`` overrides.

The text is read strictly as YAML 1.2 (its core schema), not PyYAML's YAML 1.1:
``1e-6`` is a float, ``true``/``false`` are the only booleans, and ``yes``,
``on``, ``1:30`` or ``2024-01-01`` stay plain strings. A config is plain data,
so anything that is not a mapping, list, number, string, boolean or null is
refused before it is built, each with its line and column: duplicate keys,
explicit tags (``!!set``, ``!!python/...``), aliases that expand beyond
:data:`MAX_NODES` values or into themselves, nesting deeper than
:data:`MAX_DEPTH`, text that is not UTF-8 or holds control characters, and
files over :data:`MAX_BYTES`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from adaptsamp.study.config import StudyConfig
from adaptsamp.study.errors import ConfigError, from_validation_error

#: The largest config file read (a study config is a page of text).
MAX_BYTES = 1 << 20
#: The deepest nesting of mappings and lists.
MAX_DEPTH = 64
#: The most values (scalars, mappings, lists) a document may hold once aliases are expanded.
MAX_NODES = 100_000

# YAML 1.2 core schema (https://yaml.org/spec/1.2.2/#1032-tag-resolution).
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
# What YAML calls printable: anything else (NUL, escape, DEL, C1 controls, ...) is refused.
_NOT_PRINTABLE = re.compile(
    "[^\x09\x0a\x0d\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]"
)
_TAG = "tag:yaml.org,2002:"


class _Marked(Exception):
    """A problem at a place in the text (0-based line and column)."""

    def __init__(self, problem: str, mark: yaml.Mark | None) -> None:
        super().__init__(problem)
        self.problem, self.mark = problem, mark


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with the YAML 1.2 core schema and no duplicate keys."""

    yaml_implicit_resolvers: dict[str, list[tuple[str, re.Pattern[str]]]] = {}
    yaml_constructors = dict(yaml.SafeLoader.yaml_constructors)

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        """A dict of the mapping; a key that is not a string, or comes twice, is an error."""
        seen: dict[str, yaml.Node] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, str):
                raise _Marked(
                    f"key {_plain(key)} is not a name; quote it to use it as one",
                    key_node.start_mark,
                )
            if key in seen:
                first = seen[key].start_mark.line + 1
                raise _Marked(f"duplicate key {key!r} (first at line {first})", key_node.start_mark)
            seen[key] = key_node
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_str(self, node: yaml.ScalarNode) -> str:
        """A string; an escaped control character (``"\\0"``, ``"\\e"``) is an error."""
        value = super().construct_yaml_str(node)
        bad = _NOT_PRINTABLE.search(value)
        if bad is not None:
            raise _Marked(
                f"control character U+{ord(bad.group()):04X} is not allowed", node.start_mark
            )
        return value


_Loader.add_constructor(_TAG + "str", _Loader.construct_yaml_str)


def _resolver(tag: str, pattern: re.Pattern[str], first: str) -> None:
    _Loader.add_implicit_resolver(_TAG + tag, pattern, list(first))


_resolver("null", _NULL, "~nN")
_Loader.add_implicit_resolver(_TAG + "null", _NULL, [""])
_resolver("bool", _BOOL, "tTfF")
_resolver("int", _INT, "-+0123456789")
_resolver("float", _FLOAT, "-+0123456789.")


def _construct_bool(loader: _Loader, node: yaml.ScalarNode) -> bool:
    return node.value.lower() == "true"


def _construct_int(loader: _Loader, node: yaml.ScalarNode) -> int:
    text = node.value
    try:
        if text.startswith("0o"):
            return int(text[2:], 8)
        if text.startswith("0x"):
            return int(text[2:], 16)
        return int(text, 10)
    except ValueError:  # more digits than Python converts
        raise _Marked(f"the number {text[:20]}... is too long", node.start_mark) from None


def _construct_float(loader: _Loader, node: yaml.ScalarNode) -> float:
    text = node.value.lower()
    if text.endswith(".inf"):
        return float("-inf") if text.startswith("-") else float("inf")
    if text == ".nan":
        return float("nan")
    return float(text)


_Loader.add_constructor(_TAG + "bool", _construct_bool)
_Loader.add_constructor(_TAG + "int", _construct_int)
_Loader.add_constructor(_TAG + "float", _construct_float)


def _plain(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return "null" if value is None else repr(value)


def _check_events(text: str) -> None:
    """Refuse, before anything is built, what plain config data never holds.

    One pass over the parser's events: tags, nesting depth, and the number of
    values with every alias expanded (an alias to a node still open is a
    recursion), so an alias bomb is refused after reading it, not expanding it.
    """
    loader = _Loader(text)
    total, depth = 0, 0
    start: dict[str, int] = {}  # anchor -> total when its node began
    size: dict[str, int] = {}  # anchor -> values in its node, aliases expanded
    open_anchors: list[str | None] = []
    try:
        while loader.check_event():
            event = loader.get_event()
            mark = event.start_mark
            if isinstance(event, yaml.AliasEvent):
                if event.anchor not in size:
                    why = "refers to itself" if event.anchor in start else "is not defined"
                    raise _Marked(f"alias *{event.anchor} {why}", mark)
                total += size[event.anchor]
            elif isinstance(event, (yaml.ScalarEvent, yaml.CollectionStartEvent)):
                if event.tag is not None:
                    raise _Marked(
                        f"tag {_short_tag(event.tag)} is not allowed: a study config holds "
                        "plain mappings, lists, numbers, strings and true/false",
                        mark,
                    )
                total += 1
                anchor = event.anchor
                if anchor is not None:
                    start[anchor] = total - 1
                if isinstance(event, yaml.ScalarEvent):
                    if anchor is not None:
                        size[anchor] = 1
                else:
                    depth += 1
                    if depth > MAX_DEPTH:
                        raise _Marked(f"nested deeper than {MAX_DEPTH} levels", mark)
                    open_anchors.append(anchor)
            elif isinstance(event, yaml.CollectionEndEvent):
                depth -= 1
                anchor = open_anchors.pop()
                if anchor is not None:
                    size[anchor] = total - start[anchor]
            if total > MAX_NODES:
                raise _Marked(
                    f"holds more than {MAX_NODES:,} values once its aliases are expanded", mark
                )
    finally:
        loader.dispose()


def _short_tag(tag: str) -> str:
    return "!!" + tag[len(_TAG) :] if tag.startswith(_TAG) else tag


def _check_characters(text: str) -> None:
    bad = _NOT_PRINTABLE.search(text)
    if bad is not None:
        line = text.count("\n", 0, bad.start())
        column = bad.start() - (text.rfind("\n", 0, bad.start()) + 1)
        code = f"U+{ord(bad.group()):04X}"
        raise _Marked(
            f"control character {code} is not allowed",
            yaml.Mark("", bad.start(), line, column, None, None),
        )


def _where(mark: yaml.Mark | None) -> str:
    return f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""


def _load(text: str) -> Any:
    """The plain data in ``text``; raises ``_Marked`` or a PyYAML error."""
    _check_characters(text)
    _check_events(text)
    loader = _Loader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def _problem(err: Exception) -> str:
    """One line: where in the text (if known) and what is wrong."""
    if isinstance(err, _Marked):
        return f"{_where(err.mark)}{err.problem}"
    if isinstance(err, yaml.MarkedYAMLError):
        mark = err.problem_mark or err.context_mark
        said = [str(p) for p in (err.context, err.problem) if p] or ["invalid YAML"]
        return f"YAML syntax error at {_where(mark)}{' '.join(', '.join(said).split())}"
    return f"YAML syntax error: {' '.join(str(err).split())}"


def parse_yaml(text: str, source: str) -> Any:
    """The plain data in YAML text (any top-level value), read strictly as YAML 1.2.

    Args:
        text: The YAML text.
        source: What the text is, for messages (a path, ``--set 'key=value'``).

    Raises:
        ConfigError: ``SOURCE: line L, column C: problem``, one line.
    """
    try:
        return _load(text)
    except (_Marked, yaml.YAMLError) as err:
        raise ConfigError(f"{source}: {_problem(err)}") from None


def _read_text(path: Path) -> str:
    try:
        with path.open("rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as err:
        raise ConfigError(f"{path}: cannot read ({err.strerror or err})") from None
    if len(data) > MAX_BYTES:
        raise ConfigError(
            f"{path}: larger than {MAX_BYTES // 1024} KiB; a study config is a page of text"
        )
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start)
        column = err.start - (data.rfind(b"\n", 0, err.start) + 1)
        raise ConfigError(
            f"{path}: line {line + 1}, column {column + 1}: not UTF-8 text "
            f"(byte 0x{data[err.start]:02x})"
        ) from None


def read_yaml(path: str | Path) -> dict[str, Any]:
    """The mapping in a YAML file; any problem with the file is a one-line ConfigError."""
    path = Path(path)
    data = parse_yaml(_read_text(path), str(path))
    if not isinstance(data, dict):
        kind = "an empty file" if data is None else f"a {_kind(data)}"
        raise ConfigError(f"{path}: a study config must be a mapping of keys, not {kind}")
    return data


def _kind(value: Any) -> str:
    if isinstance(value, list):
        return "list"
    if isinstance(value, str):
        return "string"
    return "single value"


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Set ``key.path=value`` overrides (values read as a file's YAML) into a copy of ``data``."""
    out = _deepcopy(data)
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set {item!r}: expected key.path=value")
        parts = key.split(".")
        if not all(parts) or _NOT_PRINTABLE.search(key):
            raise ConfigError(f"--set {item!r}: {key!r} is not a key path such as sweep.trials")
        try:
            value = _load(raw)
        except (_Marked, yaml.YAMLError) as err:
            problem = _problem(err).removeprefix("YAML syntax error at ")
            raise ConfigError(f"--set {item!r}: the value is not valid YAML ({problem})") from None
        node = out
        for part in parts[:-1]:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ConfigError(f"--set {key}: {part!r} is not a mapping")
            node = child
        node[parts[-1]] = value
    return out


def _deepcopy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _deepcopy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_deepcopy(v) for v in data]
    return data


def parse_study(data: dict[str, Any]) -> StudyConfig:
    """Validate a mapping as a :class:`StudyConfig`; every error names its key."""
    try:
        return StudyConfig.model_validate(data)
    except ValidationError as err:
        raise from_validation_error(err, data=data, model=StudyConfig) from None


def load_study(path: str | Path, overrides: list[str] | None = None) -> StudyConfig:
    """Read, override and validate a study config file."""
    return parse_study(apply_overrides(read_yaml(path), overrides or []))
