"""summary.csv and localization.csv, recomputed by hand from the run files."""

import math

import pandas as pd
import pytest

from adaptsamp.study.summary import CHECKPOINTS, checkpoint_sample, localization
from tests.study.conftest import run_files

KEY = ["scenario", "variant"]


def test_checkpoint_sample():
    assert [checkpoint_sample(c, 60) for c in CHECKPOINTS] == [10, 25, 35, 45, 50, 30, 60]
    assert [checkpoint_sample(c, 9) for c in CHECKPOINTS] == [9, 9, 9, 9, 9, 5, 9]
    assert checkpoint_sample("half", 1) == 1 and checkpoint_sample("half", 2) == 1
    assert checkpoint_sample("half", 37) == 19  # ceil(n / 2)


def test_localization_of_a_hand_made_study():
    def run(run_id, variant, flags):
        return pd.DataFrame(
            {
                "run_id": run_id,
                "scenario": "RW",
                "variant": variant,
                "sample": range(1, len(flags) + 1),
                "localized": flags,
            }
        )

    steps = pd.concat(
        [
            run("a", "MaxMean", [False] * 9 + [True] * 41),  # 50 samples, found at 10
            run("b", "MaxMean", [False] * 30 + [True] * 5),  # 35 samples, found at 31
            run("c", "MaxVar", [True, False, False]),  # 3 samples, lost again
        ]
    )
    table = localization(steps, (10, 35, 50, "half", "last")).set_index(KEY + ["checkpoint"])
    mm = table.loc[("RW", "MaxMean")]
    assert list(mm.index) == ["10", "35", "50", "half", "last"]
    assert mm["accuracy_pct"].tolist() == [50.0, 100.0, 100.0, 50.0, 100.0]
    assert mm["ended_before"].tolist() == [0, 0, 1, 0, 0]
    assert (mm["runs"] == 2).all()
    mv = table.loc[("RW", "MaxVar")]
    assert mv["accuracy_pct"].tolist() == [0.0, 0.0, 0.0, 0.0, 0.0]  # half = sample 2
    assert mv["ended_before"].tolist() == [1, 1, 1, 0, 0]


def hand_summary(files: dict[str, pd.DataFrame]) -> pd.DataFrame:
    final = pd.DataFrame(
        [
            {
                "scenario": df["scenario"].iloc[0],
                "variant": df["variant"].iloc[0],
                "samples": len(df),
                "rmse": df["rmse"].iloc[-1],
                "variance": df["variance"].iloc[-1],
                "distance": df["distance"].iloc[-1],
            }
            for df in files.values()
        ]
    )
    stats = {"runs": ("samples", "count")}
    for m in ["samples", "rmse", "variance", "distance"]:
        stats[f"{m}_mean"] = (m, "mean")
        stats[f"{m}_std"] = (m, "std")
    return final.groupby(KEY).agg(**stats).reset_index()


def hand_localization(files: dict[str, pd.DataFrame]) -> pd.DataFrame:
    rows = []
    for df in files.values():
        n = len(df)
        at = {str(c): min(c, n) for c in (10, 25, 35, 45, 50)}
        at |= {"half": math.ceil(n / 2), "last": n}
        for checkpoint, sample in at.items():
            found = df.loc[df["sample"] == sample, "localized"]
            assert len(found) == 1
            rows.append(
                {
                    "scenario": df["scenario"].iloc[0],
                    "variant": df["variant"].iloc[0],
                    "checkpoint": checkpoint,
                    "found": 100.0 * bool(found.iloc[0]),
                    "short": checkpoint.isdigit() and n < int(checkpoint),
                }
            )
    g = pd.DataFrame(rows).groupby([*KEY, "checkpoint"])
    return g.agg(
        runs=("found", "size"), ended_before=("short", "sum"), accuracy_pct=("found", "mean")
    ).reset_index()


def _sorted(frame, keys):
    return frame.sort_values(keys).reset_index(drop=True)


def test_summary_csv_is_the_final_rows_statistics(reference):
    files = run_files(reference.out)
    written = pd.read_csv(reference.out / "summary.csv")
    assert list(written.columns) == [
        *KEY,
        "runs",
        *(f"{m}_{s}" for m in ["samples", "rmse", "variance", "distance"] for s in ["mean", "std"]),
    ]
    expected = hand_summary(files)
    pd.testing.assert_frame_equal(
        _sorted(written, KEY), _sorted(expected, KEY), check_dtype=False, rtol=1e-12
    )
    assert (written["runs"] == 2).all()  # two sources, one trial


def test_localization_csv_reads_each_run_at_each_checkpoint(reference):
    files = run_files(reference.out)
    written = pd.read_csv(reference.out / "localization.csv", dtype={"checkpoint": str})
    expected = hand_localization(files)
    keys = [*KEY, "checkpoint"]
    pd.testing.assert_frame_equal(
        _sorted(written, keys), _sorted(expected, keys), check_dtype=False, rtol=1e-12
    )
    # In study order, each group's checkpoints in the study's order.
    assert written["checkpoint"].tolist()[:7] == [str(c) for c in CHECKPOINTS]
    groups = written[KEY].drop_duplicates().values.tolist()
    assert groups[:2] == [["HT", "MaxMean"], ["HT", "MaxVar"]]
    # Not vacuous: runs both past and short of a checkpoint, localised and not.
    numeric = written[written["checkpoint"].str.isdigit()]
    assert (numeric["ended_before"] == 0).any() and (numeric["ended_before"] > 0).any()
    assert written["accuracy_pct"].nunique() > 1


def test_the_results_object_holds_the_same_tables(reference):
    written = pd.read_csv(reference.out / "summary.csv")
    pd.testing.assert_frame_equal(reference.summary, written, check_dtype=False, rtol=1e-12)
    files = run_files(reference.out)
    assert reference.steps["run_id"].nunique() == len(files) == 24
    by_run = dict(tuple(reference.steps.groupby("run_id", sort=False)))
    for run_id, df in files.items():
        pd.testing.assert_frame_equal(by_run[run_id].reset_index(drop=True), df, check_exact=True)


@pytest.mark.parametrize("table", ["summary", "localization"])
def test_empty_study_tables_have_their_columns(table):
    from adaptsamp.study import summary

    func = summary.summarize if table == "summary" else summary.localization
    assert func(pd.DataFrame()).empty and len(func(pd.DataFrame()).columns) > 3


def _multi(run_id, variant, localized, *found):
    frame = pd.DataFrame(
        {
            "run_id": run_id,
            "scenario": "RW",
            "variant": variant,
            "sample": range(1, len(localized) + 1),
            "localized": localized,
        }
    )
    for j, flags in enumerate(found):
        frame[f"found_{j}"] = flags
    if found:
        frame["all_found"] = [all(f) for f in zip(*found, strict=True)]
    return frame


def test_localization_breaks_several_sources_down():
    steps = pd.concat(
        [
            # Source 0 found from sample 2, source 1 at sample 4 only.
            _multi("a", "MaxMean", [0, 1, 1, 1], [0, 1, 1, 1], [0, 0, 0, 1]),
            # Source 1 found throughout, source 0 never.
            _multi("b", "MaxMean", [1, 1, 1, 1], [0, 0, 0, 0], [1, 1, 1, 1]),
        ],
        ignore_index=True,
    )
    table = localization(steps, (2, 4)).set_index(KEY + ["checkpoint"])
    assert list(table.columns) == [
        "runs", "ended_before", "accuracy_pct", "found_0_pct", "found_1_pct", "all_found_pct"
    ]  # fmt: skip
    mm = table.loc[("RW", "MaxMean")]
    assert mm["accuracy_pct"].tolist() == [100.0, 100.0]
    assert mm["found_0_pct"].tolist() == [50.0, 50.0]
    assert mm["found_1_pct"].tolist() == [50.0, 100.0]
    assert mm["all_found_pct"].tolist() == [0.0, 50.0]


def test_one_source_runs_in_a_mixed_study_count_localized_as_found():
    steps = pd.concat(
        [
            _multi("a", "MaxMean", [0, 1], [1, 1], [0, 1]),
            _multi("b", "MaxMean", [0, 1]),  # a one-source run: no found columns
        ],
        ignore_index=True,
    )
    table = localization(steps, ("last",)).set_index(KEY + ["checkpoint"])
    row = table.loc[("RW", "MaxMean", "last")]
    assert row["found_0_pct"] == 100.0 and row["all_found_pct"] == 100.0
    assert row["found_1_pct"] == 100.0  # over the one run that has a source 1
    first = localization(steps, (1,)).set_index(KEY + ["checkpoint"]).loc[("RW", "MaxMean", "1")]
    assert first["found_0_pct"] == 50.0 and first["all_found_pct"] == 0.0


def test_one_source_studies_have_no_breakdown(reference):
    assert list(reference.localization.columns) == [
        *KEY, "checkpoint", "runs", "ended_before", "accuracy_pct"
    ]  # fmt: skip
    assert not any(c.startswith("found_") for c in reference.steps.columns)
