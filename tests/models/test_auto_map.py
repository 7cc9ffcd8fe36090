"""The auto backend: the fast map bit for bit below its threshold, the sparse one beyond."""

import math

import numpy as np
import torch

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import MAP_BACKENDS, AutoMap, GPMap, ModelSettings, SparseGP, SparseGPMap
from adaptsamp.models.exact.replicated_model import ReplicatedGP
from adaptsamp.models.sparse.collapsed_bound import SparsePosterior, log_bound
from adaptsamp.models.sparse.lattice import AxisIndex
from adaptsamp.models.sparse.sparse_map import INDUCING_PER_LENGTHSCALE
from adaptsamp.workspace import Workspace

WS = Workspace((0.0, 20.0), (0.0, 20.0), 1.0)
C = WS.candidates()
FIELD = WiFiPathLoss(WS.bounds, source=(7.0, 12.0))


def samples(n: int, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    X = C[torch.randperm(len(C), generator=g)[:n]]
    X = torch.cat([X, X[:3]])  # replicates do not count towards the threshold
    return X, FIELD(X, generator=g)


def test_below_the_threshold_it_is_the_fast_map_bit_for_bit():
    X, Y = samples(30)
    auto = AutoMap(WS.bounds, C, ModelSettings(), threshold=30)
    fast = GPMap(WS.bounds, C, ModelSettings())
    for x, y in zip(X, Y, strict=True):
        for m in (auto, fast):
            m.add(x, float(y))
            m.refit()
        a, b = auto.predict(), fast.predict()
        assert torch.equal(a.mean, b.mean) and torch.equal(a.variance, b.variance)
        assert auto.hyperparameters() == fast.hyperparameters()
    assert auto.switched_at is None and isinstance(auto.model(), ReplicatedGP)


def test_past_the_threshold_it_goes_on_sparse_from_the_same_data():
    X, Y = samples(40)
    settings = ModelSettings(refit_every=5)
    auto = AutoMap(WS.bounds, C, settings, threshold=25, inducing=100)
    for x, y in zip(X, Y, strict=True):
        auto.add(x, float(y))
        auto.refit()
    assert isinstance(auto.current, SparseGPMap) and auto.switched_at == 26
    assert auto.num_samples == len(X)
    assert auto.current.data.num_distinct == 40 and not auto.current.data.pairwise
    assert isinstance(auto.model(), SparseGP)
    # The same samples in a sparse map from the start, at the same hyperparameters.
    sparse = SparseGPMap(WS.bounds, C, settings, inducing=100)
    for x, y in zip(X, Y, strict=True):
        sparse.add(x, float(y))
    sparse.hp = auto.current.hp
    torch.testing.assert_close(auto.predict().mean, sparse.predict().mean)
    truth = FIELD.evaluate_true(C)
    rmse = float((auto.predict().mean - truth).pow(2).mean().sqrt())
    assert rmse < float((truth - truth.mean()).pow(2).mean().sqrt())


def test_past_the_threshold_the_sparse_map_learns_as_told():
    X, Y = samples(40)
    settings = ModelSettings(refit_every=5)
    auto = AutoMap(WS.bounds, C, settings, threshold=25, inducing=100, learn="bound")
    for x, y in zip(X[:41], Y[:41], strict=True):  # sample 41 is a refit
        auto.add(x, float(y))
        assert auto.refit()
    assert isinstance(auto.current, SparseGPMap) and auto.current.learn == "bound"
    # Its hyperparameters are the collapsed bound's optimum on all the data: a fit from
    # there moves them no further.
    before = auto.current.hp
    auto.current.fits.fit(auto.current._sparse_data(), log_bound)
    after = auto.current.fits.last
    assert after is not None
    assert abs(after.hp.lengthscale / before.lengthscale - 1) < 1e-4


def test_its_sparse_defaults_are_the_sparse_backend_s():
    auto, sparse = MAP_BACKENDS.entry("auto").defaults(), MAP_BACKENDS.entry("sparse").defaults()
    for key in ("inducing", "max_inducing", "learn", "subset"):
        assert auto[key] == sparse[key]
    assert auto["learn"] == "bound" and auto["inducing"] is None


def test_the_auto_map_lays_its_lattice_from_the_exact_map_lengthscale():
    auto = AutoMap(WS.bounds, C, ModelSettings(refit_every=10), threshold=60)
    g = torch.Generator().manual_seed(3)
    X = C[torch.randperm(len(C), generator=g)[:80]]
    for i, (x, y) in enumerate(zip(X, FIELD(X, generator=g), strict=True), 1):
        exact = auto.current
        auto.add(x, float(y))
        if auto.switched_at == i:
            lengthscale = exact.hyperparameters().lengthscale
            assert isinstance(auto.current, SparseGPMap)
            assert spacing(auto.current) <= lengthscale / INDUCING_PER_LENGTHSCALE
            assert math.isclose(auto.current.hyperparameters().lengthscale, lengthscale)
        auto.refit()
    assert auto.switched_at is not None and auto.current.learn == "bound"
    assert isinstance(auto.current, SparseGPMap)


def spacing(m: SparseGPMap) -> float:
    """The lattice's largest gap along either axis, in metres."""
    return max(float(torch.diff(axis).max()) * m.extent for axis in (m.lattice.xs, m.lattice.ys))


def test_past_the_threshold_its_model_conditions_as_the_sparse_posterior_refactorised():
    X, Y = samples(40)
    auto = AutoMap(WS.bounds, C, ModelSettings(refit_every=5), threshold=25)
    for x, y in zip(X, Y, strict=True):
        auto.add(x, float(y))
        auto.refit()
    sparse = auto.current
    assert isinstance(sparse, SparseGPMap)
    pending = torch.tensor([[2.5, 3.5], [15.25, 11.0]], dtype=torch.float64)
    believed = torch.tensor([[-45.0], [-52.0]], dtype=torch.float64)
    queries = torch.tensor([[2.3, 3.1], [9.3, 9.9], [15.1, 11.2]], dtype=torch.float64)
    conditioned = auto.model().condition_on_observations(pending, believed)
    data, post = sparse.data, sparse._current()
    points = np.concatenate([data.points, (pending.numpy() - data.lower) / data.extent])
    built = SparsePosterior.build(
        post.hp,
        sparse.lattice,
        AxisIndex.of(points),
        np.concatenate([data.counts, [1.0, 1.0]]),
        np.concatenate([data.means, believed[:, 0].numpy()]),
        sparse.candidate_index,
    )
    reference = SparseGP(built, sparse.lower, sparse.extent, *data.standardization())
    with torch.no_grad():
        a, b = conditioned.posterior(queries), reference.posterior(queries)
    assert float((a.mean - b.mean).abs().max()) < 1e-8
    cov_a, cov_b = a.distribution.covariance_matrix, b.distribution.covariance_matrix
    assert float((cov_a - cov_b).abs().max()) < 1e-8
