"""Every number of a config has a physically sensible range, checked when it is read (exit
2, its key named), and a run never writes NaN or an infinity its row does not explain."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import pytest
import torch
from pydantic import TypeAdapter
from torch import Tensor

from adaptsamp import run_study
from adaptsamp.cli import main
from adaptsamp.fields import FIELDS, WiFiPathLoss
from adaptsamp.recorded.readers import READERS
from adaptsamp.registry import BUILTIN
from adaptsamp.study import execute, expand, load_study
from adaptsamp.study.registrations import COMPONENT_REGISTRIES
from adaptsamp.study.storage import run_path
from tests.conftest import small_study

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.mark.parametrize(
    "config,override,line",
    [
        ("quick", "field.tx_power_dbm=1e308", "field.tx_power_dbm: must be <= 300, got 1e+308"),
        (
            "quick",
            "field.path_loss_exponent=1e30",
            "field.path_loss_exponent: must be <= 10, got 1e+30",
        ),
        (
            "quick",
            "field.noise_variance=1e300",
            "field.noise_variance: must be <= 10000, got 1e+300",
        ),
        ("quick", "field.frequency_hz=1e-300", "field.frequency_hz: must be >= 1000, got 1e-300"),
        (
            "quick",
            "workspace.x=[0, 1e300]",
            "workspace.x[1]: must be <= 10000000, got 1e+300",
        ),
        ("quick", "scenarios.RW.team.speed=1e9", "scenarios.RW.team.speed: must be <= 100, got"),
        (
            "quick",
            "scenarios.FVP.team.sample_time_s=1e30",
            "scenarios.FVP.team.sample_time_s: must be <= 1000000, got 1e+30",
        ),
        (
            "quick",
            "sweep.variants=[{name: weighted, alpha: 1e300, beta: 0}]",
            "sweep.variants[0].alpha: must be <= 1000000, got 1e+300",
        ),
        (
            "quick",
            'sweep.variants=[{name: UCB, label: ""}]',
            "sweep.variants[0]: label must be a non-empty line of printable text, got ''",
        ),
        (
            "quick",
            "model.backend={hyperparameters: {lengthscale: 1e300, outputscale: 1, noise: 1}}",
            "model.backend.hyperparameters",
        ),
        (
            "robots",
            "scenarios.DVP.team.speed=[0.5, 123, 1.2]",
            "scenarios.DVP.team.speed[1]: must be <= 100, got 123",
        ),
        ("robots", "scenarios.RW.team.acceleration=1e6", "scenarios.RW.team.acceleration"),
        ("plume", "field.wind_speed=1e200", "field.wind_speed: must be <= 100, got 1e+200"),
    ],
)
def test_a_number_past_its_range_exits_2_naming_its_key(config, override, line, capsys):
    assert main(["validate", str(CONFIGS / f"{config}.yaml"), "--set", override]) == 2
    (err,) = capsys.readouterr().err.strip().splitlines()
    assert err.startswith(f"adaptsamp: error: {line}"), err


def _numbers_without_both_bounds(schema: dict[str, Any], defs: dict[str, Any], at: str):
    """Paths of the numbers of a JSON schema lacking a lower or an upper bound."""
    if "$ref" in schema:
        schema = defs[schema["$ref"].split("/")[-1]]
    for key in ("anyOf", "oneOf", "allOf"):
        for branch in schema.get(key, []):
            yield from _numbers_without_both_bounds(branch, defs, at)
    kind = schema.get("type")
    if kind in ("number", "integer") and "enum" not in schema:
        low = "minimum" in schema or "exclusiveMinimum" in schema
        high = "maximum" in schema or "exclusiveMaximum" in schema
        if not (low and high):
            yield at
    if kind == "array":
        items = schema.get("items")
        for item in [items] if isinstance(items, dict) else []:
            yield from _numbers_without_both_bounds(item, defs, f"{at}[]")
        for item in schema.get("prefixItems", []):
            yield from _numbers_without_both_bounds(item, defs, f"{at}[]")
    if kind == "object":
        for key, item in schema.get("properties", {}).items():
            yield from _numbers_without_both_bounds(item, defs, f"{at}.{key}")


#: Built-in and installed plugins' components (not those other test modules register).
ENTRIES = [
    (registry.kind, entry)
    for registry in [*COMPONENT_REGISTRIES.values(), READERS]
    for entry in registry.entries()
    if entry.plugin or entry.source == BUILTIN
]


@pytest.mark.parametrize("kind,entry", ENTRIES, ids=[f"{k}:{e.name}" for k, e in ENTRIES])
def test_every_number_of_every_component_has_a_range_and_its_default_lies_in_it(kind, entry):
    schema = entry.options.model_json_schema()
    assert list(_numbers_without_both_bounds(schema, schema.get("$defs", {}), entry.name)) == []
    # pydantic does not check defaults itself: each numeric one, against its own type.
    for key, default in entry.defaults().items():
        if _numeric(default):
            info = entry.options.model_fields[key]
            kind = (
                Annotated[(info.annotation, *info.metadata)] if info.metadata else info.annotation
            )
            TypeAdapter(kind).validate_python(default)


def _numeric(value: Any) -> bool:
    if isinstance(value, (list, tuple)):
        return bool(value) and all(_numeric(v) for v in value)
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def test_the_plugins_components_are_among_them():
    names = {f"{k}:{e.name}" for k, e in ENTRIES}
    assert {"field:plume", "field:gridded", "variant:qUCB", "motion_model:grid"} <= names
    assert {"cost_model:hover_energy", "partition:weighted_voronoi"} <= names


def test_a_study_configs_own_numbers_have_ranges():
    from adaptsamp.config.schema import StudyConfig

    schema = StudyConfig.model_json_schema()
    defs = schema.get("$defs", {})
    own = {k: v for k, v in schema["properties"].items() if k in ("seed", "workspace", "run")}
    own["sweep"] = {"$ref": "#/$defs/SweepConfig"}
    own["record"] = {"$ref": "#/$defs/RecordConfig"}
    own["acquisition"] = {"$ref": "#/$defs/AcquisitionConfig"}
    found = [
        p
        for key, s in own.items()
        for p in _numbers_without_both_bounds(s, defs, key)
        if not p.startswith("sweep.variants")
    ]
    assert found == []


@pytest.mark.slow
def test_a_power_diagram_cell_without_a_candidate_gives_its_robot_the_nearest_one():
    # A slow robot beside a fast one gets a cell squeezed between the candidates; its
    # random walk and its adaptive choice took an argmin over no candidate (IndexError).
    study = load_study(
        CONFIGS / "robots.yaml",
        ["scenarios.DVP.team.speed=[0.5, 80, 1.2]", "sweep.scenarios=[DVP]"],
    )
    for spec in expand(study):
        frame = execute(spec)
        assert len(frame) > 0 and frame["rmse"].notna().all(), spec.variant.title
        assert set(frame["robot"]) == {0, 1, 2}


class Overflowing(WiFiPathLoss):
    """The Wi-Fi field scaled past what a float32 map holds (a plugin gone wrong)."""

    def evaluate_true(self, X: Tensor) -> Tensor:
        return super().evaluate_true(X) * 1e40


class NaNMetric(WiFiPathLoss):
    """A field whose truth is NaN everywhere but whose measurements are numbers: the
    RMSE has no candidate left and is NaN on rows marked valid."""

    def evaluate_true(self, X: Tensor) -> Tensor:
        return torch.full(X.shape[:-1], float("nan"), dtype=torch.float64)

    def forward(self, X: Tensor, generator: torch.Generator | None = None) -> Tensor:
        return torch.full(X.shape[:-1], -60.0, dtype=torch.float64)


@pytest.mark.parametrize(
    "field,where",
    [
        (Overflowing, "the run's maps would hold -inf in the posterior mean after sample 1"),
        (NaNMetric, "the run's table would hold nan in column 'rmse' at sample 1"),
    ],
    ids=["overflow", "nan"],
)
def test_a_run_that_would_write_an_unflagged_non_finite_value_fails_naming_it(
    field, where, tmp_path
):
    FIELDS.add("test_unfinished_field", field)
    try:
        # Skipping bad values lets a truth of NaN through (its candidates leave the RMSE).
        cfg = small_study(["RW"], ["MaxVar"], battery=20.0, run={"on_bad_measurement": "skip"})
        cfg["field"] = {"name": "test_unfinished_field"}
        with pytest.warns(RuntimeWarning) if field is Overflowing else _nothing():
            results = run_study(cfg, out=tmp_path / "out", executor="serial", progress=False)
    finally:
        FIELDS.remove("test_unfinished_field")
    assert not results.ok
    (run,) = results.failed
    assert run.error.startswith(f"NonFiniteError: {where}"), run.error
    assert not run_path(tmp_path / "out", run.run_id).exists()
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["runs"][0]["status"] == "failed"


class _nothing:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *args: Any) -> None:
        return None


def test_a_bad_measurement_skipped_is_flagged_and_written():
    # NaN where the row says why (valid false) is not refused.
    class Holey(WiFiPathLoss):
        def forward(self, X: Tensor, generator: torch.Generator | None = None) -> Tensor:
            value = super().forward(X, generator)
            return torch.where(X[..., 1] > 6, torch.nan, value)

    FIELDS.add("test_holey_field", Holey)
    try:
        cfg = small_study(["RW"], ["MaxVar"], battery=40.0, run={"on_bad_measurement": "skip"})
        cfg["field"] = {"name": "test_holey_field"}
        (spec,) = expand(load_study_dict(cfg))
        from adaptsamp.runs import simulate

        record = simulate(spec)
        record.check_finite()
    finally:
        FIELDS.remove("test_holey_field")
    frame = record.to_frame()
    assert (~frame["valid"]).any() and frame.loc[~frame["valid"], "value"].isna().all()


def load_study_dict(cfg: dict[str, Any]):
    from adaptsamp.study import parse_study

    return parse_study(cfg)
