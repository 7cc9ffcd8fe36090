"""The conformance cases run on the built-in components."""

import unittest

from adaptsamp.acquisition import MeanVariance
from adaptsamp.fields import WiFiPathLoss
from adaptsamp.robots import DistanceBudget, EnergyBudget, StraightLine, TimeBudget
from adaptsamp.testing import (
    AcquisitionTestCase,
    CostModelTestCase,
    FieldTestCase,
    MotionModelTestCase,
)
from adaptsamp.testing.cases import WORKSPACE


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
