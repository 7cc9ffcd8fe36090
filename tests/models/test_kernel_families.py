"""The kernels beyond one isotropic lengthscale: per-axis lengthscales (ARD), the rational
quadratic, sums and products, and the non-stationary Gibbs kernel. Each kernel of the fast
path (the Gibbs kernel's closed form in the points too) is held to BoTorch's SingleTaskGP
with the same GPyTorch kernel; the lattice takes the products over axes; the Gibbs kernel
reduces to its base and stays positive semi-definite."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import torch
from botorch.fit import fit_gpytorch_mll
from gpytorch.kernels import RBFKernel
from gpytorch.mlls import ExactMarginalLogLikelihood
from hypothesis import example, given, settings
from hypothesis import strategies as st

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import (
    KERNELS,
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
from adaptsamp.models.kernels import (
    ARDSquaredExponential,
    Attentive,
    Gibbs,
    GibbsKernel,
    KernelProduct,
    MapKernel,
    separable_kernels,
)
from adaptsamp.models.map_choices import ChoiceError
from adaptsamp.models.sparse.collapsed_bound import SparseData, log_bound
from adaptsamp.models.sparse.lattice import AxisIndex, Lattice
from adaptsamp.workspace import Workspace

D = torch.float64
WS = Workspace()
BASE = Hyperparameters(lengthscale=0.21, outputscale=1.7, noise=0.004)
#: Every kernel of the fast path beyond one isotropic lengthscale, as a config names it.
SPECS = {
    "rq": "rational_quadratic",
    "rq_fixed_ard": {"name": "rational_quadratic", "alpha": 0.7, "ard": True},
    "se_ard": {"name": "se", "ard": True},
    "matern12_ard": {"name": "matern", "nu": 0.5, "ard": True},
    "matern52_ard": {"name": "matern52", "ard": True},
    "sum": {"name": "sum", "kernels": ["se", {"name": "matern", "nu": 2.5}]},
    "product": {"name": "product", "kernels": [{"name": "se", "ard": True}, "matern32"]},
    "nested": {
        "name": "sum",
        "kernels": [
            "rational_quadratic",
            {"name": "product", "kernels": ["se", {"name": "se", "ard": True}]},
        ],
    },
    "gibbs": {"name": "gibbs", "centres": 3},
    "gibbs_sum": {"name": "sum", "kernels": [{"name": "gibbs", "centres": 2}, "matern32"]},
    "gibbs_product": {"name": "product", "kernels": [{"name": "se", "ard": True}, "gibbs"]},
    "attentive": {"name": "attentive", "primitives": 3, "hidden": 3},
    "attentive_sum": {"name": "sum", "kernels": ["matern32", {"name": "attentive", "hidden": 2}]},
}
IDS = list(SPECS)


@dataclass(frozen=True)
class ModuleOnly(MapKernel):
    """A non-stationary kernel with only its GPyTorch module (as a plugin may register)."""

    stationary = False

    def base_module(self, **lengthscale):
        return GibbsKernel(**lengthscale)

    def covariance(self, hp, sqdist):
        raise NotImplementedError


def kernel(spec) -> MapKernel:
    return KERNELS.build(spec)


def hyperparameters(k: MapKernel) -> Hyperparameters:
    """Hyperparameters for every parameter of ``k``, each different."""
    values = []
    for i, name in enumerate(k.parameter_names):
        kind = name.rsplit(".", 1)[-1].split("_")[0]
        if kind in ("stretch", "attention"):  # weights in [-0.6, 0.6]
            values.append(float(np.exp(0.6 * np.cos(1.3 * i))))
            continue
        base = {"lengthscale": 0.21, "outputscale": 1.7, "factor": 0.8, "alpha": 1.3}[kind]
        values.append(base * (1.0 + 0.17 * i))
    return k.hyperparameters(values, BASE.noise)


def samples(n_distinct: int, replicate: int, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    field = WiFiPathLoss(WS.bounds, source=(4.0, 7.0))
    X = torch.rand(n_distinct, 2, generator=g, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)
    X = torch.cat([X, X[:1].repeat(replicate, 1), X[1:2].repeat(7, 1)])
    return X, field(X, generator=g)


def filled(spec, X, Y, **options) -> GPMap:
    settings = ModelSettings(kernel=spec, **options.pop("settings", {}))
    m = GPMap(WS.bounds, WS.candidates(), settings, **options)
    for x, y in zip(X, Y, strict=True):
        m.add(x, float(y))
    return m


def reference(spec, X, Y, hp, use_priors=True):
    gp = build_gp(X, Y.unsqueeze(-1), WS.bounds, use_priors=use_priors, kernel=spec)
    set_hyperparameters(gp, hp, kernel(spec))
    return gp


def botorch_log_density(spec, X, Y, hp, use_priors) -> float:
    """BoTorch's ``ExactMarginalLogLikelihood`` (priors included) times ``N``."""
    gp = reference(spec, X, Y, hp, use_priors).train()
    mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
    with torch.no_grad():
        return float(mll(gp(*gp.train_inputs), gp.train_targets)) * len(Y)


def constrained_values(gp) -> dict[str, torch.Tensor]:
    """Every parameter of ``gp`` as its constraint makes it (flattened)."""
    return {
        name: (c.transform(raw) if c is not None else raw).detach().reshape(-1).clone()
        for name, raw, c in gp.named_parameters_and_constraints()
    }


def botorch_gradient(spec, X, Y, hp, use_priors) -> np.ndarray:
    """BoTorch's autograd gradient of ``N`` times its loss w.r.t. ``log [l, sigma_f^2, s^2,
    *extra]``: each raw parameter's gradient through its constraint, found for each of the
    kernel's parameters by where :meth:`MapKernel.load` puts it (a raw parameter without a
    constraint, a Gibbs weight, is itself the log of its stretch)."""
    k = kernel(spec)
    gp = reference(spec, X, Y, hp, use_priors).train()
    mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
    (mll(gp(*gp.train_inputs), gp.train_targets) * len(Y)).backward()
    per_log: dict[str, torch.Tensor] = {}
    for name, raw, c in gp.named_parameters_and_constraints():
        if raw.grad is None:
            continue
        if c is None:
            per_log[name] = raw.grad.reshape(-1)
            continue
        r = raw.detach().clone().requires_grad_(True)
        value = c.transform(r)
        (slope,) = torch.autograd.grad(value.sum(), r)
        per_log[name] = (raw.grad * value.detach() / slope).reshape(-1)
    base = constrained_values(gp)
    theta = np.log([hp.lengthscale, hp.outputscale, hp.noise, *(v for _, v in hp.extra)])
    out = []
    for j in range(len(theta)):
        step = np.zeros_like(theta)
        step[j] = 0.5
        moved = constrained_values(reference(spec, X, Y, with_log_values(k, hp, theta + step)))
        (where,) = [
            (n, i)
            for n in per_log
            for i in range(len(base[n]))
            if abs(float(moved[n][i] - base[n][i])) > 1e-6 * max(1.0, abs(float(base[n][i])))
        ]
        out.append(float(per_log[where[0]][where[1]]))
    return np.array(out)


def with_log_values(k: MapKernel, hp: Hyperparameters, theta: np.ndarray) -> Hyperparameters:
    """``hp`` at log-parameters ``theta`` (``log [l, sigma_f^2, s^2, *extra]``)."""
    values = np.exp(theta)
    kernel_values = [values[0], values[1], *values[3:]]
    return k.hyperparameters([float(v) for v in kernel_values], float(values[2]))


# The kernels' own forms --------------------------------------------------------------------
def test_the_registry_names_each_kernel_and_its_parameters():
    assert kernel({"name": "se", "ard": True}) == ARDSquaredExponential()
    assert kernel("rational_quadratic").parameter_names == ("lengthscale", "outputscale", "alpha")
    assert kernel({"name": "rational_quadratic", "alpha": 2.0}).parameter_names == (
        "lengthscale",
        "outputscale",
    )
    assert kernel(SPECS["product"]).parameter_names == (
        "lengthscale",
        "outputscale",
        "lengthscale_2",
        "k2.lengthscale",
        "k2.factor",
    )
    assert isinstance(kernel(SPECS["product"]), KernelProduct)
    assert separable_kernels() == ["se"]
    assert kernel(SPECS["product"]).separable is False  # a Matern part
    both = kernel({"name": "product", "kernels": ["se", {"name": "se", "ard": True}]})
    assert both.separable and not kernel(SPECS["sum"]).separable


@pytest.mark.parametrize("spec", SPECS.values(), ids=IDS)
def test_closed_form_equals_the_gpytorch_module(spec):
    k = kernel(spec)
    hp = hyperparameters(k)
    g = torch.Generator().manual_seed(3)
    A, B = torch.rand(9, 2, generator=g, dtype=D), torch.rand(7, 2, generator=g, dtype=D)
    A[0] = B[0]
    module = k.module(use_priors=False).to(D)
    k.load(module, hp)
    with torch.no_grad():
        ref = module(A, B).to_dense()
    sq = k.squared_distances(A, B)
    torch.testing.assert_close(k.covariance_between(hp, sq, A, B), ref, rtol=0, atol=1e-12)
    ours = k.covariance_between(hp, sq.numpy(), A.numpy(), B.numpy())
    np.testing.assert_allclose(ours, ref.numpy(), rtol=0, atol=1e-12)
    # One point against many, as the fast path's rank-one updates take them.
    row = k.covariance_between(hp, sq.numpy()[2], A.numpy()[2], B.numpy())
    np.testing.assert_allclose(row, ref.numpy()[2], rtol=0, atol=1e-12)
    back = k.read(module, hp.noise)
    assert back.extra_names == hp.extra_names
    np.testing.assert_allclose(back.kernel_values, hp.kernel_values, rtol=1e-12)
    assert float(k.prior_variance(hp)) == pytest.approx(float(ref[0, 0]), rel=1e-12)


def points_and_weights(k: MapKernel, n: int, seed: int):
    """`n x 2` random points, their squared distances as ``k`` takes them, a symmetric
    `n x n` ``W``."""
    rng = np.random.default_rng(seed)
    P = rng.uniform(0, 1, (n, 2))
    W = rng.normal(size=(n, n))
    return P, k.reduce_axes((P[:, None] - P[None]) ** 2), W + W.T


@pytest.mark.parametrize("spec", SPECS.values(), ids=IDS)
def test_kernel_gradients_equal_finite_differences(spec):
    k = kernel(spec)
    hp = hyperparameters(k)
    P, sq, W = points_and_weights(k, 8, seed=1)

    def weighted(at: Hyperparameters) -> float:
        return float(np.vdot(W, k.covariance_between(at, sq, P, P)))

    ours = k.gradients_between(hp, sq, W, k.covariance_between(hp, sq, P, P), P)
    theta = np.log(hp.kernel_values)
    for j in range(len(theta)):
        step = np.zeros_like(theta)
        step[j] = 1e-6
        up = k.hyperparameters(np.exp(theta + step), hp.noise)
        down = k.hyperparameters(np.exp(theta - step), hp.noise)
        fd = (weighted(up) - weighted(down)) / 2e-6
        assert ours[j] == pytest.approx(fd, rel=1e-6, abs=1e-7), k.parameter_names[j]


@pytest.mark.parametrize("spec", SPECS.values(), ids=IDS)
def test_the_likelihoods_shared_evaluation_is_the_kernels_own_to_the_bit(spec):
    # The fit's covariance (covariance_with_gradients) is the posterior's (covariance_between)
    # bit for bit, and its gradient function is gradients_between.
    k = kernel(spec)
    hp = hyperparameters(k)
    P, sq, W = points_and_weights(k, 9, seed=2)
    K, gradients = k.covariance_with_gradients(hp, sq, P)
    np.testing.assert_array_equal(K, k.covariance_between(hp, sq, P, P))
    np.testing.assert_array_equal(gradients(W), k.gradients_between(hp, sq, W, K, P))
    assert gradients(W).shape == (len(k.parameter_names),)


# The fast path against SingleTaskGP, per kernel ----------------------------------------------
@pytest.mark.parametrize("spec", SPECS.values(), ids=IDS)
def test_fast_posterior_equals_single_task_gp(spec):
    X, Y = samples(25, 40)
    m = filled(spec, X, Y)
    hp = hyperparameters(m.kernel)
    m.hp = hp
    C = WS.candidates()
    gp = reference(spec, X, Y, hp).eval()
    with torch.no_grad():
        ref = gp.posterior(C)
        joint_ref = gp.posterior(C[:5]).mvn.covariance_matrix
    mean, var = ref.mean.squeeze(-1), ref.variance.squeeze(-1)
    pred = m.predict()
    torch.testing.assert_close(pred.mean, mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(pred.variance, var, rtol=0, atol=1e-6)
    model = m.model()
    with torch.no_grad():
        post = model.posterior(C.unsqueeze(-2))
        joint = model.posterior(C[:5]).mvn.covariance_matrix
    torch.testing.assert_close(post.mean.reshape(-1), mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(post.variance.reshape(-1), var, rtol=0, atol=1e-6)
    torch.testing.assert_close(joint, joint_ref, rtol=0, atol=1e-6)


@pytest.mark.parametrize("spec", SPECS.values(), ids=IDS)
@pytest.mark.parametrize("use_priors", [True, False])
def test_marginal_likelihood_and_gradient_equal_botorch(spec, use_priors):
    X, Y = samples(20, 30)
    st_data = Standardized.from_data(filled(spec, X, Y).data)
    k = kernel(spec)
    hp = hyperparameters(k)
    ours, grad = log_posterior_density(hp, st_data, use_priors, k)
    theirs = botorch_log_density(spec, X, Y, hp, use_priors)
    # Matern-1/2's kink at 0 meets GPyTorch's rounded distances of replicates (1e-8).
    rough = "matern12" in str(spec) or "'nu': 0.5" in str(spec)
    assert ours == pytest.approx(theirs, rel=1e-6 if rough else 1e-9, abs=1e-6)
    theirs_grad = botorch_gradient(spec, X, Y, hp, use_priors)
    np.testing.assert_allclose(grad, theirs_grad, rtol=1e-4 if rough else 1e-6, atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("spec", ["rq", "se_ard", "sum", "product", "gibbs"])
def test_fast_fit_reaches_the_botorch_optimum(spec):
    # A product's signal variance and factor are one scale between them (a ridge of the
    # loss, where only their product matters): both optimisers stop on it within 1e-3.
    tolerance = 1e-3 if spec == "product" else 1e-4
    spec = SPECS[spec]
    X, Y = samples(40, 30, seed=4)
    m = filled(spec, X, Y)
    assert m.refit()
    k = kernel(spec)
    assert m.hp.extra_names == k.parameter_names[2:]
    gp = reference(spec, X, Y, k.initial_hyperparameters(Hyperparameters.initial()))
    fit_gpytorch_mll(ExactMarginalLogLikelihood(gp.likelihood, gp))
    st_data = Standardized.from_data(m.data)
    theirs, _ = log_posterior_density(get_hyperparameters(gp, k), st_data, True, k)
    ours, _ = log_posterior_density(m.hp, st_data, True, k)
    assert ours >= theirs - tolerance * abs(theirs)
    # In the field's units every lengthscale is in metres.
    field = m.hyperparameters()
    for (name, value), (_, gp_value) in zip(field.extra, m.hp.extra, strict=True):
        if "lengthscale" in name:
            assert value == pytest.approx(gp_value * m.extent)


@pytest.mark.parametrize("spec", ["rq", "se_ard", "product", "gibbs"])
def test_rank_one_updates_equal_a_fresh_factorisation(spec):
    spec = SPECS[spec]
    X, Y = samples(30, 20, seed=2)
    m = filled(spec, X[:10], Y[:10], settings={"refit_every": 1000})
    assert m.refit()
    m.predict()
    for x, y in zip(X[10:], Y[10:], strict=True):
        m.add(x, float(y))
        m.refit()
    updated = m.predict()
    assert not m._current_posterior().fresh
    data = m._gp_data(m.hp)
    fresh = ExactPosterior.build(m.hp, data, m.data.eval_sqdist, kernel(spec), m.data.eval_points)
    mean, var = fresh.predict()
    np.testing.assert_allclose(updated.mean.numpy(), mean, rtol=0, atol=1e-8)
    np.testing.assert_allclose(updated.variance.numpy(), var, rtol=0, atol=1e-8)


# Fixed hyperparameters -----------------------------------------------------------------------
def test_fixed_per_axis_lengthscales_give_the_same_map_on_both_backends():
    X, Y = samples(12, 0)
    fixed = {"lengthscale": [2.0, 5.0], "outputscale": 20.0, "noise": 0.5}
    settings = ModelSettings(kernel={"name": "matern", "nu": 1.5, "ard": True})
    m = GPMap(WS.bounds, WS.candidates(), settings, hyperparameters=fixed)
    b = BoTorchLoopMap(WS.bounds, WS.candidates(), settings, hyperparameters=fixed)
    for x, y in zip(X, Y, strict=True):
        for fmap in (m, b):
            fmap.add(x, float(y))
            assert fmap.refit()
    torch.testing.assert_close(m.predict().mean, b.predict().mean, rtol=0, atol=1e-6)
    torch.testing.assert_close(m.predict().variance, b.predict().variance, rtol=0, atol=1e-6)
    field = m.hyperparameters()
    assert (field.lengthscale, dict(field.extra)["lengthscale_2"]) == pytest.approx((2.0, 5.0))


def test_fixed_values_that_do_not_fit_the_kernel_are_refused_at_their_key():
    fixed = {"lengthscale": [2.0, 5.0], "outputscale": 20.0, "noise": 0.5}
    with pytest.raises(ChoiceError, match="needs a kernel with ard: true") as err:
        GPMap(WS.bounds, WS.candidates(), ModelSettings(), hyperparameters=fixed)
    assert err.value.path == ("hyperparameters", "lengthscale")
    three = {**fixed, "lengthscale": [1.0, 2.0, 3.0]}
    ard = ModelSettings(kernel={"name": "se", "ard": True})
    with pytest.raises(ChoiceError, match=r"one lengthscale per axis \(2\), got 3"):
        GPMap(WS.bounds, WS.candidates(), ard, hyperparameters=three)
    summed = ModelSettings(kernel=SPECS["sum"])
    with pytest.raises(ChoiceError, match="also has k2.lengthscale, k2.outputscale: learn them"):
        BoTorchLoopMap(WS.bounds, WS.candidates(), summed, hyperparameters="libgp")


# The sparse lattice takes products over axes ------------------------------------------------
@pytest.mark.parametrize(
    "spec",
    [
        {"name": "se", "ard": True},
        {"name": "product", "kernels": ["se", {"name": "se", "ard": True}]},
    ],
    ids=["se_ard", "product"],
)
def test_the_lattice_holds_a_product_kernels_covariance(spec):
    k = kernel(spec)
    hp = hyperparameters(k)
    lattice = Lattice.over(np.array([[0.0, 0.0], [1.0, 1.4]]), 30, k)
    Lx, Ly = lattice.factors(hp, jitter=0.0)
    Z = lattice.points()
    kron = float(k.prior_variance(hp)) * torch.kron(Ly @ Ly.T, Lx @ Lx.T)
    torch.testing.assert_close(
        kron, k.covariance(hp, k.squared_distances(Z, Z)), atol=1e-10, rtol=0
    )


def test_the_bound_differentiates_in_every_parameter_of_a_product_kernel():
    k = kernel({"name": "product", "kernels": ["se", {"name": "se", "ard": True}]})
    hp = hyperparameters(k)
    X, Y = samples(30, 5)
    m = GPMap(WS.bounds, WS.candidates(), ModelSettings())
    for x, y in zip(X, Y, strict=True):
        m.add(x, float(y))
    data = m.data
    mean, std = data.standardization()
    lattice = Lattice.over(np.array([[0.0, 0.0], [9.0 / 14.0, 1.0]]), 40, k)
    sparse = SparseData(
        lattice,
        AxisIndex.of(data.points),
        data.counts,
        (data.means - mean) / std,
        float(data.within_ss.sum()) / std**2,
        data.num_observations,
    )
    _, grad = log_bound(hp, sparse, use_priors=True)
    theta = np.log([hp.lengthscale, hp.outputscale, hp.noise, *(v for _, v in hp.extra)])
    for j in range(len(theta)):
        step = np.zeros_like(theta)
        step[j] = 1e-6
        up = log_bound(with_log_values(k, hp, theta + step), sparse, True)[0]
        down = log_bound(with_log_values(k, hp, theta - step), sparse, True)[0]
        assert grad[j] == pytest.approx((up - down) / 2e-6, rel=1e-5, abs=1e-5), j


@pytest.mark.parametrize("learn", ["subset", "bound"])
def test_the_sparse_map_learns_per_axis_lengthscales(learn):
    X, Y = samples(60, 0, seed=5)
    settings = ModelSettings(kernel={"name": "se", "ard": True})
    m = SparseGPMap(WS.bounds, WS.candidates(), settings, inducing=60, learn=learn)
    for x, y in zip(X, Y, strict=True):
        m.add(x, float(y))
    assert m.refit()
    assert m.hp.extra_names == ("lengthscale_2",)
    pred = m.predict()
    assert torch.isfinite(pred.mean).all() and (pred.variance > 0).all()
    post = m.model().posterior(WS.candidates()[:4])
    assert torch.isfinite(post.mvn.covariance_matrix).all()


def test_each_backend_says_which_kernels_it_takes():
    gibbs, summed = Gibbs(), kernel(SPECS["sum"])
    with_gibbs = kernel(SPECS["gibbs_sum"])
    assert kernel_refusal("fast", ModuleOnly()) == (
        "the fast backend takes kernels with a closed form (stationary ones, gibbs, attentive, "
        "and their sums and products): this one has only its GPyTorch module, which "
        "the botorch backend fits"
    )
    assert kernel_refusal("botorch", ModuleOnly()) is None
    assert kernel_refusal("fast", gibbs) is None
    assert kernel_refusal("fast", with_gibbs) is None
    assert kernel_refusal("botorch", gibbs) is None
    assert kernel_refusal("botorch", with_gibbs) is None
    assert kernel_refusal("fast", summed) is None
    for backend in ("sparse", "auto"):
        assert "takes only kernels that are products over axes" in str(
            kernel_refusal(backend, summed)
        )
        assert kernel_refusal(backend, gibbs) is not None
        assert kernel_refusal(backend, ARDSquaredExponential()) is None
    KERNELS.add("module_only", ModuleOnly)
    try:
        with pytest.raises(ValueError, match="model.kernel: the fast backend takes kernels with"):
            GPMap(WS.bounds, WS.candidates(), ModelSettings(kernel="module_only"))
    finally:
        KERNELS.remove("module_only")


# The Gibbs kernel ----------------------------------------------------------------------------
def gibbs_module(weights: torch.Tensor | None = None, lengthscale: float = 0.3) -> GibbsKernel:
    module = GibbsKernel(centres=4).to(D)
    module.lengthscale = torch.tensor(lengthscale, dtype=D)
    if weights is not None:
        with torch.no_grad():
            module.raw_weights.copy_(weights)
    return module


def test_the_gibbs_kernel_with_a_constant_field_is_its_squared_exponential():
    g = torch.Generator().manual_seed(0)
    A, B = torch.rand(11, 2, generator=g, dtype=D), torch.rand(6, 2, generator=g, dtype=D)
    rbf = RBFKernel().to(D)
    rbf.lengthscale = torch.tensor(0.3, dtype=D)
    with torch.no_grad():
        ours, theirs = gibbs_module()(A, B).to_dense(), rbf(A, B).to_dense()
        diag = gibbs_module()(A, A, diag=True)
    torch.testing.assert_close(ours, theirs, rtol=0, atol=1e-12)
    torch.testing.assert_close(diag, torch.ones(11, dtype=D), rtol=0, atol=1e-12)
    # Where the field varies, so does the kernel: not stationary.
    varied = gibbs_module(torch.linspace(-1.0, 1.0, 16, dtype=D))
    with torch.no_grad():
        k = varied(A, B).to_dense()
        shifted = varied(A + 0.1, B + 0.1).to_dense()
    assert (k - shifted).abs().max() > 1e-3


def test_the_fast_paths_gibbs_kernel_with_a_constant_field_is_the_squared_exponential():
    k = Gibbs()
    hp = k.initial_hyperparameters(BASE)  # every stretch 1: the field is l_0 everywhere
    rng = np.random.default_rng(4)
    A, B = rng.uniform(0, 1, (12, 2)), rng.uniform(0, 1, (5, 2))
    sq = ((A[:, None] - B[None]) ** 2).sum(-1)
    se = kernel("se")
    np.testing.assert_allclose(
        k.covariance_between(hp, sq, A, B), se.covariance(BASE, sq), rtol=1e-14, atol=0
    )
    W = rng.normal(size=(12, 12))
    W = W + W.T
    sqa = ((A[:, None] - A[None]) ** 2).sum(-1)
    K = se.covariance(BASE, sqa)
    gibbs_grad = k.gradients_between(hp, sqa, W, K, A)
    np.testing.assert_allclose(gibbs_grad[:2], se.log_parameter_gradients(BASE, sqa, W, K))


def test_the_fast_map_learns_the_gibbs_kernels_field():
    X, Y = samples(30, 0, seed=3)
    m = filled("gibbs", X, Y)
    assert m.refit()
    stretches = np.array([dict(m.hp.extra)[n] for n in Gibbs().stretch_names])
    assert np.abs(np.log(stretches)).max() > 1e-3  # the field moved off constant
    # Its fit is a maximum of the same objective BoTorch's SingleTaskGP has there.
    st_data = Standardized.from_data(m.data)
    value, grad = log_posterior_density(m.hp, st_data, True, m.kernel)
    assert np.abs(grad).max() / st_data.num_observations < 1e-4
    field = m.hyperparameters()  # in metres: l_0 scales, the stretches do not
    assert field.lengthscale == pytest.approx(m.hp.lengthscale * m.extent)
    assert field.extra == m.hp.extra
    pred = m.predict()
    assert torch.isfinite(pred.mean).all() and (pred.variance > 0).all()


@settings(max_examples=30, deadline=None)
@given(
    points=st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0)), min_size=2, max_size=25),
    weights=st.lists(st.floats(-3.0, 3.0), min_size=16, max_size=16),
    lengthscale=st.floats(0.03, 2.0),
)
@example(  # K was K.T only to 1e-12 here, its distances by GPyTorch's inner products
    points=[(0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 1.0), (0.0, 0.0), (0.00390625, 1.0)],
    weights=[0.0, 0.0, 0.0, -2.0] + [0.0] * 12,
    lengthscale=1.0,
)
def test_the_gibbs_covariance_is_positive_semi_definite(points, weights, lengthscale):
    X = torch.tensor(points, dtype=D)
    module = gibbs_module(torch.tensor(weights, dtype=D), lengthscale)
    with torch.no_grad():
        K = module(X).to_dense()
    assert torch.equal(K, K.T)  # symmetric to the last bit
    assert float(torch.linalg.eigvalsh(K).min()) >= -1e-9 * len(points)


# The attentive kernel --------------------------------------------------------------------------
def test_the_attentive_kernel_with_a_constant_attention_is_the_mean_of_its_primitives():
    k = Attentive(primitives=4, hidden=3, ratio=10.0)
    # The last layer's weights and biases 0: the softmax is uniform everywhere, z = 1/2.
    weights = k.start.copy()
    weights[-(4 * 3 + 4) :] = 0.0
    hp = k.hyperparameters([0.4, 1.7, *np.exp(weights)], BASE.noise)
    rng = np.random.default_rng(2)
    A, B = rng.uniform(0, 1, (9, 2)), rng.uniform(0, 1, (6, 2))
    sq = ((A[:, None] - B[None]) ** 2).sum(-1)
    lengths = 0.4 * np.linspace(0.1, 1.0, 4)
    mean = np.mean([np.exp(-0.5 * sq / length**2) for length in lengths], axis=0)
    np.testing.assert_allclose(k.covariance_between(hp, sq, A, B), 1.7 * mean, rtol=1e-13)
    # Elsewhere the attention varies, and so does the kernel: not stationary.
    varied = k.hyperparameters([0.4, 1.7, *np.exp(k.start)], BASE.noise)
    K = k.covariance_between(varied, sq, A, B)
    shifted = k.covariance_between(varied, sq, A + 0.1, B + 0.1)
    assert np.abs(K - shifted).max() > 1e-3
    assert np.allclose(np.diag(k.covariance_between(varied, np.zeros((9, 9)), A, A)), 1.7)


@settings(max_examples=30, deadline=None)
@given(
    points=st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0)), min_size=2, max_size=25),
    seed=st.integers(0, 2**16),
    lengthscale=st.floats(0.03, 2.0),
)
def test_the_attentive_covariance_is_positive_semi_definite(points, seed, lengthscale):
    k = Attentive(primitives=5, hidden=4, seed=seed)
    X = np.array(points)
    hp = k.hyperparameters([lengthscale, 1.0, *np.exp(3.0 * k.start)], BASE.noise)
    K = k.covariance_between(hp, ((X[:, None] - X[None]) ** 2).sum(-1), X, X)
    assert np.array_equal(K, K.T)
    assert float(np.linalg.eigvalsh(K).min()) >= -1e-9 * len(points)


@pytest.mark.slow
def test_the_botorch_backend_learns_the_gibbs_kernels_field():
    X, Y = samples(30, 0, seed=3)
    fmap = BoTorchLoopMap(WS.bounds, WS.candidates(), ModelSettings(kernel="gibbs"))
    for x, y in zip(X, Y, strict=True):
        fmap.add(x, float(y))
    assert fmap.refit()
    stretches = dict(fmap.hp.extra)
    assert sorted(stretches) == sorted(Gibbs().stretch_names)
    weights = torch.log(torch.tensor([stretches[n] for n in Gibbs().stretch_names], dtype=D))
    assert weights.abs().max() > 0  # the field moved off constant
    fitted = fmap.predict()
    # Off-schedule the model is rebuilt on the new data with the learned field kept.
    fmap.settings = ModelSettings(kernel="gibbs", refit_every=100)
    fmap.add(X[0], float(Y[0]))
    assert fmap.refit()
    rebuilt = fmap.model().covar_module.base_kernel
    torch.testing.assert_close(rebuilt.raw_weights.detach(), weights)
    assert torch.isfinite(fmap.predict().mean).all() and fitted.mean.shape == (
        len(WS.candidates()),
    )
    assert fmap.hyperparameters().lengthscale > 0
