"""Metrics by source position: the study's final values grouped by (scenario, variant, source)."""

import pandas as pd
import pytest
from PIL import Image

from adaptsamp.report import style
from adaptsamp.report.sources import PANELS, by_source, figure_size, sources_figure


def finals(study_dir):
    frames = [pd.read_parquet(p) for p in sorted((study_dir / "runs").glob("*.parquet"))]
    return pd.concat([f.tail(1) for f in frames], ignore_index=True)


def test_table_is_the_final_rows_grouped_by_source(study, study_dir):
    table = by_source(study.steps)
    final = finals(study_dir)
    groups = final.groupby(["scenario", "variant", "source_x", "source_y"])
    assert len(table) == groups.ngroups == 4 * 3 * 2
    for row in table.itertuples():
        runs = groups.get_group((row.scenario, row.variant, row.source_x, row.source_y))
        assert row.runs == len(runs) == 2
        assert row.rmse_mean == pytest.approx(runs["rmse"].mean())
        assert row.distance_std == pytest.approx(runs["distance"].std(ddof=1))
        assert row.samples_mean == pytest.approx(runs["sample"].mean())
        assert row.localized_last_pct == pytest.approx(100 * runs["localized"].mean())
    # In study order: scenarios, then variants, then sources.
    assert list(dict.fromkeys(table["scenario"])) == ["HT", "RW", "FVP", "DVP"]
    assert list(table["source_y"][:2]) == [7.0, 14.0]


def test_figure_has_a_point_per_variant_and_source(study):
    fig = sources_figure([study], study.scenarios)
    table = by_source(study.steps)
    panels = [ax for ax in fig.axes if ax.lines]
    assert len(panels) == 4 * len(PANELS)
    first = panels[0]  # HT, final RMSE
    ys = sorted(y for line in first.lines for y in line.get_ydata())
    expected = sorted(table.loc[table["scenario"] == "HT", "rmse_mean"])
    assert ys == pytest.approx(expected)


def test_png_has_the_stated_size(report):
    with Image.open(report.out / "sources.png") as png:
        assert png.format == "PNG" and png.size == style.pixel_size(*figure_size(4))
