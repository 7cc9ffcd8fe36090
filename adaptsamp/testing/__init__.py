"""Reusable conformance tests for plugins (GPyTorch's BaseKernelTestCase style).

A new component's test is one line of setup::

    class TestMyField(FieldTestCase, unittest.TestCase):
        def create_field(self):
            return MyField(bounds=WORKSPACE.bounds, noise_variance=0.1)
"""

from adaptsamp.testing.cases import (
    AcquisitionTestCase,
    CostModelTestCase,
    FieldTestCase,
    MotionModelTestCase,
)

__all__ = ["AcquisitionTestCase", "CostModelTestCase", "FieldTestCase", "MotionModelTestCase"]
