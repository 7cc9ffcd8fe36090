"""Installing this folder makes `TravelCost` and `qUCB` variants by name; uninstalling removes
them."""

import unittest
from pathlib import Path

import pandas as pd
import pytest

from adaptsamp import run_study
from adaptsamp.testing import PluginPackageTestCase

CONFIG = Path(__file__).resolve().parents[3] / "configs" / "acquisitions.yaml"


@pytest.mark.slow  # installs the package into a fresh virtual environment
class TestAcquisitionsPackage(PluginPackageTestCase, unittest.TestCase):
    distribution = "adaptsamp-acquisitions"
    # Two of its config's runs: a real `adaptsamp run` writing the usual tables.
    overrides = (
        "sweep.scenarios=[DVP]",
        "sweep.variants=[{name: TravelCost, inner: UCB}, qUCB]",
        "sweep.trials=1",
        "scenarios.DVP.team.battery_s=120",
    )

    def check_study(self, out, stdout):
        super().check_study(out, stdout)
        summary = pd.read_csv(out / "summary.csv")
        self.assertEqual(summary["variant"].tolist(), ["TravelCost(inner=UCB)", "qUCB"])


@pytest.mark.slow
def test_the_whole_acquisitions_config_runs(tmp_path):
    results = run_study(CONFIG, out=tmp_path / "study", jobs=1, progress=False)
    assert results.ok and len(results.manifest.runs) == 16
