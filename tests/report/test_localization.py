"""The localisation figure plots the study's localisation table, a line per variant."""

import pandas as pd
from PIL import Image

from adaptsamp.report import style
from adaptsamp.report.localization_figure import figure_size, localization_figure


def test_points_are_the_localization_csv(study, study_dir):
    table = pd.read_csv(study_dir / "localization.csv", dtype={"checkpoint": str})
    fig = localization_figure([study], study.scenarios)
    fig.canvas.draw()  # tick labels are set at drawing time
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == ["HT", "RW", "FVP", "DVP"]
    for ax in panels:
        rows = table[table["scenario"] == ax.get_title()]
        labelled = [line for line in ax.lines if not line.get_label().startswith("_")]
        assert [line.get_label() for line in labelled] == study.variants
        checkpoints = [t.get_text() for t in panels[-1].get_xticklabels()]
        assert checkpoints == ["10", "25", "35", "45", "50", "half", "last"]
        for variant in study.variants:
            expected = rows[rows["variant"] == variant].set_index("checkpoint")["accuracy_pct"]
            drawn = {}
            for line in ax.lines:
                if line.get_color() == style.variant_styles(study.variants)[variant].color:
                    for x, y in zip(line.get_xdata(), line.get_ydata(), strict=True):
                        drawn[checkpoints[round(x)]] = y
            assert drawn == expected.to_dict()


def test_png_has_the_stated_size(report):
    with Image.open(report.out / "localization.png") as png:
        assert png.format == "PNG" and png.size == style.pixel_size(*figure_size(4))
