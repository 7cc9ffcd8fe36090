"""The preset's before/after: the composed "before" study is the study run at variance f."""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd
import pytest

from adaptsamp import run_study

HERE = Path(__file__).resolve().parents[2] / "benchmarks" / "fidelity"
sys.path.insert(0, str(HERE))

from preset_change import KEY, before  # noqa: E402
from sweep import CONFIG  # noqa: E402

TEAM = "{starts: [[4.5, 0]], speed: 3.6, battery_s: 60, sample_time_s: 2.15}"
SMALL = [
    "sweep.sources=[[0, 0], [4, 7]]",
    "sweep.scenarios=[HT, RW]",
    "sweep.variants=[MaxMean, Alpha0.25, MaxVarMaxMean]",
    f"scenarios.HT.team={TEAM}",
    "scenarios.HT.opening={rows: 3, cols: 3}",
    f"scenarios.RW.team={TEAM}",
    "acquisition.threshold=7.0",
]


def _study(out: Path, *overrides: str) -> pd.DataFrame:
    results = run_study(CONFIG, out, jobs=1, overrides=[*SMALL, *overrides], progress=False)
    assert not results.failed
    return results.steps


@pytest.mark.slow
def test_before_is_the_study_at_variance_f(tmp_path: Path) -> None:
    after = _study(tmp_path / "after", "acquisition.variance=y")
    _study(tmp_path / "changed", "acquisition.variance=f", "sweep.variants=[MaxVarMaxMean]")
    reference = _study(tmp_path / "reference", "acquisition.variance=f")
    composed = before(tmp_path / "after", tmp_path / "changed", 3.0).steps
    columns = [c for c in reference.columns if c != "run_id"]
    pd.testing.assert_frame_equal(
        composed[columns].reset_index(drop=True), reference[columns].reset_index(drop=True)
    )
    # The variance changed MaxVarMaxMean's runs only, and did change them here.
    changed = after.groupby(KEY)["variance"].sum() != reference.groupby(KEY)["variance"].sum()
    assert changed.any()
    assert set(changed[changed].index.get_level_values("variant")) == {"MaxVarMaxMean"}
