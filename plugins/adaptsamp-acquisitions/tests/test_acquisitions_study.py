"""The acquisitions study: TravelCost travels less than its inner variant, and qUCB keeps a
DVP team apart where UCB crowds it."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from adaptsamp import run_study
from adaptsamp.study import execute, expand, load_study
from adaptsamp.study.storage import run_path, write_run

CONFIG = Path(__file__).resolve().parents[3] / "configs" / "acquisitions.yaml"
TRAVEL = "TravelCost(inner=Alpha0.25, per_metre=0.2)"
#: Shorter batteries, so the test runs in seconds; both trials of both scenarios.
SHORT = ["scenarios.RW.team.battery_s=150", "scenarios.DVP.team.battery_s=200"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("acquisitions")
    return run_study(CONFIG, out=out, jobs=1, overrides=SHORT, progress=False)


def final_rows(steps: pd.DataFrame) -> pd.DataFrame:
    return (
        steps.sort_values("sample")
        .groupby("run_id")
        .tail(1)
        .set_index(["scenario", "trial", "variant"])
    )


def nearest_pending(run: pd.DataFrame) -> list[float]:
    """For each adaptive choice of a robot, the distance from its target to the nearest
    target another robot was heading to when it chose."""
    run = run.sort_values(["time_s", "robot"])
    heading = {r: rows[["time_s", "x", "y"]].to_numpy() for r, rows in run.groupby("robot")}
    out = []
    for robot, rows in run.groupby("robot"):
        times, targets = rows["time_s"].to_numpy(), rows[["x", "y"]].to_numpy()
        adaptive = rows["phase"].to_numpy() == "adaptive"
        for k in range(len(rows) - 1):
            if not adaptive[k]:
                continue
            others = []
            for other, legs in heading.items():
                later = legs[legs[:, 0] > times[k]]
                if other != robot and len(later):
                    others.append(later[0, 1:])
            if others:
                out.append(float(np.min(np.linalg.norm(np.array(others) - targets[k + 1], axis=1))))
    return out


@pytest.mark.slow
def test_the_study_writes_the_usual_tables(study):
    assert study.ok and len(study.manifest.runs) == 16
    assert set(study.summary["variant"]) == {"Alpha0.25", TRAVEL, "UCB", "qUCB"}
    for name in ("manifest.json", "summary.csv", "localization.csv"):
        assert (study.out / name).is_file()


def test_travel_cost_travels_less_per_sample_than_its_inner_variant(study):
    final = final_rows(study.steps)
    per_sample = final["distance"] / final["sample"]
    for scenario in ("RW", "DVP"):
        for trial in (0, 1):
            # Common random numbers: the same walk and noise, so a paired comparison.
            wrapped = per_sample[scenario, trial, TRAVEL]
            inner = per_sample[scenario, trial, "Alpha0.25"]
            assert wrapped < 0.75 * inner, (scenario, trial, wrapped, inner)
            assert (
                final.loc[(scenario, trial, TRAVEL), "sample"]
                >= final.loc[(scenario, trial, "Alpha0.25"), "sample"]
            )


def test_batch_ucb_keeps_the_team_apart(study):
    steps = study.steps[study.steps["scenario"] == "DVP"]
    for trial in (0, 1):
        gaps = {
            variant: nearest_pending(
                steps[(steps["variant"] == variant) & (steps["trial"] == trial)]
            )
            for variant in ("UCB", "qUCB")
        }
        assert min(len(g) for g in gaps.values()) > 30
        assert np.median(gaps["qUCB"]) > 2 * np.median(gaps["UCB"]), gaps


def test_runs_are_the_same_bit_for_bit(study, tmp_path):
    specs = [
        s
        for s in expand(load_study(CONFIG, SHORT))
        if s.scenario == "DVP" and s.trial == 0 and s.variant.name in ("qUCB", "TravelCost")
    ]
    assert len(specs) == 2
    for spec in specs:  # again, in this process, against the pool worker's file
        write_run(execute(spec), tmp_path, spec.run_id, {})  # the workers' writer
        written = study.out / "runs" / f"{spec.run_id}.parquet"
        assert run_path(tmp_path, spec.run_id).read_bytes() == written.read_bytes()
