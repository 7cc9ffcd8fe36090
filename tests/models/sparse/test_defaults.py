"""The sparse map's defaults: learning by the bound, a lattice that follows the lengthscale."""

import pytest
import torch

from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import (
    MAP_BACKENDS,
    BackendOptionError,
    Hyperparameters,
    ModelSettings,
    SparseGPMap,
)
from adaptsamp.models.sparse.collapsed_bound import log_bound
from adaptsamp.models.sparse.lattice import Lattice
from adaptsamp.models.sparse.sparse_map import (
    COARSEN_MARGIN,
    INDUCING_PER_LENGTHSCALE,
    MAX_INDUCING,
)
from adaptsamp.workspace import Workspace

WS = Workspace((0.0, 40.0), (0.0, 30.0), 1.0)
C = WS.candidates()
FIELD = WiFiPathLoss(WS.bounds, source=(12.0, 20.0))


def fed(m, n: int = 120, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    X = C[torch.randperm(len(C), generator=g)[:n]]
    for x, y in zip(X, FIELD(X, generator=g), strict=True):
        m.add(x, float(y))
    assert m.refit()
    return m


def spacing(m: SparseGPMap) -> tuple[float, float]:
    """The lattice's largest gaps along x and y, in metres."""
    return tuple(float(torch.diff(axis).max()) * m.extent for axis in (m.lattice.xs, m.lattice.ys))


def test_the_defaults_are_the_bound_and_a_lattice_that_follows_the_lengthscale():
    for name in ("sparse", "auto"):
        defaults = MAP_BACKENDS.entry(name).defaults()
        assert defaults["learn"] == "bound" and defaults["inducing"] is None
        assert defaults["max_inducing"] == MAX_INDUCING == 1600
    m = SparseGPMap(WS.bounds, C, ModelSettings())
    assert m.learn == "bound" and m.fixed_inducing is None
    start = Hyperparameters.initial().lengthscale * m.extent
    assert max(spacing(m)) <= start / INDUCING_PER_LENGTHSCALE


def test_after_a_fit_there_are_two_inducing_points_per_lengthscale_along_each_axis():
    m = fed(SparseGPMap(WS.bounds, C, ModelSettings()))
    lengthscale = m.hyperparameters().lengthscale
    gap_x, gap_y = spacing(m)
    assert max(gap_x, gap_y) <= lengthscale / INDUCING_PER_LENGTHSCALE
    # ... and not many more than that.
    assert max(gap_x, gap_y) >= lengthscale / INDUCING_PER_LENGTHSCALE / COARSEN_MARGIN
    assert m.num_inducing < MAX_INDUCING


def test_a_lengthscale_that_moves_a_little_keeps_the_lattice():
    m = SparseGPMap(WS.bounds, C, ModelSettings())
    shape, hp = m.lattice.shape, m.hp
    for factor, changes in ((1.05, False), (0.97, True), (1.3, True), (0.6, True)):
        m.hp = Hyperparameters(hp.lengthscale * factor, hp.outputscale, hp.noise)
        laid = m._lay_lattice()
        assert laid == changes, factor
        gap = max(spacing(m))
        assert gap <= m.hyperparameters().lengthscale / INDUCING_PER_LENGTHSCALE
        m.hp = hp
        m._lay_lattice()
    assert m.lattice.shape == shape


def test_a_fit_that_asks_for_a_finer_lattice_is_repeated_on_it():
    m = SparseGPMap(WS.bounds, C, ModelSettings())
    before = m.num_inducing
    fed(m)
    assert m.num_inducing > before  # the cold-start lengthscale is longer than the field's
    assert 1 <= m.fits.count <= 3
    # Its lengthscale is (near) the optimum of the bound on the lattice it ended on.
    last = m.hp
    result = m.fits.fit(m._sparse_data(), log_bound)
    assert abs(result.hp.lengthscale / last.lengthscale - 1) < 0.05


def test_the_lattice_is_bounded_by_max_inducing_and_the_candidates():
    m = fed(SparseGPMap(WS.bounds, C, ModelSettings(), max_inducing=30))
    assert m.num_inducing <= 30
    small = Workspace((0.0, 9.0), (0.0, 14.0), 1.0)  # 150 candidates
    m = SparseGPMap(small.bounds, small.candidates(), ModelSettings(), max_inducing=1000)
    assert m.max_inducing == 150
    with pytest.raises(BackendOptionError, match="max_inducing") as err:
        SparseGPMap(WS.bounds, C, ModelSettings(), max_inducing=10_000)
    assert err.value.path == ("max_inducing",)


def test_a_fixed_count_stays_fixed():
    m = SparseGPMap(WS.bounds, C, ModelSettings(), inducing=100)
    shape = Lattice.over(WS.bounds.numpy(), 100).shape
    assert m.lattice.shape == shape
    assert fed(m).lattice.shape == shape
