"""The auto backend: the fast map bit for bit below its threshold, the sparse one beyond."""

import torch

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import AutoMap, GPMap, ModelSettings, SparseGP, SparseGPMap
from adaptsamp.models.exact.replicated_model import ReplicatedGP
from adaptsamp.models.sparse.collapsed_bound import log_bound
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
