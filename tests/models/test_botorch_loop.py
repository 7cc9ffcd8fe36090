"""The reference GP loops against the fast path, and through the engine end to end."""

import math
import warnings

import numpy as np
import pytest
import torch
from botorch.exceptions.warnings import OptimizationWarning
from botorch.optim import optimize_acqf_discrete
from botorch.optim.fit import fit_gpytorch_mll_scipy
from gpytorch.mlls import ExactMarginalLogLikelihood

from adaptsamp.acquisition import MeanVariance
from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import GPMap, Hyperparameters, ModelSettings
from adaptsamp.models.botorch_loop import BoTorchLoopMap
from adaptsamp.models.single_task import fit_reproducibly, get_hyperparameters
from adaptsamp.study import execute, expand, parse_study
from adaptsamp.workspace import Workspace
from benchmarks.sklearn_map import SklearnLoopMap
from tests.conftest import small_study

HP = Hyperparameters(lengthscale=0.21, outputscale=1.7, noise=0.004)
REFERENCES = [BoTorchLoopMap, SklearnLoopMap]


def filled(factory, replicate: int = 5, n_distinct: int = 20, seed: int = 0):
    """A map of ``factory`` fed random samples, one point replicated (MaxMean's habit)."""
    ws = Workspace()
    g = torch.Generator().manual_seed(seed)
    field = WiFiPathLoss(ws.bounds, source=(4.0, 7.0))
    X = torch.rand(n_distinct, 2, generator=g, dtype=torch.float64) * torch.tensor([9.0, 14.0])
    X = torch.cat([X, X[:1].repeat(replicate, 1)])
    Y = field(X, generator=g)
    m = factory(ws.bounds, ws.candidates())
    for x, y in zip(X, Y, strict=True):
        m.add(x, float(y))
    return m


def at_hp(factory):
    m = filled(factory)
    if isinstance(m, GPMap):
        m.hp = HP
    else:
        m.set_hyperparameters(HP)
    return m


@pytest.mark.parametrize("factory", REFERENCES)
def test_reference_posterior_equals_fast_path_at_equal_hyperparameters(factory):
    fast, ref = at_hp(GPMap).predict(), at_hp(factory).predict()
    torch.testing.assert_close(ref.mean, fast.mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(ref.variance, fast.variance, rtol=0, atol=1e-6)


@pytest.mark.parametrize("factory", REFERENCES)
def test_reference_hyperparameters_in_raw_units_match_fast_path(factory):
    fast, ref = at_hp(GPMap).hyperparameters(), at_hp(factory).hyperparameters()
    assert ref.lengthscale == pytest.approx(fast.lengthscale, rel=1e-9)
    assert ref.outputscale == pytest.approx(fast.outputscale, rel=1e-9)
    assert ref.noise == pytest.approx(fast.noise, rel=1e-9)


def test_sklearn_model_posterior_is_latent_batched_and_joint():
    fast, ref = at_hp(GPMap).model(), at_hp(SklearnLoopMap).model()
    C = Workspace().candidates()
    post, want = ref.posterior(C.unsqueeze(-2)), fast.posterior(C.unsqueeze(-2))
    assert post.mean.shape == (150, 1, 1)
    torch.testing.assert_close(post.mean, want.mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(post.variance, want.variance, rtol=0, atol=1e-6)
    joint, want = ref.posterior(C[:5]), fast.posterior(C[:5])
    cov = joint.mvn.covariance_matrix
    torch.testing.assert_close(cov, want.mvn.covariance_matrix, rtol=0, atol=1e-6)
    noisy = ref.posterior(C[:5].unsqueeze(-2), observation_noise=True)
    added = noisy.variance - ref.posterior(C[:5].unsqueeze(-2)).variance
    torch.testing.assert_close(added, torch.full_like(added, ref.noise))


def test_sklearn_model_runs_in_optimize_acqf_discrete():
    m = filled(SklearnLoopMap)
    assert m.refit()
    C = Workspace().candidates()
    acqf = MeanVariance(m.model(), alpha=0.0, beta=1.0)
    best, value = optimize_acqf_discrete(acqf, q=1, choices=C)
    var = m.predict().variance
    i = int(var.argmax())
    torch.testing.assert_close(best.squeeze(0), C[i])
    assert float(value) == pytest.approx(float(var[i]), rel=1e-9)


@pytest.mark.parametrize("factory", REFERENCES)
def test_refit_learns_sensible_hyperparameters(factory):
    m = filled(factory, n_distinct=30)
    assert m.refit()
    hp = m.hyperparameters()
    assert 0.5 < hp.lengthscale < 50.0 and hp.outputscale > 0 and hp.noise > 0
    pred = m.predict()
    assert torch.isfinite(pred.mean).all() and (pred.variance > 0).all()


@pytest.mark.parametrize("factory", REFERENCES)
def test_short_run_through_execute(factory):
    cfg = small_study(["RW"], ["Alpha0.5"], battery=30.0)
    (spec,) = expand(parse_study(cfg))
    frame = execute(spec, map_factory=factory)
    fast = execute(spec)
    assert len(frame) >= 5
    assert np.isfinite(frame[["rmse", "variance", "lengthscale", "noise"]].to_numpy()).all()
    # The random-walk opening is shared by construction: same places, same noise.
    walk = 5
    np.testing.assert_array_equal(frame["x"][:walk], fast["x"][:walk])
    np.testing.assert_array_equal(frame["value"][:walk], fast["value"][:walk])
    assert frame["fit_ok"].all()
    assert math.isfinite(frame["rmse"].iloc[-1])


def test_botorch_loop_keeps_its_learned_mean_between_scheduled_fits():
    # With BoTorch's learned constant mean (not the default zero mean).
    ws = Workspace()
    m = BoTorchLoopMap(ws.bounds, ws.candidates(), ModelSettings(refit_every=2), mean="constant")
    ref = filled(BoTorchLoopMap)
    for x, y in zip(ref.samples.X, ref.samples.y, strict=True):
        m.add(x, y)
    # 25 samples: (25 - 1) % 2 == 0, so this one fits (ConstantMean included).
    assert m.refit()
    hp, constant = m.hp, m.mean_constant
    assert constant != 0.0
    m.add(torch.tensor([4.0, 7.0], dtype=torch.float64), -20.0)
    assert m.refit()  # off schedule: nothing fitted, the new sample is in the model
    assert m.hp == hp
    assert float(m.model().mean_module.constant.detach()) == pytest.approx(constant)
    assert m.model().train_targets.shape == (26,)


@pytest.mark.filterwarnings("ignore::botorch.exceptions.warnings.OptimizationWarning")
def test_a_fits_restarts_draw_from_their_own_stream_not_the_global_one():
    # BoTorch restarts a failed attempt from hyperparameters drawn from their priors with
    # torch's global stream; the map's fits draw from a stream of their own, so that a
    # run does not depend on the runs before it in a process. The optimizer here warns on
    # its first attempt, as L-BFGS-B does when its line search fails.
    def warns_first(mll, **kwargs):
        attempts.append(1)
        if len(attempts) == 1:
            warnings.warn("ABNORMAL_TERMINATION_IN_LNSRCH", OptimizationWarning, stacklevel=2)
        return fit_gpytorch_mll_scipy(mll, **kwargs)

    fits = []
    for global_seed, draw in ((0, 5), (1, 5), (0, 6)):
        attempts: list[int] = []
        m = filled(BoTorchLoopMap, n_distinct=12)
        gp = m._build()
        torch.manual_seed(global_seed)
        before = torch.get_rng_state()
        fit_reproducibly(ExactMarginalLogLikelihood(gp.likelihood, gp), draw, optimizer=warns_first)
        assert len(attempts) == 2  # restarted once, from drawn hyperparameters
        assert torch.equal(torch.get_rng_state(), before)
        fits.append(get_hyperparameters(gp))
    assert fits[0] == fits[1]  # whatever the global stream held
    assert fits[0] != fits[2]  # the restart's draw is the fit's own
