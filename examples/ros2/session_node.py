"""A ROS 2 node that plans a robot's samples with an adaptsamp Session.

It subscribes to the robot's pose (``geometry_msgs/PoseStamped``) and to a
signal (``std_msgs/Float64``: a Wi-Fi RSSI, a dose rate, a gas reading); each
signal is told to the session at the latest pose, the state file is written
(so a reboot resumes where it stopped), and the session's next waypoint is
published as the goal (``geometry_msgs/PoseStamped`` on ``goal_pose``, which
Nav2's ``bt_navigator`` takes).

All the logic is :class:`SessionNode`, plain Python with no ROS in it (the
tests drive it without ROS); :func:`main` wraps it in an ``rclpy`` node and is
the only code that imports ``rclpy``. See README.md beside this file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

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


#: What the node needs to run, said when it is missing (no traceback, exit 2).
NEEDS_ROS = (
    "session_node.py: needs ROS 2's Python packages rclpy, geometry_msgs and std_msgs "
    "({error}); source a ROS 2 installation first (e.g. `source /opt/ros/jazzy/setup.bash`) "
    "and run it again. The node's logic, SessionNode, runs without ROS (see README.md here)."
)


def main() -> int:
    """Run the node: ``python session_node.py --state robot.session --config study.yaml``.

    Without ROS 2 it says what it needs and returns 2.
    """
    try:
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from rclpy.node import Node
        from std_msgs.msg import Float64
    except ImportError as err:
        print(NEEDS_ROS.format(error=err), file=sys.stderr)
        return 2
    return _spin(rclpy, Node, PoseStamped, Float64)


def _spin(rclpy, Node, PoseStamped, Float64) -> int:  # pragma: no cover - needs ROS 2
    """The rclpy node around :class:`SessionNode`, until it is shut down."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--state", type=Path, required=True)
    p.add_argument("--config", type=Path)
    p.add_argument("--robot", type=int, default=0)
    p.add_argument("--scenario")
    p.add_argument("--variant")
    p.add_argument("--frame", default="map", help="frame of the goals")
    args, ros_args = p.parse_known_args()
    logic = SessionNode(args.state, args.config, args.robot, args.scenario, args.variant)

    rclpy.init(args=ros_args)
    node = Node("adaptsamp_session")
    goals = node.create_publisher(PoseStamped, "goal_pose", 10)

    def publish(goal: tuple[float, float] | None) -> None:
        if goal is None:
            return
        msg = PoseStamped()
        msg.header.frame_id = args.frame
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y = goal
        msg.pose.orientation.w = 1.0
        goals.publish(msg)

    def on_pose(msg: PoseStamped) -> None:
        logic.on_pose(msg.pose.position.x, msg.pose.position.y)

    def on_signal(msg: Float64) -> None:
        stamp = node.get_clock().now().nanoseconds * 1e-9
        publish(logic.on_signal(float(msg.data), stamp))
        if logic.refused is not None:
            node.get_logger().warning(f"signal {msg.data} not told: {logic.refused}")

    node.create_subscription(PoseStamped, "pose", on_pose, 10)
    node.create_subscription(Float64, "signal", on_signal, 10)
    publish(logic.goal())  # the first waypoint (the opening's)
    try:
        rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
