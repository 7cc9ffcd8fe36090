"""Recordings written for real in the tests: survey walks and ROS 1 / ROS 2 bags (``rosbags``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
from rosbags.rosbag1 import Writer as Ros1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.typesys import Stores, get_typestore

from adaptsamp.fields import FIELDS
from adaptsamp.workspace import Workspace

NS = 1_000_000_000


@dataclass(frozen=True)
class Walk:
    """A survey walk: positions, the values measured there, and when (s)."""

    points: np.ndarray
    values: np.ndarray
    times: np.ndarray

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame(
            {
                "x": self.points[:, 0],
                "y": self.points[:, 1],
                "value": self.values,
                "time": self.times,
            }
        )


def wifi_walk(n: int = 40, seed: int = 0) -> Walk:
    """``n`` noisy Wi-Fi measurements at random points of the study's area, 0.5 s apart."""
    ws = Workspace()
    field = FIELDS.build({"name": "wifi", "source": [4.0, 7.0]}, bounds=ws.bounds)
    gen = torch.Generator().manual_seed(seed)
    extent = torch.tensor([9.0, 14.0], dtype=torch.float64)
    points = torch.rand(n, 2, generator=gen, dtype=torch.float64) * extent
    values = field(points, generator=gen)
    return Walk(points.numpy(), values.numpy(), 100.0 + 0.5 * np.arange(n))


class Messages:
    """Builds messages of one ROS version's types (ROS 1 headers carry a ``seq``)."""

    def __init__(self, ros1: bool) -> None:
        self.ros1 = ros1
        self.store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.LATEST)
        self.t = self.store.types

    def serialize(self, message: Any, msgtype: str) -> bytes:
        if self.ros1:
            return self.store.serialize_ros1(message, msgtype)
        return self.store.serialize_cdr(message, msgtype)

    def header(self, stamp_ns: int) -> Any:
        stamp = self.t["builtin_interfaces/msg/Time"](sec=stamp_ns // NS, nanosec=stamp_ns % NS)
        extra = {"seq": 0} if self.ros1 else {}
        return self.t["std_msgs/msg/Header"](**extra, stamp=stamp, frame_id="map")

    def pose(self, x: float, y: float) -> Any:
        t = self.t
        return t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        )

    def with_covariance(self, x: float, y: float) -> Any:
        return self.t["geometry_msgs/msg/PoseWithCovariance"](
            pose=self.pose(x, y), covariance=np.zeros(36)
        )

    def position(self, msgtype: str, stamp_ns: int, x: float, y: float) -> Any:
        """A message of pose type ``msgtype`` at ``(x, y)``, stamped ``stamp_ns``."""
        t, h = self.t, self.header(stamp_ns)
        if msgtype == "geometry_msgs/msg/PoseStamped":
            return t[msgtype](header=h, pose=self.pose(x, y))
        if msgtype == "geometry_msgs/msg/PoseWithCovarianceStamped":
            return t[msgtype](header=h, pose=self.with_covariance(x, y))
        if msgtype == "nav_msgs/msg/Odometry":
            zero = t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
            twist = t["geometry_msgs/msg/TwistWithCovariance"](
                twist=t["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
                covariance=np.zeros(36),
            )
            return t[msgtype](
                header=h, child_frame_id="base", pose=self.with_covariance(x, y), twist=twist
            )
        if msgtype == "geometry_msgs/msg/PointStamped":
            return t[msgtype](header=h, point=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0))
        if msgtype == "geometry_msgs/msg/Pose":
            return self.pose(x, y)
        raise ValueError(msgtype)

    def value(self, msgtype: str, value: float) -> Any:
        if msgtype.endswith(("Int32", "Int16", "UInt8")):
            return self.t[msgtype](data=int(value))
        return self.t[msgtype](data=value)


#: (receive ns, header stamp ns, x, y) of a pose message; (receive ns, value) of a value.
PoseRecord = tuple[int, int, float, float]
ValueRecord = tuple[int, float]


def write_bag(
    path: Path,
    poses: Sequence[PoseRecord],
    values: Sequence[ValueRecord],
    pose_type: str = "geometry_msgs/msg/PoseStamped",
    value_type: str = "std_msgs/msg/Float64",
    pose_topic: str = "/robot/pose",
    value_topic: str = "/wifi/rssi",
    extra_topics: Sequence[tuple[str, str]] = (),
    storage: StoragePlugin = StoragePlugin.SQLITE3,
) -> Path:
    """Write a ROS 1 bag (``path`` ends in ``.bag``) or a ROS 2 bag (a directory)."""
    ros1 = path.suffix == ".bag"
    m = Messages(ros1)
    writer = Ros1Writer(path) if ros1 else Ros2Writer(path, version=9, storage_plugin=storage)
    with writer:
        pose_conn = writer.add_connection(pose_topic, pose_type, typestore=m.store)
        value_conn = writer.add_connection(value_topic, value_type, typestore=m.store)
        for topic, msgtype in extra_topics:
            writer.add_connection(topic, msgtype, typestore=m.store)
        messages = [
            (rx, pose_conn, m.serialize(m.position(pose_type, stamp, x, y), pose_type))
            for rx, stamp, x, y in poses
        ] + [(rx, value_conn, m.serialize(m.value(value_type, v), value_type)) for rx, v in values]
        for rx, conn, data in sorted(messages, key=lambda r: r[0]):
            writer.write(conn, rx, data)
    return path


def walk_bag(path: Path, walk: Walk, **kwargs: Any) -> Path:
    """``walk`` as a bag: a pose 10 ms before each value, stamped in its header."""
    value_ns = [round(t * NS) for t in walk.times]
    poses = [
        (ns - 10_000_000, ns - 10_000_000, float(x), float(y))
        for ns, (x, y) in zip(value_ns, walk.points, strict=True)
    ]
    values = [(ns, float(v)) for ns, v in zip(value_ns, walk.values, strict=True)]
    return write_bag(path, poses, values, **kwargs)
