"""Acquisition arithmetic on a mock posterior (as BoTorch tests UpperConfidenceBound)."""

import pytest
import torch
from botorch.optim import optimize_acqf_discrete
from botorch.utils.testing import MockModel, MockPosterior

from adaptsamp.acquisition import (
    VARIANTS,
    Decision,
    MaxVarMaxMean,
    MeanVariance,
    choose_candidate,
)
from adaptsamp.models import GPMap

D = torch.float64


def mock(mean, variance):
    mean = torch.as_tensor(mean, dtype=D).reshape(-1, 1, 1)
    variance = torch.as_tensor(variance, dtype=D).reshape(-1, 1, 1)
    return MockModel(MockPosterior(mean=mean, variance=variance))


@pytest.mark.parametrize("alpha,beta", [(1, 0), (0.75, 0.25), (0.5, 0.5), (0.25, 0.75), (0, 1)])
def test_raw_scale_is_exact(alpha, beta):
    mean, var = [-40.0, -55.5, -70.25], [0.5, 4.0, 9.0]
    acqf = MeanVariance(mock(mean, var), alpha, beta)
    X = torch.zeros(3, 1, 2, dtype=D)
    out = acqf(X)
    assert out.shape == (3,)
    expected = torch.tensor([alpha * m + beta * v for m, v in zip(mean, var, strict=True)], dtype=D)
    torch.testing.assert_close(out, expected, rtol=0, atol=1e-12)


def test_minmax_scale_is_exact():
    mean, var = [-40.0, -60.0, -50.0], [1.0, 9.0, 3.0]
    model = mock(mean, var)
    candidates = torch.zeros(3, 2, dtype=D)
    acqf = MeanVariance(model, 0.25, 0.75, scale="minmax", candidates=candidates)
    out = acqf(torch.zeros(3, 1, 2, dtype=D))
    mean_u = torch.tensor([1.0, 0.0, 0.5], dtype=D)
    var_u = torch.tensor([0.0, 1.0, 0.25], dtype=D)
    torch.testing.assert_close(out, 0.25 * mean_u + 0.75 * var_u, rtol=0, atol=1e-12)


def test_minmax_flat_term_contributes_zero():
    acqf = MeanVariance(
        mock([1.0, 1.0], [2.0, 4.0]),
        0.5,
        0.5,
        scale="minmax",
        candidates=torch.zeros(2, 2, dtype=D),
    )
    torch.testing.assert_close(
        acqf(torch.zeros(2, 1, 2, dtype=D)), torch.tensor([0.0, 0.5], dtype=D)
    )


def test_minmax_needs_candidates_and_scale_is_checked():
    with pytest.raises(ValueError, match="candidate"):
        MeanVariance(mock([0.0], [1.0]), 0.5, 0.5, scale="minmax")
    with pytest.raises(ValueError, match="scale"):
        MeanVariance(mock([0.0], [1.0]), 0.5, 0.5, scale="log")


def test_rejects_q_greater_than_one():
    acqf = MeanVariance(mock([0.0, 1.0], [1.0, 1.0]), 1, 0)
    with pytest.raises(AssertionError):
        acqf(torch.zeros(1, 2, 2, dtype=D))


def decision(model, C):
    """A decision over every candidate of ``C`` for a lone robot at the origin."""
    allowed = torch.ones(len(C), dtype=torch.bool)
    return Decision(model, C, allowed, torch.zeros(2, dtype=D), C[:0])


def test_maxvarmaxmean_switches_on_the_threshold_and_stays():
    C = torch.zeros(3, 2, dtype=D)
    high = mock([-40.0, -50.0, -45.0], [9.0, 8.0, 7.0])  # mean var 8 > 5: MaxVar
    acqf = MaxVarMaxMean(high, C, threshold=5.0)
    assert not acqf.switched
    torch.testing.assert_close(acqf(C.unsqueeze(-2)), torch.tensor([9.0, 8.0, 7.0], dtype=D))
    low = mock([-40.0, -50.0, -45.0], [1.0, 2.0, 3.0])  # mean var 2 < 5: MaxMean
    acqf = MaxVarMaxMean(low, C, threshold=5.0)
    assert acqf.switched
    torch.testing.assert_close(acqf(C.unsqueeze(-2)), torch.tensor([-40.0, -50.0, -45.0], dtype=D))
    # The run's variant remembers the switch even if the variance rises again.
    variant = VARIANTS.build({"name": "MaxVarMaxMean", "threshold": 5.0})
    variant.acquisition(decision(low, C))
    again = variant.acquisition(decision(high, C))
    assert variant.switched and again.switched


def test_works_inside_optimize_acqf_discrete_on_a_real_map(workspace, candidates):
    m = GPMap(workspace.bounds, candidates)
    for x, y in [((1.0, 1.0), -50.0), ((8.0, 12.0), -60.0), ((4.0, 7.0), -30.0)]:
        m.add(torch.tensor(x, dtype=D), y)
    m.refit()
    pred = m.predict()
    acqf = MeanVariance(m.model(), 1.0, 0.0)
    best, value = optimize_acqf_discrete(acqf, q=1, choices=candidates)
    assert torch.equal(best[0], candidates[int(pred.mean.argmax())])
    acqf = MeanVariance(m.model(), 0.0, 1.0)
    idx = choose_candidate(acqf, candidates, torch.ones(len(candidates), dtype=torch.bool))
    assert idx == int(pred.variance.argmax())


def test_ties_go_to_the_lowest_allowed_index():
    C = torch.arange(10, dtype=D).reshape(5, 2)
    values = torch.tensor([1.0, 3.0, 3.0, 3.0, 0.0], dtype=D)

    class Lookup(torch.nn.Module):
        """Acquisition value looked up by candidate (x = 2 * index)."""

        def forward(self, X):
            return values[(X[..., 0, 0] / 2).long()]

    allowed = torch.ones(5, dtype=torch.bool)
    assert choose_candidate(Lookup(), C, allowed) == 1
    allowed[1] = False
    assert choose_candidate(Lookup(), C, allowed) == 2


@pytest.mark.parametrize("name", ["MaxMean", "Alpha0.75", "Alpha0.5", "Alpha0.25", "MaxVar"])
def test_registry_weights(name):
    v = VARIANTS.build(name)
    weights = {"MaxMean": 1.0, "MaxVar": 0.0}
    alpha = weights[name] if name in weights else float(name.removeprefix("Alpha"))
    assert (v.alpha, v.beta) == (alpha, 1 - alpha)


def test_unknown_variant_lists_known_names():
    with pytest.raises(KeyError, match="did you mean 'MaxVar'"):
        VARIANTS.build("MaxVarr")


# The variance of a measurement (variance: y) ------------------------------------------
def fitted(backend: str):
    from adaptsamp.models import ModelSettings, backend_factory
    from adaptsamp.testing.decisions import SAMPLES, WORKSPACE

    m = backend_factory(backend)(
        bounds=WORKSPACE.bounds, candidates=WORKSPACE.candidates(), settings=ModelSettings()
    )
    for x, y in SAMPLES:
        m.add(torch.tensor(x, dtype=D), y)
    assert m.refit()
    return m


@pytest.mark.parametrize("backend", ["fast", "botorch"])
def test_y_variance_is_f_variance_plus_the_noise_on_the_candidates(backend, candidates):
    m = fitted(backend)
    X = candidates.unsqueeze(-2)
    with torch.no_grad():
        f = MeanVariance(m.model(), 0.0, 1.0)(X)
        y = MeanVariance(m.model(), 0.0, 1.0, observation_noise=True)(X)
        weighted_f = MeanVariance(m.model(), 0.25, 0.75)(X)
        weighted_y = MeanVariance(m.model(), 0.25, 0.75, observation_noise=True)(X)
    noise = m.hyperparameters().noise
    torch.testing.assert_close(f, m.predict().variance, rtol=1e-9, atol=1e-12)
    torch.testing.assert_close(y, f + noise, rtol=1e-9, atol=1e-12)
    # On the raw scale every score rises by beta * noise: the same argmax.
    torch.testing.assert_close(weighted_y, weighted_f + 0.75 * noise, rtol=1e-9, atol=1e-9)
    assert int(weighted_y.argmax()) == int(weighted_f.argmax())
    # On the min-max scale the noise cancels.
    minmax = [
        MeanVariance(m.model(), 0.5, 0.5, "minmax", candidates, observation_noise=o)(X)
        for o in (False, True)
    ]
    torch.testing.assert_close(minmax[0], minmax[1], rtol=1e-9, atol=1e-9)


def test_maxvarmaxmean_on_y_compares_the_measurement_variance_with_the_threshold(candidates):
    m = fitted("fast")
    f_level = float(m.predict().variance.mean())
    threshold = f_level + 0.5 * m.hyperparameters().noise  # between f's and y's level
    f = MaxVarMaxMean(m.model(), candidates, threshold=threshold)
    y = MaxVarMaxMean(m.model(), candidates, threshold=threshold, observation_noise=True)
    assert f.switched and not y.switched
    # The variant option reaches it, and explores the variance of y until it switches.
    variant = VARIANTS.build({"name": "MaxVarMaxMean", "threshold": threshold, "variance": "y"})
    acqf = variant.acquisition(decision(m.model(), candidates))
    assert not variant.switched and acqf.observation_noise
