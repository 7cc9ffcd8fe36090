"""ROS 2 bags stored as MCAP, through ``adaptsamp map`` and ``replay`` as the other formats."""

import re

import pandas as pd
import pytest
from rosbags.rosbag2 import StoragePlugin

from adaptsamp.cli import main
from tests.recorded.recordings import walk_bag, wifi_walk

TOPICS = ["--pose-topic", "/robot/pose", "--value-topic", "/wifi/rssi"]
AREA = ["--x", "0", "9", "--y", "0", "14"]


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """One walk as a ROS 2 bag twice: SQLite storage and MCAP storage (written by rosbags)."""
    root = tmp_path_factory.mktemp("bags")
    walk = wifi_walk(30)
    sqlite = walk_bag(root / "sqlite", walk, storage=StoragePlugin.SQLITE3)
    mcap = walk_bag(root / "mcap", walk, storage=StoragePlugin.MCAP)
    return next(sqlite.glob("*.db3")), next(mcap.glob("*.mcap"))


@pytest.mark.parametrize("command", ["map", "replay"])
def test_an_mcap_bag_maps_and_replays_as_its_sqlite_twin(tmp_path, bags, command):
    extra = ["--variant", "MaxVar"] if command == "replay" else []
    tables = []
    for bag in bags:
        out = tmp_path / bag.suffix[1:]
        assert main([command, str(bag), *TOPICS, *AREA, *extra, "--out", str(out)]) == 0
        tables.append(pd.read_parquet(out / f"{command}.parquet"))
    pd.testing.assert_frame_equal(tables[0], tables[1])
    assert len(tables[1]) == (150 if command == "map" else 30)


def test_an_mcap_bag_without_its_topics_lists_them(tmp_path, bags, capsys):
    out = tmp_path / "out"
    topics = ["--pose-topic", "/odom", "--value-topic", "/wifi/rssi"]
    code = main(["map", str(bags[1]), *topics, "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no topic '/odom'" in err and "/robot/pose" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "the file is empty"),
        (b"\x89MCAP0\r\n" + b"\x00" * 40, "not a whole MCAP file"),
        (b"x,y,value\n1,2,3\n", "not an MCAP file"),
    ],
)
def test_a_malformed_mcap_is_one_line_and_nothing_written(tmp_path, capsys, data, message):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(data)
    out = tmp_path / "out"
    assert main(["map", str(bad), *TOPICS, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("adaptsamp: error:") and "\n" not in err, err
    assert "Traceback" not in err
    assert re.search(message, err), err
    assert not out.exists()


def test_a_cut_mcap_bag_is_refused(tmp_path, bags, capsys):
    whole = bags[1].read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole[: len(whole) // 2])
    assert main(["map", str(cut), *TOPICS, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "cut.mcap" in err and "\n" not in err and "Traceback" not in err
