"""The channels of an adaptsamp MCAP log: topics, schema names and their JSON schemas.

Where a Foxglove well-known schema fits, a channel uses it by name (so Foxglove's
panels draw it): robot poses and next targets are ``foxglove.PoseInFrame``, a
robot's path ``foxglove.PosesInFrame``, the map ``foxglove.Grid``. A sample keeps
every column of its row, under adaptsamp's own schema. Every message is JSON.
"""

from __future__ import annotations

import json
from typing import Any

#: The frame every position is in: the workspace's metric frame.
FRAME = "map"
#: One message per measurement: every column of the run's row (or the session's call).
SAMPLES = "/adaptsamp/samples"
#: The posterior after a measurement: its mean and its variance, each a grid of one float32
#: field (two grids rather than one of two fields: each layer's floats lie together, which
#: compresses a sixth better).
MAP_MEAN = "/adaptsamp/map/mean"
MAP_VARIANCE = "/adaptsamp/map/variance"


def pose_topic(robot: int) -> str:
    """Where robot ``robot``'s position is published (after each measurement of the team)."""
    return f"/adaptsamp/robot{robot}/pose"


def path_topic(robot: int) -> str:
    """Where robot ``robot``'s path (its measurement positions, in order) is published."""
    return f"/adaptsamp/robot{robot}/path"


def target_topic(robot: int) -> str:
    """Where robot ``robot``'s next target is published."""
    return f"/adaptsamp/robot{robot}/target"


_TIME = {
    "type": "object",
    "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
}
_VECTOR = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in ("x", "y", "z")},
}
_QUATERNION = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in ("x", "y", "z", "w")},
}
_POSE = {"type": "object", "properties": {"position": _VECTOR, "orientation": _QUATERNION}}

#: JSON schemas by schema name.
SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.PoseInFrame": {
        "title": "foxglove.PoseInFrame",
        "type": "object",
        "properties": {"timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE},
    },
    "foxglove.PosesInFrame": {
        "title": "foxglove.PosesInFrame",
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "frame_id": {"type": "string"},
            "poses": {"type": "array", "items": _POSE},
        },
    },
    "foxglove.Grid": {
        "title": "foxglove.Grid",
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "frame_id": {"type": "string"},
            "pose": _POSE,
            "column_count": {"type": "integer"},
            "cell_size": {
                "type": "object",
                "properties": {"x": {"type": "number"}, "y": {"type": "number"}},
            },
            "row_stride": {"type": "integer"},
            "cell_stride": {"type": "integer"},
            "fields": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "name": {"type": "string"},
                        "offset": {"type": "integer"},
                        "type": {"type": "integer"},
                    },
                },
            },
            "data": {"type": "string", "contentEncoding": "base64"},
        },
    },
    "adaptsamp.Sample": {
        "title": "adaptsamp.Sample",
        "description": "One measurement and the state after it: a row of the run's table "
        "(null where the table holds NaN)",
        "type": "object",
        "properties": {
            "robot": {"type": "integer"},
            "sample": {"type": "integer"},
            "x": {"type": "number"},
            "y": {"type": "number"},
            "value": {"type": ["number", "null"]},
        },
        "required": ["robot", "x", "y", "value"],
    },
}

#: foxglove.NumericType of a 32-bit float.
FLOAT32 = 7


def schema_bytes(name: str) -> bytes:
    """The JSON schema ``name``, as an MCAP schema record holds it."""
    return json.dumps(SCHEMAS[name], sort_keys=True).encode()


def stamp(ns: int) -> dict[str, int]:
    """A Foxglove timestamp of ``ns`` nanoseconds."""
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def pose(x: float, y: float) -> dict[str, Any]:
    """A pose at ``(x, y, 0)``, unrotated."""
    return {
        "position": {"x": x, "y": y, "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
    }
