"""``--set key.path=value`` overrides: any key, YAML values, clear errors."""

import pytest

from adaptsamp.study import ConfigError, check, expand, load_study, parse_study
from adaptsamp.study.loading import apply_overrides
from adaptsamp.study.runner import resolve_study
from tests.conftest import small_study


@pytest.fixture
def path(write_config):
    return write_config(small_study(["HT", "RW"], ["MaxMean", "baseline"]))


def test_override_scalars_lists_and_nested_keys(path):
    base = load_study(path)
    study = load_study(
        path,
        [
            "seed=11",
            "sweep.trials=3",
            "sweep.variants=[MaxVar]",
            "field.path_loss_exponent=2",
            "scenarios.RW.opening.samples=4",
            "acquisition.scale=minmax",
        ],
    )
    assert (base.seed, study.seed) == (7, 11)
    assert study.sweep.trials == 3 and [v.title for v in study.sweep.variants] == ["MaxVar"]
    assert study.field.options["path_loss_exponent"] == 2
    assert study.setup("RW").scenario.opening.options == {"samples": 4}
    assert study.acquisition.scale == "minmax"
    assert len(expand(study)) == 2 * 1 * 1 * 3


def test_override_creates_missing_mappings(path):
    study = load_study(path, ["model.refit_every=5"])
    assert study.model.refit_every == 5


def test_overrides_do_not_touch_the_input():
    data = small_study(["HT"], ["MaxMean"])
    apply_overrides(data, ["sweep.trials=9"])
    assert data["sweep"]["trials"] == 1


def test_later_overrides_win(path):
    assert load_study(path, ["seed=1", "seed=2"]).seed == 2


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("seed", "--set 'seed': expected key.path=value"),
        ("=3", "--set '=3': expected key.path=value"),
        ("sweep.trials=[1", "--set 'sweep.trials=[1': the value is not valid YAML"),
        ("seed.x=1", "--set seed.x: 'seed' is not a mapping"),
        ("colour=red", "colour: unknown key"),
        ("sweep.trials=many", "sweep.trials: Input should be a valid integer"),
        ("sweep.trials=0", "sweep.trials: Input should be greater than 0"),
        ("sweep.variants=[]", "sweep.variants: List should have at least 1 item"),
    ],
)
def test_bad_override_names_the_key(path, override, message):
    with pytest.raises(ConfigError) as err:
        load_study(path, [override])
    assert str(err.value).startswith(message), str(err.value)


def test_resolve_takes_objects_mappings_and_paths_alike(path):
    data = small_study(["HT", "RW"], ["MaxMean", "baseline"])
    from_path = resolve_study(path, ["seed=3"])
    from_dict = resolve_study(data, ["seed=3"])
    from_object = resolve_study(parse_study(data), ["seed=3"])
    assert from_path == from_dict == from_object
    assert resolve_study(from_object) is from_object


def test_an_option_that_only_fails_when_built_is_caught_before_any_run(path):
    # Each option is valid alone; together measuring would cost nothing.
    change = "scenarios.HT.team={cost: energy, capacity_j: 100}"
    with pytest.raises(ConfigError, match=r"^scenarios\.HT\.team\.cost: energy: a measurement"):
        check(expand(load_study(path, [change])))
