"""examples/ros2: the node's logic, driven without ROS over a simulated Wi-Fi field."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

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
