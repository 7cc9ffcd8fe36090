"""What-if replay: on a simulated run's own rows it picks exactly the run's targets."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from adaptsamp.recorded import RecordingError, VariantOptionError, read_recording, replay, survey
from adaptsamp.recorded.replay import planner
from adaptsamp.study import execute, expand, parse_study
from tests.conftest import small_study

STUDY_AREA = {"x": (0.0, 9.0), "y": (0.0, 14.0), "spacing": 1.0}


def recorded_run(tmp_path, scenario, variant, battery=90.0):
    """A simulated run, recorded as its run table, read back as a recording."""
    spec = expand(parse_study(small_study([scenario], [variant], battery=battery)))[0]
    frame = execute(spec)
    path = tmp_path / f"{scenario}-{variant}.parquet"
    frame.to_parquet(path, index=False)
    return frame, survey(read_recording(path), **STUDY_AREA)


@pytest.mark.parametrize(
    ("scenario", "variant"),
    [("RW", "MaxVar"), ("RW", "Alpha0.5"), ("HT", "MaxMean"), ("HT", "MaxVarMaxMean")],
)
def test_replay_picks_exactly_the_targets_the_run_picked(tmp_path, scenario, variant):
    frame, walked = recorded_run(tmp_path, scenario, variant)
    opening = int((frame["phase"] == "opening").sum())
    # MaxVarMaxMean remembers its switch: ask it first where the run first did.
    result = replay(walked, variant=variant, start=opening if variant == "MaxVarMaxMean" else 1)
    table = result.table
    assert len(table) == len(frame)
    adaptive = (frame["phase"] == "adaptive").to_numpy()[1:]  # row k + 1 chosen after row k
    assert adaptive.sum() >= 10
    chosen = table[["choice_x", "choice_y"]].to_numpy()[:-1][adaptive]
    taken = frame[["x", "y"]].to_numpy()[1:][adaptive]
    np.testing.assert_array_equal(chosen, taken)
    assert (table["distance"].to_numpy()[:-1][adaptive] == 0).all()
    assert table["same_candidate"].to_numpy()[:-1][adaptive].all()
    assert pd.isna(table["next_step"].iloc[-1]) and np.isnan(table["distance"].iloc[-1])


def test_a_different_variant_chooses_differently_and_the_summary_says_so(tmp_path):
    frame, walked = recorded_run(tmp_path, "RW", "MaxMean")
    result = replay(walked, variant="MaxVar")
    s = result.summary()
    assert s["steps"] == len(frame) and s["compared"] == len(frame) - 1
    assert s["same_candidate"] < s["compared"]
    assert s["distance_m"]["median"] > 0
    assert s["variant"] == "MaxVar" and s["data"]["used"] == len(frame)
    assert "with MaxVar" in result.describe() and "median" in result.describe()


def test_start_leaves_the_first_steps_unasked(tmp_path):
    _, walked = recorded_run(tmp_path, "RW", "MaxVar", battery=40.0)
    table = replay(walked, variant="MaxVar", start=4).table
    assert table["choice"].isna().tolist()[:4] == [True, True, True, False]
    assert not table["same_candidate"].iloc[:3].any()
    assert (
        replay(walked, "MaxVar").table["choice"].iloc[3:].tolist()
        == table["choice"].iloc[3:].tolist()
    )


def test_in_a_team_the_next_measurement_is_the_same_robots(tmp_path):
    path = tmp_path / "team.csv"
    rows = [(0, 0.0, 0.0), (1, 9.0, 14.0), (0, 1.0, 0.0), (1, 8.0, 14.0), (0, 2.0, 0.0)]
    pd.DataFrame(
        {
            "robot": [r for r, _, _ in rows],
            "x": [x for _, x, _ in rows],
            "y": [y for _, _, y in rows],
            "value": [-50.0, -60.0, -51.0, -61.0, -52.0],
        }
    ).to_csv(path, index=False)
    table = replay(survey(read_recording(path), **STUDY_AREA), variant="MaxVar").table
    assert table["next_step"].tolist()[:3] == [3, 4, 5]
    assert table["next_x"].tolist()[:3] == [1.0, 8.0, 2.0]
    assert table["next_step"].isna().tolist()[3:] == [True, True]


def test_the_baseline_unknown_variants_and_bad_options_are_refused():
    with pytest.raises(RecordingError, match="'baseline' is not adaptive"):
        planner("baseline")
    with pytest.raises(RecordingError, match="unknown variant 'MaxVariance'.*did you mean"):
        planner("MaxVariance")
    with pytest.raises(VariantOptionError, match="must be > 0") as err:
        planner({"name": "MaxVarMaxMean", "threshold": -1.0})
    assert err.value.option == "threshold"
    with pytest.raises(VariantOptionError, match="not an option of this variant"):
        planner({"name": "UCB", "scale": "raw"})


def test_a_variant_with_options_is_replayed_under_its_title(tmp_path):
    _, walked = recorded_run(tmp_path, "RW", "MaxVar", battery=40.0)
    result = replay(walked, variant={"name": "UCB", "beta": 9.0})
    assert result.variant == "UCB(beta=9)"
    assert result.summary()["variant"] == "UCB(beta=9)"
