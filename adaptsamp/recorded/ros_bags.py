"""ROS 1 and ROS 2 bags, read with the pure-Python ``rosbags`` package (no ROS needed).

A bag holds a pose topic and a value topic; each value is paired with the pose
nearest to it in time, and dropped (counted) when none is within ``max_dt``.
A message's time is its header stamp where it has one (a zero stamp is taken
as unset), else the time the bag received it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_typestore

from adaptsamp.options import Duration
from adaptsamp.recorded.readers import READERS, RecordReader
from adaptsamp.recorded.recording import OptionError, Recording, RecordingError

#: How to find the position ``(x, y)`` in a pose message, by message type.
POSE_TYPES: dict[str, Callable[[Any], Any]] = {
    "geometry_msgs/msg/PoseStamped": lambda m: m.pose.position,
    "geometry_msgs/msg/PoseWithCovarianceStamped": lambda m: m.pose.pose.position,
    "nav_msgs/msg/Odometry": lambda m: m.pose.pose.position,
    "geometry_msgs/msg/PointStamped": lambda m: m.point,
    "geometry_msgs/msg/Pose": lambda m: m.position,
    "geometry_msgs/msg/Point": lambda m: m,
}
#: Field types a value message's ``data`` may have.
NUMERIC = frozenset(
    {"float32", "float64", "int8", "int16", "int32", "int64", "uint8", "uint16", "uint32"}
    | {"uint64", "byte", "char", "octet"}
)
UNPAIRED = "no pose within max_dt"
NS = 1_000_000_000
Stamps = Literal["header", "receive"]


def nearest_in_time(
    pose_ns: NDArray[np.int64], value_ns: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """For each value time, the pose nearest in time (ties: the earlier pose).

    Args:
        pose_ns: `p` pose times in nanoseconds, sorted (p >= 1).
        value_ns: `v` value times in nanoseconds, any order.

    Returns:
        `v` indices into ``pose_ns`` and `v` absolute time differences (ns).
    """
    after = np.searchsorted(pose_ns, value_ns, side="left").clip(1, len(pose_ns) - 1)
    before = after - 1
    if len(pose_ns) == 1:
        after = before = np.zeros_like(after)
    gap_before = np.abs(value_ns - pose_ns[before])
    gap_after = np.abs(pose_ns[after] - value_ns)
    pick = np.where(gap_after < gap_before, after, before)
    return pick, np.minimum(gap_before, gap_after)


def _stamp_ns(message: Any, received_ns: int, stamps: Stamps) -> int:
    header = getattr(message, "header", None)
    if stamps == "header" and header is not None:
        ns = int(header.stamp.sec) * NS + int(header.stamp.nanosec)
        if ns != 0:
            return ns
    return received_ns


def _topic_list(reader: AnyReader) -> str:
    items = [f"{name} ({t.msgtype}, {t.msgcount} messages)" for name, t in reader.topics.items()]
    return "; ".join(items) if items else "none"


class RosBagReader(RecordReader):
    """A bag with a pose topic and a value topic.

    Args:
        pose_topic: Topic of the robot's position (``PoseStamped``,
            ``PoseWithCovarianceStamped``, ``Odometry``, ``PointStamped``,
            ``Pose`` or ``Point``); required.
        value_topic: Topic of the measurements: any message with a numeric
            ``data`` field (``std_msgs/Float32``, ``Float64``, ``Int32``, ...);
            required.
        max_dt: Largest time in seconds between a value and its pose; values
            further from every pose are dropped and counted.
        stamps: ``"header"``: a message's header stamp where it has one, else
            the bag's receive time; ``"receive"``: always the receive time
            (for bags whose stamps and receive times run on other clocks).
    """

    #: The reader's name in :data:`READERS`, and what it reads, for messages.
    name: ClassVar[str] = "bag"
    kind: ClassVar[str] = "ROS bag"

    def __init__(
        self,
        pose_topic: str | None = None,
        value_topic: str | None = None,
        max_dt: Duration = 0.25,
        stamps: Stamps = "header",
    ) -> None:
        self.pose_topic, self.value_topic = pose_topic, value_topic
        self.max_dt, self.stamps = max_dt, stamps

    def read(self, path: Path) -> Recording:
        """The values of the bag at ``path``, each at the pose nearest in time."""
        if path.is_file() and path.stat().st_size == 0:
            raise RecordingError(f"{path}: the file is empty")
        try:
            with AnyReader([path], default_typestore=get_typestore(Stores.LATEST)) as reader:
                return self._read(path, reader)
        except RecordingError:
            raise
        except (AnyReaderError, OSError, ValueError, KeyError) as err:
            raise RecordingError(f"{path}: not a readable {self.kind} ({err})") from None

    def _connections(self, reader: AnyReader, path: Path) -> tuple[list[Any], list[Any]]:
        """The connections of the pose and value topics, checked against the bag."""
        topics = reader.topics
        chosen = []
        for option, topic in (("pose_topic", self.pose_topic), ("value_topic", self.value_topic)):
            if topic is None:
                raise OptionError(
                    option, f"required for a bag; the topics of {path}: {_topic_list(reader)}"
                )
            if topic not in topics:
                raise RecordingError(
                    f"{path}: no topic {topic!r}; the bag's topics: {_topic_list(reader)}"
                )
            if topics[topic].msgcount == 0:
                raise RecordingError(f"{path}: topic {topic!r} has no messages")
            chosen.append(topics[topic])
        pose_info, value_info = chosen
        if pose_info.msgtype not in POSE_TYPES:
            raise RecordingError(
                f"{path}: topic {self.pose_topic!r} is {pose_info.msgtype}, not a pose; "
                f"pose types: {', '.join(POSE_TYPES)}"
            )
        msgtype = str(value_info.msgtype)
        data = dict(reader.typestore.fielddefs[msgtype][1]).get("data")
        if not (data and data[0] == Nodetype.BASE and data[1][0] in NUMERIC):
            raise RecordingError(
                f"{path}: topic {self.value_topic!r} is {value_info.msgtype}, "
                "which has no numeric 'data' field"
            )
        return pose_info.connections, value_info.connections

    def _read(self, path: Path, reader: AnyReader) -> Recording:
        pose_conns, value_conns = self._connections(reader, path)
        position = POSE_TYPES[pose_conns[0].msgtype]
        pose_ns: list[int] = []
        pose_xy: list[tuple[float, float]] = []
        value_ns: list[int] = []
        values: list[float] = []
        for conn, received, raw in reader.messages(connections=[*pose_conns, *value_conns]):
            message = reader.deserialize(raw, conn.msgtype)
            ns = _stamp_ns(message, received, self.stamps)
            if conn.topic == self.pose_topic:
                p = position(message)
                pose_ns.append(ns)
                pose_xy.append((float(p.x), float(p.y)))
            else:
                value_ns.append(ns)
                values.append(float(message.data))  # type: ignore[attr-defined]
        order = np.argsort(np.asarray(pose_ns, dtype=np.int64), kind="stable")
        poses_ns = np.asarray(pose_ns, dtype=np.int64)[order]
        poses_xy = np.asarray(pose_xy, dtype=np.float64)[order]
        times_ns = np.asarray(value_ns, dtype=np.int64)
        pick, gap = nearest_in_time(poses_ns, times_ns)
        paired = gap <= round(self.max_dt * NS)
        if not paired.any():
            raise RecordingError(
                f"{path}: no value of {self.value_topic!r} has a pose of {self.pose_topic!r} "
                f"within max_dt = {self.max_dt} s (values at {_span(times_ns)} s, poses at "
                f"{_span(poses_ns)} s; stamps = {self.stamps!r})"
            )
        dropped = int((~paired).sum())
        return Recording(
            source=str(path),
            format=self.name,
            points=poses_xy[pick[paired]],
            values=np.asarray(values, dtype=np.float64)[paired],
            times=times_ns[paired] / NS,
            robots=np.zeros(int(paired.sum()), dtype=np.int64),
            dropped={UNPAIRED: dropped} if dropped else {},
            settings={
                "pose_topic": self.pose_topic,
                "value_topic": self.value_topic,
                "max_dt_s": self.max_dt,
                "stamps": self.stamps,
                "poses": len(poses_ns),
            },
        )


def _span(ns: NDArray[np.int64]) -> str:
    return f"{ns.min() / NS:.3f} to {ns.max() / NS:.3f}"


@READERS.register("ros1", "a ROS 1 bag")
class Ros1BagReader(RosBagReader):
    """A ROS 1 bag (a ``.bag`` file); options as :class:`RosBagReader`."""

    suffixes = (".bag",)
    name = "ros1"
    kind = "ROS 1 bag"


@READERS.register("ros2", "a ROS 2 bag")
class Ros2BagReader(RosBagReader):
    """A ROS 2 bag: its directory, or its ``.db3`` (SQLite) or ``.mcap`` storage file."""

    suffixes = (".db3", ".mcap")
    reads_directories = True
    name = "ros2"
    kind = "ROS 2 bag"
