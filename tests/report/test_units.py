"""Units come from the field: every label of a study's report is in its field's unit, a
study whose scenarios have fields of their own labels each in its own, and two studies
whose fields' units differ are not compared (exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from torch import Tensor

from adaptsamp import run_study
from adaptsamp.cli import main
from adaptsamp.fields import FIELDS, Field
from adaptsamp.options import Point, Positive
from adaptsamp.report import open_study, write_report
from adaptsamp.report.formatted_tables import difference_table, summary_table
from adaptsamp.report.maps import scenario_figure
from adaptsamp.report.timeseries import metrics_figure
from adaptsamp.report.writer import MapSelection, _map_runs
from adaptsamp.study import ConfigError
from tests.conftest import small_study

NAME = "test_celsius"


class Celsius(Field):
    """A warm spot at ``source`` over 20 degrees C."""

    unit = "°C"

    def __init__(
        self, bounds: Tensor, source: Point = (4.0, 7.0), noise_variance: Positive = 0.05
    ) -> None:
        super().__init__(bounds, noise_variance)
        self.centre = torch.tensor(source, dtype=torch.float64)

    def evaluate_true(self, X: Tensor) -> Tensor:
        return 20.0 + 10.0 * torch.exp(-((X - self.centre) ** 2).sum(-1) / 8.0)

    @property
    def sources(self) -> Tensor:
        return self.centre.unsqueeze(0)


@pytest.fixture(scope="module")
def celsius():
    FIELDS.add(NAME, Celsius)
    yield NAME
    FIELDS.remove(NAME)


def _study(out: Path, field: dict | None = None, **extra) -> Path:
    cfg = small_study(["HT", "RW"], ["MaxVar", "baseline"], battery=30.0, **extra)
    if field is not None:
        cfg["field"] = field
    run_study(cfg, out=out, executor="serial", progress=False)
    return out


@pytest.fixture(scope="module")
def studies(celsius, tmp_path_factory):
    root = tmp_path_factory.mktemp("units")
    wifi = _study(root / "wifi")
    warm = _study(root / "warm", {"name": celsius}, name="warm")
    # RW's field is its own: the study's scenarios are in different units.
    mixed = root / "mixed"
    cfg = small_study(["HT", "RW"], ["MaxVar", "baseline"], battery=30.0, name="mixed")
    cfg["scenarios"]["RW"]["field"] = {"name": celsius}
    run_study(cfg, out=mixed, executor="serial", progress=False)
    return wifi, warm, mixed


def test_a_study_is_labelled_in_its_fields_unit(studies):
    _, warm, _ = studies
    study = open_study(warm)
    assert study.units == {"HT": "°C", "RW": "°C"} and study.unit == "°C"
    labels = [ax.get_ylabel() for ax in metrics_figure([study], "RW").axes]
    assert labels[:2] == ["RMSE (°C)", "mean variance (°C²)"]
    table = summary_table(study)
    assert "RMSE (°C)" in table.columns and "variance (°C²)" in table.columns
    fig = scenario_figure(study, "RW", _map_runs(study, "RW", MapSelection()))
    bars = [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel().startswith(("mean", "var"))]
    assert bars == ["mean (°C)", "variance (°C²)"]


def test_scenarios_with_fields_of_their_own_are_labelled_each_in_its_unit(studies):
    _, _, mixed = studies
    study = open_study(mixed)
    assert study.units == {"HT": "dBm", "RW": "°C"} and study.unit is None
    assert metrics_figure([study], "HT").axes[0].get_ylabel() == "RMSE (dBm)"
    assert metrics_figure([study], "RW").axes[0].get_ylabel() == "RMSE (°C)"
    table = summary_table(study)
    assert "RMSE" in table.columns  # no one unit for the column: each cell says its own
    for scenario, cell in zip(table["scenario"], table["RMSE"], strict=True):
        assert cell.endswith({"HT": " dBm", "RW": " °C"}[scenario]), cell
    for scenario, cell in zip(table["scenario"], table["variance"], strict=True):
        assert cell.endswith({"HT": " dBm²", "RW": " °C²"}[scenario]), cell


def test_studies_whose_units_differ_are_not_compared(studies, tmp_path, capsys):
    wifi, warm, _ = studies
    out = tmp_path / "compare"
    with pytest.raises(ConfigError, match="different units"):
        write_report([wifi, warm], out=out, progress=False)
    code = main(["report", str(wifi), str(warm), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("adaptsamp: error: cannot compare")
    assert "HT: dBm in 'small', °C in 'warm'" in err[0]
    assert "RW: dBm in 'small', °C in 'warm'" in err[0]
    assert not out.exists()


@pytest.mark.slow
def test_studies_of_one_unit_are_compared_with_it(studies, tmp_path):
    wifi, _, _ = studies
    report = write_report([wifi, wifi], ["a", "b"], tmp_path / "same", progress=False)
    table = difference_table(report.studies)
    assert "RMSE (dBm) [a]" in table.columns and "RMSE (dBm) \u0394" in table.columns


def test_a_compound_unit_is_squared_in_brackets():
    from adaptsamp.report.style import squared

    assert [squared(u) for u in ("dBm", "m", "°C", "")] == ["dBm²", "m²", "°C²", ""]
    assert [squared(u) for u in ("g/m³", "counts/s", "100 m", "m³")] == [
        "(g/m³)²",
        "(counts/s)²",
        "(100 m)²",
        "(m³)²",
    ]


def test_the_figures_of_a_study_of_mixed_units_have_no_overlap(studies):
    from adaptsamp.report.sources import sources_figure
    from tests.report.test_layout import layout_problems

    _, _, mixed = studies
    study = open_study(mixed)
    fig = sources_figure([study], ["HT", "RW"])
    assert layout_problems(fig) == []
    titles = [ax.get_title().replace("\n", " ") for ax in fig.axes]
    assert "final RMSE (dBm)" in titles and "final RMSE (°C)" in titles
