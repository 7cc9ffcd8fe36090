"""An MCAP log of a mission: samples, robot poses and paths, the map, the next targets.

The file is written under a temporary name beside its destination and renamed
into place when the log is closed, so a log is either whole or absent: a run
that fails, or a process that dies, leaves no half-written log under its name.
"""

from __future__ import annotations

import base64
import json
import math
import os
import tempfile
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, IndexType, Writer

from adaptsamp.mcap_log import schemas
from adaptsamp.mcap_log.grid import Lattice

#: The library field of every log's header: a reader knows a log of ours by it.
LIBRARY = "adaptsamp"
#: The indexes a log has: of its chunks (a reader seeks by time through them), its
#: metadata and attachments, not of every message (16 bytes each, uncompressed: an eighth
#: of a run's log; a reader finds a chunk's messages by reading the chunk).
INDEXES = IndexType.CHUNK | IndexType.METADATA | IndexType.ATTACHMENT
#: Metadata record holding what a reader needs to rebuild the tables: the columns'
#: types, the candidates, the log's kind.
LAYOUT = "adaptsamp.layout"


class LogWriteError(OSError):
    """A log cannot be written; ``str(err)`` names the file and why."""


def plain(value: Any) -> Any:
    """``value`` as JSON holds it: NaN and infinities as null, NumPy scalars as numbers."""
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [plain(v) for v in value]
    return value


class McapLog:
    """Writes one MCAP log; use as a context manager, or call :meth:`close`.

    Args:
        path: The ``.mcap`` file to write (replaced when the log closes whole).
        candidates: `c x 2` candidate positions (m), on a regular grid: the map
            channel's cells.
        kind: What the log is of (``"run"``, ``"session"``), kept in its layout.
        info: Plain data about the mission, kept in its layout (a run's id, ...).
        chunk_size: Bytes per compressed chunk.
    """

    def __init__(
        self,
        path: str | Path,
        candidates: np.ndarray,
        kind: str,
        info: dict[str, Any] | None = None,
        chunk_size: int = 1 << 20,
    ) -> None:
        self.file = Path(path)
        self.lattice = Lattice.of(np.asarray(candidates, dtype=np.float64))
        self._layout: dict[str, Any] = {
            "kind": kind,
            "info": plain(dict(info or {})),
            "candidates": np.asarray(candidates, dtype=np.float64).tolist(),
        }
        try:
            self.file.parent.mkdir(parents=True, exist_ok=True)
            fd, self._tmp = tempfile.mkstemp(
                prefix=f".{self.file.name}.", suffix=".tmp", dir=self.file.parent
            )
        except OSError as err:
            raise LogWriteError(f"{self.file}: cannot write ({err.strerror or err})") from None
        self._stream: IO[bytes] = os.fdopen(fd, "wb")
        self._writer = Writer(
            self._stream,
            chunk_size=chunk_size,
            compression=CompressionType.ZSTD,
            index_types=INDEXES,
        )
        self._writer.start(profile="", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequence = 0
        self.closed = False

    # Channels ------------------------------------------------------------------
    def _channel(self, topic: str, schema: str) -> int:
        channel = self._channels.get(topic)
        if channel is None:
            if schema not in self._schemas:
                self._schemas[schema] = self._writer.register_schema(
                    schema, SchemaEncoding.JSONSchema, schemas.schema_bytes(schema)
                )
            channel = self._writer.register_channel(
                topic, MessageEncoding.JSON, self._schemas[schema]
            )
            self._channels[topic] = channel
        return channel

    def _write(self, topic: str, schema: str, ns: int, message: dict[str, Any]) -> None:
        data = json.dumps(message, allow_nan=False, separators=(",", ":")).encode()
        self._sequence += 1
        self._writer.add_message(self._channel(topic, schema), ns, data, ns, self._sequence)

    # Messages ------------------------------------------------------------------
    def sample(self, ns: int, row: dict[str, Any]) -> None:
        """One measurement: ``row``'s columns (NaN as null) at ``ns`` nanoseconds."""
        self._write(schemas.SAMPLES, "adaptsamp.Sample", ns, plain(row))

    def pose(self, ns: int, robot: int, x: float, y: float) -> None:
        """Robot ``robot`` at ``(x, y)``."""
        self._pose_message(schemas.pose_topic(robot), ns, x, y)

    def target(self, ns: int, robot: int, x: float, y: float) -> None:
        """Robot ``robot``'s next target, ``(x, y)``."""
        self._pose_message(schemas.target_topic(robot), ns, x, y)

    def _pose_message(self, topic: str, ns: int, x: float, y: float) -> None:
        message = {
            "timestamp": schemas.stamp(ns),
            "frame_id": schemas.FRAME,
            "pose": schemas.pose(float(x), float(y)),
        }
        self._write(topic, "foxglove.PoseInFrame", ns, message)

    def path(self, ns: int, robot: int, points: np.ndarray) -> None:
        """Robot ``robot``'s path: `n x 2` positions (m), in order."""
        poses = [schemas.pose(float(x), float(y)) for x, y in np.asarray(points).reshape(-1, 2)]
        message = {"timestamp": schemas.stamp(ns), "frame_id": schemas.FRAME, "poses": poses}
        self._write(schemas.path_topic(robot), "foxglove.PosesInFrame", ns, message)

    def grid(self, ns: int, sample: int, mean: np.ndarray, variance: np.ndarray) -> None:
        """The posterior after sample ``sample``: `c` mean and `c` variance on the candidates,
        a grid message each."""
        for topic, name, layer in (
            (schemas.MAP_MEAN, "mean", mean),
            (schemas.MAP_VARIANCE, "variance", variance),
        ):
            self._write(topic, "foxglove.Grid", ns, self._grid_message(ns, sample, name, layer))

    def _grid_message(self, ns: int, sample: int, name: str, layer: np.ndarray) -> dict[str, Any]:
        lattice = self.lattice
        dx, dy = lattice.cell
        # A grid's pose is its corner; the candidates are cell centres.
        corner = (lattice.origin[0] - dx / 2, lattice.origin[1] - dy / 2)
        return {
            "timestamp": schemas.stamp(ns),
            "frame_id": schemas.FRAME,
            "pose": schemas.pose(*corner),
            "column_count": lattice.columns,
            "cell_size": {"x": dx, "y": dy},
            "row_stride": lattice.columns * 4,
            "cell_stride": 4,
            "fields": [{"name": name, "offset": 0, "type": schemas.FLOAT32}],
            "data": base64.b64encode(lattice.cell_data(layer)).decode(),
            "sample": int(sample),
        }

    # Closing -------------------------------------------------------------------
    def close(self, columns: dict[str, str] | None = None) -> Path:
        """Finish the file and rename it into place.

        Args:
            columns: The sample rows' column types (``pandas`` dtype names), in
                order, so a reader rebuilds the table as it was.

        Raises:
            LogWriteError: If it cannot be written (nothing is left behind).
        """
        if self.closed:
            return self.file
        self._layout["columns"] = dict(columns or {})
        try:
            self._writer.add_metadata(LAYOUT, {"json": json.dumps(self._layout)})
            self._writer.finish()
            self._stream.close()
            os.chmod(self._tmp, 0o644)
            os.replace(self._tmp, self.file)
        except OSError as err:
            self.abandon()
            raise LogWriteError(f"{self.file}: cannot write ({err.strerror or err})") from None
        self.closed = True
        return self.file

    def abandon(self) -> None:
        """Drop the log: nothing is left under its name or its temporary one."""
        self.closed = True
        if not self._stream.closed:
            self._stream.close()
        Path(self._tmp).unlink(missing_ok=True)

    def __enter__(self) -> McapLog:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if kind is None:
            self.close()
        else:
            self.abandon()
