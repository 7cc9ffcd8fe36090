"""Reusable conformance tests for plugins (GPyTorch's BaseKernelTestCase style).

A new component's test is one line of setup::

    class TestMyField(FieldTestCase, unittest.TestCase):
        def create_field(self):
            return MyField(bounds=WORKSPACE.bounds, noise_variance=0.1)

Each mixin checks the contract the engine relies on for its kind: shapes,
dtypes, finite values, determinism under a generator, budgets that are never
overspent, partitions that cover the workspace without overlap.

A plugin package's install test is its package's name
(:class:`PluginPackageTestCase`).
"""

from adaptsamp.testing.cases import (
    AcquisitionTestCase,
    CostModelTestCase,
    FieldTestCase,
    MapBackendTestCase,
    MotionModelTestCase,
)
from adaptsamp.testing.decisions import OpeningTestCase, PartitionTestCase, VariantTestCase
from adaptsamp.testing.environment import (
    PluginPackage,
    PluginPackageTestCase,
    ThrowawayEnvironment,
)
from adaptsamp.testing.planners import PlannerTestCase

__all__ = [
    "AcquisitionTestCase",
    "CostModelTestCase",
    "FieldTestCase",
    "MapBackendTestCase",
    "MotionModelTestCase",
    "OpeningTestCase",
    "PartitionTestCase",
    "PlannerTestCase",
    "VariantTestCase",
    "PluginPackage",
    "PluginPackageTestCase",
    "ThrowawayEnvironment",
]
