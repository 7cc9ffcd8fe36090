"""Run identity: the id hashes what differs from the defaults, plus the algorithm version."""

import pytest

from adaptsamp.acquisition import VARIANTS, WeightedVariant
from adaptsamp.options import Finite
from adaptsamp.runs import spec as spec_module
from adaptsamp.study import expand, parse_study
from tests.conftest import small_study


def ids(cfg):
    return [r.run_id for r in expand(parse_study(cfg))]


def test_stating_a_default_changes_no_id():
    base = small_study(["RW", "FVP"], ["MaxMean", "MaxVarMaxMean"])
    explicit = small_study(["RW", "FVP"], ["MaxMean", {"name": "MaxVarMaxMean", "threshold": 5}])
    explicit["acquisition"] = {"scale": "raw"}
    explicit["model"] = {"refit_every": 1, "priors": True}
    explicit["scenarios"]["FVP"]["partition"] = {"fixed": True}
    assert ids(base) == ids(explicit)


def test_a_label_or_the_study_name_changes_no_id():
    base = small_study(["RW"], ["MaxVar"])
    labelled = small_study(["RW"], [{"name": "MaxVar", "label": "explore"}], name="other")
    assert ids(base) == ids(labelled)


def test_a_new_option_with_a_default_changes_no_id():
    class WithDamping(WeightedVariant):
        def __init__(self, alpha: Finite, beta: Finite, scale="raw", damping: Finite = 0.0):
            super().__init__(alpha, beta, scale)

    cfg = small_study(["RW"], ["test_v"])
    VARIANTS.add("test_v", WeightedVariant, alpha=0.5, beta=0.5)
    before = ids(cfg)
    VARIANTS.remove("test_v")
    VARIANTS.add("test_v", WithDamping, alpha=0.5, beta=0.5)
    try:
        assert ids(cfg) == before
    finally:
        VARIANTS.remove("test_v")


def test_settings_that_change_results_change_the_id():
    base = ids(small_study(["RW"], ["MaxVar"]))
    assert ids(small_study(["RW"], [{"name": "MaxVar", "scale": "minmax"}])) != base
    assert ids(small_study(["RW"], ["MaxVar"], model={"refit_every": 2})) != base


def test_the_algorithm_version_is_part_of_the_id(monkeypatch):
    cfg = small_study(["RW"], ["MaxVar"])
    before = ids(cfg)
    monkeypatch.setattr(spec_module, "ALGORITHM_VERSION", spec_module.ALGORITHM_VERSION + 1)
    assert ids(cfg) != before


@pytest.mark.parametrize("variant", ["MaxVar", {"name": "UCB", "beta": 4}])
def test_identity_is_plain_json(variant):
    (spec,) = expand(parse_study(small_study(["RW"], [variant])))
    identity = spec.identity()
    assert "study" not in identity and identity["team"][0]["sample_time_s"] == 2.15
