"""The basics a newcomer reaches for: ``--version``, ``runs`` (a study's run ids), ``plot``
refusing what it cannot draw, undefined values printed as a dash, plural kinds."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pandas as pd
import pytest

from adaptsamp.cli import main
from adaptsamp.study.manifest import read_manifest

QUICK = Path(__file__).resolve().parents[2] / "configs" / "quick.yaml"
#: Four short runs of the quick study: RW and DVP, MaxVar and the baseline, one trial.
SHORT = [
    "sweep.scenarios=[RW, DVP]",
    "sweep.variants=[MaxVar, baseline]",
    "scenarios.RW.team.battery_s=40",
    "scenarios.DVP.team.battery_s=60",
]


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("basics") / "quick"
    argv = ["run", str(QUICK), "--out", str(out), "--jobs", "1", "--quiet"]
    assert main(argv + [a for s in SHORT for a in ("--set", s)]) == 0
    return out


def test_version_is_the_installed_packages():
    done = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "--version"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == f"adaptsamp {version('adaptsamp')}\n"


def test_runs_lists_every_run_of_the_study_in_its_order(study, capsys):
    assert main(["runs", str(study)]) == 0
    lines = capsys.readouterr().out.splitlines()
    entries = read_manifest(study).runs
    assert len(lines) == len(entries) == 4
    for line, entry in zip(lines, entries, strict=True):
        assert line.split()[:5] == [
            entry.run_id,
            "done",
            str(entry.samples),
            entry.scenario,
            entry.variant,
        ]
        assert line.endswith(f"(4, 7)  {entry.trial}")


def test_runs_filters_by_prefix_scenario_and_variant(study, capsys):
    entries = read_manifest(study).runs
    first = entries[0].run_id
    assert main(["runs", str(study), first[:6]]) == 0
    assert [line.split()[0] for line in capsys.readouterr().out.splitlines()] == [
        r.run_id for r in entries if r.run_id.startswith(first[:6])
    ]
    assert main(["runs", str(study), "--scenario", "DVP", "--variant", "MaxVar"]) == 0
    (line,) = capsys.readouterr().out.splitlines()
    assert line.split()[3:5] == ["DVP", "MaxVar"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["zzzz"], "none of its 4 runs has id prefix 'zzzz'"),
        (["--scenario", "HT"], "none of its 4 runs has scenario 'HT' (its scenarios: RW, DVP)"),
        (["--variant", "maxvar"], "(its variants: MaxVar, baseline)"),
    ],
)
def test_runs_refuses_a_filter_that_matches_no_run(study, capsys, argv, message):
    assert main(["runs", str(study), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("adaptsamp: error: ") and message in err


def test_runs_refuses_a_directory_that_is_no_study(tmp_path, capsys):
    assert main(["runs", str(tmp_path)]) == 2
    assert "no manifest.json here; not a study directory" in capsys.readouterr().err


def test_plot_of_a_short_prefix_lists_the_runs_it_matches(study, capsys, tmp_path):
    entries = read_manifest(study).runs
    prefix = entries[0].run_id[:1]
    matching = [r.run_id for r in entries if r.run_id.startswith(prefix)]
    out = tmp_path / "never.png"
    assert main(["plot", prefix, "--study", str(study), "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    word = "run starts" if len(matching) == 1 else "runs start"
    assert err[0] == (
        f"adaptsamp: error: run {prefix!r}: a prefix needs 4 characters at least; "
        f"{len(matching)} {word} so; give more of its id:"
    )
    assert [line.split()[0] for line in err[1:]] == matching
    assert not out.exists()


def test_plot_refuses_a_sample_past_the_runs_end(study, capsys, tmp_path):
    entry = read_manifest(study).runs[0]
    out = tmp_path / "run.png"
    argv = ["plot", entry.run_id[:8], "--study", str(study), "--out", str(out)]
    assert main([*argv, "--at", str(entry.samples + 1)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"adaptsamp: error: --at: run {entry.run_id} has {entry.samples} samples; give a "
        f"sample from 1 to {entry.samples} (or none for its last)\n"
    )
    assert not out.exists()
    assert main([*argv, "--at", str(entry.samples)]) == 0
    assert out.stat().st_size > 0


def test_a_single_runs_std_prints_as_a_dash_and_stays_nan_in_the_csv(study, capsys):
    assert main(["summarize", str(study)]) == 0
    printed = capsys.readouterr().out
    assert "NaN" not in printed and "nan" not in printed
    header, *rows = printed.split("\n\n")[0].splitlines()
    std = header.split().index("rmse_std")
    assert all(row.split()[std] == "\u2013" for row in rows) and len(rows) == 4
    table = pd.read_csv(study / "summary.csv")
    assert table["rmse_std"].isna().all() and table["rmse_mean"].notna().all()


@pytest.mark.parametrize("given", ["variants", "Variant", "VARIANTS"])
def test_list_takes_a_kind_in_the_plural_or_any_case(capsys, given):
    assert main(["list", "variant"]) == 0
    expected = capsys.readouterr().out
    assert main(["list", given]) == 0
    assert capsys.readouterr().out == expected


def test_list_suggests_the_kind_meant(capsys):
    assert main(["list", "varaint"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("adaptsamp: error: unknown kind 'varaint'; did you mean 'variant'?")
    assert err.count("\n") == 1


def test_report_at_past_every_runs_end_is_refused(study, capsys, tmp_path):
    longest = max(r.samples for r in read_manifest(study).runs)
    out = tmp_path / "report"
    argv = ["report", str(study), "--out", str(out), "--quiet", "--at"]
    assert main([*argv, str(longest + 1)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"adaptsamp: error: --at: sample {longest + 1} is past the end of every run (the "
        f"longest has {longest} samples); a run that ends before --at is drawn at its last\n"
    )
    assert not out.exists()
