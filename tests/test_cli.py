"""The command line end to end: run files, columns, and bad input (exit 2, nothing written)."""

import subprocess
import sys

import pandas as pd
import pytest

from adaptsamp.acquisition import STUDY_VARIANTS
from adaptsamp.cli import main
from tests.conftest import small_study

COLUMNS = [
    "run_id",
    "scenario",
    "variant",
    "source_x",
    "source_y",
    "trial",
    "seed",
    "robot",
    "sample",
    "time_s",
    "x",
    "y",
    "value",
    "rmse",
    "variance",
    "distance",
    "localized",
    "fit_ok",
]


def test_run_writes_one_parquet_per_run(tmp_path, write_config, capsys):
    path = write_config(small_study(["HT", "RW"], STUDY_VARIANTS, battery=30.0))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    files = sorted((out / "runs").glob("*.parquet"))
    assert len(files) == 14
    for f in files:
        df = pd.read_parquet(f)
        assert list(df.columns[: len(COLUMNS) - 11]) == COLUMNS[:7]
        assert set(COLUMNS) <= set(df.columns)
        assert df["run_id"].iloc[0] == f.stem
        assert df["sample"].is_monotonic_increasing and df["distance"].is_monotonic_increasing
        assert df["time_s"].is_monotonic_increasing
        assert df[["rmse", "variance"]].notna().all().all()
    assert not list((out / "runs").glob(".*"))  # no temporary files left behind
    printed = capsys.readouterr().out
    assert "rmse_mean" in printed and "MaxVarMaxMean" in printed


def test_validate_counts_runs(write_config, capsys):
    path = write_config(small_study(["HT", "RW"], ["MaxMean", "baseline"]))
    assert main(["validate", str(path)]) == 0
    assert "4 runs" in capsys.readouterr().out


def test_python_dash_m_entry_point(write_config):
    path = write_config(small_study(["HT"], ["MaxMean"]))
    res = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "validate", str(path)],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0 and "1 runs" in res.stdout


def _bad(cfg_edit):
    cfg = small_study(["HT", "RW"], ["MaxMean"])
    cfg_edit(cfg)
    return cfg


BAD = {
    "unknown top key": (lambda c: c.update(colour="red"), "colour: unknown key"),
    "unknown nested key": (
        lambda c: c["sweep"].update(trails=3),
        "sweep.trails: unknown key",
    ),
    "unknown variant": (
        lambda c: c["sweep"].update(variants=["MaxMeen"]),
        "unknown variant 'MaxMeen'",
    ),
    "unknown scenario": (
        lambda c: c["sweep"].update(scenarios=["XX"]),
        "unknown scenario 'XX'",
    ),
    "unknown field": (
        lambda c: c.update(field={"name": "radon"}),
        "unknown field 'radon'; known: wifi",
    ),
    "unknown field option": (
        lambda c: c.update(field={"name": "wifi", "power": 3}),
        "'power' is not an option",
    ),
    "source outside": (
        lambda c: c["sweep"].update(sources=[[4, 20]]),
        "sweep.sources[0]: [4.0, 20.0] is outside",
    ),
    "start outside": (
        lambda c: c["scenarios"]["HT"]["team"].update(starts=[[-1, 0]]),
        "starts[0]: [-1.0, 0.0] is outside",
    ),
    "zero speed": (
        lambda c: c["scenarios"]["HT"]["team"].update(speed=0),
        "scenarios.HT.team.speed",
    ),
    "negative battery": (
        lambda c: c["scenarios"]["RW"]["team"].update(battery_s=-5),
        "scenarios.RW.team.battery_s",
    ),
    "zero sample time": (
        lambda c: c["scenarios"]["RW"]["team"].update(sample_time_s=0),
        "sample_time_s",
    ),
    "zero noise": (
        lambda c: c.update(field={"name": "wifi", "noise_variance": 0}),
        "noise_variance must be > 0",
    ),
    "bad log base": (
        lambda c: c.update(field={"name": "wifi", "log_base": "2"}),
        "log_base",
    ),
    "bad scale": (
        lambda c: c.update(acquisition={"scale": "log"}),
        "acquisition.scale",
    ),
    "empty sweep": (lambda c: c["sweep"].update(scenarios=[]), "sweep.scenarios"),
    "duplicate variant": (
        lambda c: c["sweep"].update(variants=["MaxVar", "MaxVar"]),
        "duplicate names: MaxVar",
    ),
    "wrong type": (lambda c: c["sweep"].update(trials="five"), "sweep.trials"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_config_exits_2_with_one_message_and_writes_nothing(
    case, tmp_path, write_config, capsys
):
    edit, expected = BAD[case]
    path = write_config(_bad(edit))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def test_yaml_syntax_error(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("sweep:\n  scenarios: [HT\n  variants: x\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "YAML syntax error at line" in err and len(err.strip().splitlines()) == 1


def test_missing_file(tmp_path, capsys):
    assert main(["validate", str(tmp_path / "nope.yaml")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_cli_subprocess_bad_input_has_no_traceback(tmp_path, write_config):
    path = write_config(_bad(lambda c: c.update(colour="red")))
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "adaptsamp",
            "run",
            str(path),
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2
    assert res.stderr.strip() == "adaptsamp: error: colour: unknown key"
