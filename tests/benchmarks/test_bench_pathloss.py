"""The path-loss benchmark's config and its reading of run tables (figures not asserted)."""

import math

import pandas as pd
import pytest

from adaptsamp.study import expand, load_study
from benchmarks.bench_pathloss import CONFIG, MEANS, at_sample, source_errors, specs


@pytest.mark.parametrize("mean", list(MEANS.values()))
def test_the_config_gives_both_maps_the_same_runs(mean):
    runs = specs(mean, 3)
    assert [s.seed for s in runs] == [
        s.seed for s in expand(load_study(CONFIG, ["sweep.trials=3"]))
    ]
    assert runs[0].field.name == "wifi_walls" and len(runs[0].field.options["walls"]) == 3
    given = runs[0].model.backend.options["mean"]
    assert (given if isinstance(given, str) else given.name) == mean


def test_source_errors_read_the_estimate_against_the_true_source_at_a_sample():
    frame = pd.DataFrame(
        {
            "sample": [1, 2],
            "source_x": [4.0, 4.0],
            "source_y": [7.0, 7.0],
            "source_estimate_x": [1.0, 4.3],
            "source_estimate_y": [3.0, 7.4],
        }
    )
    assert source_errors([frame], 2) == [pytest.approx(0.5)]
    assert source_errors([frame], 3) == []  # the run ended before
    assert at_sample(frame, 1)["source_estimate_x"] == 1.0
    assert source_errors([frame], 1) == [pytest.approx(math.hypot(3, 4))]
