"""A ROS 2 node that plans a robot's samples with an adaptsamp Session.

It subscribes to the robot's pose (``geometry_msgs/PoseStamped``) and to a
signal (``std_msgs/Float64``: a Wi-Fi RSSI, a dose rate, a gas reading); each
signal is told to the session at the latest pose, the state file is written
(so a reboot resumes where it stopped), and the session's next waypoint is
published as the goal (``geometry_msgs/PoseStamped`` on ``goal_pose``, which
Nav2's ``bt_navigator`` takes).

The session's side is :class:`SessionNode`, plain Python; the ROS side is
:func:`attach` (subscriptions, the publisher, message conversion), written
against rclpy's ``Node`` interface and message classes passed in, so the tests
drive it with ROS's real message definitions (``rosbags``) over a stand-in for
rclpy's transport. Only :func:`main` imports ``rclpy``. See README.md beside
this file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, NamedTuple

from adaptsamp import Session
from adaptsamp.engine import SessionError


class SessionNode:
    """The node's logic: poses and signals in, goals out, the state kept in a file.

    Args:
        state: The session's state file: loaded if it exists, else made from ``config``.
        config: A study config naming the scenario and variant (used once, to start).
        robot: This robot's index in the session's team.
        scenario: The config's scenario, if its sweep has several.
        variant: The config's variant, if its sweep has several.
    """

    def __init__(
        self,
        state: Path,
        config: Path | None = None,
        robot: int = 0,
        scenario: str | None = None,
        variant: str | None = None,
    ) -> None:
        self.state, self.robot = Path(state), robot
        if self.state.exists():
            self.session = Session.load(self.state)
        elif config is not None:
            self.session = Session.from_config(config, scenario, variant)
            self.session.save(self.state)
        else:
            raise ValueError(f"{state}: no state file, and no config to start one from")
        self.pose: tuple[float, float] | None = None
        self.start_stamp: float | None = None
        #: Why the last signal was not told (None: it was).
        self.refused: str | None = None

    def on_pose(self, x: float, y: float) -> None:
        """The robot's latest position (metres, the workspace's frame)."""
        self.pose = (x, y)

    def goal(self) -> tuple[float, float] | None:
        """The waypoint to publish: the session's next for this robot (None: it is done)."""
        target = self.session.ask(self.robot)
        if target is None:
            return None
        self.session.save(self.state)
        return float(target[0]), float(target[1])

    def on_signal(self, value: float, stamp: float) -> tuple[float, float] | None:
        """A measurement at ``stamp`` (seconds): tell it at the latest pose, then the next goal.

        A value the session refuses (no pose yet, NaN, outside the workspace, ...)
        is not told and leaves the session as it was; :attr:`refused` says why.

        Returns:
            The next goal, or None if the signal was refused or the robot is done.
        """
        self.refused = None
        if self.pose is None:
            self.refused = "no pose received yet"
            return None
        if self.start_stamp is None:
            self.start_stamp = stamp - self.session.clock[self.robot]
        try:
            self.session.tell(self.robot, *self.pose, value, time=stamp - self.start_stamp)
        except SessionError as err:
            self.refused = str(err)
            return None
        self.session.save(self.state)
        return self.goal()


# Messages -------------------------------------------------------------------------------
class MessageTypes(NamedTuple):
    """The ROS message classes the node uses: rclpy's generated ones on a robot, or any
    classes of the same definitions (``rosbags``' typestore, in the tests and offline).

    Each is built with keyword arguments, as both kinds allow.
    """

    PoseStamped: Any
    Header: Any
    Time: Any
    Pose: Any
    Point: Any
    Quaternion: Any
    Float64: Any


def pose_xy(message: Any) -> tuple[float, float]:
    """``(x, y)`` of a ``geometry_msgs/PoseStamped`` (metres, its frame)."""
    position = message.pose.position
    return float(position.x), float(position.y)


def signal_value(message: Any) -> float:
    """The measurement of a ``std_msgs/Float64``."""
    return float(message.data)


def goal_message(types: MessageTypes, goal: tuple[float, float], frame: str, stamp_ns: int) -> Any:
    """The ``geometry_msgs/PoseStamped`` of ``goal`` in ``frame`` at ``stamp_ns``, unrotated."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return types.PoseStamped(
        header=types.Header(stamp=types.Time(sec=sec, nanosec=nanosec), frame_id=frame),
        pose=types.Pose(
            position=types.Point(x=float(goal[0]), y=float(goal[1]), z=0.0),
            orientation=types.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )


# The node ---------------------------------------------------------------------------------
def attach(node: Any, logic: SessionNode, types: MessageTypes, frame: str = "map") -> Any:
    """Wire ``logic`` into ``node``: subscriptions to ``pose`` and ``signal``, goals on
    ``goal_pose``; the first goal (the opening's first waypoint) is published at once.

    Args:
        node: An ``rclpy.node.Node`` (or anything with its ``create_publisher``,
            ``create_subscription``, ``get_clock`` and ``get_logger``).
        logic: The session's side.
        types: The message classes.
        frame: The frame of the goals.

    Returns:
        The goal publisher.
    """
    goals = node.create_publisher(types.PoseStamped, "goal_pose", 10)

    def now_ns() -> int:
        return int(node.get_clock().now().nanoseconds)

    def publish(goal: tuple[float, float] | None) -> None:
        if goal is not None:
            goals.publish(goal_message(types, goal, frame, now_ns()))

    def on_pose(message: Any) -> None:
        logic.on_pose(*pose_xy(message))

    def on_signal(message: Any) -> None:
        value = signal_value(message)
        publish(logic.on_signal(value, now_ns() * 1e-9))
        if logic.refused is not None:
            node.get_logger().warning(f"signal {value} not told: {logic.refused}")

    node.create_subscription(types.PoseStamped, "pose", on_pose, 10)
    node.create_subscription(types.Float64, "signal", on_signal, 10)
    publish(logic.goal())
    return goals


#: What the node needs to run, said when it is missing (no traceback, exit 2).
NEEDS_ROS = (
    "session_node.py: needs ROS 2's Python packages rclpy, geometry_msgs, std_msgs and "
    "builtin_interfaces ({error}); source a ROS 2 installation first (e.g. `source "
    "/opt/ros/jazzy/setup.bash`) and run it again. Without ROS, replay_mcap.py here runs "
    "the same node on a recorded MCAP bag (see README.md here)."
)


def arguments() -> argparse.ArgumentParser:
    """The node's command line (ROS's own arguments, ``--ros-args ...``, pass through)."""
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--state", type=Path, required=True, help="the session's state file")
    p.add_argument("--config", type=Path, help="the study config that starts a session")
    p.add_argument("--robot", type=int, default=0, help="this robot's index in the team")
    p.add_argument("--scenario", help="the config's scenario, if its sweep has several")
    p.add_argument("--variant", help="the config's variant, if its sweep has several")
    p.add_argument("--frame", default="map", help="frame of the goals (map)")
    return p


def main() -> int:
    """Run the node: ``python session_node.py --state robot.session --config study.yaml``.

    Without ROS 2 it says what it needs and returns 2.
    """
    try:
        import rclpy
        from builtin_interfaces.msg import Time
        from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
        from rclpy.node import Node
        from std_msgs.msg import Float64, Header
    except ImportError as err:
        print(NEEDS_ROS.format(error=err), file=sys.stderr)
        return 2
    args, ros_args = arguments().parse_known_args()
    logic = SessionNode(args.state, args.config, args.robot, args.scenario, args.variant)
    types = MessageTypes(PoseStamped, Header, Time, Pose, Point, Quaternion, Float64)
    rclpy.init(args=ros_args)  # pragma: no cover - needs ROS 2 from here on
    node = Node("adaptsamp_session")
    attach(node, logic, types, args.frame)
    try:
        rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
