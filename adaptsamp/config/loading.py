"""Reading a study from a YAML file, with command-line ``--set key.path=value`` overrides.

The text is read by :func:`adaptsamp.config.yaml12.parse_yaml` (strictly YAML 1.2, plain
data only); files over :data:`MAX_BYTES` and anything but a regular file are refused.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from adaptsamp.config.errors import ConfigError, Problem, config_error, problems
from adaptsamp.config.schema import REPAIRED, StudyConfig
from adaptsamp.config.yaml12 import YAMLTextError, load_text, parse_yaml, printable

#: The largest config file read (a study config is a page of text).
MAX_BYTES = 1 << 20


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
        if not all(parts) or not printable(key):
            raise ConfigError(f"--set {item!r}: {key!r} is not a key path such as sweep.trials")
        try:
            value = load_text(raw)
        except YAMLTextError as err:
            problem = str(err).removeprefix("YAML syntax error at ")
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
