"""The command line end to end: run files, columns, and bad input (exit 2, nothing written)."""

import json
import subprocess
import sys
from pathlib import Path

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


@pytest.mark.slow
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
    "negative rival margin": (
        lambda c: c.update(model={"backend": {"rival_margin": -1}}),
        "model.backend.rival_margin: must be >= 0, got -1",
    ),
    "more inducing points than candidates": (
        lambda c: c.update(model={"backend": {"name": "sparse", "inducing": 1000}}),
        "model.backend.inducing: 1,000 inducing points for 150 candidates",
    ),
    "inducing grid beyond memory": (
        lambda c: c.update(
            workspace={"x": [0, 400], "y": [0, 400], "spacing": 1},
            model={"backend": {"name": "auto", "inducing": 100_000}},
        ),
        "model.backend.inducing: 100,000 inducing points need 447.0 GiB for their",
    ),
    "unknown way to learn the sparse map's hyperparameters": (
        lambda c: c.update(model={"backend": {"name": "auto", "learn": "guess"}}),
        "model.backend.learn",
    ),
    "NaN inducing points": (
        lambda c: c.update(model={"backend": {"name": "auto", "inducing": float("nan")}}),
        "model.backend.inducing",
    ),
    "zero auto threshold": (
        lambda c: c.update(model={"backend": {"name": "auto", "threshold": 0}}),
        "model.backend.threshold",
    ),
    "infinite surprise residual": (
        lambda c: c.update(model={"surprise_residual": float("inf")}),
        "model.surprise_residual",
    ),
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
        # The known names are the built-in wifi and whatever plugins are installed.
        "unknown field 'radon'; known: ",
    ),
    "unknown field option": (
        lambda c: c.update(field={"name": "wifi", "power": 3}),
        "field.power: unknown key",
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
        "field.noise_variance",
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


@pytest.mark.slow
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
    (line,) = res.stderr.strip().splitlines()
    assert line.startswith("adaptsamp: error: colour: unknown key; known keys: acquisition, ")
    assert "scenarios, seed, sweep" in line


def test_validate_applies_set_overrides(write_config, capsys):
    path = write_config(small_study(["HT", "RW"], ["MaxMean", "baseline"]))
    assert main(["validate", str(path), "--set", "sweep.trials=3", "--set", "seed=4"]) == 0
    out = capsys.readouterr().out
    assert "12 runs (2 scenarios x 2 variants x 1 sources x 3 trials)" in out


def test_run_with_set_overrides_changes_the_runs(tmp_path, write_config):
    path = write_config(small_study(["HT"], ["MaxMean"], battery=20.0))
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["run", str(path), "--out", str(a), "--quiet", "--executor", "serial"]) == 0
    args = ["--quiet", "--executor", "serial", "--set", "seed=8", "--set", "sweep.trials=2"]
    assert main(["run", str(path), "--out", str(b), *args]) == 0
    manifest = json.loads((b / "manifest.json").read_text())
    assert manifest["config"]["seed"] == 8 and manifest["config"]["sweep"]["trials"] == 2
    assert len(list((b / "runs").glob("*.parquet"))) == 2
    assert not {p.name for p in (a / "runs").iterdir()} & {p.name for p in (b / "runs").iterdir()}


def test_schema_is_the_json_schema_of_a_study(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["title"] == "StudyConfig" and schema["required"] == ["sweep"]
    assert {"seed", "field", "scenarios", "sweep"} <= set(schema["properties"])
    assert schema["additionalProperties"] is False


def test_summarize_rebuilds_the_tables_from_the_run_files(tmp_path, write_config, capsys):
    path = write_config(small_study(["HT", "RW"], ["MaxMean", "baseline"], battery=20.0))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--executor", "serial"]) == 0
    tables = {name: (out / name).read_text() for name in ["summary.csv", "localization.csv"]}
    for name in tables:
        (out / name).unlink()
    capsys.readouterr()
    assert main(["summarize", str(out)]) == 0
    assert {name: (out / name).read_text() for name in tables} == tables
    assert "rmse_mean" in capsys.readouterr().out
    # With a run file gone, the tables cover the others, say so, and exit 1.
    next((out / "runs").glob("*.parquet")).unlink()
    assert main(["summarize", str(out)]) == 1
    assert "1 of 4 runs have no good run file" in capsys.readouterr().err
    assert pd.read_csv(out / "summary.csv")["runs"].sum() == 3


def test_summarize_a_directory_that_holds_no_study(tmp_path, capsys):
    assert main(["summarize", str(tmp_path)]) == 2
    assert "no manifest.json here" in capsys.readouterr().err


BAD_ARGS = {
    "zero jobs": (["--jobs", "0"], "--jobs: must be a whole number >= 1, got 0"),
    "negative jobs": (["--jobs", "-2"], "--jobs: must be a whole number >= 1, got -2"),
    "jobs not a number": (["--jobs", "many"], "argument --jobs: invalid int value: 'many'"),
    "unknown executor": (
        ["--executor", "ray"],
        "--executor: unknown executor 'ray'; known: dask, process, serial",
    ),
    "misspelt executor": (["--executor", "proces"], "did you mean 'process'?"),
    "dask without scheduler": (
        ["--executor", "dask"],
        "--scheduler: the dask executor needs a scheduler address",
    ),
    "scheduler without dask": (
        ["--scheduler", "tcp://127.0.0.1:8786"],
        "--scheduler: only the dask executor takes a scheduler address",
    ),
    "set without value": (["--set", "seed"], "--set 'seed': expected key.path=value"),
    "set bad yaml": (["--set", "sweep.trials=[2"], "the value is not valid YAML"),
    "set unknown key": (["--set", "sweep.trails=2"], "sweep.trails: unknown key"),
    "set wrong type": (["--set", "seed=abc"], "seed: must be a whole number, got 'abc'"),
    "set empty sweep": (["--set", "sweep.variants=[]"], "sweep.variants: must have at least 1"),
    "set duplicate variants": (
        ["--set", "sweep.variants=[MaxVar, MaxVar]"],
        "sweep.variants: duplicate names: MaxVar",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_ARGS))
def test_bad_run_arguments_exit_2_with_one_message_and_write_nothing(
    case, tmp_path, write_config, capsys
):
    extra, expected = BAD_ARGS[case]
    path = write_config(small_study(["HT"], ["MaxMean"]))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("where", ["out", "out/sub"])
def test_an_out_that_is_a_file_exits_2(where, tmp_path, write_config, capsys):
    path = write_config(small_study(["HT"], ["MaxMean"]))
    (tmp_path / "out").write_text("not a directory")
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["run", str(path), "--out", str(tmp_path / where), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"adaptsamp: error: --out {tmp_path / where}: "), err
    assert err.rstrip().endswith("is a file, not a directory"), err
    assert len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert (tmp_path / "out").read_text() == "not a directory"


@pytest.mark.parametrize(
    "override,expected",
    [
        ("scenarios.RW.opening.samples=-3", "scenarios.RW.opening.samples"),
        ("scenarios.DVP.opening.step=0", "scenarios.DVP.opening.step"),
        ("scenarios.HT.opening.rows=1", "scenarios.HT.opening.rows"),
        ("scenarios.FVP.partition={name: voronoi, fixed: 3}", "scenarios.FVP.partition.fixed"),
        ("scenarios.FVP.team.batery_s=3", "scenarios.FVP.team.batery_s: unknown team key"),
    ],
)
def test_bad_scenario_options_exit_2(override, expected, capsys):
    quick = Path(__file__).parents[2] / "configs" / "quick.yaml"
    assert main(["validate", str(quick), "--set", override]) == 2
    err = capsys.readouterr().err
    assert expected in err and len(err.strip().splitlines()) == 1


def test_every_problem_is_printed_one_line_each_and_nothing_is_written(
    tmp_path, write_config, capsys
):
    cfg = small_study(["HT", "RW"], ["MaxMean"])
    cfg["sweep"]["scenario"] = cfg["sweep"].pop("scenarios")
    cfg.update(seed="three", model={"priors": "yes"})
    out = tmp_path / "out"
    assert main(["run", str(write_config(cfg)), "--out", str(out)]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "adaptsamp: error: sweep.scenario: unknown key; did you mean 'scenarios'?",
        "adaptsamp: error: seed: must be a whole number, got 'three'",
        "adaptsamp: error: model.priors: must be true or false, got 'yes'",
        "adaptsamp: error: sweep.scenarios: required, but missing",
    ]
    assert not out.exists()


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--set", "field.path_loss_exponent=.nan"], "field.path_loss_exponent: must be a finite"),
        (["--set", "field.noise_variance=.nan"], "field.noise_variance: must be a finite number"),
        (["--set", "seed=1:30"], "seed: must be a whole number, got '1:30'"),
        (["--set", "run.max_samples=0"], "run.max_samples: must be > 0, got 0"),
        (["--grace", "nan"], "--grace: must be a number of seconds >= 0, got nan"),
        (["--grace", "-1"], "--grace: must be a number of seconds >= 0, got -1.0"),
    ],
)
def test_nan_and_other_bad_values_from_the_command_line_exit_2(
    extra, expected, tmp_path, write_config, capsys
):
    out = tmp_path / "out"
    path = write_config(small_study(["HT"], ["MaxMean"]))
    assert main(["run", str(path), "--out", str(out), *extra]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert expected in line and not out.exists()


#: One file with problems of every stage of validation: key typos, a bad value, a team
#: key misspelt and a source outside the workspace.
EVERY_STAGE = """\
name: broken
feild: {name: wifi}
scenarios:
  DVP:
    team: {battery_s: -5, sped: 0.5}
sweep:
  scenarios: [DVP]
  variants: [MaxVar]
  sources: [[40, 7]]
  trails: 2
"""


@pytest.mark.slow
def test_validate_reports_the_problems_of_every_stage_in_one_pass(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text(EVERY_STAGE)
    res = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "validate", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2, res.stderr
    assert res.stderr.splitlines() == [
        "adaptsamp: error: sweep.trails: unknown key; did you mean 'trials'?",
        "adaptsamp: error: feild: unknown key; did you mean 'field'?",
        "adaptsamp: error: scenarios.DVP.team.sped: unknown team key; known: starts, "
        "sample_time_s, motion, cost, speed, battery_s; did you mean 'speed'?",
        "adaptsamp: error: scenarios.DVP.team.battery_s: must be > 0, got -5",
        "adaptsamp: error: sweep.sources[0]: [40.0, 7.0] is outside the workspace",
    ]
    assert "Traceback" not in res.stderr and res.stdout == ""
