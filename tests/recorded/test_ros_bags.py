"""ROS 1 and ROS 2 bags written with rosbags: message types, time pairing, bad bags."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin

from adaptsamp.recorded import OptionError, RecordingError, read_recording
from adaptsamp.recorded.ros_bags import UNPAIRED, nearest_in_time
from tests.recorded.recordings import NS, walk_bag, write_bag

TOPICS = {"pose_topic": "/robot/pose", "value_topic": "/wifi/rssi"}


def test_nearest_in_time_picks_the_closest_pose_and_the_earlier_on_a_tie():
    poses = np.array([0, 10, 20, 30], dtype=np.int64)
    values = np.array([-5, 1, 6, 15, 29, 100, 10], dtype=np.int64)
    pick, gap = nearest_in_time(poses, values)
    assert pick.tolist() == [0, 0, 1, 1, 3, 3, 1]
    assert gap.tolist() == [5, 1, 4, 5, 1, 70, 0]
    one, gap1 = nearest_in_time(np.array([7], dtype=np.int64), values)
    assert one.tolist() == [0] * len(values) and gap1.tolist() == [12, 6, 1, 8, 22, 93, 3]


@pytest.mark.parametrize("bag", ["walk.bag", "walk_ros2"])
def test_a_bag_gives_the_walk_back(tmp_path, walk, bag):
    path = walk_bag(tmp_path / bag, walk)
    rec = read_recording(path, **TOPICS)
    assert rec.format == ("ros1" if bag.endswith(".bag") else "ros2")
    np.testing.assert_array_equal(rec.points, walk.points)
    np.testing.assert_array_equal(rec.values, walk.values)
    np.testing.assert_allclose(rec.times, walk.times, rtol=0, atol=1e-9)
    assert rec.dropped == {} and rec.settings["poses"] == len(walk.values)


@pytest.mark.parametrize(
    ("storage", "suffix"), [(StoragePlugin.SQLITE3, ".db3"), (StoragePlugin.MCAP, ".mcap")]
)
def test_a_ros2_storage_file_is_read_like_its_directory(tmp_path, walk, storage, suffix):
    path = walk_bag(tmp_path / "walk_ros2", walk, storage=storage)
    (file,) = path.glob(f"*{suffix}")
    for where in (path, file):
        rec = read_recording(where, **TOPICS)
        assert rec.format == "ros2"
        np.testing.assert_array_equal(rec.values, walk.values)
        np.testing.assert_array_equal(rec.points, walk.points)


def _pairs(tmp_path, name, max_dt=None, stamps=None):
    # Poses every second at x = 0, 1, 2, ...; values near some of them, one far from all.
    poses = [(k * NS, k * NS, float(k), 0.0) for k in range(5)]
    values = [
        (int(0.1 * NS), 1.0),  # -> pose 0
        (int(1.6 * NS), 2.0),  # -> pose 2 (0.4 s) rather than pose 1 (0.6 s)
        (int(2.5 * NS), 3.0),  # tie between poses 2 and 3 -> the earlier, 2
        (int(9.0 * NS), 4.0),  # 5 s after the last pose
        (int(3.9 * NS), 5.0),  # -> pose 4
    ]
    path = write_bag(tmp_path / name, poses, values)
    return read_recording(path, **TOPICS, max_dt=max_dt, stamps=stamps)


@pytest.mark.parametrize("name", ["pairs.bag", "pairs"])
def test_values_pair_with_the_nearest_pose_and_far_ones_are_dropped(tmp_path, name):
    rec = _pairs(tmp_path, name, max_dt=0.5)
    assert rec.values.tolist() == [1.0, 2.0, 3.0, 5.0]
    assert rec.points[:, 0].tolist() == [0.0, 2.0, 2.0, 4.0]
    assert rec.dropped == {UNPAIRED: 1}
    assert rec.records == 5
    tight = _pairs(tmp_path, "tight" + name, max_dt=0.2)  # 0.4 s and 0.5 s gaps now too far
    assert tight.values.tolist() == [1.0, 5.0] and tight.dropped == {UNPAIRED: 3}


def test_header_stamps_win_over_receive_times_unless_told(tmp_path):
    # Received late (10 s later) but stamped at the time of the measurement.
    poses = [(10 * NS + k * NS, k * NS, float(k), 0.0) for k in range(3)]
    values = [(int(1.05 * NS), 7.0)]
    path = write_bag(tmp_path / "late", poses, values)
    rec = read_recording(path, **TOPICS)
    assert rec.points.tolist() == [[1.0, 0.0]]
    with pytest.raises(RecordingError, match="no value of '/wifi/rssi' has a pose"):
        read_recording(path, **TOPICS, stamps="receive")


def test_a_zero_header_stamp_falls_back_to_the_receive_time(tmp_path):
    poses = [(k * NS, 0, float(k), 0.0) for k in range(3)]
    path = write_bag(tmp_path / "unset", poses, [(int(2.01 * NS), 7.0)])
    assert read_recording(path, **TOPICS).points.tolist() == [[2.0, 0.0]]


@pytest.mark.parametrize(
    "pose_type",
    [
        "geometry_msgs/msg/PoseWithCovarianceStamped",
        "nav_msgs/msg/Odometry",
        "geometry_msgs/msg/PointStamped",
        "geometry_msgs/msg/Pose",
    ],
)
@pytest.mark.parametrize("value_type", ["std_msgs/msg/Float32", "std_msgs/msg/Int32"])
@pytest.mark.parametrize("bag", ["types.bag", "types"])
def test_pose_and_value_message_types(tmp_path, pose_type, value_type, bag):
    poses = [(k * NS, k * NS, 0.5 * k, 2.0 * k) for k in range(4)]
    values = [(k * NS + 1000, -40.0 - k) for k in range(4)]
    path = write_bag(tmp_path / bag, poses, values, pose_type=pose_type, value_type=value_type)
    rec = read_recording(path, **TOPICS)
    assert rec.points.tolist() == [[0.5 * k, 2.0 * k] for k in range(4)]
    assert rec.values.tolist() == [-40.0, -41.0, -42.0, -43.0]


@pytest.mark.parametrize("bag", ["bad.bag", "bad"])
def test_a_bag_without_the_named_topics_lists_its_topics(tmp_path, walk, bag):
    path = walk_bag(tmp_path / bag, walk, extra_topics=[("/camera/info", "std_msgs/msg/String")])
    with pytest.raises(RecordingError) as err:
        read_recording(path, pose_topic="/odom", value_topic="/wifi/rssi")
    message = str(err.value)
    assert "no topic '/odom'; the bag's topics:" in message
    assert "/robot/pose (geometry_msgs/msg/PoseStamped, 40 messages)" in message
    assert "/wifi/rssi (std_msgs/msg/Float64, 40 messages)" in message
    assert "/camera/info (std_msgs/msg/String, 0 messages)" in message
    with pytest.raises(RecordingError, match="topic '/camera/info' has no messages"):
        read_recording(path, pose_topic="/robot/pose", value_topic="/camera/info")
    with pytest.raises(OptionError, match="required for a bag; the topics of") as missing:
        read_recording(path, value_topic="/wifi/rssi")
    assert missing.value.option == "pose_topic"


def test_topics_of_the_wrong_type_are_refused(tmp_path, walk):
    path = walk_bag(tmp_path / "w.bag", walk)
    with pytest.raises(RecordingError, match="'/wifi/rssi' is std_msgs/msg/Float64, not a pose"):
        read_recording(path, pose_topic="/wifi/rssi", value_topic="/wifi/rssi")
    with pytest.raises(RecordingError, match="PoseStamped, which has no numeric 'data' field"):
        read_recording(path, pose_topic="/robot/pose", value_topic="/robot/pose")


def test_foreign_empty_and_corrupt_bags(tmp_path, walk):
    text = tmp_path / "notes.bag"
    text.write_text("x,y,value\n1,2,3\n")
    with pytest.raises(RecordingError, match="notes.bag: not a readable ROS 1 bag"):
        read_recording(text, **TOPICS)
    empty = tmp_path / "empty.bag"
    empty.write_bytes(b"")
    with pytest.raises(RecordingError, match="empty.bag: the file is empty"):
        read_recording(empty, **TOPICS)
    whole = walk_bag(tmp_path / "whole.bag", walk)
    cut = tmp_path / "cut.bag"
    cut.write_bytes(whole.read_bytes()[:300])
    with pytest.raises(RecordingError, match="cut.bag: not a readable ROS 1 bag"):
        read_recording(cut, **TOPICS)
    folder = tmp_path / "folder"
    folder.mkdir()
    with pytest.raises(RecordingError, match="folder: not a readable ROS 2 bag"):
        read_recording(folder, **TOPICS)
    ros2 = walk_bag(tmp_path / "r2", walk)
    (ros2 / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    with pytest.raises(RecordingError, match="r2: not a readable ROS 2 bag"):
        read_recording(ros2, **TOPICS)


@pytest.mark.parametrize(
    ("options", "option", "message"),
    [
        ({"max_dt": float("nan")}, "max_dt", "finite number"),
        ({"max_dt": float("inf")}, "max_dt", "finite number"),
        ({"max_dt": 0.0}, "max_dt", "must be > 0"),
        ({"stamps": "gps"}, "stamps", "'header' or 'receive'"),
    ],
)
def test_bad_bag_options_name_the_option(tmp_path, walk, options, option, message):
    path = walk_bag(tmp_path / "w.bag", walk)
    with pytest.raises(OptionError, match=message) as err:
        read_recording(path, **TOPICS, **options)
    assert err.value.option == option


def test_bag_options_are_refused_for_tables(tmp_path, walk):
    path = tmp_path / "w.csv"
    walk.frame().to_csv(path, index=False)
    with pytest.raises(OptionError, match="not an option of csv files") as err:
        read_recording(path, pose_topic="/pose")
    assert err.value.option == "pose_topic"
