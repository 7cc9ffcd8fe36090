"""Every field declares the unit of its values; the conformance case checks it."""

import unittest

from adaptsamp.fields import Field, WiFiPathLoss
from adaptsamp.testing import FieldTestCase
from adaptsamp.testing.cases import WORKSPACE


class Undeclared(Field):
    def evaluate_true(self, X):
        return X.sum(-1)


class Unitless(Undeclared):
    unit = ""


def _outcome(field_class) -> unittest.TestResult:
    class Case(FieldTestCase, unittest.TestCase):
        def create_field(self):
            return field_class(WORKSPACE.bounds, 0.1)

    result = unittest.TestResult()
    Case("test_declares_the_unit_of_its_values").run(result)
    return result


def test_the_wifi_field_is_in_dbm():
    assert WiFiPathLoss(WORKSPACE.bounds, (4.0, 7.0)).unit == "dBm"


def test_a_field_that_does_not_declare_its_unit_fails_the_conformance_case():
    result = _outcome(Undeclared)
    assert len(result.failures) == 1
    assert "Undeclared does not declare its unit" in result.failures[0][1]
    # A quantity without a unit says so, and passes.
    assert _outcome(Unitless).wasSuccessful()
