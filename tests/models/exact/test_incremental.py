"""The fast map between fits: rank-one updates against fresh factorisations, surprise refits."""

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import GPMap, Hyperparameters, ModelSettings
from adaptsamp.models.exact.incremental import ExactPosterior
from adaptsamp.workspace import Workspace

PROPERTY = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
WS = Workspace((0.0, 20.0), (0.0, 15.0), 1.0)
C = WS.candidates()
FIELD = WiFiPathLoss(WS.bounds, source=(6.0, 9.0))


def fresh(m: GPMap) -> ExactPosterior:
    return ExactPosterior.build(m.hp, m.standardized(), m.data.eval_sqdist)


@given(
    st.integers(0, 2**16),
    st.lists(st.integers(0, len(C) - 1), min_size=5, max_size=80),
    st.floats(0.0, 0.6),
    st.sampled_from([7, 25, 1000]),
)
@PROPERTY
def test_updates_between_fits_equal_a_fresh_factorisation(seed, picks, repeat, every):
    g = torch.Generator().manual_seed(seed)
    rng = np.random.default_rng(seed)
    # Revisit earlier points with probability `repeat`: replicates change a diagonal.
    points = []
    for p in picks:
        points.append(points[rng.integers(len(points))] if points and rng.random() < repeat else p)
    X = C[torch.tensor(points)]
    Y = FIELD(X, generator=g)
    m = GPMap(WS.bounds, C, ModelSettings(refit_every=every))
    for k, (x, y) in enumerate(zip(X, Y, strict=True)):
        m.add(x, float(y))
        assert m.refit()
        pred = m.predict()
        if k % 5 == 4 or k == len(points) - 1:
            ref = fresh(m)
            post = m._current_posterior()
            np.testing.assert_allclose(post.state.chol, ref.state.chol, atol=1e-8, rtol=0)
            np.testing.assert_allclose(post.state.alpha, ref.state.alpha, atol=1e-8, rtol=1e-8)
            mean, var = ref.predict()
            np.testing.assert_allclose(pred.mean.numpy(), mean, atol=1e-8, rtol=0)
            np.testing.assert_allclose(pred.variance.numpy(), var, atol=1e-8, rtol=0)
    assert m.num_fits == len(range(0, len(points), every))


def test_the_model_answers_the_candidates_from_the_kept_posterior():
    g = torch.Generator().manual_seed(2)
    m = GPMap(WS.bounds, C, ModelSettings(refit_every=10))
    X = C[torch.randperm(len(C), generator=g)[:23]]
    for x, y in zip(X, FIELD(X, generator=g), strict=True):
        m.add(x, float(y))
        m.refit()
    model, pred = m.model(), m.predict()
    assert model.candidates is not None
    with torch.no_grad():
        kept = model.posterior(C[::3].unsqueeze(-2))
        model.candidates = None  # the same question on the factor
        computed = model.posterior(C[::3].unsqueeze(-2))
    torch.testing.assert_close(kept.mean, computed.mean, rtol=0, atol=1e-9)
    torch.testing.assert_close(kept.variance, computed.variance, rtol=0, atol=1e-9)
    torch.testing.assert_close(kept.mean.reshape(-1), pred.mean[::3])
    # Off the candidates the model computes.
    off = torch.tensor([[[0.5, 0.5]]], dtype=torch.float64)
    assert model.posterior(off).mean.shape == (1, 1, 1)


def filled(settings: ModelSettings, n: int = 30) -> GPMap:
    g = torch.Generator().manual_seed(5)
    m = GPMap(WS.bounds, C, settings)
    X = C[torch.randperm(len(C), generator=g)[:n]]
    for x, y in zip(X, FIELD(X, generator=g), strict=True):
        m.add(x, float(y))
        m.refit()
    return m


def test_a_surprising_measurement_triggers_a_refit():
    calm = filled(ModelSettings(refit_every=1000, surprise_residual=4.0))
    before = calm.num_fits
    x = C[17]
    mean = float(calm.predict().mean[17])
    calm.add(x, mean + 0.01)  # as expected: no refit
    calm.refit()
    assert calm.num_fits == before
    calm.add(C[40], float(calm.predict().mean[40]) + 60.0)  # 60 dBm off: a surprise
    calm.refit()
    assert calm.num_fits == before + 1
    off = filled(ModelSettings(refit_every=1000))
    off.add(C[40], float(off.predict().mean[40]) + 60.0)
    off.refit()
    assert off.num_fits == 1  # no rule, no refit


def test_a_rise_of_the_loss_per_datum_triggers_a_refit():
    m = filled(ModelSettings(refit_every=1000, surprise_loss=0.05))
    fits = m.num_fits
    # Hand-set hyperparameters that explain the data badly: the loss rises at once.
    m.hp = Hyperparameters(0.01, 0.01, 0.01)
    m._posterior = None
    m.add(C[3], -60.0)
    m.refit()
    assert m.num_fits == fits + 1


# The open modelling choices (models/choices.py) between fits ---------------------------
CHOICES = [
    {"mean": "constant"},
    {"mean": "zero"},
    {"units": "raw"},
    {"mean": "zero", "units": "raw"},
    {"hyperparameters": "libgp"},
    {"hyperparameters": "libgp", "mean": "constant"},
    {"start": "libgp"},
]


@pytest.mark.parametrize(
    "choices", CHOICES, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items())
)
def test_updates_with_each_choice_equal_a_fresh_factorisation(choices):
    g = torch.Generator().manual_seed(11)
    X = C[torch.randint(len(C), (40,), generator=g)]  # replicates among them
    Y = FIELD(X, generator=g)
    m = GPMap(WS.bounds, C, ModelSettings(refit_every=15, surprise_residual=3.0), **choices)
    for k, (x, y) in enumerate(zip(X, Y, strict=True)):
        m.add(x, float(y))
        assert m.refit()
        pred = m.predict()
        if k % 6 == 5:
            # A learned constant is re-profiled at every sample, as a fresh build does.
            ref = ExactPosterior.build(m.hp, m._gp_data(m.hp), m.data.eval_sqdist)
            assert m._current_posterior().state.y_mean == pytest.approx(ref.state.y_mean)
            mean, var = ref.predict()
            np.testing.assert_allclose(pred.mean.numpy(), mean, atol=1e-7, rtol=0)
            np.testing.assert_allclose(pred.variance.numpy(), var, atol=1e-8, rtol=0)
    if "hyperparameters" in choices:
        assert m.num_fits == 0 and m.hp == m.choices.fixed(m.extent)


def test_fixed_hyperparameters_are_never_refitted_even_on_a_surprise():
    m = filled(ModelSettings(refit_every=1, surprise_residual=0.1, surprise_loss=0.01))
    fixed = GPMap(
        WS.bounds,
        C,
        ModelSettings(surprise_residual=0.1, surprise_loss=0.01),
        hyperparameters="libgp",
    )
    for x, y in zip(m.data.raw_points, m.data.means, strict=True):
        fixed.add(torch.from_numpy(x), float(y))
        fixed.refit()
    fixed.add(C[40], float(fixed.predict().mean[40]) + 60.0)
    assert fixed.refit() and fixed.num_fits == 0 and fixed.evaluations == 0
    assert fixed.hp == fixed.choices.fixed(fixed.extent)
