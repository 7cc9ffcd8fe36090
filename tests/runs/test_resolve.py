"""One road from a config to a run: resolve gives the sweep's own runs, and says what is wrong."""

import pytest

from adaptsamp.config.errors import ConfigError
from adaptsamp.runs import assemble, expand, map_for, resolve
from adaptsamp.study import parse_study
from adaptsamp.workspace import Workspace
from tests.conftest import small_study


def test_resolve_gives_each_run_of_the_sweep():
    study = parse_study(small_study(["RW", "FVP"], ["MaxVar", {"name": "UCB", "beta": 4}]))
    for spec in expand(study):
        again = resolve(
            study, spec.scenario, spec.variant.title, source=spec.source, trial=spec.trial
        )
        assert again == spec and again.run_id == spec.run_id


def test_the_only_scenario_and_variant_are_the_defaults():
    study = parse_study(small_study(["DVP"], ["Alpha0.25"]))
    (spec,) = expand(study)
    assert resolve(study, source=spec.source).run_id == spec.run_id


@pytest.mark.parametrize(
    ("scenario", "variant", "message"),
    [
        (None, "MaxVar", "scenario: the config sweeps 2 scenarios (RW, FVP); name one"),
        ("XX", "MaxVar", "scenario: unknown scenario 'XX'"),
        ("RW", None, "variant: the config sweeps 2 variants (MaxVar, MaxMean); name one"),
        ("RW", "Nope", "variant: 'Nope' is neither a variant of the sweep (MaxVar, MaxMean)"),
    ],
)
def test_a_missing_or_unknown_choice_is_named(scenario, variant, message):
    study = parse_study(small_study(["RW", "FVP"], ["MaxVar", "MaxMean"]))
    with pytest.raises(ConfigError) as err:
        resolve(study, scenario, variant)
    assert str(err.value).startswith(message)


def test_a_bad_seed_is_refused_at_its_key():
    study = parse_study(small_study(["RW"], ["MaxVar"]))
    with pytest.raises(ConfigError, match="seed: must be a whole number, got 1.5"):
        resolve(study, seed=1.5)  # type: ignore[arg-type]


def test_a_session_needs_no_simulated_source():
    cfg = small_study(["RW"], ["MaxVar"])
    cfg["sweep"].pop("sources", None)
    cfg["field"] = {"name": "wifi"}  # no source: a simulation could not run it
    study = parse_study(cfg)
    with pytest.raises(ConfigError, match="needs a source"):
        resolve(study)
    spec = resolve(study, seed=3, simulated=False)
    parts = assemble(spec, simulated=False)
    assert parts.field is None and spec.seed == 3
    assert parts.workspace.candidates().shape[-1] == 2


def test_map_for_builds_the_backend_a_model_section_names():
    study = parse_study(
        {
            **small_study(["RW"], ["MaxVar"]),
            "model": {"backend": {"name": "sparse", "inducing": 49}},
        }
    )
    model = study.setup("RW").model
    assert type(map_for(model, Workspace())).__name__ == "SparseGPMap"
    assert model.backend.name == "sparse"
