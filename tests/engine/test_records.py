"""What a run keeps: its table (one row per sample, per-source columns only for several
sources) and its posterior maps on the candidates (thinned, the last always kept)."""

import math
from dataclasses import fields, replace

import numpy as np
import pyarrow as pa
import pytest

from adaptsamp.engine import RunRecord, SampleRow
from adaptsamp.engine.run_record import NonFiniteError
from adaptsamp.runs import simulate
from adaptsamp.study import build, expand, parse_study
from tests.conftest import small_study

ROW = SampleRow(
    robot=0,
    sample=1,
    time_s=2.0,
    x=1.0,
    y=2.0,
    value=-40.0,
    valid=True,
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
    expanded = ("found", "source")
    expected = ["run_id", *(f.name for f in fields(SampleRow) if f.name not in expanded)]
    assert list(frame.columns) == expected


def test_a_source_estimate_adds_its_columns_after_localized_and_found():
    rows = [replace(ROW, found=(True, False)), replace(ROW, sample=2, found=(True, True))]
    plain = RunRecord(rows).to_frame()
    rows = [replace(r, source=(4.0 + r.sample, 7.0)) for r in rows]
    frame = RunRecord(rows).to_frame()
    at = list(frame.columns).index("all_found") + 1
    assert list(frame.columns)[at : at + 2] == ["source_estimate_x", "source_estimate_y"]
    assert frame["source_estimate_x"].tolist() == [5.0, 6.0]
    assert frame.drop(columns=["source_estimate_x", "source_estimate_y"]).equals(plain)


def test_a_non_finite_source_estimate_is_refused():
    record = RunRecord([replace(ROW, source=(math.nan, 7.0))])
    with pytest.raises(NonFiniteError, match="source estimate at sample 1"):
        record.check_finite()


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


def record_of(scenario, variant, every):
    cfg = small_study([scenario], [variant], battery=40.0, record={"maps_every": every})
    (spec,) = expand(parse_study(cfg))
    return spec, simulate(spec)


@pytest.mark.parametrize("every", [1, 3])
def test_maps_are_kept_every_so_many_samples_and_after_the_last(every):
    _, record = record_of("DVP", "Alpha0.5", every)
    n = len(record.rows)
    expected = [s for s in range(1, n + 1) if s % every == 0]
    expected += [] if expected[-1] == n else [n]
    assert [m.sample for m in record.maps] == expected
    for m in record.maps:
        assert m.mean.dtype == np.float32 and m.mean.shape == (150,)
        assert m.variance.dtype == np.float32 and (m.variance > 0).all()


def test_a_map_is_the_posterior_its_row_was_measured_on():
    spec, record = record_of("RW", "MaxVar", 1)
    truth = build(spec).truth.numpy()
    for row, m in zip(record.rows, record.maps, strict=True):
        assert m.sample == row.sample
        rmse = float(np.sqrt(np.mean((m.mean.astype(np.float64) - truth) ** 2)))
        assert rmse == pytest.approx(row.rmse, rel=1e-5)
        assert float(m.variance.astype(np.float64).mean()) == pytest.approx(row.variance, rel=1e-5)


def test_maps_do_not_change_the_run():
    # Thinning the maps changes what is kept, never the run itself.
    _, every1 = record_of("DVP", "MaxVar", 1)
    _, every7 = record_of("DVP", "MaxVar", 7)
    assert every1.rows == every7.rows


def test_maps_table_is_one_row_per_kept_map():
    _, record = record_of("HT", "MaxVar", 2)
    table = record.maps_table()
    assert table.schema.field("mean").type == pa.list_(pa.float32(), 150)
    assert table.column("sample").to_pylist() == [m.sample for m in record.maps]
    means = np.array(table.column("mean").to_pylist(), dtype=np.float32)
    np.testing.assert_array_equal(means, np.stack([m.mean for m in record.maps]))
