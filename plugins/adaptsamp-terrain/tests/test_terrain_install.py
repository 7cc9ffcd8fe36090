"""Installing this folder makes `dem` and `gridded` fields by name; uninstalling removes them."""

import unittest
from pathlib import Path

import pandas as pd
import pytest

from adaptsamp import run_study
from adaptsamp.testing import PluginPackageTestCase

CONFIG = Path(__file__).resolve().parents[3] / "configs" / "terrain.yaml"


@pytest.mark.slow  # installs the package into a fresh virtual environment
class TestTerrainPackage(PluginPackageTestCase, unittest.TestCase):
    distribution = "adaptsamp-terrain"
    # Two of its config's runs: a real `adaptsamp run` writing the usual tables.
    overrides = ("sweep.scenarios=[RW]", "sweep.variants=[Alpha0.5, baseline]")

    def check_study(self, out, stdout):
        super().check_study(out, stdout)
        self.assertIn("localisation accuracy", stdout)
        self.assertEqual(len(list((out / "runs").glob("*.parquet"))), 2)
        summary = pd.read_csv(out / "summary.csv")
        self.assertEqual(summary["variant"].tolist(), ["Alpha0.5", "baseline"])
        self.assertTrue((summary["rmse_mean"] > 0).all())


@pytest.mark.slow
def test_the_whole_terrain_config_runs(tmp_path):
    results = run_study(CONFIG, out=tmp_path / "study", jobs=1, progress=False)
    assert results.ok and len(results.manifest.runs) == 10
    assert set(results.localization["scenario"]) == {"HT", "RW"}
    assert results.localization["accuracy_pct"].between(0, 100).all()
