"""Messages of bad configs: every problem, one line each, its key path, the user's words."""

import pytest
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, ValidationError

from adaptsamp.config.errors import MAX_VALUE_CHARS, from_validation_error, known_keys, show
from adaptsamp.config.schema import StudyConfig
from adaptsamp.study import ConfigError, parse_study
from tests.conftest import small_study

#: What pydantic says that a user must never read.
JARGON = (
    "constrained-float",
    "function-after",
    "function-",
    "tagged-union",
    "list[",
    "(top level)",
    "Input should",
    "Field required",
    "Extra inputs",
    "Value error",
    "and 1 more",
    "more error",
)


def messages(cfg):
    with pytest.raises(ConfigError) as err:
        parse_study(cfg)
    lines = str(err.value).splitlines()
    assert lines == err.value.messages
    for line in lines:
        assert not any(j in line for j in JARGON), line
    return lines


def test_every_problem_is_listed_one_line_each_unknown_keys_first():
    cfg = small_study(["HT", "RW"], ["MaxMean"])
    cfg["sweep"]["scenario"] = cfg["sweep"].pop("scenarios")  # the typo of the issue
    cfg["seed"] = "three"
    cfg["model"] = {"priors": "yes", "refit_every": 0}
    cfg["run"] = {"on_bad_measurement": "ignore"}
    assert messages(cfg) == [
        "sweep.scenario: unknown key; did you mean 'scenarios'?",
        "seed: must be a whole number, got 'three'",
        "model.priors: must be true or false, got 'yes'",
        "model.refit_every: must be > 0, got 0",
        "run.on_bad_measurement: must be 'fail' or 'skip', got 'ignore'",
        "sweep.scenarios: required, but missing",
    ]


def test_a_teams_problems_name_each_key():
    cfg = small_study(["RW"], ["MaxMean"])
    team = cfg["scenarios"]["RW"]["team"]
    team.update(speed="fast", sample_time_s=0, sped=2)
    lines = messages(cfg)
    assert "scenarios.RW.team.speed: must be a number, got 'fast'" in lines
    assert "scenarios.RW.team.sample_time_s: must be > 0, got 0" in lines
    assert any(line.startswith("scenarios.RW.team.sped: unknown team key") for line in lines)


@pytest.mark.parametrize("value", [float("nan"), float("inf")], ids=["nan", "inf"])
def test_a_battery_that_never_ends_is_refused(value):
    cfg = small_study(["RW"], ["MaxMean"])
    cfg["scenarios"]["RW"]["team"]["battery_s"] = value
    assert messages(cfg) == [
        f"scenarios.RW.team.battery_s: must be a finite number, got {show(value)}"
    ]


def test_union_branches_give_one_message_for_the_branch_that_applies():
    class Team(BaseModel):
        model_config = ConfigDict(extra="forbid")
        speed: PositiveFloat | list[PositiveFloat] = 1.0
        battery_s: PositiveFloat | list[PositiveFloat] = 1.0
        sample_time_s: PositiveFloat | list[PositiveFloat] = 1.0

    data = {"speed": "fast", "battery_s": [10, -2], "sample_time_s": 0}
    with pytest.raises(ValidationError) as err:
        Team.model_validate(data)
    assert from_validation_error(err.value, data=data, model=Team).messages == [
        "speed: must be a number or a list, got 'fast'",
        "battery_s[1]: must be > 0, got -2",
        "sample_time_s: must be > 0, got 0",
    ]


def test_points_and_lists_name_the_item():
    cfg = small_study(["RW"], ["MaxMean"])
    cfg["sweep"]["sources"] = [[4], "ab", [1, 2, 3]]
    assert messages(cfg) == [
        "sweep.sources[0][1]: missing: the list has 1 item, got [4]",
        "sweep.sources[1]: must be a list, got 'ab'",
        "sweep.sources[2]: must have at most 2 items, got [1, 2, 3]",
    ]


def test_unknown_keys_list_the_known_ones_when_none_is_close():
    (line,) = messages({**small_study(["HT"], ["MaxMean"]), "colour": "red"})
    assert line.startswith("colour: unknown key; known keys: acquisition, field, ")
    assert "sweep" in line and "workspace" in line


def test_a_problem_without_a_key_is_the_validators_own_words():
    cfg = small_study(["HT"], ["MaxMean"])
    cfg["sweep"]["sources"] = [[4, 20]]
    assert messages(cfg) == ["sweep.sources[0]: [4.0, 20.0] is outside the workspace"]


def test_long_values_are_cut():
    cfg = small_study(["HT"], ["MaxMean"])
    cfg["seed"] = "x" * 500
    (line,) = messages(cfg)
    assert line.startswith("seed: must be a whole number, got 'xxx") and line.endswith("...")
    assert len(line) < 40 + MAX_VALUE_CHARS


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (float("nan"), ".nan"),
        (float("inf"), ".inf"),
        (-float("inf"), "-.inf"),
        (True, "true"),
        (None, "null"),
        ("three", "'three'"),
        ("a\nb", "'a\\nb'"),
        ([4, 7.5], "[4, 7.5]"),
        ({"a": [1]}, "{a: [1]}"),
        (10**400, "10000000000000000000..."),
    ],
)
def test_values_are_shown_as_yaml_on_one_line(value, text):
    assert show(value) == text


def test_known_keys_follow_the_schema_through_dicts_lists_and_optionals():
    assert known_keys(StudyConfig, ["scenarios", "RW"])[:3] == ["acquisition", "field", "model"]
    assert "trials" in known_keys(StudyConfig, ["sweep"])
    assert known_keys(StudyConfig, ["run"]) == ["max_samples", "max_time_s", "on_bad_measurement"]
    assert known_keys(StudyConfig, ["nowhere"]) == []


class Inner(BaseModel):
    model_config = ConfigDict(extra="forbid")
    rate: PositiveFloat | list[PositiveFloat] = 1.0


class Outer(BaseModel):
    model_config = ConfigDict(extra="forbid")
    inner: Inner = Field(default_factory=Inner)
    names: list[str] = []


def test_without_the_input_pydantic_names_are_still_dropped():
    with pytest.raises(ValidationError) as err:
        Outer.model_validate({"inner": {"rate": -1, "rte": 2}, "names": [1]})
    error = from_validation_error(err.value, prefix="scenarios.X")
    assert error.messages == [
        "scenarios.X.inner.rte: unknown key",
        "scenarios.X.inner.rate: must be > 0, got -1",
        "scenarios.X.names[0]: must be a string, got 1",
    ]


def test_an_unknown_scenario_of_the_sweep_names_its_item():
    # Found by the config fuzzer: the message named the whole list.
    cfg = small_study(["HT"], ["MaxMean"])
    cfg["sweep"]["scenarios"] = ["HT", "XX"]
    (line,) = messages(cfg)
    assert line.startswith("sweep.scenarios[1]: unknown scenario 'XX'")


@pytest.mark.parametrize(
    "key, value, expected",
    [
        (
            "variants",
            ["MaxMean", {"name": "UCB", "label": "a"}, {"name": "UCB", "beta": 2.0, "label": "b"}],
            "sweep.variants[2]: the same variant as sweep.variants[1] (labels aside): "
            "its runs would be the same runs",
        ),
        (
            "sources",
            [[4, 7], [1, 1], [4.0, 7.0]],
            "sweep.sources[2]: the same point as sweep.sources[0]",
        ),
    ],
)
def test_a_variant_or_source_given_twice_names_both(key, value, expected):
    # Found by the config fuzzer: 'sweep: two runs resolve to the same settings
    # (duplicate sources?)' for two variants of one setting under two labels.
    from adaptsamp.study import expand

    cfg = small_study(["HT"], ["MaxMean"])
    cfg["sweep"][key] = value
    with pytest.raises(ConfigError) as err:
        expand(parse_study(cfg))
    assert err.value.messages == [expected]


def test_a_default_start_outside_a_small_workspace_names_its_robot_and_what_to_set():
    # Found by the config fuzzer: 'scenarios: [3.0, 10.0] is outside the workspace' for
    # a scenario the config does not change, its key path lost.
    cfg = small_study(["HT"], ["MaxMean"])
    cfg["workspace"] = {"x": [0, 4], "y": [0, 4]}
    cfg["sweep"].update(scenarios=["HT", "FVP"], sources=[[1, 1]])
    cfg["scenarios"] = {"HT": {"opening": {"rows": 3}}}
    assert messages(cfg) == [
        "scenarios.HT.team.starts[0]: the default team's start [4.5, 0.0] is outside the "
        "workspace; set scenarios.HT.team.starts",
        "scenarios.FVP.team.starts[1]: the default team's start [3.0, 10.0] is outside the "
        "workspace; set scenarios.FVP.team.starts",
        "scenarios.FVP.team.starts[2]: the default team's start [7.0, 7.0] is outside the "
        "workspace; set scenarios.FVP.team.starts",
    ]


def test_an_opening_too_large_is_listed_beside_a_start_outside():
    cfg = small_study(["HT"], ["MaxMean"])
    cfg["scenarios"]["HT"]["team"]["starts"] = [[40, 0]]
    cfg["scenarios"]["HT"]["opening"] = {"rows": 200, "cols": 200}  # each in range, not both
    lines = messages(cfg)
    assert [line.split(":")[0] for line in lines] == [
        "scenarios.HT.team.starts[0]",
        "scenarios.HT.opening",
    ]


def test_a_sweep_count_past_its_range_is_named_at_its_key():
    cfg = small_study(["HT"], ["MaxMean"])
    cfg["scenarios"]["HT"]["opening"] = {"rows": 10**6, "cols": 3}
    assert messages(cfg) == ["scenarios.HT.opening.rows: must be <= 5000, got 1000000"]


def test_a_scenarios_source_outside_is_named_beside_its_default_start_outside():
    cfg = small_study(["HT"], ["MaxMean"])
    cfg["workspace"] = {"x": [0, 12], "y": [0, 8], "spacing": 2}
    cfg["sweep"].pop("sources")
    cfg["scenarios"]["DVP"] = {"field": {"source": [100, 100]}}
    assert [line.split(": ")[0] for line in messages(cfg)] == [
        "scenarios.DVP.team.starts[1]",
        "scenarios.DVP.field.source",
    ]


@pytest.mark.parametrize("spacing", [5e-324, 1e-300])
def test_a_spacing_too_fine_to_count_is_refused_naming_it(spacing):
    # Found by the slow fuzzer: 5e-324 raised OverflowError (9 / 5e-324 is inf).
    cfg = small_study(["HT"], ["MaxMean"])
    cfg["workspace"] = {"spacing": spacing}
    (line,) = messages(cfg)
    assert line.startswith("workspace.spacing: gives more than 1,000,000 candidates")


def test_later_stages_are_checked_around_the_values_already_found_wrong():
    cfg = small_study(["RW", "DVP"], ["MaxMean", "UCB"])
    cfg["sweep"]["scenarios"] = ["RW", "XX", "DVP"]
    cfg["sweep"]["variants"] = ["Nope", {"name": "UCB", "beta": -1}, "MaxVar"]
    cfg["sweep"]["sources"] = ["ab", [4, 7], [40, 7]]
    cfg["scenarios"]["DVP"]["model"] = {"refit_every": 0}
    cfg["scenarios"]["DVP"]["team"]["sped"] = 1
    lines = messages(cfg)
    assert [line.split(": ")[0] for line in lines] == [
        "scenarios.DVP.model.refit_every",
        "sweep.scenarios[1]",
        "sweep.variants[0]",
        "sweep.variants[1].beta",
        "sweep.sources[0]",
        "scenarios.DVP.team.sped",
        "sweep.sources[2]",  # its index in the file, though sources[0] was left out
    ]
    assert lines[-1] == "sweep.sources[2]: [40.0, 7.0] is outside the workspace"


def test_a_check_that_reads_a_value_found_wrong_is_not_run_against_its_default():
    # The source lies in the workspace the user meant, not in the default one.
    cfg = small_study(["RW"], ["MaxMean"])
    cfg["workspace"] = {"x": [0, -5], "y": [0, 30]}
    cfg["sweep"]["sources"] = [[4, 20]]
    cfg["scenarios"]["RW"]["team"]["sped"] = 2
    assert messages(cfg) == [
        "workspace.x: must be [low, high] with low < high, got [0.0, -5.0]",
        "scenarios.RW.team.sped: unknown team key; known: starts, sample_time_s, motion, "
        "cost, speed, battery_s; did you mean 'speed'?",
    ]


def test_a_misspelt_option_of_a_component_gets_a_did_you_mean():
    cfg = small_study(["RW"], [{"name": "UCB", "bta": 3}])
    cfg["field"] = {"name": "wifi", "sources": [[4, 7]]}
    cfg["scenarios"]["RW"]["opening"] = {"sampels": 3, "colour": 1}
    assert messages(cfg) == [
        "field.sources: unknown key; did you mean 'source'?",
        "sweep.variants[0].bta: unknown key; did you mean 'beta'?",
        "scenarios.RW.opening.sampels: unknown key; did you mean 'samples'?",
        "scenarios.RW.opening.colour: unknown key",
    ]
