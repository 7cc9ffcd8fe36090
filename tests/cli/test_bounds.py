"""Work without bounds and wrong keys: what a config may ask for is refused when it is read,
before the sweep is expanded or a run starts, each problem in one line naming its key."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from adaptsamp.acquisition.standard import MAX_DRAWS, MAX_FANTASIES
from adaptsamp.cli import main
from adaptsamp.config.schema import MAX_RUNS
from adaptsamp.robots.team import MAX_ROBOTS
from adaptsamp.study import load_study

QUICK = Path(__file__).resolve().parents[2] / "configs" / "quick.yaml"


def refused(capsys, *argv: str) -> list[str]:
    """``adaptsamp ARGV``'s error lines; it must exit 2 without a traceback."""
    code = main(list(argv))
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, err
    return err.splitlines()


@pytest.mark.slow
def test_a_fifo_as_config_is_refused_not_waited_on(tmp_path):
    fifo = tmp_path / "study.yaml"
    os.mkfifo(fifo)
    for command in (["validate", str(fifo)], ["run", str(fifo), "--out", str(tmp_path / "o")]):
        res = subprocess.run(
            [sys.executable, "-m", "adaptsamp", *command],
            capture_output=True,
            text=True,
            timeout=120,  # it blocked forever, waiting for a writer
        )
        assert res.returncode == 2 and "not a regular file" in res.stderr, res.stderr
    assert not (tmp_path / "o").exists()


def test_a_directory_or_a_device_as_config_is_refused(tmp_path, capsys):
    for path in (tmp_path, Path("/dev/zero")):
        (line,) = refused(capsys, "validate", str(path))
        assert "not a regular file" in line


def test_copies_of_a_source_are_found_before_the_sweep_is_expanded(tmp_path, capsys):
    cfg = yaml.safe_load(QUICK.read_text())
    cfg["sweep"]["sources"] = [[4, 7]] * 30_000
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(cfg))
    lines = refused(capsys, "validate", str(path))
    assert lines[0] == "adaptsamp: error: sweep.sources[1]: the same point as sweep.sources[0]"
    assert len(lines) <= 25  # not 30,000 lines (the runs they make are counted too)


def test_the_run_cap_is_checked_before_expanding(capsys):
    trials = MAX_RUNS // 28 + 1
    (line,) = refused(capsys, "validate", str(QUICK), "--set", f"sweep.trials={trials}")
    assert f"sweep: asks for {28 * trials:,} runs, more than {MAX_RUNS:,}" in line


@pytest.mark.parametrize(
    ("option", "cap"),
    [("num_y_samples", MAX_DRAWS), ("num_mv_samples", MAX_DRAWS), ("num_fantasies", MAX_FANTASIES)],
)
def test_max_value_entropy_draws_are_bounded_at_validation(capsys, option, cap):
    variant = f"sweep.variants=[{{name: MaxValueEntropy, {option}: 100000}}]"
    (line,) = refused(capsys, "validate", str(QUICK), "--set", variant)
    assert f"sweep.variants[0].{option}: must be <= {cap}" in line
    variant = f"sweep.variants=[{{name: MaxValueEntropy, {option}: {cap}}}]"
    load_study(QUICK, [variant])  # the cap itself is valid


def test_the_team_size_is_bounded(capsys):
    starts = [[i % 9, i // 9] for i in range(MAX_ROBOTS + 1)]
    (line,) = refused(
        capsys, "validate", str(QUICK), "--set", f"scenarios.DVP.team.starts={starts}"
    )
    assert f"scenarios.DVP.team.starts: has {MAX_ROBOTS + 1} points" in line
    load_study(QUICK, [f"scenarios.DVP.team.starts={starts[:MAX_ROBOTS]}"])


def test_an_option_given_twice_in_a_team_is_refused_not_overridden(capsys):
    team = "scenarios.HT.team={motion: {name: straight_line, speed: -1}, speed: 3.6}"
    lines = refused(capsys, "validate", str(QUICK), "--set", team)
    assert any("scenarios.HT.team.speed: is given twice" in line for line in lines), lines


def test_a_scenarios_own_model_is_named_at_its_key(capsys):
    model = "scenarios.RW.model={backend: {name: sparse, inducing: 100}}"
    argv = ("validate", str(QUICK), "--set", model, "--set", "workspace.spacing=7")
    (line,) = refused(capsys, *argv)
    assert line.startswith("adaptsamp: error: scenarios.RW.model.backend.inducing: "), line


def test_a_value_the_fields_formula_cannot_take_is_named_at_its_key(capsys):
    (line,) = refused(capsys, "validate", str(QUICK), "--set", "field.reference_distance=1e308")
    assert line == "adaptsamp: error: field.reference_distance: must be <= 1000, got 1e+308"
