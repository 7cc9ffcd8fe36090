"""Teams changed in part: one key, per-robot lists, another size, the models' options."""

import pytest
from pydantic import ValidationError

from adaptsamp.registry import Component
from adaptsamp.robots import UAV, UGVS, override_team


def errors(change, team=UGVS):
    with pytest.raises(ValidationError) as err:
        override_team(team, change)
    return [(e["loc"], e["msg"]) for e in err.value.errors()]


def test_one_key_changes_only_that_key():
    team = override_team(UGVS, {"battery_s": 300})
    assert [r.cost for r in team] == [Component("time_budget", {"battery_s": 300.0})] * 3
    for new, old in zip(team, UGVS, strict=True):
        assert (new.start, new.sample_time_s, new.motion, new.name) == (
            old.start,
            old.sample_time_s,
            old.motion,
            old.name,
        )


def test_per_robot_lists_and_scalars_mix():
    team = override_team(UGVS, {"speed": [0.5, 0.8, 1.2], "sample_time_s": 2.0})
    assert [r.motion.options["speed"] for r in team] == [0.5, 0.8, 1.2]
    assert {r.sample_time_s for r in team} == {2.0}


def test_a_list_of_the_wrong_length_is_an_error_naming_the_key():
    assert errors({"speed": [0.5, 0.8]}) == [(("speed",), "has 2 values for 3 robots")]


def test_other_sizes_copy_the_first_default_robot():
    team = override_team(UGVS, {"starts": [[1, 1], [8, 13]]})
    assert [r.start for r in team] == [(1.0, 1.0), (8.0, 13.0)]
    assert {(r.sample_time_s, r.motion) for r in team} == {(3.2, UGVS[0].motion)}
    assert override_team([UAV], {}) == (UAV,)


def test_another_cost_model_starts_from_its_own_defaults():
    team = override_team([UAV], {"cost": "energy", "capacity_j": 900, "j_per_sample": 2})
    assert team[0].cost == Component("energy", {"capacity_j": 900.0, "j_per_sample": 2.0})
    assert errors({"cost": "energy"}, [UAV]) == [(("capacity_j",), "Field required")]


def test_unknown_and_bad_keys_name_themselves():
    ((loc, msg),) = errors({"battery": 3})
    assert loc == ("battery",) and msg.startswith("unknown team key; known: starts")
    assert errors({"speed": 0})[0][0] == ("speed",)
    assert errors({"battery_s": [1, float("nan"), 3]}) == [
        (("battery_s", 1), "Input should be a finite number")
    ]
    assert errors({"starts": [[0, 0], [0, 0]]})[0][0] == ("starts", 1)


def test_a_bad_start_is_listed_beside_a_list_of_the_wrong_length():
    # Found by the config fuzzer: a team of one bad start hid the start's own error.
    assert sorted(errors({"starts": [[1]], "battery_s": [20, 20, 20]})) == [
        (("battery_s",), "has 3 values for 1 robots"),
        (("starts", 0, 1), "Field required"),
    ]
