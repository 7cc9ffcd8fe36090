"""The sensitivity sweep runs real studies of its config keys and tabulates every choice."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from adaptsamp.study import expand, load_results, load_study

HERE = Path(__file__).resolve().parents[2] / "benchmarks" / "fidelity"
sys.path.insert(0, str(HERE))

from choices import CHOICES  # noqa: E402
from sweep import CONFIG, main  # noqa: E402

TEAM = "{starts: [[4.5, 0]], speed: 3.6, battery_s: 30, sample_time_s: 2.15}"
SMALL = [
    "sweep.sources=[[0, 0]]",
    "sweep.scenarios=[HT, RW]",
    "sweep.variants=[MaxMean, MaxVar, baseline]",
    f"scenarios.HT.team={TEAM}",
    "scenarios.HT.opening={rows: 3, cols: 3}",
    f"scenarios.RW.team={TEAM}",
]


@pytest.mark.parametrize("name", sorted(CHOICES))
def test_every_choice_is_a_valid_config(name):
    study = load_study(CONFIG, list(CHOICES[name].overrides))
    assert len(expand(study)) == 140


def test_the_choices_are_distinct_settings():
    settings = [frozenset(c.overrides) for c in CHOICES.values()]
    assert len(set(settings)) == len(settings)


@pytest.mark.slow
def test_sweep_runs_and_tabulates_every_choice(tmp_path: Path, capsys) -> None:
    names = ["default", "libgp-fixed-y", "not-here"]
    argv = ["--choices", *names, "--n2", "--out", str(tmp_path)]
    main([*argv, *(a for o in SMALL for a in ("--set", o))])
    text = (tmp_path / "fidelity.md").read_text()
    assert text == capsys.readouterr().out
    header = next(line for line in text.splitlines() if line.startswith("| # |"))
    assert header == "| # | finding | " + " | ".join(names) + " |"
    findings = [line for line in text.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert len(findings) == 9
    assert all(f"`{o}`" in text for o in CHOICES["libgp-fixed-y"].overrides)
    # Real study directories, one per choice and exponent.
    fixed = load_results(tmp_path / "n3" / "libgp-fixed-y").steps
    assert fixed["lengthscale"].nunique() == 1
    assert load_results(tmp_path / "n2" / "default").steps["scenario"].unique().tolist() == [
        "HT",
        "RW",
    ]
    here = load_results(tmp_path / "n3" / "not-here").steps
    for _, run in here[here["phase"] == "adaptive"].groupby("run_id"):
        legs = run[["x", "y"]].diff().abs().sum(axis=1).iloc[1:]
        assert (legs > 0).all()  # never measures twice in a row where it stands
    # Run again: every study is complete, nothing is run, the same table.
    main([*argv, *(a for o in SMALL for a in ("--set", o))])
    assert capsys.readouterr().out == text
