"""Fixtures of the online tests: a survey walk over the study's area."""

from __future__ import annotations

import pytest

from tests.recorded.recordings import Walk, wifi_walk


@pytest.fixture
def walk() -> Walk:
    """40 noisy Wi-Fi measurements at random points, 0.5 s apart."""
    return wifi_walk()
