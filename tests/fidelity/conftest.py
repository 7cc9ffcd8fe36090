"""Fixtures of the fidelity tests: the small real study the findings are tested on."""

from tests.study.conftest import reference  # noqa: F401  (a fixture, used by name)
