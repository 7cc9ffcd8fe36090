"""Reading a study from YAML, with command-line ``--set key.path=value`` overrides.

The text is read strictly as YAML 1.2 (its core schema), not PyYAML's YAML 1.1:
``1e-6`` is a float, ``true``/``false`` are the only booleans, and ``yes``,
``on``, ``1:30`` or ``2024-01-01`` stay plain strings. A config is plain data,
so anything that is not a mapping, list, number, string, boolean or null is
refused as it is read, each with its line and column: duplicate keys,
explicit tags (``!!set``, ``!!python/...``), aliases that expand beyond
:data:`MAX_NODES` values or into themselves, nesting deeper than
:data:`MAX_DEPTH`, text that is not UTF-8 or holds control characters, and
files over :data:`MAX_BYTES`.

The text is parsed once, into its events, and the data built from them in
the same pass; libyaml's parser makes the events where PyYAML has it (several
times faster than the pure-Python one on a large config:
``benchmarks/bench_loading.py``), and a text it refuses is parsed again by
the pure-Python parser, whose messages say what it found where. The two
parsers give the same events for every text both read; libyaml also reads a
few that the pure one refuses as syntax and YAML 1.2 allows (a tab between
tokens, a ``?`` inside a plain scalar of a flow collection).
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError
from yaml.composer import ComposerError
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.scanner import Scanner

from adaptsamp.literals import FLOAT, INT
from adaptsamp.study.config import REPAIRED, StudyConfig
from adaptsamp.study.errors import ConfigError, Problem, config_error, problems

#: The largest config file read (a study config is a page of text).
MAX_BYTES = 1 << 20
#: The deepest nesting of mappings and lists.
MAX_DEPTH = 64
#: The most values (scalars, mappings, lists) a document may hold once aliases are expanded.
MAX_NODES = 100_000

# YAML 1.2 core schema (https://yaml.org/spec/1.2.2/#1032-tag-resolution).
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
# Numbers: the rule the command line shares (adaptsamp.literals).
_INT, _FLOAT = INT, FLOAT
# What YAML calls printable: anything else (NUL, escape, DEL, C1 controls, ...) is refused.
_NOT_PRINTABLE = re.compile(
    "[^\x09\x0a\x0d\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]"
)
_TAG = "tag:yaml.org,2002:"

try:  # libyaml's parser, when PyYAML was built with it
    from yaml.cyaml import CParser as _CParser
except ImportError:  # pragma: no cover - PyYAML without libyaml
    _CParser = None


class _Marked(Exception):
    """A problem at a place in the text (0-based line and column)."""

    def __init__(self, problem: str, mark: yaml.Mark | None) -> None:
        super().__init__(problem)
        self.problem, self.mark = problem, mark


class _PureParser(Reader, Scanner, Parser):
    """PyYAML's pure-Python parser: the events of a text, and the messages of its errors."""

    def __init__(self, text: str) -> None:
        Reader.__init__(self, text)
        Scanner.__init__(self)
        Parser.__init__(self)


def _plain(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return "null" if value is None else repr(value)


def _construct_int(text: str, mark: yaml.Mark) -> int:
    try:
        if text.startswith("0o"):
            return int(text[2:], 8)
        if text.startswith("0x"):
            return int(text[2:], 16)
        return int(text, 10)
    except ValueError:  # more digits than Python converts
        raise _Marked(f"the number {text[:20]}... is too long", mark) from None


def _construct_float(text: str) -> float:
    text = text.lower()
    if text.endswith(".inf"):
        return float("-inf") if text.startswith("-") else float("inf")
    if text == ".nan":
        return float("nan")
    return float(text)


def _short_tag(tag: str) -> str:
    return "!!" + tag[len(_TAG) :] if tag.startswith(_TAG) else tag


class _Builder:
    """The plain data of a parser's events, built in one pass that refuses, at its place,
    what a config never holds.

    It does what PyYAML's composer and safe constructor do for plain data, with
    the YAML 1.2 core schema's scalars, and counts as it goes: the values with
    every alias expanded (an alias counts its anchor's values, so an alias bomb
    is refused when read, never expanded) and the nesting depth.
    """

    def __init__(self, parser: Any) -> None:
        self.parser = parser
        self.total = 0  # values so far, aliases expanded
        self.depth = 0
        self.anchors: dict[str, tuple[Any, int, yaml.Mark]] = {}  # value, its values, mark
        self.open: dict[str, yaml.Mark] = {}  # anchors of collections not yet closed

    def document(self) -> Any:
        """The single document's data (None for an empty text)."""
        parser = self.parser
        parser.get_event()  # the stream's start
        data, start = None, None
        if not parser.check_event(yaml.StreamEndEvent):
            parser.get_event()  # the document's start
            start = parser.peek_event().start_mark
            data = self.node()
            parser.get_event()  # the document's end
        if not parser.check_event(yaml.StreamEndEvent):
            event = parser.get_event()
            raise ComposerError(
                "expected a single document in the stream",
                start,
                "but found another document",
                event.start_mark,
            )
        parser.get_event()
        return data

    def _count(self, values: int, mark: yaml.Mark) -> None:
        self.total += values
        if self.total > MAX_NODES:
            raise _Marked(
                f"holds more than {MAX_NODES:,} values once its aliases are expanded", mark
            )

    def node(self) -> Any:
        """The value of the next node (its events consumed)."""
        event = self.parser.get_event()
        mark = event.start_mark
        if isinstance(event, yaml.AliasEvent):
            if event.anchor not in self.anchors:
                why = "refers to itself" if event.anchor in self.open else "is not defined"
                raise _Marked(f"alias *{event.anchor} {why}", mark)
            value, values, _ = self.anchors[event.anchor]
            self._count(values, mark)
            return value
        if event.tag is not None:
            raise _Marked(
                f"tag {_short_tag(event.tag)} is not allowed: a study config holds "
                "plain mappings, lists, numbers, strings and true/false",
                mark,
            )
        anchor = event.anchor
        if anchor is not None and (anchor in self.anchors or anchor in self.open):
            first = self.open[anchor] if anchor in self.open else self.anchors[anchor][2]
            raise ComposerError(
                f"found duplicate anchor {anchor!r}; first occurrence",
                first,
                "second occurrence",
                mark,
            )
        start = self.total
        self._count(1, mark)
        if isinstance(event, yaml.ScalarEvent):
            value = self._scalar(event)
        else:
            self.depth += 1
            if self.depth > MAX_DEPTH:
                raise _Marked(f"nested deeper than {MAX_DEPTH} levels", mark)
            if anchor is not None:
                self.open[anchor] = mark
            value = (
                self._sequence() if isinstance(event, yaml.SequenceStartEvent) else self._mapping()
            )
            self.depth -= 1
            self.open.pop(anchor, None)  # type: ignore[arg-type]
        if anchor is not None:
            self.anchors[anchor] = (value, self.total - start, mark)
        return value

    def _sequence(self) -> list[Any]:
        items = []
        while not self.parser.check_event(yaml.SequenceEndEvent):
            items.append(self.node())
        self.parser.get_event()
        return items

    def _mapping(self) -> dict[str, Any]:
        """A dict of the mapping; a key that is not a string, or comes twice, is an error."""
        data: dict[str, Any] = {}
        seen: dict[str, yaml.Mark] = {}
        while not self.parser.check_event(yaml.MappingEndEvent):
            mark = self.parser.peek_event().start_mark
            key = self.node()
            if not isinstance(key, str):
                raise _Marked(f"key {_plain(key)} is not a name; quote it to use it as one", mark)
            if key in seen:
                first = seen[key].line + 1
                raise _Marked(f"duplicate key {key!r} (first at line {first})", mark)
            seen[key] = mark
            data[key] = self.node()
        self.parser.get_event()
        return data

    @staticmethod
    def _scalar(event: yaml.ScalarEvent) -> Any:
        """A plain scalar by the core schema (null, bool, int, float, else a string); a
        quoted one is a string. A string may not hold an (escaped) control character."""
        text = event.value
        if event.implicit[0]:  # plain: resolved as the core schema says
            if _NULL.match(text):
                return None
            if _BOOL.match(text):
                return text.lower() == "true"
            if _INT.match(text):
                return _construct_int(text, event.start_mark)
            if _FLOAT.match(text):
                return _construct_float(text)
        bad = _NOT_PRINTABLE.search(text)
        if bad is not None:
            raise _Marked(
                f"control character U+{ord(bad.group()):04X} is not allowed", event.start_mark
            )
        return text


def _build(parser: Any) -> Any:
    try:
        return _Builder(parser).document()
    finally:
        parser.dispose()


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
    """The plain data in ``text``; raises ``_Marked`` or a PyYAML error.

    libyaml's parser reads the text when it is installed; a text it refuses is
    read again by the pure-Python one, whose messages (what it found, and where)
    are the loader's. Both give the same events for a text both read.
    """
    _check_characters(text)
    if _CParser is not None:
        try:
            return _build(_CParser(text))
        except ComposerError:  # the builder's own: the same from either parser
            raise
        except yaml.YAMLError:
            pass
    return _build(_PureParser(text))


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


class NotRegularFileError(OSError):
    """A path that is a directory, a device or a FIFO where a file is read."""


class FileTooLargeError(OSError):
    """A file larger than its reader takes."""


def read_regular_file(path: Path, max_bytes: int) -> bytes:
    """The bytes of ``path``, a regular file (through links) of at most ``max_bytes``.

    Opened without waiting, so a FIFO is refused rather than waited on, and never read
    past ``max_bytes`` (a link to ``/dev/zero`` is refused before a byte is read).

    Raises:
        NotRegularFileError: ``path`` is a directory, a device or a FIFO.
        FileTooLargeError: It holds more than ``max_bytes``.
        OSError: It cannot be opened or read (``FileNotFoundError`` among them).
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise NotRegularFileError(f"{path}: not a regular file")
        with os.fdopen(os.dup(fd), "rb") as fh:
            data = fh.read(max_bytes + 1)
    finally:
        os.close(fd)
    if len(data) > max_bytes:
        raise FileTooLargeError(f"{path}: larger than {max_bytes} bytes")
    return data


def _read_text(path: Path) -> str:
    """The text of config file ``path``: a regular file (through links) of at most
    :data:`MAX_BYTES`, opened without waiting (a FIFO is refused, not waited on)."""
    try:
        data = read_regular_file(path, MAX_BYTES)
    except NotRegularFileError:
        raise ConfigError(
            f"{path}: not a regular file (a directory, a device or a FIFO); a study "
            "config is a YAML file"
        ) from None
    except FileTooLargeError:
        raise ConfigError(
            f"{path}: larger than {MAX_BYTES // 1024} KiB; a study config is a page of text"
        ) from None
    except OSError as err:
        raise ConfigError(f"{path}: cannot read ({err.strerror or err})") from None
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


#: The most validation passes one config gets to find every problem of its stages.
MAX_PASSES = 8


def parse_study(data: dict[str, Any]) -> StudyConfig:
    """Validate a mapping as a :class:`StudyConfig`; every error names its key.

    A config is checked in stages: each key and value, then what holds between
    them (a source in the workspace, a team's options routed to its models, the
    components built on trial). A later stage runs only on values that passed
    the earlier ones, so a broken config is validated again without the keys
    and values already found wrong (their defaults in their place, and the
    checks that read them skipped), until no stage finds more: every problem
    of the file is reported in one pass.

    Raises:
        ConfigError: One line per problem, each naming its key path.
    """
    try:
        return StudyConfig.model_validate(data)
    except ValidationError as err:
        raise _every_problem(data, err) from None


def _every_problem(data: dict[str, Any], err: ValidationError) -> ConfigError:
    """Every problem of ``data`` over the stages of its validation (see :func:`parse_study`)."""
    current = _deepcopy(data)
    kept: dict[tuple[Any, ...], list[int]] = {}  # a list's path -> the items left of it
    left_out: set[tuple[Any, ...]] = set()  # paths removed (original indices)
    values: set[tuple[Any, ...]] = set()  # of them, those that held a value (not a typo)
    found: list[Problem] = []
    said: set[tuple[tuple[Any, ...], str]] = set()
    for _ in range(MAX_PASSES):
        removals = []
        for problem in problems(err, current, StudyConfig):
            path = _original(problem.path, kept)
            if any(path[: len(p)] == p for p in left_out) or any(
                p[:-1] == path and isinstance(p[-1], int) for p in left_out
            ):
                # A default in place of what was left out, or a list short of an item
                # left out: not the user's problem.
                continue
            if (path, problem.text) not in said:
                said.add((path, problem.text))
                found.append(Problem(list(path), problem.kind, problem.text, problem.shape))
            removals.append((problem.path, problem.kind))
        removed = False
        # The deepest paths and highest indices first, so that the others stay where they are.
        for at, kind in sorted(removals, key=lambda r: [str(k) for k in r[0]], reverse=True):
            gone = _remove(current, at, kept)
            if gone is not None:
                removed = True
                left_out.add(gone)
                if kind != "extra_forbidden":
                    values.add(gone)
        if not removed:
            break
        try:
            StudyConfig.model_validate(current, context={REPAIRED: frozenset(values)})
        except ValidationError as again:
            err = again
            continue
        break
    # Unknown keys first: a misspelt key often explains a missing one.
    return config_error(sorted(found, key=lambda p: p.kind != "extra_forbidden"))


def _original(path: list[int | str], kept: dict[tuple[Any, ...], list[int]]) -> tuple[Any, ...]:
    """A path into the data with items removed, as a path into the data as given."""
    out: list[Any] = []
    for item in path:
        items = kept.get(tuple(out))
        if isinstance(item, int) and items:
            # An index past the items left (a list found short) counts on from the last.
            item = items[item] if item < len(items) else items[-1] + 1 + item - len(items)
        out.append(item)
    return tuple(out)


def _remove(
    data: dict[str, Any], path: list[int | str], kept: dict[tuple[Any, ...], list[int]]
) -> tuple[Any, ...] | None:
    """Remove the value at ``path`` (or, where there is none, the list item that lacks it;
    a component's whole mapping for its ``name``; a list's last item with the list);
    the original path removed, or None if nothing could be."""
    nodes: list[Any] = [data]
    for item in path:
        node = nodes[-1]
        if (
            isinstance(node, dict)
            and item in node
            or isinstance(node, list)
            and isinstance(item, int)
            and 0 <= item < len(node)
        ):
            nodes.append(node[item])  # type: ignore[index]  # checked: a key or an index
        else:
            break
    depth = len(nodes) - 1  # how much of the path exists
    if depth < len(path) and not (depth > 0 and isinstance(path[depth - 1], int)):
        return None  # missing, and not an item of a list: nothing to leave out
    if depth > 1 and path[depth - 1] == "name" and isinstance(nodes[depth - 1], dict):
        depth -= 1  # a bad name: the component goes
    while depth > 1 and isinstance(nodes[depth - 1], list) and len(nodes[depth - 1]) == 1:
        depth -= 1  # a list's only item: the list goes
    if depth == 0:
        return None
    parent, item = nodes[depth - 1], path[depth - 1]
    gone = _original(list(path[:depth]), kept)
    if isinstance(parent, list):
        assert isinstance(item, int)
        items = kept.setdefault(gone[:-1], list(range(len(parent))))
        del items[item]
    del parent[item]
    return gone


def load_study(path: str | Path, overrides: list[str] | None = None) -> StudyConfig:
    """Read, override and validate a study config file."""
    return parse_study(apply_overrides(read_yaml(path), overrides or []))
