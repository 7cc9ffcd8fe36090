"""Teams: a scenario's default robots, changed in part by a config.

A team override is one flat mapping. Each key holds one value for every robot
or a list with one value per robot:

- ``starts``: the start points (their number sets the team's size);
- ``sample_time_s``: seconds per measurement;
- ``motion``, ``cost``: the motion and cost models, by name or ``{name: ..., options}``;
- any option of the robots' motion or cost models (``speed``, ``battery_s``,
  ``capacity_j``, ...), routed to the model that declares it.

Keys not given keep the default team's values. A team of another size than the
default is made of copies of the default team's first robot.
"""

from __future__ import annotations

import difflib
import typing
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

from pydantic import TypeAdapter, ValidationError

from adaptsamp.options import MAX_DURATION, Duration, Point
from adaptsamp.registry import Component, Registry, line_error
from adaptsamp.robots.cost import COST_MODELS
from adaptsamp.robots.motion import MOTION_MODELS
from adaptsamp.robots.robot import RobotSpec

Team = tuple[RobotSpec, ...]
#: The most robots a team may have: every ask partitions the area among them and every
#: sample of a run is one robot's, so a run's cost grows with the square of the team.
MAX_ROBOTS = 32
#: The robot's own keys of a team override (the rest are its models' options).
ROBOT_KEYS = ("starts", "sample_time_s", "motion", "cost")
_MODELS: dict[str, Registry[Any]] = {"motion": MOTION_MODELS, "cost": COST_MODELS}
_POINT = TypeAdapter(Point)
_DURATION = TypeAdapter(Duration)


class _Errors:
    """Errors of a team override, located at their key (and robot index)."""

    def __init__(self) -> None:
        self.lines: list[Any] = []
        self._seen: set[tuple[Any, ...]] = set()

    def add(
        self,
        loc: tuple[Any, ...],
        message: str,
        value: Any,
        kind: str = "team",
        ctx: Mapping[str, Any] | None = None,
    ) -> None:
        if (loc, message) in self._seen:
            return
        self._seen.add((loc, message))
        self.lines.append(line_error(loc, message, value, kind, ctx))

    def add_validation(self, err: ValidationError, prefix: tuple[Any, ...]) -> None:
        for e in err.errors():  # a plugin's origin kept, in the context
            self.add((*prefix, *e["loc"]), e["msg"], e["input"], e["type"], e.get("ctx"))

    def raise_any(self) -> None:
        if self.lines:
            raise ValidationError.from_exception_data("team", self.lines)


def override_team(default: Sequence[RobotSpec], changes: Mapping[str, Any]) -> Team:
    """The ``default`` team with a config's ``changes`` applied (see the module doc).

    Raises:
        pydantic.ValidationError: One error per bad key or value, located at
            the key and, for per-robot lists, the robot's index.
    """
    errors = _Errors()
    size = _size(default, changes, errors)
    errors.raise_any()
    robots = list(default) if size == len(default) else _copies(default[0], size)
    values = {key: _per_robot(key, value, size, errors) for key, value in changes.items()}
    # The starts are checked with the lists' lengths: a bad start often explains a size.
    starts = [_start(i, p, errors) for i, p in enumerate(values.get("starts", []))]
    errors.raise_any()
    if starts:
        robots = [replace(r, start=p) for r, p in zip(robots, starts, strict=True)]
    if "sample_time_s" in values:
        robots = [
            replace(r, sample_time_s=_sample_time(i, v, errors))
            for i, (r, v) in enumerate(zip(robots, values["sample_time_s"], strict=True))
        ]
    robots = [_with_models(i, r, values, changes, errors) for i, r in enumerate(robots)]
    errors.raise_any()
    _distinct_starts(robots, errors)
    errors.raise_any()
    return tuple(robots)


def _size(default: Sequence[RobotSpec], changes: Mapping[str, Any], errors: _Errors) -> int:
    starts = changes.get("starts")
    if starts is None:
        return len(default)
    if not isinstance(starts, list) or not starts:
        errors.add(("starts",), "must be a non-empty list of [x, y] points", starts)
        return 0
    if len(starts) > MAX_ROBOTS:
        errors.add(
            ("starts",), f"has {len(starts):,} points: a team has at most {MAX_ROBOTS} robots", ""
        )
        return 0
    return len(starts)


def _copies(robot: RobotSpec, size: int) -> list[RobotSpec]:
    return [replace(robot, name=f"{robot.name}{i}") for i in range(size)]


def _is_sequence_option(key: str, robots_models: list[Registry[Any]]) -> bool:
    """Whether an option's own values are lists (then a per-robot value is a list of lists)."""
    for registry in robots_models:
        for entry in registry.entries():
            info = entry.options.model_fields.get(key)
            if info is not None and typing.get_origin(info.annotation) in (list, tuple):
                return True
    return False


def _per_robot(key: str, value: Any, size: int, errors: _Errors) -> list[Any]:
    """``value`` as one value per robot."""
    if key == "starts":
        return list(value)
    listed = isinstance(value, list) and not (
        _is_sequence_option(key, list(_MODELS.values()))
        and not all(isinstance(v, list) for v in value)
    )
    if not listed:
        return [value] * size
    if len(value) != size:
        errors.add((key,), f"has {len(value)} values for {size} robots", value)
        return [None] * size
    return list(value)


def _start(i: int, point: Any, errors: _Errors) -> tuple[float, float]:
    try:
        return _POINT.validate_python(point)
    except ValidationError as err:
        errors.add_validation(err, ("starts", i))
        return (0.0, 0.0)


def _sample_time(i: int, value: Any, errors: _Errors) -> float:
    try:
        return float(_DURATION.validate_python(value))
    except ValidationError as err:
        errors.add_validation(err, ("sample_time_s",))
        return 1.0


def _with_models(
    i: int,
    robot: RobotSpec,
    values: Mapping[str, list[Any]],
    changes: Mapping[str, Any],
    errors: _Errors,
) -> RobotSpec:
    """Robot ``i`` with its motion and cost models renamed and their options changed."""
    specs: dict[str, dict[str, Any]] = {}
    for slot, registry in _MODELS.items():
        current: Component = getattr(robot, slot)
        given = values.get(slot, [None])[i] if slot in values else None
        if given is None:
            specs[slot] = {"name": current.name, **current.options}
            continue
        if isinstance(given, str):
            given = {"name": given}
        if not isinstance(given, Mapping) or not isinstance(given.get("name"), str):
            errors.add((slot,), f"must be a {registry.kind} name or a mapping with a name", given)
            return robot
        # A new model starts from its own defaults; the same one keeps its options.
        kept = dict(current.options) if given["name"] == current.name else {}
        specs[slot] = {**kept, **given}
        for key in given:
            if key != "name" and key in values:  # given twice: neither may silently win
                errors.add(
                    (key,),
                    f"is given twice, here and as {slot}.{key}; give it once",
                    changes[key],
                )
    for slot, registry in _MODELS.items():
        # An unknown model (a plugin not installed) is the error, not the options routed to it.
        try:
            registry.entry(specs[slot]["name"])
        except KeyError as err:
            errors.add((slot,), str(err).strip("'\""), specs[slot]["name"])
            return robot
    for key, per_robot in values.items():
        if key in ROBOT_KEYS:
            continue
        owners = [s for s in _MODELS if _declares(_MODELS[s], specs[s]["name"], key)]
        if len(owners) != 1:
            _unroutable(key, owners, specs, changes, errors)
            continue
        specs[owners[0]][key] = per_robot[i]
    built = {}
    for slot, registry in _MODELS.items():
        try:
            built[slot] = registry.component(specs[slot])
        except ValidationError as err:
            for e in err.errors():
                key = str(e["loc"][0]) if e["loc"] else slot
                listed = key in changes and isinstance(changes[key], list)
                loc = (key, i, *e["loc"][1:]) if listed else (key, *e["loc"][1:])
                given = changes.get(slot)
                inside = isinstance(given, Mapping) and key in given  # the model's own mapping
                if key not in changes and (slot not in changes or inside):
                    loc = (slot, *e["loc"])
                errors.add(loc, e["msg"], e["input"], e["type"], e.get("ctx"))
            return robot
        except (KeyError, ValueError) as err:
            errors.add((slot,), str(err).strip("'\""), specs[slot].get("name"))
            return robot
        try:  # a model's own checks that no option type expresses (it is cheap to build)
            registry.build(built[slot])
        except (TypeError, ValueError) as err:
            errors.add((slot,), f"{built[slot].name}: {err}", built[slot].to_config())
            return robot
    return replace(robot, motion=built["motion"], cost=built["cost"])


def _declares(registry: Registry[Any], name: str, key: str) -> bool:
    try:
        return key in registry.entry(name).options.model_fields
    except KeyError:
        return False


def _unroutable(
    key: str,
    owners: list[str],
    specs: Mapping[str, Mapping[str, Any]],
    changes: Mapping[str, Any],
    errors: _Errors,
) -> None:
    if owners:
        errors.add((key,), "is an option of both the motion and the cost model", changes[key])
        return
    known = list(ROBOT_KEYS)
    for slot, registry in _MODELS.items():
        try:
            known += list(registry.entry(specs[slot]["name"]).options.model_fields)
        except KeyError:
            continue
    close = difflib.get_close_matches(key, known, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    errors.add((key,), f"unknown team key; known: {', '.join(known)}{hint}", changes[key])


def _distinct_starts(robots: Sequence[RobotSpec], errors: _Errors) -> None:
    for i, robot in enumerate(robots):
        for j in range(i):
            if tuple(robots[j].start) == tuple(robot.start):
                errors.add(
                    ("starts", i),
                    f"robots {j} and {i} start at the same point {list(robot.start)}: "
                    "their Voronoi partition is degenerate",
                    list(robot.start),
                )
                return


def team_json_schema() -> dict[str, Any]:
    """JSON schema of a team override: the robot's keys and every motion and cost option."""
    from adaptsamp.registry import component_json_schema

    def each(schema: dict[str, Any]) -> dict[str, Any]:
        return {"anyOf": [schema, {"type": "array", "items": schema}]}

    number = {"type": "number", "exclusiveMinimum": 0, "maximum": MAX_DURATION}
    point = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
    props: dict[str, Any] = {
        "starts": {"type": "array", "items": point, "minItems": 1, "description": "start points"},
        "sample_time_s": each(number | {"description": "seconds per measurement, in (0, 1e6]"}),
    }
    for slot, registry in _MODELS.items():
        props[slot] = each(component_json_schema(registry))
        for entry in registry.entries():
            for key, info in entry.options.model_json_schema().get("properties", {}).items():
                info = dict(
                    info,
                    description=f"{registry.kind} {entry.name}: "
                    f"{info.get('description', '')}".rstrip(": "),
                )
                props.setdefault(key, each(info))
    return {
        "type": "object",
        "description": "changes to the scenario's team: one value for every robot, or a list "
        "with one per robot",
        "properties": props,
        "additionalProperties": False,
    }
