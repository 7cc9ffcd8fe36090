"""The sparse GP: its bound against GPyTorch's SGPR, its updates, its approach to the exact GP."""

import math

import gpytorch
import numpy as np
import pytest
import torch

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import (
    BackendOptionError,
    GPMap,
    Hyperparameters,
    ModelSettings,
    SparseGPMap,
)
from adaptsamp.models.exact.likelihood import Standardized, log_posterior_density
from adaptsamp.models.exact.replicated_data import ReplicatedData
from adaptsamp.models.sparse.collapsed_bound import (
    SparseData,
    SparsePosterior,
    at_measured_points,
    inducing_grid,
    log_bound,
)
from adaptsamp.models.sparse.lattice import AxisIndex, Lattice
from adaptsamp.models.sparse.sparse_map import MATRICES, MEMORY_LIMIT, check_inducing
from adaptsamp.workspace import Workspace

D = torch.float64
HP = Hyperparameters(0.3, 1.2, 0.05)
UNIT = np.array([[0.0, 0.0], [1.0, 1.0]])


def sqdist(A, B):
    return ((A[:, None] - B[None]) ** 2).sum(-1)


def replicated(seed: int = 1, n: int = 40):
    """Points in the unit square (some measured three times), standardised values."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(0, 1, (n, 2))
    X = np.concatenate([X, X[:5], X[:2]])
    y = np.sin(4 * X[:, 0]) + np.cos(3 * X[:, 1]) + 0.1 * rng.normal(size=len(X))
    y = (y - y.mean()) / y.std(ddof=1)
    data = ReplicatedData(np.zeros(2), 1.0, np.zeros((0, 2)), pairwise=True)
    for x, v in zip(X, y, strict=True):
        data.add(x, float(v))
    return X, y, data


def sparse_data(data: ReplicatedData, lattice: Lattice, jitter: float) -> SparseData:
    return SparseData(
        lattice,
        AxisIndex.of(data.points),
        data.counts,
        data.means,
        float(data.within_ss.sum()),
        data.num_observations,
        jitter,
    )


class SGPR(gpytorch.models.ExactGP):
    """GPyTorch's own SGPR: the SE kernel in an InducingPointKernel, zero mean."""

    def __init__(self, X, y, Z, likelihood):
        super().__init__(X, y, likelihood)
        self.mean_module = gpytorch.means.ZeroMean()
        base = gpytorch.kernels.ScaleKernel(gpytorch.kernels.RBFKernel())
        self.covar_module = gpytorch.kernels.InducingPointKernel(
            base, inducing_points=Z, likelihood=likelihood
        )

    def forward(self, x):
        return gpytorch.distributions.MultivariateNormal(self.mean_module(x), self.covar_module(x))


@pytest.fixture
def float64_default():
    # GPyTorch's inducing-point loss term makes some tensors in the default dtype.
    before = torch.get_default_dtype()
    torch.set_default_dtype(D)
    yield
    torch.set_default_dtype(before)


def test_the_collapsed_bound_is_gpytorch_sgpr_objective(float64_default):
    X, y, data = replicated()
    lattice = Lattice.over(UNIT, 16)
    Z = lattice.points().numpy()
    value, _ = log_bound(HP, sparse_data(data, lattice, jitter=1e-12), use_priors=False)
    likelihood = gpytorch.likelihoods.GaussianLikelihood().to(D)
    model = SGPR(torch.tensor(X), torch.tensor(y), torch.tensor(Z), likelihood).to(D)
    model.covar_module.base_kernel.base_kernel.lengthscale = HP.lengthscale
    model.covar_module.base_kernel.outputscale = HP.outputscale
    likelihood.noise = HP.noise
    model.train()
    mll = gpytorch.mlls.ExactMarginalLogLikelihood(likelihood, model)
    # GPyTorch's Cholesky of K_mm adds its jitter setting to the diagonal; the bound adds it
    # to each lattice axis' factor, which differs by O(jitter).
    with torch.no_grad(), gpytorch.settings.cholesky_jitter(double_value=1e-12):
        reference = float(mll(model(torch.tensor(X)), torch.tensor(y))) * len(y)
    assert value == pytest.approx(reference, rel=1e-9, abs=1e-8)


def test_the_bound_gradient_matches_finite_differences():
    _, _, data = replicated(seed=2)
    sd = sparse_data(data, Lattice.over(UNIT, 25), jitter=1e-6)
    _, grad = log_bound(HP, sd, use_priors=True)
    theta, eps = np.log([HP.lengthscale, HP.outputscale, HP.noise]), 1e-6
    for k in range(3):
        up, down = theta.copy(), theta.copy()
        up[k] += eps
        down[k] -= eps
        numeric = (
            log_bound(Hyperparameters(*np.exp(up)), sd, True)[0]
            - log_bound(Hyperparameters(*np.exp(down)), sd, True)[0]
        ) / (2 * eps)
        assert grad[k] == pytest.approx(numeric, rel=1e-5, abs=1e-6)


def test_with_inducing_points_at_the_data_the_bound_is_the_exact_likelihood():
    # Data on a 5 x 4 lattice (some points measured twice), inducing points on the same one.
    lattice = Lattice.over(np.array([[0.0, 0.0], [1.0, 0.8]]), 20)
    assert lattice.shape == (4, 5)
    rng = np.random.default_rng(3)
    data = ReplicatedData(np.zeros(2), 1.0, np.zeros((0, 2)), pairwise=True)
    points = lattice.points().numpy()
    for x in np.concatenate([points, points[::3]]):
        data.add(x, float(np.sin(4 * x[0]) + x[1] + 0.1 * rng.normal()))
    value, _ = log_bound(HP, sparse_data(data, lattice, jitter=1e-12), use_priors=False)
    exact, _ = log_posterior_density(
        HP,
        Standardized.from_data(data, centre=0.0, scale=1.0),
        use_priors=False,
    )
    assert value == pytest.approx(exact, rel=1e-6)


def test_one_measurement_at_a_time_equals_all_at_once():
    X, y, data = replicated(seed=4)
    lattice = Lattice.over(UNIT, 36)
    C = AxisIndex.of(np.random.default_rng(0).uniform(0, 1, (50, 2)))
    empty = AxisIndex.of(np.zeros((0, 2)))
    post = SparsePosterior.build(HP, lattice, empty, np.zeros(0), np.zeros(0), C)
    for x, v in zip(X, y, strict=True):
        post = post.add(x, float(v))
    full = SparsePosterior.build(HP, lattice, AxisIndex.of(data.points), data.counts, data.means, C)
    for a, b in zip(post.predict(0.3, 2.0), full.predict(0.3, 2.0), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-10, rtol=1e-10)
    sum_sq = float((y**2).sum())
    assert post.log_bound(0.0, 1.0, sum_sq) == pytest.approx(full.log_bound(0.0, 1.0, sum_sq))
    bound, _ = log_bound(HP, sparse_data(data, lattice, jitter=1e-6), use_priors=False)
    assert full.log_bound(0.0, 1.0, sum_sq) == pytest.approx(bound, rel=1e-9)


def test_the_posterior_approaches_the_exact_one_as_inducing_points_grow():
    ws = Workspace((0.0, 12.0), (0.0, 12.0), 1.0)
    C = ws.candidates()
    field = WiFiPathLoss(ws.bounds, source=(5.0, 6.0))
    g = torch.Generator().manual_seed(0)
    X = C[torch.randperm(len(C), generator=g)[:60]]
    Y = field(X, generator=g)
    exact = GPMap(ws.bounds, C, ModelSettings())
    for x, v in zip(X, Y, strict=True):
        exact.add(x, float(v))
    exact.refit()
    truth = exact.predict()
    gaps = []
    for count in (4, 16, 49, 100):
        sparse = SparseGPMap(ws.bounds, C, ModelSettings(), inducing=count)
        for x, v in zip(X, Y, strict=True):
            sparse.add(x, float(v))
        sparse.hp = exact.hp  # the same hyperparameters: only the approximation differs
        pred = sparse.predict()
        gaps.append(
            (
                float((pred.mean - truth.mean).abs().max()),
                float((pred.variance - truth.variance).abs().max()),
            )
        )
    means, variances = zip(*gaps, strict=True)
    assert all(a > b for a, b in zip(means, means[1:], strict=False)), gaps
    assert all(a > b for a, b in zip(variances, variances[1:], strict=False)), gaps
    assert means[-1] < 0.05 * means[0] and variances[-1] < 0.05 * variances[0], gaps


def test_inducing_grid_follows_the_workspace_shape():
    Z = inducing_grid(np.array([[0.0, 0.0], [100.0, 50.0]]), 200)
    assert Z.shape == (200, 2)
    assert len(np.unique(Z[:, 0])) == 20 and len(np.unique(Z[:, 1])) == 10
    assert Z.min() == 0 and Z[:, 0].max() == 100 and Z[:, 1].max() == 50
    assert inducing_grid(np.array([[0.0, 0.0], [4.0, 2.0]]), 1).tolist() == [[2.0, 1.0]]


def test_inducing_points_that_make_no_sense_are_refused():
    with pytest.raises(BackendOptionError, match="inducing: 200 inducing points for 150"):
        check_inducing(200, 150)
    most = math.isqrt(MEMORY_LIMIT // (8 * MATRICES))
    check_inducing(most, 10**6)
    with pytest.raises(BackendOptionError, match="GiB for their"):
        check_inducing(most + 1, 10**6)
    ws = Workspace()
    with pytest.raises(BackendOptionError) as err:
        SparseGPMap(ws.bounds, ws.candidates(), inducing=151)
    assert err.value.option == "inducing"


def test_the_residual_at_a_measured_point_is_informed_by_its_measurements():
    mean, var, ybar = np.array([1.0, 1.0]), np.array([0.5, 0.5]), np.array([3.0, 3.0])
    # Nothing left to inform: the sparse posterior as it is.
    m, v = at_measured_points(mean, var, np.zeros(2), np.array([1.0, 9.0]), ybar, 0.1)
    assert np.array_equal(m, mean) and np.array_equal(v, var)
    # More measurements at a point: its mean moves to theirs, its variance falls.
    m, v = at_measured_points(mean, var, np.full(2, 0.3), np.array([1.0, 1e6]), ybar, 0.1)
    assert 1.0 < m[0] < m[1] and m[1] == pytest.approx(3.0, abs=1e-5)
    assert var[0] > v[0] > v[1] and v[1] < 1e-6


def test_a_point_measured_again_and_again_loses_its_variance_on_a_coarse_lattice():
    # 4 inducing points for a 12 x 12 m area: most of the prior is residual.
    ws = Workspace((0.0, 12.0), (0.0, 12.0), 1.0)
    C = ws.candidates()
    field = WiFiPathLoss(ws.bounds, source=(5.0, 6.0))
    sparse = SparseGPMap(ws.bounds, C, ModelSettings(), inducing=4)
    sparse.hp = Hyperparameters(0.1, 1.0, 0.01)
    g = torch.Generator().manual_seed(0)
    for i in (0, 12, 160, 168):  # the corners
        sparse.add(C[i], float(field(C[i], generator=g)))
    x = C[40]
    before = float(sparse.predict().variance[40])
    variances = []
    for _ in range(20):
        sparse.add(x, float(field(x, generator=g)))
        variances.append(float(sparse.predict().variance[40]))
    assert before > variances[0] > variances[-1]
    assert variances[-1] < 0.05 * before
    others = sparse.predict().variance[torch.arange(len(C)) != 40]
    assert float(others.min()) > variances[-1]  # the measured point is no longer the max


def test_the_sparse_model_marginal_is_its_posterior():
    ws = Workspace((0.0, 12.0), (0.0, 12.0), 1.0)
    C = ws.candidates()
    field = WiFiPathLoss(ws.bounds, source=(5.0, 6.0))
    sparse = SparseGPMap(ws.bounds, C, ModelSettings(), inducing=49)
    g = torch.Generator().manual_seed(0)
    for i in torch.randperm(len(C), generator=g)[:30]:
        sparse.add(C[i], float(field(C[i], generator=g)))
    sparse.refit()
    model = sparse.model()
    X = torch.cat([C[:5], C[:3] + 0.5]).unsqueeze(-2)  # at candidates and between them
    for noise in (False, True):
        mean, variance = model.marginal(X, noise)
        posterior = model.posterior(X, observation_noise=noise)
        assert torch.equal(mean, posterior.mean.squeeze(-1))
        assert torch.equal(variance, posterior.variance.squeeze(-1))
    assert torch.allclose(model.marginal(X[:5])[0].squeeze(-1), sparse.predict().mean[:5])
