"""One located error: every validator's refusal carries its key path, value and origin as
data, and says the same one line it always did."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from pydantic import ValidationError

from adaptsamp.acquisition import VARIANTS
from adaptsamp.cli import main
from adaptsamp.config.errors import ConfigError
from adaptsamp.config.loading import parse_study
from adaptsamp.located import MISSING, LocatedError, Origin
from adaptsamp.models import BackendOptionError
from adaptsamp.models.map_choices import ChoiceError, MapChoices
from adaptsamp.models.sparse.sparse_map import check_inducing
from adaptsamp.recorded import OptionError, Recording, VariantOptionError, survey
from adaptsamp.recorded.recording import option_error
from adaptsamp.recorded.replay import planner
from adaptsamp.runs import check, expand
from tests.conftest import small_study
from tests.optional import needs_plugin

TRAVEL = Origin("variant", "TravelCost", "adaptsamp-acquisitions")


def config_error(cfg) -> ConfigError:
    """The error of a config refused when read or when its runs are built on trial."""
    with pytest.raises(ConfigError) as err:
        study = parse_study(cfg)
        check(expand(study), study)
    return err.value


def only(err: ConfigError) -> LocatedError:
    (located,) = err.errors
    assert err.messages == [str(located)]
    return located


# The type ---------------------------------------------------------------------------
def test_a_located_error_says_its_path_message_and_origin_in_one_line():
    err = LocatedError(("sweep", "variants", 0, "beta"), "must be > 0, got -1", -1, TRAVEL)
    assert str(err) == (
        "sweep.variants[0].beta: must be > 0, got -1 "
        "(variant 'TravelCost' of plugin package 'adaptsamp-acquisitions')"
    )
    assert (err.path, err.message, err.value, err.origin) == (
        ("sweep", "variants", 0, "beta"),
        "must be > 0, got -1",
        -1,
        TRAVEL,
    )
    # The origin follows "unknown key", before a hint.
    hint = LocatedError(("per_metr",), "unknown key; did you mean 'per_metre'?", 1, TRAVEL)
    assert hint.text == (
        "unknown key (variant 'TravelCost' of plugin package 'adaptsamp-acquisitions'); "
        "did you mean 'per_metre'?"
    )
    assert str(LocatedError((), "a file's own problem")) == "a file's own problem"
    assert str(LocatedError(("field",), "bad", component="wifi")) == "field (wifi): bad"
    assert LocatedError(("x",), "required").value is MISSING


def test_a_located_error_moves_under_a_prefix_and_survives_pickling():
    err = BackendOptionError("inducing", "too many", 200)
    moved = err.under("scenarios", "RW", "model", "backend")
    assert str(moved) == "scenarios.RW.model.backend.inducing: too many"
    assert (moved.value, err.path) == (200, ("inducing",))  # the original is unchanged
    for original in (err, moved, OptionError(("inner", "beta"), "must be > 0", -1, TRAVEL)):
        copy = pickle.loads(pickle.dumps(original))
        assert type(copy) is type(original) and str(copy) == str(original)
        assert (copy.path, copy.value, copy.origin) == (
            original.path,
            original.value,
            original.origin,
        )
    assert pickle.loads(pickle.dumps(MISSING)) is MISSING
    many = ConfigError(moved, "a line of its own", more=3)
    assert (
        pickle.loads(pickle.dumps(many)).messages
        == many.messages
        == [
            "scenarios.RW.model.backend.inducing: too many",
            "a line of its own",
            "... and 3 more problems",
        ]
    )


def test_every_validators_error_is_a_located_error():
    for cls in (BackendOptionError, ChoiceError, OptionError, VariantOptionError):
        assert issubclass(cls, LocatedError) and issubclass(cls, ValueError)
    with pytest.raises(ChoiceError) as err:
        MapChoices(hyperparameters="libgp", start="libgp")
    assert (err.value.path, err.value.value, err.value.option) == (("start",), "libgp", "start")
    assert str(err.value) == "start: has no effect with fixed hyperparameters (none is fitted)"


# A built-in component's option --------------------------------------------------------
def test_a_bad_option_of_a_built_in_component_is_located_with_its_value():
    cfg = small_study(["RW"], [{"name": "UCB", "beta": -1}])
    located = only(config_error(cfg))
    assert located.path == ("sweep", "variants", 0, "beta")
    assert (located.value, located.origin) == (-1, None)
    assert str(located) == "sweep.variants[0].beta: must be > 0, got -1"


def test_an_unknown_key_is_located_with_the_value_given():
    cfg = small_study(["RW"], ["MaxMean"])
    cfg["run"] = {"max_sample": 5}
    located = only(config_error(cfg))
    assert (located.path, located.value, located.kind) == (
        ("run", "max_sample"),
        5,
        "extra_forbidden",
    )


# A plugin's component -------------------------------------------------------------------
def test_a_bad_option_of_a_plugins_component_carries_the_plugin_as_its_origin():
    needs_plugin("adaptsamp-acquisitions")
    cfg = small_study(["RW"], [{"name": "TravelCost", "per_metre": math.inf}])
    located = only(config_error(cfg))
    assert located.path == ("sweep", "variants", 0, "per_metre")
    assert located.value == math.inf and located.origin == TRAVEL
    assert located.origin.package == "adaptsamp-acquisitions"
    assert located.message == "must be a finite number, got .inf"
    assert str(located) == f"sweep.variants[0].per_metre: {located.message} ({TRAVEL})"


def test_a_built_in_component_inside_a_plugins_keeps_the_plugin_as_origin():
    needs_plugin("adaptsamp-acquisitions")
    inner = {"name": "TravelCost", "inner": {"name": "UCB", "beta": -1}, "per_metr": 1}
    located = config_error(small_study(["RW"], [inner])).errors
    by_path = {e.path: e for e in located}
    beta = by_path["sweep", "variants", 0, "inner", "beta"]
    typo = by_path["sweep", "variants", 0, "per_metr"]
    assert (beta.value, beta.origin) == (-1, TRAVEL)
    # The hint of a close key is the registry's, its origin still data.
    assert typo.origin == TRAVEL and typo.message == "unknown key; did you mean 'per_metre'?"


def test_an_option_of_a_plugins_motion_model_is_located_in_its_mapping_with_its_origin():
    # Was located at the team alone (scenarios.RW.team), and its origin lost on the way.
    needs_plugin("adaptsamp-robots")
    cfg = small_study(["RW"], ["MaxMean"])
    team = cfg["scenarios"]["RW"]["team"]
    team.pop("speed")
    team["motion"] = {"name": "grid", "speed": 1.0, "cell": -1}
    located = only(config_error(cfg))
    assert located.path == ("scenarios", "RW", "team", "motion", "cell")
    assert (located.value, located.origin) == (
        -1,
        Origin("motion_model", "grid", "adaptsamp-robots"),
    )
    assert str(located) == (
        "scenarios.RW.team.motion.cell: must be > 0, got -1 "
        "(motion_model 'grid' of plugin package 'adaptsamp-robots')"
    )


def test_a_recorded_data_option_of_a_plugins_component_carries_its_origin():
    needs_plugin("adaptsamp-acquisitions")
    with pytest.raises(ValidationError) as invalid:
        VARIANTS.build({"name": "TravelCost", "per_metre": -1})
    err = option_error(invalid.value)
    assert (err.path, err.value, err.origin, err.option) == (
        ("per_metre",),
        -1,
        TRAVEL,
        "per_metre",
    )
    assert str(err) == f"must be >= 0, got -1 ({TRAVEL})"
    with pytest.raises(VariantOptionError) as replayed:  # what replay says of it
        planner({"name": "TravelCost", "per_metre": -1})
    assert str(replayed.value) == str(err) and replayed.value.path == err.path


# A backend's option -----------------------------------------------------------------------
def test_a_bad_backend_option_is_located_under_the_models_key():
    with pytest.raises(BackendOptionError) as direct:
        check_inducing(200, 150)
    assert (direct.value.path, direct.value.value, direct.value.option) == (
        ("inducing",),
        200,
        "inducing",
    )
    cfg = small_study(["RW"], ["MaxMean"], model={"backend": {"name": "sparse", "inducing": 200}})
    located = only(config_error(cfg))
    assert (located.path, located.value, located.origin) == (
        ("model", "backend", "inducing"),
        200,
        None,
    )
    assert str(located).startswith("model.backend.inducing: 200 inducing points for 150 ")


def test_a_scenarios_own_backend_option_is_located_under_its_key():
    cfg = small_study(["RW"], ["MaxMean"])
    cfg["scenarios"]["RW"]["model"] = {"backend": {"name": "sparse", "inducing": 200}}
    located = only(config_error(cfg))
    assert located.path == ("scenarios", "RW", "model", "backend", "inducing")


# A recorded-data option -------------------------------------------------------------------
def recording() -> Recording:
    return Recording(
        source="test.csv",
        format="csv",
        points=np.array([[0.0, 0.0], [4.0, 3.0]]),
        values=np.array([1.0, 2.0]),
        times=None,
        robots=np.zeros(2, dtype=np.int64),
    )


def test_a_bad_recorded_data_option_is_located_with_its_value():
    with pytest.raises(OptionError) as err:
        survey(recording(), spacing=-1.0)
    assert (err.value.path, err.value.value, err.value.origin) == (("spacing",), -1.0, None)
    # A command line names the option by its flag: the message leaves its name out.
    assert str(err.value) == "must be > 0, got -1.0"
    assert err.value.line() == "spacing: must be > 0, got -1.0"
    assert ConfigError(err.value).messages == [err.value.line()]  # a config names its key
    with pytest.raises(OptionError) as unknown:
        survey(recording(), spaceing=1.0)
    assert (unknown.value.path, unknown.value.value) == (("spaceing",), 1.0)


# The command line: the same one line as ever ----------------------------------------------
def _refused(capsys, argv) -> str:
    assert main(argv) == 2
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert out == "" and len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _config(tmp_path, text: str):
    path = tmp_path / "c.yaml"
    path.write_text(f"sweep: {{scenarios: [RW], variants: {text}, sources: [[4, 7]]}}\n")
    return path


def test_a_built_in_components_bad_option_on_the_command_line(tmp_path, capsys):
    config = _config(tmp_path, "[{name: UCB, beta: -1}]")
    line = _refused(capsys, ["validate", str(config)])
    assert line == "adaptsamp: error: sweep.variants[0].beta: must be > 0, got -1"


def test_a_plugins_bad_option_on_the_command_line(tmp_path, capsys):
    needs_plugin("adaptsamp-acquisitions")
    config = _config(tmp_path, "[{name: TravelCost, per_metre: .inf}]")
    line = _refused(capsys, ["validate", str(config)])
    assert line == (
        "adaptsamp: error: sweep.variants[0].per_metre: must be a finite number, got .inf "
        "(variant 'TravelCost' of plugin package 'adaptsamp-acquisitions')"
    )


def test_a_bad_backend_option_on_the_command_line(tmp_path, capsys):
    config = _config(tmp_path, "[MaxVar]")
    argv = ["validate", str(config), "--set", "model.backend={name: sparse, inducing: 200}"]
    line = _refused(capsys, argv)
    assert line == (
        "adaptsamp: error: model.backend.inducing: 200 inducing points for 150 candidates: "
        "a sparse map needs fewer inducing points than candidates (the fast backend is exact)"
    )


def test_a_bad_recorded_data_option_on_the_command_line(tmp_path, capsys):
    data = tmp_path / "walk.csv"
    data.write_text("x,y,value\n0,0,-40\n4,3,-50\n9,14,-60\n")
    line = _refused(capsys, ["map", str(data), "--out", str(tmp_path / "o"), "--spacing", "-1"])
    assert line == "adaptsamp: error: --spacing: must be > 0, got -1.0"
    assert not (tmp_path / "o").exists()
