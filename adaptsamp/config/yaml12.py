"""YAML 1.2 text to plain data: the reader of every config and ``--set`` value.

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

import re
from typing import Any

import yaml
from yaml.composer import ComposerError
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.scanner import Scanner

from adaptsamp.config.errors import ConfigError
from adaptsamp.config.literals import FLOAT, INT

#: The deepest nesting of mappings and lists.
MAX_DEPTH = 64
#: The most values (scalars, mappings, lists) a document may hold once aliases are expanded.
MAX_NODES = 100_000

# YAML 1.2 core schema (https://yaml.org/spec/1.2.2/#1032-tag-resolution).
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
# Numbers: the rule the command line shares (adaptsamp.config.literals).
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


class YAMLTextError(ValueError):
    """Text that is not YAML 1.2 plain data; the message says where and what, in one line."""


def load_text(text: str) -> Any:
    """The plain data in YAML text, or :class:`YAMLTextError` with :func:`parse_yaml`'s line."""
    try:
        return _load(text)
    except (_Marked, yaml.YAMLError) as err:
        raise YAMLTextError(_problem(err)) from None


def printable(text: str) -> bool:
    """Whether ``text`` holds only characters YAML calls printable."""
    return _NOT_PRINTABLE.search(text) is None
