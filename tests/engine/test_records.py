"""A run's table: one row per sample, per-source columns only for several sources."""

from dataclasses import fields, replace

from adaptsamp.engine import RunRecord, SampleRow

ROW = SampleRow(
    robot=0,
    sample=1,
    time_s=2.0,
    x=1.0,
    y=2.0,
    value=-40.0,
    rmse=3.0,
    variance=1.0,
    distance=2.2,
    robot_distance=2.2,
    robot_budget_used=6.0,
    localized=True,
    fit_ok=True,
    phase="opening",
    lengthscale=2.0,
    outputscale=5.0,
    noise=0.6,
    team_x=[1.0],
    team_y=[2.0],
)


def test_one_source_tables_have_the_study_columns_only():
    frame = RunRecord([ROW, replace(ROW, sample=2)], info={"run_id": "r"}).to_frame()
    expected = ["run_id", *(f.name for f in fields(SampleRow) if f.name != "found")]
    assert list(frame.columns) == expected


def test_several_sources_add_found_columns_after_localized():
    rows = [
        replace(ROW, sample=1, localized=False, found=(False, False, True)),
        replace(ROW, sample=2, localized=True, found=(True, False, True)),
        replace(ROW, sample=3, localized=True, found=(True, True, True)),
    ]
    frame = RunRecord(rows, info={"run_id": "r"}).to_frame()
    columns = list(frame.columns)
    at = columns.index("localized")
    assert columns[at + 1 : at + 5] == ["found_0", "found_1", "found_2", "all_found"]
    assert columns[at + 5] == "fit_ok"
    assert frame["found_0"].tolist() == [False, True, True]
    assert frame["found_1"].tolist() == [False, False, True]
    assert frame["found_2"].tolist() == [True, True, True]
    assert frame["all_found"].tolist() == [False, False, True]
    assert frame["all_found"].dtype == bool
