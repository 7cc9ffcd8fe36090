import math

import pytest
import torch

from adaptsamp.fields import FIELDS, WiFiPathLoss

BOUNDS = torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=torch.float64)


def hand_rss(
    d: float, n: float, log, p_tx: float = 20.0, f: float = 2.4e9, d0: float = 1.0
) -> float:
    lam = 299_792_458.0 / f
    rss_d0 = p_tx + 20 * math.log10(lam / (4 * math.pi * d0))
    return rss_d0 - 10 * n * log(max(d, d0) / d0)


@pytest.mark.parametrize("base,log", [("e", math.log), ("10", math.log10)])
@pytest.mark.parametrize("n", [2.0, 3.0])
def test_matches_hand_computed_values(base, log, n):
    field = WiFiPathLoss(BOUNDS, source=(4.0, 7.0), path_loss_exponent=n, log_base=base)
    X = torch.tensor([[4.0, 7.0], [7.0, 11.0], [0.0, 0.0], [9.0, 14.0]], dtype=torch.float64)
    dists = [0.0, 5.0, math.hypot(4, 7), math.hypot(5, 7)]
    expected = torch.tensor([hand_rss(d, n, log) for d in dists], dtype=torch.float64)
    torch.testing.assert_close(field.evaluate_true(X), expected, rtol=0, atol=1e-12)


def test_free_space_level_at_reference_distance():
    field = WiFiPathLoss(BOUNDS, source=(0.0, 0.0))
    # lambda = c / 2.4 GHz ~ 0.1249 m; 20 log10(lambda / 4 pi) ~ -40.05 dB
    assert field.wavelength == pytest.approx(0.12491, abs=1e-5)
    assert field.rss_d0 == pytest.approx(20 - 40.05, abs=0.01)


def test_clamps_inside_reference_distance():
    field = WiFiPathLoss(BOUNDS, source=(4.0, 7.0), reference_distance=2.0)
    near = torch.tensor([[4.0, 7.0], [4.5, 7.0], [5.9, 7.0], [4.0, 9.0]], dtype=torch.float64)
    values = field.evaluate_true(near)
    assert torch.all(values == values[0])
    assert values[0] == pytest.approx(field.rss_d0)
    beyond = field.evaluate_true(torch.tensor([[4.0, 11.0]], dtype=torch.float64))
    assert beyond[0] == pytest.approx(field.rss_d0 - 30 * math.log(2.0))


def test_noise_is_reproducible_and_has_the_configured_variance():
    field = WiFiPathLoss(BOUNDS, source=(4.0, 7.0), noise_variance=0.65)
    X = torch.full((20000, 2), 2.0, dtype=torch.float64)
    a = field(X, generator=torch.Generator().manual_seed(3))
    b = field(X, generator=torch.Generator().manual_seed(3))
    assert torch.equal(a, b)
    resid = a - field.evaluate_true(X)
    assert resid.var().item() == pytest.approx(0.65, rel=0.05)
    assert abs(resid.mean().item()) < 0.03


def test_batch_shapes():
    field = FIELDS.build({"name": "wifi", "source": (1.0, 1.0)}, bounds=BOUNDS)
    X = torch.rand(3, 5, 2, dtype=torch.float64)
    assert field.evaluate_true(X).shape == (3, 5)
    assert field.sources.shape == (1, 2)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"log_base": "2"}, "log_base"),
        ({"noise_variance": 0.0}, "noise_variance"),
        ({"reference_distance": -1.0}, "reference_distance"),
        ({"frequency_hz": 0.0}, "frequency_hz"),
    ],
)
def test_rejects_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        WiFiPathLoss(BOUNDS, source=(1.0, 1.0), **kwargs)
