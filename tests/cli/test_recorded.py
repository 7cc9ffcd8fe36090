"""``adaptsamp map`` and ``adaptsamp replay`` end to end: files, bags = CSV, bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest
import yaml
from matplotlib.image import imread

from adaptsamp.cli import main
from adaptsamp.study import execute, expand, parse_study
from tests.conftest import small_study
from tests.recorded.recordings import Walk, walk_bag, wifi_walk


@pytest.fixture
def walk() -> Walk:
    return wifi_walk()


BAG_TOPICS = ["--pose-topic", "/robot/pose", "--value-topic", "/wifi/rssi"]


def test_map_writes_the_map_its_summary_and_its_figure(tmp_path, walk, capsys):
    data = tmp_path / "walk.csv"
    frame = walk.frame()
    frame.loc[3, "value"] = float("nan")
    frame.loc[5, "x"] = 20.0
    frame.to_csv(data, index=False)
    out = tmp_path / "out"
    code = main(["map", str(data), "--out", str(out), "--x", "0", "9", "--y", "0", "14"])
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == ["map.json", "map.parquet", "map.png"]
    grid = pd.read_parquet(out / "map.parquet")
    assert list(grid.columns) == ["x", "y", "mean", "variance"] and len(grid) == 150
    assert grid[["mean", "variance"]].notna().all().all() and (grid["variance"] > 0).all()
    summary = json.loads((out / "map.json").read_text())
    assert summary["records"] == 40 and summary["used"] == 38
    assert summary["rejected"] == {"non-finite value": 1, "outside the workspace": 1}
    assert summary["workspace"]["candidates"] == 150
    assert summary["hyperparameters"]["fit_ok"] is True
    assert summary["hyperparameters"]["lengthscale_m"] > 0
    assert imread(out / "map.png").shape[0] > 300
    printed = capsys.readouterr().out
    assert "40 records, 38 used, 2 left out (1 non-finite value, 1 outside the workspace)" in (
        printed
    )
    assert "lengthscale" in printed


def test_map_takes_a_study_configs_model_section(tmp_path, walk, capsys):
    data = tmp_path / "walk.csv"
    walk.frame().to_csv(data, index=False)
    config = tmp_path / "study.yaml"
    study = small_study(["RW"], ["MaxVar"])
    study["model"] = {"backend": {"name": "sparse", "inducing": 100, "learn": "bound"}}
    config.write_text(yaml.safe_dump(study))
    by_config, summary = _map(tmp_path, "config", data, "--config", str(config))
    assert summary["backend"] == "sparse"
    assert "40 distinct positions, mapped by the sparse backend" in capsys.readouterr().out
    by_set, again = _map(
        tmp_path, "set", data, "--set", "model.backend={name: sparse, inducing: 100, learn: bound}"
    )
    pd.testing.assert_frame_equal(by_set, by_config, check_exact=True)
    fast, exact = _map(
        tmp_path, "fast", data, "--config", str(config), "--set", "model.backend=fast"
    )
    assert exact["backend"] == "fast" and not fast.equals(by_config)


def _map(tmp_path, name, data, *extra):
    out = tmp_path / name
    assert main(["map", str(data), "--out", str(out), "--spacing", "0.5", *extra]) == 0
    return pd.read_parquet(out / "map.parquet"), json.loads((out / "map.json").read_text())


def test_ros2_and_ros1_bags_map_to_the_same_result_as_the_csv(tmp_path, walk):
    csv = tmp_path / "walk.csv"
    walk.frame().to_csv(csv, index=False)
    ros2 = walk_bag(tmp_path / "walk_ros2", walk)
    ros1 = walk_bag(tmp_path / "walk.bag", walk)
    from_csv, csv_summary = _map(tmp_path, "csv", csv)
    for name, bag in (("ros2", ros2), ("ros1", ros1)):
        from_bag, bag_summary = _map(tmp_path, name, bag, *BAG_TOPICS)
        pd.testing.assert_frame_equal(from_bag, from_csv, check_exact=True)
        assert bag_summary["hyperparameters"] == csv_summary["hyperparameters"]
        assert bag_summary["workspace"] == csv_summary["workspace"]
        assert bag_summary["used"] == csv_summary["used"] == 40
        assert bag_summary["format"] == name
        assert bag_summary["reader"]["pose_topic"] == "/robot/pose"


def _recorded_run(tmp_path, variant):
    spec = expand(parse_study(small_study(["RW"], [variant], battery=60.0)))[0]
    frame = execute(spec)
    path = tmp_path / "run.parquet"
    frame.to_parquet(path, index=False)
    return frame, path


def test_replay_writes_its_table_and_summary(tmp_path, capsys):
    frame, run = _recorded_run(tmp_path, "MaxVar")
    out = tmp_path / "replay"
    area = ["--x", "0", "9", "--y", "0", "14"]
    code = main(["replay", str(run), "--variant", "MaxVar", "--out", str(out), "--quiet", *area])
    assert code == 0
    table = pd.read_parquet(out / "replay.parquet")
    adaptive = (frame["phase"] == "adaptive").to_numpy()[1:]
    assert table["same_candidate"].to_numpy()[:-1][adaptive].all()
    summary = json.loads((out / "replay.json").read_text())
    assert summary["steps"] == len(frame) and summary["compared"] == len(frame) - 1
    assert summary["same_candidate"] >= adaptive.sum()
    printed = capsys.readouterr().out
    assert f"with MaxVar: {len(frame)} steps" in printed and "wrote" in printed
    # Without --out it only prints.
    assert main(["replay", str(run), "--variant", "MaxMean", "--quiet", *area]) == 0
    assert "with MaxMean" in capsys.readouterr().out


@pytest.fixture
def files(tmp_path, walk):
    """Good and bad inputs, by name."""
    made = {}
    made["csv"] = tmp_path / "walk.csv"
    walk.frame().to_csv(made["csv"], index=False)
    made["bag"] = walk_bag(tmp_path / "walk.bag", walk)
    made["ros2"] = walk_bag(tmp_path / "walk_ros2", walk)
    made["empty"] = tmp_path / "empty.csv"
    made["empty"].write_text("")
    made["columns"] = tmp_path / "columns.csv"
    made["columns"].write_text("x,y,rssi\n1,2,-50\n")
    made["text"] = tmp_path / "text.csv"
    made["text"].write_text("x,y,value\n1,2,-50\n3,four,-51\n")
    made["png"] = tmp_path / "picture.csv"
    made["png"].write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00")
    made["corrupt"] = tmp_path / "corrupt.parquet"
    made["corrupt"].write_bytes(b"PAR1 this is not really parquet PAR1")
    made["dir"] = tmp_path / "a-file"
    made["dir"].write_text("not a directory")
    made["line"] = tmp_path / "line.csv"
    made["line"].write_text("x,y,value\n2,1,-50\n2,2,-55\n2,3,-52\n2,4,-60\n")
    return made


BAD = {
    "bag without the topics": (
        ["map", "{bag}", "--pose-topic", "/odom", "--value-topic", "/wifi/rssi"],
        "walk.bag: no topic '/odom'; the bag's topics: /robot/pose "
        "(geometry_msgs/msg/PoseStamped, 40 messages); /wifi/rssi",
    ),
    "ros2 bag without the topics": (
        ["map", "{ros2}", "--pose-topic", "/robot/pose", "--value-topic", "/rssi"],
        "walk_ros2: no topic '/rssi'; the bag's topics: /robot/pose",
    ),
    "bag without --pose-topic": (
        ["map", "{bag}", "--value-topic", "/wifi/rssi"],
        "--pose-topic: required for a bag; the topics of",
    ),
    "missing columns": (
        ["map", "{columns}"],
        "columns.csv: missing column value (needs x, y, value; optional time, robot); "
        "its columns: x, y, rssi",
    ),
    "text in a numeric column": (
        ["map", "{text}"],
        "text.csv, line 3, column 'y': 'four' is not a number",
    ),
    "empty file": (["map", "{empty}"], "empty.csv: the file is empty"),
    "foreign file": (["map", "{png}"], "picture.csv: not a CSV file (it holds binary data)"),
    "corrupt parquet": (["map", "{corrupt}"], "corrupt.parquet: not a Parquet file, or a corrupt"),
    "missing file": (["map", "{tmp}/nope.parquet"], "nope.parquet: no such file or directory"),
    "zero spacing": (
        ["map", "{csv}", "--spacing", "0"],
        "--spacing: must be > 0",
    ),
    "negative spacing": (["map", "{csv}", "--spacing", "-1"], "--spacing: must be > 0"),
    "nan spacing": (["map", "{csv}", "--spacing", "nan"], "--spacing: not a finite number: 'nan'"),
    "inf spacing": (["map", "{csv}", "--spacing", "inf"], "--spacing: not a finite number: 'inf'"),
    "text spacing": (["map", "{csv}", "--spacing", "1m"], "--spacing: not a number: '1m'"),
    "tiny spacing": (["map", "{csv}", "--spacing", "0.001"], "--spacing: 0.001 m gives"),
    "nan x": (["map", "{csv}", "--x", "0", "nan"], "--x: not a finite number: 'nan'"),
    "reversed y": (["map", "{csv}", "--y", "14", "0"], "--y: must be LOW HIGH with LOW < HIGH"),
    "nan max-dt": (["map", "{bag}", "--max-dt", "nan"], "--max-dt: not a finite number"),
    "zero max-dt": (
        ["map", "{bag}", "--max-dt", "0", "--pose-topic", "/robot/pose"],
        "--max-dt: must be > 0",
    ),
    "bad stamps": (["map", "{bag}", "--stamps", "gps"], "--stamps: must be 'header'"),
    "bag option on a csv": (
        ["map", "{csv}", "--pose-topic", "/pose"],
        "--pose-topic: not an option of csv files",
    ),
    "zero refit": (["map", "{csv}", "--set", "model.refit_every=0"], "model.refit_every: must be"),
    "unknown backend": (
        ["map", "{csv}", "--set", "model.backend=nope"],
        "model.backend: unknown map_backend 'nope'",
    ),
    "not a model key": (
        ["map", "{csv}", "--set", "sweep.trials=2"],
        "--set sweep: without --config only the model's keys can be set (model.*)",
    ),
    "missing config": (["map", "{csv}", "--config", "{tmp}/nope.yaml"], "nope.yaml: "),
    "bad backend option": (
        ["replay", "{csv}", "--variant", "MaxVar", "--set", "model.backend.name=sparse"]
        + ["--set", "model.backend.inducing=400"],
        "model.backend.inducing: 400 inducing points for 140 candidates",
    ),
    "out is a file": (["map", "{csv}", "--out", "{dir}"], "--out: "),
    "unknown variant": (
        ["replay", "{csv}", "--variant", "MaxVariance"],
        "unknown variant 'MaxVariance'; known:",
    ),
    "baseline variant": (
        ["replay", "{csv}", "--variant", "baseline"],
        "variant 'baseline' is not adaptive",
    ),
    "bad scale": (
        ["replay", "{csv}", "--variant", "MaxVar", "--option", "scale=log"],
        "--option scale: must be 'raw' or 'minmax'",
    ),
    "inf threshold": (
        ["replay", "{csv}", "--variant", "MaxVarMaxMean", "--option", "threshold=.inf"],
        "--option threshold: must be a finite number",
    ),
    "nan threshold": (
        ["replay", "{csv}", "--variant", "MaxVarMaxMean", "--option", "threshold=.nan"],
        "--option threshold: must be a finite number",
    ),
    "negative threshold": (
        ["replay", "{csv}", "--variant", "MaxVarMaxMean", "--option", "threshold=-1"],
        "--option threshold: must be > 0",
    ),
    "unknown variant option": (
        ["replay", "{csv}", "--variant", "UCB", "--option", "alpha=1"],
        "--option alpha: not an option of this variant",
    ),
    "malformed option": (
        ["replay", "{csv}", "--variant", "UCB", "--option", "beta"],
        "--option 'beta': expected KEY=VALUE",
    ),
    "zero start": (
        ["replay", "{csv}", "--variant", "MaxVar", "--start", "0"],
        "--start: must be > 0",
    ),
    "replay of an empty file": (["replay", "{empty}", "--variant", "MaxVar"], "the file is empty"),
    "start past the end": (
        ["replay", "{csv}", "--variant", "MaxVar", "--start", "600"],
        "--start: 600 is past the recording's last measurement (",
    ),
    "collinear data": (["map", "{line}"], "line.csv: every usable measurement has x = 2 (they"),
    "an x range no float spans": (
        ["map", "{csv}", "--x", "-1e308", "1e308"],
        "--x: must be >= -10000000, got -1e+308",
    ),
    "a huge x range": (
        ["map", "{csv}", "--x", "-1e300", "1e300"],
        "--x: must be >= -10000000, got -1e+300",
    ),
}


def test_a_value_too_large_for_a_map_is_left_out_and_counted(tmp_path, capsys, recwarn):
    data = tmp_path / "big.csv"
    data.write_text("x,y,value\n1,1,-50\n2,3,-55\n5,2,1e308\n4,4,-60\n")
    assert main(["map", str(data), "--out", str(tmp_path / "o")]) == 0
    assert not [w for w in recwarn if "matplotlib" in str(w.filename)]
    out = capsys.readouterr().out
    assert "4 records, 3 used, 1 left out (1 value beyond +-1e+100)" in out
    assert "1e+308" not in (tmp_path / "o" / "map.json").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, files, capsys, case):
    template, message = BAD[case]
    names = {k: str(v) for k, v in files.items()} | {"tmp": str(tmp_path)}
    argv = [a.format(**names) for a in template]
    out = tmp_path / "never"
    if "--out" not in argv:
        argv += ["--out", str(out)]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("adaptsamp: error: ") and err.count("\n") == 1, err
    assert message in err, err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.slow
def test_bad_input_from_the_shell_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,value\n1,2,loud\n")
    res = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "map", str(bad), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2
    assert (
        res.stderr == f"adaptsamp: error: {bad}, line 2, column 'value': 'loud' is not a number\n"
    )
    assert not (tmp_path / "o").exists()
