"""Reading MCAP files back: adaptsamp's own logs, and ROS 2 bags stored as MCAP.

:func:`read_log` gives a log's tables as they were written (a run's rows equal
its table). :class:`McapReader` is the recorded-data reader of ``.mcap`` files
(``adaptsamp map`` and ``replay``): a ROS 2 bag goes to the ROS 2 bag reader,
with the same options and results as its directory; an adaptsamp log gives its
samples.
"""

from __future__ import annotations

import base64
import json
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pandas as pd
from mcap.exceptions import InvalidMagic, McapError
from mcap.reader import make_reader

from adaptsamp.mcap_log import schemas
from adaptsamp.mcap_log.grid import Lattice
from adaptsamp.mcap_log.writer import LAYOUT, LIBRARY
from adaptsamp.options import Duration
from adaptsamp.recorded.readers import READERS, RecordReader
from adaptsamp.recorded.recording import Recording, RecordingError
from adaptsamp.recorded.ros_bags import Ros2BagReader, Stamps

#: What reading an MCAP file may raise on a file that is not whole or not MCAP.
_BROKEN = (McapError, struct.error, EOFError, ValueError, KeyError, TypeError, IndexError)


class LogReadError(RecordingError):
    """An MCAP file that cannot be read as asked; ``str(err)`` names it and why."""


@dataclass(frozen=True)
class LogContents:
    """An adaptsamp MCAP log, read back.

    Args:
        kind: ``"run"`` or ``"session"``.
        info: What the writer kept about the mission (a run's id, scenario, ...).
        samples: One row per sample message, with the columns and types written.
        candidates: `c x 2` candidate positions (m).
        map_samples: `k` samples after which a map was logged.
        mean: `k x c` float32 posterior means on the candidates.
        variance: `k x c` float32 posterior variances on the candidates.
        topics: Message count by topic.
    """

    kind: str
    info: dict[str, Any]
    samples: pd.DataFrame
    candidates: np.ndarray
    map_samples: np.ndarray
    mean: np.ndarray
    variance: np.ndarray
    topics: dict[str, int]


def _open(path: Path) -> Any:
    if not path.is_file():
        raise LogReadError(f"{path}: not a file")
    if path.stat().st_size == 0:
        raise LogReadError(f"{path}: the file is empty")
    return path.open("rb")


def profile(path: Path) -> tuple[str, str]:
    """``(profile, library)`` of the MCAP file ``path``'s header.

    Raises:
        LogReadError: If it is not an MCAP file.
    """
    with _open(path) as stream:
        try:
            header = make_reader(stream).get_header()
        except InvalidMagic as err:
            raise LogReadError(f"{path}: not an MCAP file ({_why(err)})") from None
        except _BROKEN as err:
            raise LogReadError(f"{path}: not a whole MCAP file ({_why(err)})") from None
    return header.profile, header.library


def read_log(path: str | Path) -> LogContents:
    """The adaptsamp log at ``path``.

    Raises:
        LogReadError: If it is empty, cut short, corrupt, not MCAP, or not a log
            of adaptsamp (the message says which).
    """
    path = Path(path)
    with _open(path) as stream:
        try:
            return _read(path, make_reader(stream, validate_crcs=True))
        except LogReadError:
            raise
        except InvalidMagic as err:
            raise LogReadError(f"{path}: not an MCAP file ({_why(err)})") from None
        except _BROKEN as err:
            raise LogReadError(f"{path}: not a whole MCAP log ({_why(err)})") from None


def _why(err: Exception) -> str:
    if isinstance(err, struct.error | EOFError) or type(err).__name__ == "EndOfFile":
        return "cut short"
    if isinstance(err, InvalidMagic):
        return "it does not start or end with MCAP's magic bytes"
    text = str(err).strip() or type(err).__name__
    return text if len(text) <= 200 else text[:197] + "..."


def _read(path: Path, reader: Any) -> LogContents:
    header = reader.get_header()
    if not header.library.startswith(LIBRARY):
        raise LogReadError(
            f"{path}: not an adaptsamp log (written by {header.library or 'an unnamed library'!r}"
            f"{f', profile {header.profile!r}' if header.profile else ''})"
        )
    layout = None
    for record in reader.iter_metadata():
        if record.name == LAYOUT:
            layout = json.loads(record.metadata["json"])
    if layout is None:
        raise LogReadError(f"{path}: an adaptsamp log without its layout (cut short?)")
    candidates = np.asarray(layout["candidates"], dtype=np.float64).reshape(-1, 2)
    lattice = Lattice.of(candidates)
    rows: list[dict[str, Any]] = []
    layers: dict[str, list[tuple[int, np.ndarray]]] = {
        schemas.MAP_MEAN: [],
        schemas.MAP_VARIANCE: [],
    }
    topics: dict[str, int] = {}
    for _, channel, message in reader.iter_messages(log_time_order=False):
        topics[channel.topic] = topics.get(channel.topic, 0) + 1
        if channel.topic == schemas.SAMPLES:
            rows.append(json.loads(message.data))
        elif channel.topic in layers:
            grid = json.loads(message.data)
            values = lattice.values(base64.b64decode(grid["data"]), 1)[0]
            layers[channel.topic].append((int(grid["sample"]), values))
    columns: dict[str, str] = layout.get("columns", {})
    samples = _table(rows, columns)
    means, variances = layers[schemas.MAP_MEAN], layers[schemas.MAP_VARIANCE]
    if [s for s, _ in means] != [s for s, _ in variances]:
        raise LogReadError(f"{path}: its mean and variance grids are not of the same samples")
    c = len(candidates)

    def stack(grids: list[tuple[int, np.ndarray]]) -> np.ndarray:
        return np.stack([g for _, g in grids]) if grids else np.empty((0, c), np.float32)

    return LogContents(
        kind=str(layout["kind"]),
        info=dict(layout.get("info", {})),
        samples=samples,
        candidates=candidates,
        map_samples=np.asarray([s for s, _ in means], dtype=np.int64),
        mean=stack(means),
        variance=stack(variances),
        topics=topics,
    )


def _table(rows: list[dict[str, Any]], columns: dict[str, str]) -> pd.DataFrame:
    """The sample rows as a table of the columns and types written (null back to NaN)."""
    frame = pd.DataFrame.from_records(rows, columns=list(columns) or None)
    for name, dtype in columns.items():
        if dtype.startswith(("float", "int", "bool")):
            frame[name] = frame[name].astype("float64" if dtype.startswith("float") else dtype)
    return frame


@READERS.register("mcap", "an MCAP file: a ROS 2 bag, or an adaptsamp log")
class McapReader(RecordReader):
    """An ``.mcap`` file: a ROS 2 bag's storage file, or an adaptsamp log.

    A ROS 2 bag is read as :class:`~adaptsamp.recorded.ros_bags.Ros2BagReader`
    reads it (the options are its own, ``pose_topic`` and ``value_topic``
    required); an adaptsamp log's samples are its measurements, and it takes
    no topic.

    Args:
        pose_topic: A ROS 2 bag's pose topic.
        value_topic: A ROS 2 bag's value topic.
        max_dt: As the ROS 2 bag reader's.
        stamps: As the ROS 2 bag reader's.
    """

    suffixes: ClassVar[tuple[str, ...]] = (".mcap",)

    def __init__(
        self,
        pose_topic: str | None = None,
        value_topic: str | None = None,
        max_dt: Duration = 0.25,
        stamps: Stamps = "header",
    ) -> None:
        self.options = {
            "pose_topic": pose_topic,
            "value_topic": value_topic,
            "max_dt": max_dt,
            "stamps": stamps,
        }

    def read(self, path: Path) -> Recording:
        """The measurements of the MCAP file ``path``."""
        kind, library = profile(path)
        if not library.startswith(LIBRARY):
            return Ros2BagReader(**self.options).read(path)  # type: ignore[arg-type]
        given = [k for k in ("pose_topic", "value_topic") if self.options[k] is not None]
        if given:
            raise RecordingError(
                f"{path}: an adaptsamp log holds its samples with their positions; "
                f"it takes no {' or '.join('--' + k.replace('_', '-') for k in given)}"
            )
        log = read_log(path)
        samples = log.samples
        if samples.empty:
            raise LogReadError(f"{path}: the log holds no sample")
        return Recording(
            source=str(path),
            format="mcap",
            points=samples[["x", "y"]].to_numpy(dtype=np.float64),
            values=samples["value"].to_numpy(dtype=np.float64),
            times=samples["time_s"].to_numpy(dtype=np.float64),
            robots=samples["robot"].to_numpy(dtype=np.int64),
            dropped={},
            settings={"log": log.kind, **log.info},
        )
