"""The conformance cases run on the built-in components."""

import unittest

import pytest

from adaptsamp.acquisition import VARIANTS, MeanVariance
from adaptsamp.fields import WiFiPathLoss
from adaptsamp.partition import PARTITIONS
from adaptsamp.robots import DistanceBudget, EnergyBudget, StraightLine, TimeBudget
from adaptsamp.scenarios import OPENINGS
from adaptsamp.testing import (
    AcquisitionTestCase,
    CostModelTestCase,
    FieldTestCase,
    MotionModelTestCase,
    OpeningTestCase,
    PartitionTestCase,
    VariantTestCase,
)
from adaptsamp.testing.cases import WORKSPACE
from tests.optional import needs_plugin


class TestWiFiField(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return WiFiPathLoss(WORKSPACE.bounds, source=(4.0, 7.0))


class TestWiFiFieldLog10(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return WiFiPathLoss(WORKSPACE.bounds, source=(0.0, 14.0), log_base="10", noise_variance=2.0)


class TestStraightLine(MotionModelTestCase, unittest.TestCase):
    def create_motion_model(self):
        return StraightLine(speed=0.8)


class TestTimeBudget(CostModelTestCase, unittest.TestCase):
    def create_cost_model(self):
        return TimeBudget(battery_s=500.0)


class TestEnergyBudget(CostModelTestCase, unittest.TestCase):
    def create_cost_model(self):
        return EnergyBudget(capacity_j=2e4, j_per_m=15.0, j_per_sample=2.0, power_w=10.0)


class TestDistanceBudget(CostModelTestCase, unittest.TestCase):
    def create_cost_model(self):
        return DistanceBudget(max_m=300.0, m_per_sample=0.5)


class TestMeanVariance(AcquisitionTestCase, unittest.TestCase):
    def create_acquisition(self, model):
        return MeanVariance(model, alpha=0.5, beta=0.5)


class TestMeanVarianceMinmax(AcquisitionTestCase, unittest.TestCase):
    def create_acquisition(self, model):
        return MeanVariance(model, 0.25, 0.75, scale="minmax", candidates=WORKSPACE.candidates())


# Every registered variant, partition and opening of the package passes its mixin.
def _variant_case(name):
    class Case(VariantTestCase, unittest.TestCase):
        def create_variant(self):
            return VARIANTS.build(name)

    Case.__name__ = Case.__qualname__ = f"TestVariant_{name.replace('.', '_')}"
    return Case


for _name in [e.name for e in VARIANTS.entries() if e.source == "adaptsamp"]:
    if _name not in ("weighted",):  # weighted has no default weights; its presets run
        globals()[f"TestVariant_{_name.replace('.', '_')}"] = _variant_case(_name)


class TestWeightedVariant(VariantTestCase, unittest.TestCase):
    def create_variant(self):
        return VARIANTS.build({"name": "weighted", "alpha": 0.2, "beta": 0.8, "scale": "minmax"})


class TestFixedVoronoi(PartitionTestCase, unittest.TestCase):
    def create_partition(self, bounds, team):
        return PARTITIONS.build({"name": "voronoi", "fixed": True}, bounds=bounds, team=team)


class TestDynamicVoronoi(PartitionTestCase, unittest.TestCase):
    def create_partition(self, bounds, team):
        return PARTITIONS.build("voronoi", bounds=bounds, team=team)


class TestSweep(OpeningTestCase, unittest.TestCase):
    def create_opening(self, bounds, start, baseline):
        return OPENINGS.build("sweep", bounds=bounds, start=start, baseline=baseline)


class TestRandomWalk(OpeningTestCase, unittest.TestCase):
    def create_opening(self, bounds, start, baseline):
        return OPENINGS.build("random_walk", bounds=bounds, start=start, baseline=baseline)


def test_a_throwaway_environment_sees_this_one_but_the_hidden(tmp_path):
    import yaml

    from adaptsamp.testing.environment import ThrowawayEnvironment, hidden_entries

    assert {p.name for p in hidden_entries(["pyyaml"])} >= {"yaml"}
    assert hidden_entries(["no-such-distribution"]) == set()
    env = ThrowawayEnvironment(tmp_path, hide=["pyyaml"])
    seen = env.python("-c", "import adaptsamp, torch; print(adaptsamp.__file__)")
    assert seen.returncode == 0, seen.stderr
    assert seen.stdout.strip() == __import__("adaptsamp").__file__
    hidden = env.python("-c", "import yaml")
    assert hidden.returncode == 1 and "No module named 'yaml'" in hidden.stderr
    assert yaml.__file__  # still here, in this environment


def test_a_plugin_package_is_found_by_its_name_alone():
    from adaptsamp.testing import PluginPackage

    needs_plugin("adaptsamp-terrain")
    needs_plugin("adaptsamp-robots")

    package = PluginPackage.installed("adaptsamp-terrain")
    assert (package.folder / "pyproject.toml").is_file()
    assert package.folder.name == "adaptsamp-terrain" and package.module == "adaptsamp_terrain"
    assert package.components == (("field", "dem"), ("field", "gridded"))
    assert package.unknown() == ["unknown field 'dem'", "unknown field 'gridded'"]
    robots = PluginPackage.installed("adaptsamp-robots")
    assert ("motion_model", "trapezoidal") in robots.components
    with pytest.raises(LookupError, match="not installed"):
        PluginPackage.installed("no-such-distribution")


def test_a_probe_runs_commands_and_imports_in_one_interpreter(tmp_path):
    from adaptsamp.testing.probe import run_step

    missing = run_step({"cli": ["validate", str(tmp_path / "none.yaml")]})
    assert missing["code"] == 2 and "cannot read" in missing["stderr"]
    listing = run_step({"cli": ["list"]})
    assert listing["code"] == 0 and "  MaxVar" in listing["stdout"]
    assert run_step({"import": "no_such_module_here"}) == {"file": None}
    assert run_step({"import": "adaptsamp"})["file"] == __import__("adaptsamp").__file__
    usage = run_step({"cli": ["no-such-command"]})
    assert usage["code"] == 2 and usage["stderr"]
