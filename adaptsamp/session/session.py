"""A robot's planning session from a study config, kept in a state file between calls.

:class:`Session` is the engine's ask/tell :class:`~adaptsamp.engine.TeamSession`
built from the same YAML as a study (workspace, candidates, model, team,
opening, partition, variant, acquisition options; the field is left out, as the
world supplies the measurements), that saves and loads its whole state.

A session names one scenario and one variant of the config: those given, or
the sweep's only ones (``sweep: {scenarios: [RW], variants: [MaxVar]}``). A
variant is named by its title in the sweep (its label, or its name) or by any
variant name (``UCB``). The seed is the config's ``seed`` unless given.

The state file is JSON: the config as read, the scenario, the variant, the
seed, and every call that changed the session (:attr:`Session.events`), with a
summary of the state they led to and a SHA-256 of the whole. Loading rebuilds
the session from the config and makes the same calls again, which restores
everything bit for bit (the map's data and fitted hyperparameters, its
optimiser's warm start, the variant's own state, the openings' progress and
random streams, the robots' positions and pending targets) whatever the map
backend; the summary is then checked against the one saved, so a file that
this code would not replay to the same state is refused rather than trusted.
So that a call need not replay the whole mission, a save also writes a
snapshot of those objects beside the file (:mod:`adaptsamp.session.resume`),
which a load takes instead of the replay when it is sealed to this very state
by this user.

A state file is read only if it is a regular file of at most
:data:`MAX_STATE_BYTES`, nested at most :data:`MAX_DEPTH` deep, and each of its
calls is checked before it is made: anything else is refused with one line
naming the file.
:func:`editing` holds a lock on the file while a process loads, changes and
writes it (atomically), so concurrent calls never lose a measurement.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
import time as clock
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from torch import Tensor

from adaptsamp.config.errors import ConfigError, OutputError
from adaptsamp.config.loading import (
    FileTooLargeError,
    NotRegularFileError,
    apply_overrides,
    parse_study,
    read_regular_file,
    read_yaml,
)
from adaptsamp.config.schema import StudyConfig
from adaptsamp.config.yaml12 import MAX_DEPTH as MAX_CONFIG_DEPTH
from adaptsamp.engine import SessionError
from adaptsamp.engine.team_session import TeamSession, event_problem
from adaptsamp.engine.threads import OneThread
from adaptsamp.fields import FIELDS
from adaptsamp.models import MapPrediction
from adaptsamp.registry import Component
from adaptsamp.runs import ALGORITHM_VERSION, RunSpec, assemble, resolve
from adaptsamp.session import resume
from adaptsamp.study.storage import write_text_atomic

try:
    import fcntl
except ImportError:  # Windows: no lock (one process per state file)
    fcntl = None  # type: ignore[assignment]

#: What the first key of a state file says it is.
FORMAT = "adaptsamp-session"
#: The layout of the state file; a file of another version is refused, not guessed at.
FORMAT_VERSION = 1
#: How long a call waits for another process's hold on a state file.
LOCK_TIMEOUT_S = 60.0
#: The largest state file read (a mission of about 500,000 calls).
MAX_STATE_BYTES = 64 << 20
#: The deepest nesting of a state file's lists and mappings (a config's, and the state's own).
MAX_DEPTH = MAX_CONFIG_DEPTH + 8
# Opening a state file never follows into a FIFO's wait.
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)


class SessionStateError(ConfigError):
    """A state file that cannot be used (missing, empty, corrupt, foreign, another
    version); ``str(err)`` is one line naming the file. The file is left as it was."""


@dataclass(frozen=True)
class Recipe:
    """How a session was made: what :meth:`Session.from_config` was given, as plain data.

    Args:
        config: The study config's mapping, as read (overrides applied).
        scenario: The scenario asked for, or None (the sweep's only one).
        variant: The variant asked for, or None (the sweep's only one).
        seed: The seed asked for, or None (the config's).
    """

    config: dict[str, Any]
    scenario: str | None = None
    variant: str | None = None
    seed: int | None = None


class Session(TeamSession):
    """An ask/tell session built from a study config, saved to and loaded from a file.

    Build one with :meth:`from_config` or :meth:`load`; then ``ask(robot)``,
    ``tell(robot, x, y, value, time=None)`` and ``map()`` as the engine's
    :class:`~adaptsamp.engine.TeamSession`, and :meth:`save`.

    Example:
        >>> session = Session.from_config("configs/quick.yaml", scenario="RW", variant="MaxVar")
        >>> x, y = session.ask(robot=0).tolist()
        >>> session.tell(robot=0, x=x, y=y, value=-52.3)
        >>> session.save("robot.session")
    """

    recipe: Recipe
    #: Whether :meth:`load` took the state's snapshot (else it replayed every call).
    resumed: bool = False
    _one_thread: OneThread
    config: StudyConfig
    scenario_name: str
    variant_title: str
    unit: str

    @classmethod
    def from_config(
        cls,
        config: str | Path | Mapping[str, Any],
        scenario: str | None = None,
        variant: str | None = None,
        seed: int | None = None,
        overrides: list[str] | None = None,
    ) -> Session:
        """A fresh session of ``scenario`` and ``variant`` of a study config.

        Args:
            config: A study config file, or its mapping.
            scenario: A scenario name (HT, RW, FVP, DVP, ...); default: the sweep's only one.
            variant: A variant's title in the sweep, or any variant name; default:
                the sweep's only one.
            seed: Seeds the robots' random streams; default: the config's ``seed``.
            overrides: ``key.path=value`` changes, as ``--set`` gives them.

        Raises:
            ConfigError: One line per problem, naming its key (or the argument).
        """
        data = read_yaml(config) if isinstance(config, str | Path) else dict(config)
        data = apply_overrides(data, overrides or [])
        return cls._build(Recipe(data, scenario, variant, seed))

    def __init__(self, spec: RunSpec, recipe: Recipe, config: StudyConfig) -> None:
        """The session of the resolved run ``spec``; build one with :meth:`from_config`.

        Args:
            spec: The run, resolved from ``config`` (:func:`adaptsamp.runs.resolve`).
            recipe: What :meth:`from_config` was given, kept in the state file.
            config: The study config ``spec`` was resolved from.

        Raises:
            ConfigError: If a component rejects its options (the message names it).
        """
        parts = assemble(spec, simulated=False, variant_key="variant {title}")
        super().__init__(
            parts.workspace,
            parts.scenario,
            parts.variant,
            parts.map_factory,
            parts.settings,
            spec.seed,
        )
        self.recipe, self.config = recipe, config
        self.scenario_name, self.variant_title = spec.scenario, spec.variant.title
        self.unit = _unit(spec.field)
        self._one_thread = OneThread()

    @classmethod
    def _build(cls, recipe: Recipe) -> Session:
        study = parse_study(recipe.config)
        seed = study.seed if recipe.seed is None else recipe.seed
        spec = resolve(study, recipe.scenario, recipe.variant, seed=seed, simulated=False)
        return cls(spec, recipe, study)

    # On one thread, as a study's runs: the same bits whatever the machine's cores.
    def ask(self, robot: int = 0, time: float | None = None) -> Tensor | None:
        """As :meth:`adaptsamp.engine.TeamSession.ask`, on one thread."""
        with self._one_thread():
            return super().ask(robot, time)

    def tell(self, robot: int, x: float, y: float, value: float, time: float | None = None) -> bool:
        """As :meth:`adaptsamp.engine.TeamSession.tell`, on one thread."""
        with self._one_thread():
            return super().tell(robot, x, y, value, time)

    def tell_invalid(self, robot: int, x: float, y: float, time: float | None = None) -> None:
        """As :meth:`adaptsamp.engine.TeamSession.tell_invalid`, on one thread."""
        with self._one_thread():
            super().tell_invalid(robot, x, y, time)

    def prediction(self) -> MapPrediction:
        """As :meth:`adaptsamp.engine.TeamSession.prediction`, on one thread."""
        with self._one_thread():
            return super().prediction()

    def apply(self, events: Iterable[Sequence[Any]]) -> None:
        """As :meth:`adaptsamp.engine.TeamSession.apply`, on one thread."""
        with self._one_thread():
            super().apply(events)

    # The state file ------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        """The whole state as the state file holds it (plain JSON data)."""
        body = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "written_by": _written_by(),
            "recipe": {
                "config": self.recipe.config,
                "scenario": self.recipe.scenario,
                "variant": self.recipe.variant,
                "seed": self.recipe.seed,
            },
            "events": [list(e) for e in self.events],
            "summary": self.summary(),
        }
        return {**body, "sha256": _checksum(body)}

    def save(self, path: str | Path) -> None:
        """Write the state to ``path``, atomically (a reader sees the old file or the new).

        Raises:
            OutputError: If it cannot be written (the old file is kept).
        """
        state = self.state()
        try:
            text = json.dumps(state, indent=1, allow_nan=False) + "\n"
        except ValueError as err:  # a config holding a non-finite number in a free key
            raise ConfigError(f"{path}: the session's config cannot be saved ({err})") from None
        write_text_atomic(text, Path(path))
        resume.write(Path(path), state["sha256"], _stamp(), self._objects())

    def _objects(self) -> dict[str, Any]:
        """The engine session's objects, as a snapshot keeps them (the config's are rebuilt)."""
        own = (
            "recipe",
            "config",
            "_one_thread",
            "scenario_name",
            "variant_title",
            "unit",
            "resumed",
        )
        return {k: v for k, v in vars(self).items() if k not in own}

    @classmethod
    def load(cls, path: str | Path) -> Session:
        """The session saved in ``path``, exactly as it was.

        Raises:
            SessionStateError: A missing, empty, corrupt, truncated or foreign file, one
                of another format version, or one that does not replay to the state
                it recorded (one line, naming the file).
        """
        path = Path(path)
        state, sha256 = _read_state(path)
        recipe = state["recipe"]
        try:
            session = cls._build(
                Recipe(
                    _mapping(recipe.get("config"), path, "recipe.config"),
                    recipe.get("scenario"),
                    recipe.get("variant"),
                    recipe.get("seed"),
                )
            )
        except ConfigError as err:
            raise SessionStateError(f"{path}: its config is refused: {err.messages[0]}") from None
        objects = resume.read(path, sha256, _stamp())
        if objects is not None and objects.get("events") == [tuple(e) for e in state["events"]]:
            vars(session).update(objects)
            session.resumed = True
        else:
            try:
                session.apply(state["events"])
            except SessionError as err:
                raise SessionStateError(f"{path}: cannot replay its calls ({err})") from None
            session.resumed = False
        if _plain(session.summary()) != state["summary"]:
            who = state.get("written_by", {})
            raise SessionStateError(
                f"{path}: its calls do not replay to the state it recorded (written by "
                f"adaptsamp {who.get('adaptsamp', '?')}, algorithm {who.get('algorithm', '?')}; "
                f"this is adaptsamp {_version()}, algorithm {ALGORITHM_VERSION})"
            )
        return session


@contextmanager
def editing(path: str | Path, timeout_s: float = LOCK_TIMEOUT_S) -> Iterator[Session]:
    """The session of state file ``path``, held against other processes while it changes.

    Loads it under an exclusive lock on ``PATH.lock`` and saves it (atomically)
    when the block ends without an error, then releases the lock; on an error
    the file is left as it was.

    Raises:
        SessionStateError: As :meth:`Session.load`.
        OutputError: If the lock is held longer than ``timeout_s`` or cannot be taken.
    """
    path = Path(path)
    with _locked(path, timeout_s):
        session = Session.load(path)
        events = len(session.events)
        yield session
        if len(session.events) != events or not session.resumed:
            session.save(path)  # also (re)writes the snapshot a replay could not take


@contextmanager
def _locked(path: Path, timeout_s: float) -> Iterator[None]:
    if fcntl is None:
        yield
        return
    lock = path.with_name(path.name + ".lock")
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | _NONBLOCK | getattr(os, "O_NOFOLLOW", 0), 0o666)
    except OSError as err:
        raise OutputError(f"{lock}: cannot take the lock ({err.strerror or err})") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise OutputError(f"{lock}: not a regular file; remove it")
    try:
        deadline = clock.monotonic() + timeout_s
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if clock.monotonic() > deadline:
                    raise OutputError(
                        f"{path}: another process has held it for more than {timeout_s:g} s"
                    ) from None
                clock.sleep(0.01)
        yield
    finally:
        os.close(fd)  # releases the lock


# Reading a state file ------------------------------------------------------------
def _read_bytes(path: Path) -> bytes:
    """The bytes of state file ``path``: a regular file (through links) of a bounded size."""
    try:
        return read_regular_file(path, MAX_STATE_BYTES)
    except FileNotFoundError:
        raise SessionStateError(
            f"{path}: no such state file (create one with: adaptsamp session new CONFIG "
            f"--state {path})"
        ) from None
    except NotRegularFileError:
        raise SessionStateError(
            f"{path}: not a regular file (a device, a FIFO or a directory); a state file "
            "is one that adaptsamp session new wrote"
        ) from None
    except FileTooLargeError:
        raise SessionStateError(
            f"{path}: larger than {MAX_STATE_BYTES >> 20} MiB, more than a state file holds"
        ) from None
    except OSError as err:
        raise SessionStateError(f"{path}: cannot read it ({err.strerror or err})") from None


def _too_deep(raw: bytes) -> bool:
    """Whether the JSON text ``raw`` nests deeper than :data:`MAX_DEPTH` (found without
    recursion: strings blanked, then the running count of brackets)."""
    blanked = _STRING.sub(b'""', raw)
    codes = np.frombuffer(blanked, dtype=np.uint8)
    opens = (codes == ord("[")) | (codes == ord("{"))
    closes = (codes == ord("]")) | (codes == ord("}"))
    if not opens.any():
        return False
    depth = np.cumsum(opens.astype(np.int64) - closes.astype(np.int64))
    return int(depth.max()) > MAX_DEPTH


_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)


def _read_state(path: Path) -> tuple[dict[str, Any], str]:
    """The checked state of ``path`` (its checksum removed) and that checksum."""
    raw = _read_bytes(path)
    if not raw.strip():
        raise SessionStateError(f"{path}: the state file is empty")
    if _too_deep(raw):
        raise SessionStateError(
            f"{path}: not a session state file (nested deeper than {MAX_DEPTH} levels)"
        )
    try:
        state = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    except RecursionError:  # not reached below MAX_DEPTH; kept as a last guard
        raise SessionStateError(f"{path}: not a session state file (nested too deep)") from None
    except (UnicodeDecodeError, ValueError) as err:
        raise SessionStateError(
            f"{path}: not a session state file, or a truncated or corrupt one ({_why(err)})"
        ) from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise SessionStateError(
            f"{path}: not an adaptsamp session state file (a foreign file: no 'format: {FORMAT}')"
        )
    version = state.get("version")
    if version != FORMAT_VERSION:
        raise SessionStateError(
            f"{path}: a session state of format version {version!r}, from another version "
            f"of adaptsamp; this one reads version {FORMAT_VERSION}"
        )
    saved = state.pop("sha256", None)
    if saved != _checksum(state):
        raise SessionStateError(f"{path}: corrupt: its content does not match its checksum")
    for key, kind in (("recipe", dict), ("events", list), ("summary", dict)):
        if not isinstance(state.get(key), kind):
            raise SessionStateError(f"{path}: corrupt: '{key}' is missing or malformed")
    for i, event in enumerate(state["events"]):
        problem = event_problem(event)
        if problem is not None:
            raise SessionStateError(f"{path}: corrupt: event {i}: {problem}")
    return state, saved


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number a state file holds")


def _why(err: Exception) -> str:
    if isinstance(err, json.JSONDecodeError):
        return f"{err.msg} at line {err.lineno}, column {err.colno}"
    if isinstance(err, UnicodeDecodeError):
        return f"not UTF-8 text at byte {err.start}"
    return str(err)


def _mapping(value: Any, path: Path, key: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise SessionStateError(f"{path}: corrupt: '{key}' is not a mapping")
    return value


def _checksum(body: Mapping[str, Any]) -> str:
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _plain(data: Any) -> Any:
    """``data`` as JSON gives it back (tuples as lists, float subclasses as floats)."""
    return json.loads(json.dumps(data))


def _version() -> str:
    try:
        return metadata.version("adaptsamp")
    except metadata.PackageNotFoundError:
        return "unknown"


def _written_by() -> dict[str, Any]:
    return {"adaptsamp": _version(), "algorithm": ALGORITHM_VERSION}


def _stamp() -> str:
    """What a snapshot is sealed to besides its state: this adaptsamp and its algorithm."""
    return f"adaptsamp {_version()}, algorithm {ALGORITHM_VERSION}"


def _unit(field: Component) -> str:
    """The unit of the config's field (what the robots measure), for figures."""
    try:
        factory = FIELDS.entry(field.name).factory
    except KeyError:
        return ""
    unit = getattr(factory, "unit", "")
    return unit if isinstance(unit, str) else ""
