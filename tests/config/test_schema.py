"""The open modelling choices as config keys: where each is set, what it reaches, and each
bad value refused at its key path (exit 2, one line, nothing written)."""

import dataclasses
import math
from pathlib import Path

import pytest
from pydantic import ValidationError

from adaptsamp.acquisition import VARIANTS
from adaptsamp.cli import main
from adaptsamp.config.schema import SETTINGS_KEYS, ModelConfig, settings_options
from adaptsamp.models import MAP_BACKENDS, ModelSettings
from adaptsamp.options import PositiveInt, Switch
from adaptsamp.partition import PARTITIONS
from adaptsamp.registry import Component
from adaptsamp.study import expand, load_study

QUICK = Path(__file__).resolve().parents[2] / "configs" / "quick.yaml"


def test_the_acquisition_block_gives_every_variant_the_choices_it_takes():
    study = load_study(QUICK, ["acquisition={variance: y, ties: nearest, revisit: false}"])
    for spec in expand(study):
        options = VARIANTS.resolve(spec.variant)
        assert options["ties"] == "nearest" and options["revisit"] is False, spec.variant
        if "variance" in options:  # the weighted variants and MaxVarMaxMean
            assert options["variance"] == "y"
        assert spec.variant.title in {"MaxMean", "Alpha0.75", "Alpha0.5", "Alpha0.25",
                                      "MaxVar", "MaxVarMaxMean", "baseline"}  # fmt: skip
    # A variant's own value wins over the block's.
    study = load_study(
        QUICK,
        [
            "acquisition.ties=lowest_index",
            "sweep.variants=[{name: MaxVar, ties: nearest}, MaxMean]",
        ],
    )
    first, second = (VARIANTS.resolve(s.variant)["ties"] for s in expand(study)[:2])
    assert (first, second) == ("nearest", "lowest_index")


def test_map_and_partition_choices_reach_the_runs():
    study = load_study(
        QUICK,
        [
            "model.backend={mean: zero, units: raw, hyperparameters: libgp}",
            "scenarios.DVP.partition={generator: target}",
        ],
    )
    for spec in expand(study):
        backend = MAP_BACKENDS.resolve(spec.model.backend)
        assert (backend["mean"], backend["units"], backend["hyperparameters"]) == (
            "zero",
            "raw",
            "libgp",
        )
        if spec.scenario == "DVP":
            assert PARTITIONS.resolve(spec.partition)["generator"] == "target"
    fixed = "{lengthscale: 1.65, outputscale: 2.72, noise: 1.22}"
    study = load_study(QUICK, [f"model.backend={{name: botorch, hyperparameters: {fixed}}}"])
    backend = MAP_BACKENDS.resolve(expand(study)[0].model.backend)
    assert backend["hyperparameters"] == {"lengthscale": 1.65, "outputscale": 2.72, "noise": 1.22}


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("acquisition.variance=fy", "acquisition.variance: must be 'f' or 'y', got 'fy'"),
        (
            "acquisition.ties=first",
            "acquisition.ties: must be 'lowest_index' or 'nearest', got 'first'",
        ),
        (
            "acquisition.revisit=sometimes",
            "acquisition.revisit: must be true or false, got 'sometimes'",
        ),
        ("sweep.variants=[{name: MaxVar, ties: any}]", "sweep.variants[0].ties"),
        ("sweep.variants=[{name: UCB, variance: y}]", "sweep.variants[0].variance: unknown key"),
        ("scenarios.DVP.partition={generator: goal}", "scenarios.DVP.partition.generator"),
        (
            "model.backend.mean=median",
            "model.backend.mean: must be 'data', 'constant', 'zero' or a mean function "
            "('path_loss'), got 'median'",
        ),
        (
            "model.backend.units=dBm",
            "model.backend.units: must be 'standardised' or 'raw', got 'dBm'",
        ),
        ("model.backend.start=0.5", "model.backend.start: must be 'botorch' or 'libgp', got 0.5"),
        (
            "model.backend.hyperparameters=fixed",
            "model.backend.hyperparameters: must be 'learned', 'libgp' or fixed values",
        ),
        (
            "model.backend.hyperparameters={lengthscale: 1, outputscale: .nan, noise: 1}",
            "model.backend.hyperparameters.outputscale: must be a finite number, got .nan",
        ),
        (
            "model.backend.hyperparameters={lengthscale: 0, outputscale: 1, noise: 1}",
            "model.backend.hyperparameters.lengthscale: must be > 0, got 0",
        ),
        (
            "model.backend.hyperparameters={lengthscale: 1, outputscale: 1}",
            "model.backend.hyperparameters.noise: required, but missing",
        ),
        (
            "model.backend={hyperparameters: libgp, start: libgp}",
            "model.backend.start: has no effect with fixed hyperparameters",
        ),
        (
            "scenarios.RW.model={backend: {name: botorch, hyperparameters: libgp, start: libgp}}",
            "scenarios.RW.model.backend.start: has no effect",
        ),
        ("model.backend={name: botorch, kernel: rbf}", "model.backend: unknown kernel 'rbf'"),
        ("model.kernel=rbf", "model.kernel: unknown kernel 'rbf'; known: attentive, gibbs, matern"),
        ("model.kernel={name: matern, nu: 2}", "model.kernel.nu: must be 0.5, 1.5 or 2.5, got 2"),
        ("model.kernel={name: matern, nu: .nan}", "model.kernel.nu: must be 0.5, 1.5 or 2.5"),
        ("model.kernel={nu: 1.5}", "model.kernel.nu: unknown key"),
        (
            "model={kernel: matern32, backend: sparse}",
            "model.kernel: the sparse backend takes only kernels that are products over axes (se,",
        ),
        (
            "scenarios.RW.model={kernel: {name: matern, nu: 0.5}, backend: auto}",
            "scenarios.RW.model.kernel: the auto backend takes only kernels that are products",
        ),
    ],
)
def test_a_bad_choice_exits_2_naming_its_key(override, expected, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(QUICK), "--set", override, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def test_the_model_block_declares_no_setting_of_its_own():
    # Its keys, types and defaults are ModelSettings' signature: nothing is repeated here.
    assert set(ModelConfig.__annotations__) == {"backend"}
    fields = {SETTINGS_KEYS.get(f.name, f.name): f for f in dataclasses.fields(ModelSettings)}
    assert set(ModelConfig.model_fields) == {*fields, "backend"}
    for key, field in fields.items():
        assert ModelConfig.model_fields[key].default == field.default, key
        assert ModelConfig.model_fields[key].description, key
    assert ModelConfig().settings() == ModelSettings()


def test_a_default_changed_in_model_settings_changes_the_config():
    @dataclasses.dataclass(frozen=True)
    class Changed(ModelSettings):
        use_priors: Switch = False
        refit_every: PositiveInt = 7

    defaults = {k: f.default for k, f in settings_options(Changed).model_fields.items()}
    assert defaults == {
        "priors": False,
        "refit_every": 7,
        "surprise_residual": None,
        "surprise_loss": None,
        "kernel": Component("se"),
    }


def test_the_model_block_gives_the_map_every_setting():
    config = load_study(
        QUICK,
        [
            "model={priors: false, refit_every: 3, surprise_residual: 4.0, surprise_loss: 0.5, "
            "kernel: {name: matern, nu: 0.5}}"
        ],
    )
    matern = Component("matern", {"nu": 0.5})
    assert config.model.settings() == ModelSettings(False, 3, 4.0, 0.5, matern)


@pytest.mark.parametrize(
    "key, value",
    [("refit_every", True), ("refit_every", "2"), ("refit_every", 0), ("priors", "yes"),
     ("surprise_loss", math.nan), ("surprise_residual", -1.0), ("use_priors", False)],
)  # fmt: skip
def test_the_model_block_keeps_the_strict_types(key, value):
    with pytest.raises(ValidationError) as err:
        ModelConfig(**{key: value})
    assert err.value.errors()[0]["loc"] == (key,)
