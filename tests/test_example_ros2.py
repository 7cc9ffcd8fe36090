"""examples/ros2: the node's logic, driven without ROS over a simulated Wi-Fi field."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest
import torch
import yaml

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.workspace import Workspace
from tests.conftest import small_study

NODE = Path(__file__).parent.parent / "examples" / "ros2" / "session_node.py"


def load_node():
    spec = importlib.util.spec_from_file_location("session_node", NODE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_node_tells_signals_at_the_pose_and_publishes_the_next_goal(tmp_path):
    node_module = load_node()
    config = tmp_path / "robot.yaml"
    config.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar"])))
    state = tmp_path / "robot.session"
    node = node_module.SessionNode(state, config)
    assert "rclpy" not in sys.modules
    field = WiFiPathLoss(Workspace().bounds, source=(4.0, 7.0))
    generator = torch.Generator().manual_seed(3)

    assert node.on_signal(-50.0, 100.0) is None and node.refused == "no pose received yet"
    goal, stamp = node.goal(), 100.0
    for _ in range(8):
        # The robot stops near its goal, not on it, and measures there.
        x, y = min(goal[0] + 0.05, 9.0), max(goal[1] - 0.05, 0.0)
        node.on_pose(x, y)
        stamp += 4.0
        value = float(field(torch.tensor([x, y], dtype=torch.float64), generator=generator))
        goal = node.on_signal(value, stamp)
        assert goal is not None and node.refused is None
    assert node.session.num_samples == 8
    assert node.session.clock[0] == 28.0  # seconds since the first signal (7 x 4 s)

    node.on_pose(50.0, 3.0)  # off the map: refused, the session unchanged
    assert node.on_signal(-50.0, stamp + 1) is None and "outside the workspace" in node.refused
    assert node.on_signal(math.nan, stamp + 1) is None

    rebooted = node_module.SessionNode(state)  # no config needed: the state file is loaded
    assert rebooted.session.num_samples == 8
    assert rebooted.goal() == goal


@pytest.mark.slow
def test_the_node_without_ros_says_what_it_needs_and_exits_2():
    import subprocess

    if importlib.util.find_spec("rclpy") is not None:
        import pytest

        pytest.skip("ROS 2 is installed here: the node would start")
    for args in (["--help"], ["--state", "robot.session"]):
        done = subprocess.run(
            [sys.executable, str(NODE), *args], capture_output=True, text=True, timeout=120
        )
        assert done.returncode == 2, done.stderr
        assert "Traceback" not in done.stderr and done.stdout == ""
        assert done.stderr.startswith("session_node.py: needs ROS 2's Python packages rclpy")
        assert "No module named 'rclpy'" in done.stderr


# The ROS side, without ROS: ROS's own message definitions (rosbags' typestore, serialised to
# CDR and back as on the wire) over a stand-in for rclpy's Node: the transport is the only
# part not real.
def ros_types(node_module):
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.LATEST)
    names = {
        "PoseStamped": "geometry_msgs/msg/PoseStamped",
        "Header": "std_msgs/msg/Header",
        "Time": "builtin_interfaces/msg/Time",
        "Pose": "geometry_msgs/msg/Pose",
        "Point": "geometry_msgs/msg/Point",
        "Quaternion": "geometry_msgs/msg/Quaternion",
        "Float64": "std_msgs/msg/Float64",
    }
    return store, node_module.MessageTypes(**{k: store.types[v] for k, v in names.items()})


class Wire:
    """rclpy's side of a node: topics carry CDR bytes, as DDS does; a clock; a logger."""

    def __init__(self, store):
        self.store, self.ns, self.warnings = store, 100 * 10**9, []
        self.published: list[bytes] = []
        self.callbacks = {}

    # The rclpy.node.Node interface the node uses.
    def create_publisher(self, msgtype, topic, qos):
        assert topic == "goal_pose" and qos == 10
        wire = self

        class Publisher:
            def publish(self, message):
                wire.published.append(wire.store.serialize_cdr(message, message.__msgtype__))

        return Publisher()

    def create_subscription(self, msgtype, topic, callback, qos):
        self.callbacks[topic] = (msgtype.__msgtype__, callback)

    def get_clock(self):
        wire = self

        class Clock:
            def now(self):
                return type("Now", (), {"nanoseconds": wire.ns})()

        return Clock()

    def get_logger(self):
        return type("Logger", (), {"warning": lambda _, text: self.warnings.append(text)})()

    # What the robot's other nodes do.
    def send(self, topic, message):
        msgtype, callback = self.callbacks[topic]
        callback(self.store.deserialize_cdr(self.store.serialize_cdr(message, msgtype), msgtype))

    def goals(self):
        return [
            self.store.deserialize_cdr(raw, "geometry_msgs/msg/PoseStamped")
            for raw in self.published
        ]


def test_goal_messages_are_ros_pose_stamped_on_the_wire():
    node_module = load_node()
    store, types = ros_types(node_module)
    message = node_module.goal_message(types, (4.5, 3.25), "odom", 12_500_000_000)
    raw = store.serialize_cdr(message, "geometry_msgs/msg/PoseStamped")
    back = store.deserialize_cdr(raw, "geometry_msgs/msg/PoseStamped")
    assert node_module.pose_xy(back) == (4.5, 3.25)
    assert (back.header.frame_id, back.header.stamp.sec, back.header.stamp.nanosec) == (
        "odom",
        12,
        500_000_000,
    )
    assert back.pose.orientation.w == 1.0
    assert node_module.signal_value(types.Float64(data=-61.5)) == -61.5


def test_the_node_on_rclpy_s_interface_tells_signals_and_publishes_goals(tmp_path):
    node_module = load_node()
    store, types = ros_types(node_module)
    config = tmp_path / "robot.yaml"
    config.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar"])))
    logic = node_module.SessionNode(tmp_path / "robot.session", config)
    wire = Wire(store)
    node_module.attach(wire, logic, types, frame="map")
    assert set(wire.callbacks) == {"pose", "signal"} and len(wire.published) == 1
    field = WiFiPathLoss(Workspace().bounds, source=(4.0, 7.0))
    generator = torch.Generator().manual_seed(3)
    for _ in range(5):
        goal = node_module.pose_xy(wire.goals()[-1])
        wire.send("pose", node_module.goal_message(types, goal, "map", wire.ns))
        wire.ns += 4 * 10**9
        value = float(field(torch.tensor(goal, dtype=torch.float64), generator=generator))
        wire.send("signal", types.Float64(data=value))
    assert logic.session.num_samples == 5 and len(wire.published) == 6
    told = [e[2:4] for e in logic.session.events if e[0] == "tell"]
    assert [node_module.pose_xy(g) for g in wire.goals()[:5]] == [tuple(t) for t in told]
    assert wire.goals()[-1].header.stamp.sec == wire.ns // 10**9
    wire.send("pose", node_module.goal_message(types, (50.0, 3.0), "map", wire.ns))
    wire.send("signal", types.Float64(data=-50.0))
    assert len(wire.published) == 6 and "outside the workspace" in wire.warnings[-1]
    assert logic.session.num_samples == 5


# The offline path: a recorded ROS 2 MCAP bag replayed through the same node, without ROS.
REPLAY = NODE.parent / "replay_mcap.py"


def replay(*args):
    import subprocess

    return subprocess.run(
        [sys.executable, str(REPLAY), *map(str, args)], capture_output=True, text=True, timeout=240
    )


@pytest.mark.slow
def test_replay_mcap_runs_a_recorded_bag_through_the_node(tmp_path):
    import json

    from rosbags.rosbag2 import StoragePlugin

    from adaptsamp import Session
    from adaptsamp.recorded.mcap_files import read_log
    from tests.recorded.recordings import walk_bag, wifi_walk

    walk = wifi_walk(12)
    bag = walk_bag(tmp_path / "flight", walk, storage=StoragePlugin.MCAP)
    (file,) = bag.glob("*.mcap")
    config = tmp_path / "robot.yaml"
    config.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar"])))
    state, log = tmp_path / "replay.session", tmp_path / "replay.mcap"
    topics = ["--pose-topic", "/robot/pose", "--value-topic", "/wifi/rssi"]
    done = replay(file, "--config", config, "--state", state, *topics, "--log", log)
    assert done.returncode == 0, done.stderr
    lines = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(lines) == 13 and all(line["told"] for line in lines[1:])
    session = Session.load(state)
    assert session.num_samples == 12
    told = [e[2:5] for e in session.events if e[0] == "tell"]
    assert [list(t[:2]) for t in told] == walk.points.tolist()  # each at its pose, 10 ms before
    assert [t[2] for t in told] == walk.values.tolist()
    assert len(read_log(log).samples) == 12


@pytest.mark.slow
def test_replay_mcap_refuses_a_bag_without_its_topics(tmp_path):
    from rosbags.rosbag2 import StoragePlugin

    from tests.recorded.recordings import walk_bag, wifi_walk

    bag = walk_bag(tmp_path / "flight", wifi_walk(3), storage=StoragePlugin.MCAP)
    config = tmp_path / "robot.yaml"
    config.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar"])))
    topics = ["--pose-topic", "/odom", "--value-topic", "/wifi/rssi"]
    done = replay(bag, "--config", config, "--state", tmp_path / "s.session", *topics)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip().count("\n") == 0
    assert "no topic '/odom'; the bag's topics: /robot/pose" in done.stderr
