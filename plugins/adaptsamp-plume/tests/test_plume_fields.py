"""The plume and radiation fields: their documented formulas, several sources, bad options."""

import math
import re
import unittest

import numpy as np
import pytest
import torch
from adaptsamp_plume import GaussianPlume, PointSources

from adaptsamp.fields import FIELDS
from adaptsamp.testing import FieldTestCase
from adaptsamp.testing.cases import WORKSPACE

D = torch.float64
B = WORKSPACE.bounds


class TestPlume(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return GaussianPlume(B)


class TestPlumeThreeSourcesDiagonalWind(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return GaussianPlume(
            B,
            sources=((1.0, 1.0), (8.0, 2.0), (4.5, 9.0)),
            release_rates=(1.0, 3.0, 0.5),
            wind_direction_deg=135.0,
            wind_speed=3.0,
            release_height=0.0,
            noise_variance=0.5,
        )


class TestRadiation(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return PointSources(B)


class TestRadiationOneSourceNoAir(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return PointSources(B, sources=((9.0, 14.0),), strengths=(500.0,), attenuation=0.0)


def plume_formula(q, s, rate, wind_deg, u, H, z, ay, by, az, bz, x0):
    """The module's formula, written out for one source and one point."""
    th = math.radians(wind_deg)
    dx, dy = q[0] - s[0], q[1] - s[1]
    x = dx * math.cos(th) + dy * math.sin(th)
    y = -dx * math.sin(th) + dy * math.cos(th)
    if x < 0:
        return 0.0
    sy, sz = ay * (x + x0) ** by, az * (x + x0) ** bz
    vertical = math.exp(-((z - H) ** 2) / (2 * sz**2)) + math.exp(-((z + H) ** 2) / (2 * sz**2))
    return rate / (2 * math.pi * u * sy * sz) * math.exp(-(y**2) / (2 * sy**2)) * vertical


OPTIONS = {
    "wind_direction_deg": 30.0,
    "wind_speed": 2.5,
    "release_height": 0.8,
    "sensor_height": 0.3,
    "dispersion_y": (0.5, 0.8),
    "dispersion_z": (0.25, 0.9),
    "virtual_distance": 0.7,
}


def test_the_plume_is_the_documented_standard_form():
    sources, rates = ((2.0, 3.0), (6.0, 10.0)), (1.5, 4.0)
    field = GaussianPlume(B, sources=sources, release_rates=rates, background=0.2, **OPTIONS)
    gen = torch.Generator().manual_seed(1)
    X = torch.rand(300, 2, generator=gen, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)
    args = [OPTIONS[k] for k in ("wind_direction_deg", "wind_speed", "release_height")]
    args += [OPTIONS["sensor_height"], *OPTIONS["dispersion_y"], *OPTIONS["dispersion_z"]]
    args += [OPTIONS["virtual_distance"]]
    expected = [
        0.2
        + sum(plume_formula(q.tolist(), s, r, *args) for s, r in zip(sources, rates, strict=True))
        for q in X
    ]
    np.testing.assert_allclose(field.evaluate_true(X).numpy(), expected, rtol=1e-12)
    # Not vacuous: points both in and out of the plumes.
    values = field.evaluate_true(X)
    assert (values == 0.2).any() and (values > 0.3).any()


def test_upwind_is_background_and_the_peak_is_at_the_release():
    field = GaussianPlume(B, sources=((4.0, 3.0),), release_rates=(2.0,), background=0.1)
    upwind = torch.tensor([[4.0, 2.9], [1.0, 0.0], [8.0, 2.0]], dtype=D)
    assert field.evaluate_true(upwind).tolist() == [0.1, 0.1, 0.1]
    fine = torch.cartesian_prod(
        torch.linspace(0, 9, 91, dtype=D), torch.linspace(0, 14, 141, dtype=D)
    )
    values = field.evaluate_true(fine)
    assert fine[values.argmax()].tolist() == pytest.approx([4.0, 3.0])
    # Downwind along the centreline the concentration falls off.
    line = torch.tensor([[4.0, y] for y in (3.0, 4.0, 6.0, 10.0, 14.0)], dtype=D)
    assert (field.evaluate_true(line).diff() < 0).all()


def test_turning_the_wind_turns_the_plume():
    source = (4.5, 7.0)
    east = GaussianPlume(B, sources=(source,), release_rates=(1.0,), wind_direction_deg=0.0)
    north = GaussianPlume(B, sources=(source,), release_rates=(1.0,), wind_direction_deg=90.0)
    offsets = torch.tensor([[1.0, 0.3], [3.0, -1.0], [0.5, 0.0], [-2.0, 1.0]], dtype=D)
    s = torch.tensor(source, dtype=D)
    turned = torch.stack([-offsets[:, 1], offsets[:, 0]], dim=-1)  # rotated 90 degrees
    assert torch.allclose(east.evaluate_true(s + offsets), north.evaluate_true(s + turned))


def test_sources_add_and_every_source_is_listed():
    a = GaussianPlume(B, sources=((2.0, 2.0),), release_rates=(2.0,), background=0.0)
    b = GaussianPlume(B, sources=((6.0, 6.0),), release_rates=(1.5,), background=0.0)
    both = GaussianPlume(B, background=0.0)
    X = WORKSPACE.candidates()
    assert torch.allclose(both.evaluate_true(X), a.evaluate_true(X) + b.evaluate_true(X))
    assert both.sources.tolist() == [[2.0, 2.0], [6.0, 6.0]]
    assert PointSources(B).sources.tolist() == [[2.0, 11.0], [7.0, 3.0]]


def test_radiation_is_inverse_square_with_attenuation():
    s, h, mu = (4.0, 7.0), 0.5, 0.2
    field = PointSources(
        B, sources=(s,), strengths=(80.0,), attenuation=mu, detector_height=h, background=3.0
    )
    for d in (0.0, 1.0, 2.5, 6.0):
        r = math.sqrt(d**2 + h**2)
        q = torch.tensor([s[0], s[1] + d], dtype=D)
        assert field.evaluate_true(q).item() == pytest.approx(3.0 + 80.0 * math.exp(-mu * r) / r**2)
    # Without air, doubling the slant distance quarters the rate above background.
    air_free = PointSources(B, sources=(s,), strengths=(80.0,), attenuation=0.0, background=0.0)
    near, far = torch.tensor([[4.0, 8.0]], dtype=D), torch.tensor([[4.0, 7.0 + 3**0.5]], dtype=D)
    # slant distances sqrt(1 + 1) and sqrt(3 + 1) = 2: ratio (2 / sqrt 2)^2 = 2
    assert (air_free.evaluate_true(near) / air_free.evaluate_true(far)).item() == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("factory", "options", "message"),
    [
        (GaussianPlume, {"release_rates": (1.0,)}, "release_rates: has 1 values for 2 sources"),
        (PointSources, {"strengths": (1.0, 2.0, 3.0)}, "strengths: has 3 values for 2 sources"),
        (GaussianPlume, {"sources": ((2.0, 2.0), (9.5, 3.0))}, "sources[1]: [9.5, 3.0] is outside"),
        (PointSources, {"sources": ((1.0, 1.0), (1.0, 1.0))}, "sources[1]: [1.0, 1.0] repeats"),
        (PointSources, {"sources": ((float("nan"), 1.0), (1.0, 1.0))}, "not a finite point"),
        (GaussianPlume, {"sources": ()}, "sources: must be a non-empty list"),
        (GaussianPlume, {"release_rates": (1.0, 0.0)}, "release_rates: must all be finite and > 0"),
    ],
)
def test_bad_sources_and_rates_are_refused(factory, options, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        factory(B, **options)


def test_registered_by_name():
    assert isinstance(FIELDS.build("plume", bounds=B), GaussianPlume)
    built = FIELDS.build({"name": "radiation", "background": 0.0}, bounds=B)
    assert isinstance(built, PointSources) and built.background == 0.0
