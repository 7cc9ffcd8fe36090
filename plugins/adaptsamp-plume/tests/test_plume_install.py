"""Installing this folder makes `plume` and `radiation` fields by name; uninstalling drops them."""

import unittest
from pathlib import Path

import pandas as pd
import pytest

from adaptsamp import run_study
from adaptsamp.testing import PluginPackageTestCase

CONFIG = Path(__file__).resolve().parents[3] / "configs" / "plume.yaml"
BREAKDOWN = {"found_0_pct", "found_1_pct", "all_found_pct"}


@pytest.mark.slow  # installs the package into a fresh virtual environment
class TestPlumePackage(PluginPackageTestCase, unittest.TestCase):
    distribution = "adaptsamp-plume"
    # Two of its config's runs: a real `adaptsamp run` writing the usual tables.
    overrides = ("sweep.scenarios=[RW]", "sweep.variants=[Alpha0.5, baseline]")

    def check_study(self, out, stdout):
        super().check_study(out, stdout)
        self.assertIn("all sources found", stdout)
        self.assertEqual(len(list((out / "runs").glob("*.parquet"))), 2)
        self.assertTrue(set(pd.read_csv(out / "localization.csv").columns) >= BREAKDOWN)


@pytest.mark.slow
def test_the_whole_plume_config_runs(tmp_path):
    results = run_study(CONFIG, out=tmp_path / "study", jobs=1, progress=False)
    assert results.ok and len(results.manifest.runs) == 8
    assert set(results.localization.columns) >= BREAKDOWN
