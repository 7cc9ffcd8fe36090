"""The ROS 2 node offline: a recorded bag (MCAP, or any ROS 2 bag) replayed through its logic.

No ROS installation is needed: the bag is read with ``rosbags``, and each message
goes to the node's own handlers in the order the bag recorded them, as
``rclpy`` would deliver them on the robot: a pose (``geometry_msgs/PoseStamped``)
moves the robot, a signal (``std_msgs/Float64``) is told to the session at the
latest pose, and the next goal is printed, one JSON line per signal. The
session's state file is written as on the robot (a rerun with another state
file replays the mission against another config), and ``--log`` writes the
mission's MCAP log (``adaptsamp.mcap_log``) for Foxglove or ``adaptsamp map``.

    python examples/ros2/replay_mcap.py rosbag2_2024_05_01/ --config lab.yaml \\
        --state replay.session --pose-topic /amcl_pose --value-topic /wifi/rssi

Bad input (a bag without the topics, of other message types, not a bag) exits 2
with one line.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.typesys import Stores, get_typestore

sys.path.insert(0, str(Path(__file__).parent))
from session_node import SessionNode, pose_xy, signal_value  # noqa: E402

POSE = "geometry_msgs/msg/PoseStamped"
SIGNAL = "std_msgs/msg/Float64"


def arguments() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("bag", type=Path, help="a ROS 2 bag: its directory or its .mcap/.db3 file")
    p.add_argument("--state", type=Path, required=True, help="the session's state file")
    p.add_argument("--config", type=Path, help="the study config that starts a session")
    p.add_argument("--pose-topic", required=True, help=f"the robot's pose ({POSE})")
    p.add_argument("--value-topic", required=True, help=f"the signal ({SIGNAL})")
    p.add_argument("--robot", type=int, default=0, help="the robot's index in the team")
    p.add_argument("--scenario", help="the config's scenario, if its sweep has several")
    p.add_argument("--variant", help="the config's variant, if its sweep has several")
    p.add_argument("--log", type=Path, help="also write the mission's MCAP log here")
    return p


class BadBag(Exception):
    """The bag cannot be replayed; ``str(err)`` says why."""


def _connections(reader: AnyReader, topic: str, msgtype: str) -> list[Any]:
    topics = {name: info.msgtype for name, info in reader.topics.items()}
    if topic not in topics:
        listed = ", ".join(f"{n} ({t})" for n, t in sorted(topics.items())) or "none"
        raise BadBag(f"no topic {topic!r}; the bag's topics: {listed}")
    if topics[topic] != msgtype:
        raise BadBag(f"topic {topic!r} is {topics[topic]}, not {msgtype}")
    return [c for c in reader.connections if c.topic == topic]


def replay(args: argparse.Namespace, out: Any = sys.stdout) -> SessionNode:
    """Replay ``args.bag`` through the node; one JSON line per signal on ``out``."""
    logic = SessionNode(args.state, args.config, args.robot, args.scenario, args.variant)
    log = None  # a log of this replay alone: a state resumed logs its calls so far first
    if args.log is not None:
        from adaptsamp.mcap_log import SessionLog

        log = SessionLog(logic.session, args.log, {"bag": str(args.bag)})
    try:
        with AnyReader([args.bag], default_typestore=get_typestore(Stores.LATEST)) as reader:
            poses = _connections(reader, args.pose_topic, POSE)
            signals = _connections(reader, args.value_topic, SIGNAL)
            first = logic.goal()
            print(json.dumps({"goal": first}), file=out)
            for connection, received_ns, raw in reader.messages(connections=poses + signals):
                message = reader.deserialize(raw, connection.msgtype)
                if connection.topic == args.pose_topic:
                    logic.on_pose(*pose_xy(message))
                    continue
                value = signal_value(message)
                goal = logic.on_signal(value, received_ns * 1e-9)
                line = {"value": value, "told": logic.refused is None, "goal": goal}
                if logic.refused is not None:
                    line["refused"] = logic.refused
                print(json.dumps(line), file=out)
                if log is not None:
                    log.sync()
    except (AnyReaderError, OSError, ValueError, KeyError) as err:
        raise BadBag(f"not a readable ROS 2 bag ({err})") from None
    finally:
        if log is not None:
            log.close()
    return logic


def main(argv: list[str] | None = None) -> int:
    """Replay a bag; 0 when done, 2 on bad input (one line, no traceback)."""
    args = arguments().parse_args(argv)
    try:
        logic = replay(args)
    except BadBag as err:
        print(f"replay_mcap.py: {args.bag}: {err}", file=sys.stderr)
        return 2
    except ValueError as err:  # a config or state file refused (adaptsamp says which, how)
        print(f"replay_mcap.py: {err}", file=sys.stderr)
        return 2
    summary = {"samples": logic.session.num_samples, "state": str(args.state)}
    print(json.dumps(summary), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
