"""The map's kernels: each form of each kernel held to GPyTorch's, and every backend built on
them held to BoTorch's SingleTaskGP with the same kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from botorch.fit import fit_gpytorch_mll
from gpytorch.kernels import MaternKernel, RBFKernel
from gpytorch.mlls import ExactMarginalLogLikelihood

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import (
    KERNELS,
    AutoMap,
    BoTorchLoopMap,
    GPMap,
    Hyperparameters,
    ModelSettings,
    SparseGPMap,
    build_gp,
    get_hyperparameters,
    kernel_refusal,
    set_hyperparameters,
)
from adaptsamp.models.exact.incremental import ExactPosterior
from adaptsamp.models.exact.likelihood import Standardized, log_posterior_density
from adaptsamp.models.kernels import SE, MapKernel, Matern, SquaredExponential, separable_kernels
from adaptsamp.models.sparse.lattice import Lattice
from adaptsamp.workspace import Workspace

D = torch.float64
WS = Workspace()
HP = Hyperparameters(lengthscale=0.21, outputscale=1.7, noise=0.004)
#: Every kernel family the map offers, as a config names it.
SPECS = ["se", {"name": "matern", "nu": 0.5}, {"name": "matern", "nu": 1.5}, "matern52"]
IDS = ["se", "matern12", "matern32", "matern52"]


def kernel(spec) -> MapKernel:
    return KERNELS.build(spec)


def samples(n_distinct: int, replicate: int, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    field = WiFiPathLoss(WS.bounds, source=(4.0, 7.0))
    X = torch.rand(n_distinct, 2, generator=g, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)
    # Heavy replication of one point (MaxMean's habit) plus a few of another.
    X = torch.cat([X, X[:1].repeat(replicate, 1), X[1:2].repeat(7, 1)])
    return X, field(X, generator=g)


def filled(spec, X, Y, **settings) -> GPMap:
    m = GPMap(WS.bounds, WS.candidates(), ModelSettings(kernel=spec, **settings))
    for x, y in zip(X, Y, strict=True):
        m.add(x, float(y))
    return m


def reference(spec, X, Y, hp, use_priors=True):
    """BoTorch's SingleTaskGP of the map (build_gp) on every measurement, with the same
    GPyTorch kernel."""
    gp = build_gp(X, Y.unsqueeze(-1), WS.bounds, use_priors=use_priors, kernel=spec)
    set_hyperparameters(gp, hp)
    return gp


# The kernel's own forms ------------------------------------------------------------
def test_the_registry_offers_each_family():
    assert isinstance(kernel("se"), SquaredExponential) and kernel("se") == SE
    assert kernel({"name": "matern", "nu": 0.5}) == Matern(0.5)
    assert kernel("matern") == Matern(2.5)
    assert (kernel("matern12"), kernel("matern32")) == (Matern(0.5), Matern(1.5))
    assert separable_kernels() == ["se"]


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_closed_form_equals_the_gpytorch_module(spec):
    k = kernel(spec)
    g = torch.Generator().manual_seed(3)
    A, B = torch.rand(9, 2, generator=g, dtype=D), torch.rand(7, 2, generator=g, dtype=D)
    A[0] = B[0]  # a zero distance
    module = k.module(use_priors=False).to(D)
    module.base_kernel.lengthscale = torch.tensor(HP.lengthscale, dtype=D)
    module.outputscale = torch.tensor(HP.outputscale, dtype=D)
    with torch.no_grad():
        ref = module(A, B).to_dense()
    sq = torch.cdist(A, B).pow(2)
    torch.testing.assert_close(k.covariance(HP, sq), ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(k.covariance(HP, sq.numpy()), ref.numpy(), rtol=0, atol=1e-12)
    base = type(module.base_kernel)
    assert base is (RBFKernel if spec == "se" else MaternKernel)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_log_lengthscale_gradient_equals_autograd(spec):
    k = kernel(spec)
    rng = np.random.default_rng(1)
    P = rng.uniform(0, 1, (8, 2))
    sq = ((P[:, None] - P[None]) ** 2).sum(-1)
    W = rng.normal(size=(8, 8))
    W = W + W.T
    module = k.module(use_priors=False).to(D)
    module.outputscale = torch.tensor(HP.outputscale, dtype=D)
    module.base_kernel.lengthscale = torch.tensor(HP.lengthscale, dtype=D)
    raw = module.base_kernel.raw_lengthscale  # the lengthscale itself (no transform)
    K = module(torch.from_numpy(P)).to_dense()
    (torch.from_numpy(W) * K).sum().backward()
    assert raw.grad is not None
    autograd = float(raw.grad.squeeze()) * HP.lengthscale  # d / d log l
    weighted = W * k.covariance(HP, sq)
    ours = k.log_lengthscale_gradient(HP, sq, weighted)
    assert ours == pytest.approx(autograd, rel=1e-9, abs=1e-12)


def test_the_squared_exponential_is_the_product_of_its_axis_factors():
    g = torch.Generator().manual_seed(0)
    A, B = torch.rand(5, 2, generator=g, dtype=D), torch.rand(4, 2, generator=g, dtype=D)
    fx = SE.axis_factor(A[:, 0], B[:, 0], HP.lengthscale)
    fy = SE.axis_factor(A[:, 1], B[:, 1], HP.lengthscale)
    full = SE.covariance(HP, torch.cdist(A, B).pow(2))
    torch.testing.assert_close(HP.outputscale * fx * fy, full, rtol=0, atol=1e-12)


@pytest.mark.parametrize("nu", [0.5, 1.5, 2.5])
def test_matern_is_not_a_product_over_axes(nu):
    k = Matern(nu)
    assert not k.separable
    x = torch.tensor([0.0, 0.3], dtype=D)
    with pytest.raises(NotImplementedError, match="not a product over axes"):
        k.axis_factor(x, x, 0.2)
    with pytest.raises(ValueError, match="product over axes"):
        Lattice(x, x, k)


def test_a_smoothness_outside_the_offered_ones_is_refused():
    for nu in (2.0, math.nan, 3.5):
        with pytest.raises(ValueError, match="must be 0.5, 1.5 or 2.5"):
            Matern(nu)  # type: ignore[arg-type]


# The fast path against SingleTaskGP, per kernel ---------------------------------------
@pytest.mark.parametrize("spec", SPECS, ids=IDS)
@pytest.mark.parametrize("replicate", [0, 300])
def test_fast_posterior_equals_single_task_gp(spec, replicate):
    X, Y = samples(25, replicate)
    m = filled(spec, X, Y)
    m.hp = HP
    C = WS.candidates()
    gp = reference(spec, X, Y, HP).eval()
    with torch.no_grad():
        ref = gp.posterior(C)
        joint_ref = gp.posterior(C[:5]).mvn.covariance_matrix
    mean, var = ref.mean.squeeze(-1), ref.variance.squeeze(-1)
    pred = m.predict()
    torch.testing.assert_close(pred.mean, mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(pred.variance, var, rtol=0, atol=1e-6)
    # The BoTorch-facing model: q = 1 on the cached factor, and joint.
    model = m.model()
    with torch.no_grad():
        post = model.posterior(C.unsqueeze(-2))
        joint = model.posterior(C[:5]).mvn.covariance_matrix
    torch.testing.assert_close(post.mean.reshape(-1), mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(post.variance.reshape(-1), var, rtol=0, atol=1e-6)
    torch.testing.assert_close(joint, joint_ref, rtol=0, atol=1e-6)


def reference_kernel_error(spec, X, Y) -> float:
    """How far GPyTorch's own kernel matrix on ``X`` is from the closed form.

    GPyTorch computes distances as ``|a|^2 + |b|^2 - 2 a.b``, whose rounding (1e-16)
    leaves replicated points 1e-8 apart; only a kernel with a kink at distance 0
    (Matern-1/2) shows it.
    """
    gp = reference(spec, X, Y, HP)
    with torch.no_grad():
        Xn = gp.input_transform(X)
        sq = torch.cdist(Xn, Xn, compute_mode="donot_use_mm_for_euclid_dist").pow(2)
        theirs = gp.covar_module(Xn).to_dense()
    return float((theirs - kernel(spec).covariance(HP, sq)).abs().max())


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
@pytest.mark.parametrize("use_priors", [True, False])
@pytest.mark.parametrize("replicate", [0, 40])
def test_marginal_likelihood_and_gradient_equal_botorch(spec, use_priors, replicate):
    X, Y = samples(20, replicate)
    st = Standardized.from_data(filled(spec, X, Y).data)
    k = kernel(spec)

    # BoTorch's loss and its autograd gradient w.r.t. log [l, sigma_f^2, s^2].
    gp = reference(spec, X, Y, HP, use_priors).train()
    mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
    value = mll(gp(*gp.train_inputs), gp.train_targets) * len(Y)
    value.backward()
    raw_l = gp.covar_module.base_kernel.raw_lengthscale  # no transform: the value itself
    raw_s = gp.covar_module.raw_outputscale  # softplus: d sigma_f^2 / d raw = sigmoid(raw)
    raw_n = gp.likelihood.noise_covar.raw_noise  # no transform
    assert raw_l.grad is not None and raw_s.grad is not None and raw_n.grad is not None
    theirs = np.array(
        [
            float(raw_l.grad.sum()) * HP.lengthscale,
            float(raw_s.grad) * HP.outputscale / float(torch.sigmoid(raw_s.detach())),
            float(raw_n.grad.sum()) * HP.noise,
        ]
    )
    # Exact where the reference's kernel matrix is; else to the reference's own error.
    exact = reference_kernel_error(spec, X, Y) < 1e-12
    assert exact or (spec == SPECS[1] and replicate > 0)
    rel = 1e-9 if exact else 1e-6
    ours, grad = log_posterior_density(HP, st, use_priors, k)
    assert ours == pytest.approx(float(value.detach()), rel=rel, abs=1e-6)
    np.testing.assert_allclose(grad, theirs, rtol=1e-6 if exact else 1e-4, atol=1e-6)


@pytest.mark.parametrize("spec", SPECS[1:], ids=IDS[1:])
def test_fast_fit_reaches_the_botorch_optimum(spec):
    X, Y = samples(40, 30, seed=4)
    m = filled(spec, X, Y)
    assert m.refit()
    gp = reference(spec, X, Y, Hyperparameters.initial())
    fit_gpytorch_mll(ExactMarginalLogLikelihood(gp.likelihood, gp))
    st, k = Standardized.from_data(m.data), kernel(spec)
    theirs, _ = log_posterior_density(get_hyperparameters(gp), st, True, k)
    ours, _ = log_posterior_density(m.hp, st, True, k)
    assert ours >= theirs - 1e-4 * abs(theirs)


@pytest.mark.parametrize("spec", SPECS[1:], ids=IDS[1:])
def test_rank_one_updates_equal_a_fresh_factorisation(spec):
    X, Y = samples(30, 20, seed=2)
    m = filled(spec, X[:10], Y[:10], refit_every=1000)
    assert m.refit()
    m.predict()
    for x, y in zip(X[10:], Y[10:], strict=True):
        m.add(x, float(y))
        m.refit()
    updated = m.predict()
    assert not m._current_posterior().fresh
    fresh = ExactPosterior.build(m.hp, m._gp_data(m.hp), m.data.eval_sqdist, kernel(spec))
    mean, var = fresh.predict()
    np.testing.assert_allclose(updated.mean.numpy(), mean, rtol=0, atol=1e-8)
    np.testing.assert_allclose(updated.variance.numpy(), var, rtol=0, atol=1e-8)


@pytest.mark.parametrize("spec", SPECS[1:], ids=IDS[1:])
def test_fixed_hyperparameters_take_any_kernel(spec):
    X, Y = samples(12, 0)
    fixed = {"lengthscale": 3.0, "outputscale": 20.0, "noise": 0.5}
    settings = ModelSettings(kernel=spec)
    m = GPMap(WS.bounds, WS.candidates(), settings, hyperparameters=fixed)
    b = BoTorchLoopMap(WS.bounds, WS.candidates(), settings, hyperparameters=fixed)
    for x, y in zip(X, Y, strict=True):
        for fmap in (m, b):
            fmap.add(x, float(y))
            assert fmap.refit()
    torch.testing.assert_close(m.predict().mean, b.predict().mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(m.predict().variance, b.predict().variance, rtol=0, atol=1e-6)


# Every backend takes the kernel from the settings ---------------------------------------
def test_the_botorch_backend_builds_its_model_with_the_settings_kernel():
    X, Y = samples(8, 0)
    fmap = BoTorchLoopMap(WS.bounds, WS.candidates(), ModelSettings(kernel="matern32"))
    for x, y in zip(X, Y, strict=True):
        fmap.add(x, float(y))
    base = fmap.model().covar_module.base_kernel
    assert isinstance(base, MaternKernel) and base.nu == 1.5
    with pytest.deprecated_call(match="set model.kernel"):
        old = BoTorchLoopMap(WS.bounds, WS.candidates(), kernel="matern12")
    assert old.kernel == Matern(0.5)


@pytest.mark.parametrize("backend", [SparseGPMap, AutoMap])
def test_the_lattice_backends_refuse_a_kernel_that_is_not_a_product(backend):
    settings = ModelSettings(kernel={"name": "matern", "nu": 1.5})
    name = "sparse" if backend is SparseGPMap else "auto"
    message = f"model.kernel: the {name} backend takes only kernels that are products over axes"
    with pytest.raises(ValueError, match=message):
        backend(WS.bounds, WS.candidates(), settings, inducing=60)
    listed = " (se, with or without ard, and products of those)"
    assert kernel_refusal(name, Matern(1.5)) == message.removeprefix("model.kernel: ") + listed
    assert kernel_refusal(name, SE) is None
    assert kernel_refusal("fast", Matern(1.5)) is None
    backend(WS.bounds, WS.candidates(), ModelSettings(), inducing=60)  # se: taken
