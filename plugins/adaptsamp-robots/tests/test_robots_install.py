"""Installing this folder makes `grid`, `trapezoidal`, `hover_energy` and `weighted_voronoi`
components by name; uninstalling removes them."""

import unittest
from pathlib import Path

import pandas as pd
import pytest

from adaptsamp import run_study
from adaptsamp.testing import PluginPackageTestCase

CONFIG = Path(__file__).resolve().parents[3] / "configs" / "robots.yaml"


class TestRobotsPackage(PluginPackageTestCase, unittest.TestCase):
    distribution = "adaptsamp-robots"
    # Two of its config's runs: a real `adaptsamp run` writing the usual tables.
    overrides = ("sweep.variants=[MaxVar]",)

    def check_study(self, out, stdout):
        super().check_study(out, stdout)
        summary = pd.read_csv(out / "summary.csv")
        self.assertEqual(summary["scenario"].tolist(), ["RW", "DVP"])
        self.assertTrue((summary["samples_mean"] > 20).all())


@pytest.mark.slow
def test_the_whole_robots_config_runs(tmp_path):
    results = run_study(CONFIG, out=tmp_path / "study", jobs=1, progress=False)
    assert results.ok and len(results.manifest.runs) == 6
