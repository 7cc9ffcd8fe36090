"""The plume study: run files and the localisation table report every source and all found."""

from pathlib import Path

import pandas as pd
import pytest
import torch

from adaptsamp import run_study
from adaptsamp.metrics import sources_found
from adaptsamp.runs import build
from adaptsamp.study import expand, load_study

CONFIG = Path(__file__).resolve().parents[3] / "configs" / "plume.yaml"
#: Short batteries, so the test runs in seconds: one UAV, and the three UGVs of DVP.
SHORT = [
    "scenarios.RW.team={starts: [[4.5, 0]], speed: 3.6, battery_s: 110, sample_time_s: 2.15}",
    "scenarios.DVP.team={starts: [[3, 2], [3, 10], [7, 7]], speed: 0.8, battery_s: 110,"
    " sample_time_s: 3.2}",
    "sweep.variants=[Alpha0.5, MaxVar]",
]


@pytest.fixture(scope="module")
def plume_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("plume")
    return run_study(CONFIG, out=out, jobs=1, overrides=SHORT, progress=False)


def test_localisation_columns_cover_every_source(plume_study):
    table = pd.read_csv(plume_study.out / "localization.csv")
    assert list(table.columns) == [
        "scenario", "variant", "checkpoint", "runs", "ended_before",
        "accuracy_pct", "found_0_pct", "found_1_pct", "all_found_pct",
    ]  # fmt: skip
    assert len(table) == 4 * 7  # (RW, DVP) x 2 variants x 7 checkpoints
    for column in ("found_0_pct", "found_1_pct", "all_found_pct"):
        assert table[column].between(0, 100).all()
    # All found is never more than either source alone.
    assert (table["all_found_pct"] <= table[["found_0_pct", "found_1_pct"]].min(axis=1)).all()


def test_run_files_have_a_column_per_source(plume_study):
    steps = plume_study.steps
    assert steps["run_id"].nunique() == 4
    assert (steps["all_found"] == (steps["found_0"] & steps["found_1"])).all()
    assert steps["found_0"].dtype == bool and "found_2" not in steps
    # Not vacuous: some runs find a source at some sample, and miss one at others.
    assert steps["found_0"].any() and steps["found_1"].any() and not steps["all_found"].all()


def test_found_flags_are_the_final_maps_own(plume_study):
    specs = {(r.scenario, r.variant.title): r for r in expand(load_study(CONFIG, SHORT))}
    sim = build(specs[("RW", "Alpha0.5")])
    record = sim.run()
    mean = sim.map.predict().mean
    expected = sources_found(mean, sim.candidates, sim.sources).tolist()
    assert list(record.rows[-1].found) == expected
    frame = plume_study.steps[plume_study.steps["run_id"] == specs[("RW", "Alpha0.5")].run_id]
    assert frame[["found_0", "found_1"]].iloc[-1].tolist() == expected


def test_three_radiation_sources(tmp_path):
    field = "field={name: radiation, sources: [[1, 1], [8, 7], [3, 13]], strengths: [80, 50, 120]}"
    results = run_study(
        CONFIG,
        out=tmp_path / "radiation",
        jobs=1,
        overrides=[*SHORT, field, "sweep.scenarios=[RW]", "sweep.variants=[MaxVar]"],
        progress=False,
    )
    columns = list(results.localization.columns)
    assert columns[-4:] == ["found_0_pct", "found_1_pct", "found_2_pct", "all_found_pct"]
    assert {"found_0", "found_1", "found_2", "all_found"} <= set(results.steps.columns)
    assert torch.equal(
        build(expand(load_study(CONFIG, [*SHORT, field]))[0]).sources,
        torch.tensor([[1.0, 1.0], [8.0, 7.0], [3.0, 13.0]], dtype=torch.float64),
    )


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("field.wind_speed=.nan", "field.wind_speed: must be a finite number, got .nan"),
        ("field.wind_speed=0", "field.wind_speed: must be > 0, got 0"),
        ("field.release_rates=[1, .inf]", "field.release_rates[1]: must be a finite number"),
        ("field.release_rates=[1]", "field.release_rates: has 1 values for 2 sources"),
        ("field.sources=[[2, 2], [3, .nan]]", "field.sources[1][1]: must be a finite number"),
        ("field.sources=[[2, 2], [9.5, 3]]", "field.sources[1]: [9.5, 3.0] is outside"),
        ("field.sources=[[2, 2], [2, 2]]", "field.sources[1]: [2.0, 2.0] repeats"),
        ("field.dispersion_y=[0.4]", "field.dispersion_y[1]: missing: the list has 1 item"),
        ("field.background=yes", "field.background: must be a number, got 'yes'"),
        ("field.wind_speed='2'", "field.wind_speed: must be a number, got '2'"),
        ("field={name: radiation, attenuation: -1}", "field.attenuation: must be >= 0, got -1"),
        ("field.colour=red", "field.colour: unknown key"),
    ],
)
def test_bad_options_exit_2_naming_the_key_and_write_nothing(tmp_path, capsys, setting, message):
    from adaptsamp.cli import main

    out = tmp_path / "out"
    assert main(["run", str(CONFIG), "--out", str(out), "--quiet", "--set", setting]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"adaptsamp: error: {message}"), err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


@pytest.mark.slow
def test_the_report_labels_the_plume_in_its_unit_and_refuses_a_wifi_comparison(
    plume_study, tmp_path
):
    import subprocess
    import sys

    from adaptsamp.report import open_study
    from adaptsamp.report.timeseries import metrics_figure

    study = open_study(plume_study.out)
    assert study.units == {"RW": "g/m³", "DVP": "g/m³"}
    assert metrics_figure([study], "RW").axes[0].get_ylabel() == "RMSE (g/m³)"
    # A Wi-Fi study of the same scenarios: comparing dBm with g/m³ is refused, exit 2.
    quick = CONFIG.parent / "quick.yaml"
    wifi = tmp_path / "quick"
    short = ["sweep.scenarios=[RW]", "sweep.variants=[MaxVar]", "scenarios.RW.team.battery_s=40"]
    run_study(quick, out=wifi, jobs=1, overrides=short, progress=False)
    cli = [sys.executable, "-m", "adaptsamp", "report", str(wifi), str(plume_study.out)]
    done = subprocess.run([*cli, "--quiet"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == (
        "adaptsamp: error: cannot compare 'quick' and 'plume': their fields' values are in "
        "different units (RW: dBm in 'quick', g/m³ in 'plume'); an RMSE or a variance in "
        "one unit is no measure of one in another: report each study on its own"
    )
    assert "Traceback" not in done.stderr and done.stdout == ""
