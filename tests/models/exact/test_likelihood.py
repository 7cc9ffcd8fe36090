"""The fast path against BoTorch's SingleTaskGP and an independent implementation."""

import math

import numpy as np
import pytest
import torch
from gpytorch.mlls import ExactMarginalLogLikelihood
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import (
    GPMap,
    Hyperparameters,
    ModelSettings,
    build_gp,
    set_hyperparameters,
)
from adaptsamp.models.exact.fitting import fit_hyperparameters
from adaptsamp.models.exact.likelihood import (
    Standardized,
    log_posterior_density,
)
from adaptsamp.workspace import Workspace

HP = Hyperparameters(lengthscale=0.21, outputscale=1.7, noise=0.004)


def samples(n_distinct: int, replicate: int, seed: int = 0):
    ws = Workspace()
    g = torch.Generator().manual_seed(seed)
    field = WiFiPathLoss(ws.bounds, source=(4.0, 7.0))
    X = torch.rand(n_distinct, 2, generator=g, dtype=torch.float64) * torch.tensor([9.0, 14.0])
    # Heavy replication of one point (MaxMean's habit) plus a few of another.
    X = torch.cat([X, X[:1].repeat(replicate, 1), X[1:2].repeat(7, 1)])
    Y = field(X, generator=g)
    return ws, X, Y


def gp_map(ws, X, Y, settings=None):
    m = GPMap(ws.bounds, ws.candidates(), settings or ModelSettings())
    for x, y in zip(X, Y, strict=True):
        m.add(x, float(y))
    return m


def botorch_posterior(ws, X, Y, hp, points):
    gp = build_gp(X, Y.unsqueeze(-1), ws.bounds)
    set_hyperparameters(gp, hp)
    gp.eval()
    with torch.no_grad():
        post = gp.posterior(points)
    return post.mean.squeeze(-1), post.variance.squeeze(-1)


@pytest.mark.parametrize("replicate", [0, 3, 300])
def test_fast_posterior_equals_single_task_gp(replicate):
    ws, X, Y = samples(25, replicate)
    m = gp_map(ws, X, Y)
    m.hp = HP
    C = ws.candidates()
    mean, var = botorch_posterior(ws, X, Y, HP, C)
    pred = m.predict()
    torch.testing.assert_close(pred.mean, mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(pred.variance, var, rtol=0, atol=1e-6)
    # The BoTorch-facing model gives the same posterior, batched and joint.
    post = m.model().posterior(C.unsqueeze(-2))
    torch.testing.assert_close(post.mean.reshape(-1), mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(post.variance.reshape(-1), var, rtol=0, atol=1e-6)
    joint = m.model().posterior(C[:5])
    gp = build_gp(X, Y.unsqueeze(-1), ws.bounds)
    set_hyperparameters(gp, HP)
    gp.eval()
    with torch.no_grad():
        ref = gp.posterior(C[:5]).mvn.covariance_matrix
    torch.testing.assert_close(joint.mvn.covariance_matrix, ref, rtol=0, atol=1e-6)


def test_posterior_matches_scikit_learn_closed_form():
    ws, X, Y = samples(30, 20)
    m = gp_map(ws, X, Y)
    m.hp = HP
    # Independent implementation: scikit-learn on every raw measurement, in the
    # same standardised / normalised units, kernel fixed at the same values.
    y_mean, y_std = Y.mean().item(), Y.std().item()
    Xn = X.numpy() / 14.0
    kernel = ConstantKernel(HP.outputscale, "fixed") * RBF(HP.lengthscale, "fixed")
    sk = GaussianProcessRegressor(kernel, alpha=HP.noise, optimizer=None, normalize_y=False)
    sk.fit(Xn, (Y.numpy() - y_mean) / y_std)
    mu, sd = sk.predict(ws.candidates().numpy() / 14.0, return_std=True)
    pred = m.predict()
    np.testing.assert_allclose(pred.mean.numpy(), y_mean + y_std * mu, rtol=0, atol=1e-6)
    np.testing.assert_allclose(pred.variance.numpy(), (y_std * sd) ** 2, rtol=0, atol=1e-6)


@pytest.mark.parametrize("use_priors", [True, False])
@pytest.mark.parametrize("replicate", [0, 300])
def test_marginal_likelihood_equals_botorch(use_priors, replicate):
    ws, X, Y = samples(20, replicate)
    m = gp_map(ws, X, Y)
    gp = build_gp(X, Y.unsqueeze(-1), ws.bounds, use_priors=use_priors)
    set_hyperparameters(gp, HP)
    mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
    gp.train()
    with torch.no_grad():
        ref = mll(gp(*gp.train_inputs), gp.train_targets).item() * len(Y)
    ours, _ = log_posterior_density(HP, Standardized.from_data(m.data), use_priors)
    assert ours == pytest.approx(ref, rel=1e-9, abs=1e-6)


def test_gradient_matches_finite_differences():
    ws, X, Y = samples(15, 10)
    st = Standardized.from_data(gp_map(ws, X, Y).data)
    theta = np.log([HP.lengthscale, HP.outputscale, HP.noise])

    def f(t):
        hp = Hyperparameters(*np.exp(t))
        return log_posterior_density(hp, st, True)

    _, grad = f(theta)
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1e-6
        fd = (f(theta + e)[0] - f(theta - e)[0]) / 2e-6
        assert grad[k] == pytest.approx(fd, rel=1e-5, abs=1e-6)


def test_fit_reaches_botorch_optimum():
    from botorch.fit import fit_gpytorch_mll

    ws, X, Y = samples(40, 30, seed=4)
    m = gp_map(ws, X, Y)
    assert m.refit()
    gp = build_gp(X, Y.unsqueeze(-1), ws.bounds)
    mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
    fit_gpytorch_mll(mll)
    st = Standardized.from_data(m.data)
    from adaptsamp.models import get_hyperparameters

    ref_value, _ = log_posterior_density(get_hyperparameters(gp), st, True)
    ours, _ = log_posterior_density(m.hp, st, True)
    assert ours >= ref_value - 1e-4 * abs(ref_value)


def test_non_finite_measurements_are_refused():
    ws, X, Y = samples(10, 0)
    m = gp_map(ws, X, Y)
    for x, y in [((1.0, 1.0), math.nan), ((1.0, 1.0), math.inf), ((math.nan, 1.0), -40.0)]:
        with pytest.raises(ValueError, match="is not finite"):
            m.add(torch.tensor(x, dtype=torch.float64), y)
    assert m.num_samples == len(Y)


def test_failed_fit_keeps_previous_hyperparameters():
    # A loss that is nowhere finite (NaN data reach no map: add() refuses
    # them; here the standardised data are spoilt behind its back).
    ws, X, Y = samples(10, 0)
    m = gp_map(ws, X, Y)
    assert m.refit()
    before = m._fit
    spoilt = Standardized.from_data(m.data)
    spoilt.means[0] = math.nan
    result = fit_hyperparameters(before, spoilt, m.fit_options, cold_start=True)
    assert not result.ok
    assert result.hp == before.hp and result.curvature is before.curvature


def test_curvature_warm_start_reaches_the_same_optimum():
    # As in a run: one sample at a time, warm-started from the last optimum,
    # by L-BFGS-B from scratch (no curvature) and by BFGS from the last fit's
    # inverse Hessian.
    from adaptsamp.models.exact.fitting import fit_from

    ws, X, Y = samples(40, 10, seed=5)
    m = gp_map(ws, X[:10], Y[:10])
    settings = m.fit_options
    last = fit_from(Hyperparameters.initial(), Standardized.from_data(m.data), settings)
    plain_evals = warm_evals = 0
    gaps = []
    for x, y in zip(X[10:], Y[10:], strict=True):
        m.add(x, float(y))
        st = Standardized.from_data(m.data)
        plain = fit_from(last.hp, st, settings)
        warm = fit_from(last.hp, st, settings, last.curvature)
        assert warm.ok and warm.curvature is not None and warm.curvature.shape == (3, 3)
        assert np.all(np.linalg.eigvalsh(warm.curvature) > 0)
        gaps.append(warm.loss - plain.loss)
        plain_evals += plain.evaluations
        warm_evals += warm.evaluations
        last = warm
    # Two local searches from one start: they agree almost always, and where
    # they part (the early, small-data steps) neither is a stuck optimum.
    gaps_arr = np.array(gaps)
    assert (np.abs(gaps_arr) < 1e-8).mean() >= 0.9
    assert gaps_arr.max() < 0.05
    assert warm_evals < 0.75 * plain_evals
