"""The inducing lattice's Kronecker algebra against the dense products it avoids forming."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptsamp.models.sparse.lattice import AxisIndex, Lattice

D = torch.float64
BOUNDS = np.array([[0.0, 0.0], [1.0, 0.7]])


def dense_case(count: int, seed: int, ls: float = 0.3, sf: float = 1.7):
    """A lattice, its factors and points (on a grid, scattered, replicated), and the dense
    projections ``L_m^{-1} k_m(p)`` from the jittered Kronecker ``K_mm``."""
    lattice = Lattice.over(BOUNDS, count)
    factors = lattice.factors(ls)
    g = torch.Generator().manual_seed(seed)
    grid = torch.cartesian_prod(
        torch.linspace(0, 1, 6, dtype=D), torch.linspace(0, 0.7, 5, dtype=D)
    )
    scattered = torch.rand(15, 2, dtype=D, generator=g)
    points = torch.cat([grid, scattered, scattered[:4]])
    Z = lattice.points()
    K_mp = sf**2 * torch.exp(-0.5 * torch.cdist(Z, points) ** 2 / ls**2)
    L_m = sf * torch.kron(factors[1], factors[0])
    dense = torch.linalg.solve_triangular(L_m, K_mp, upper=False)
    projections = lattice.project(factors, ls, sf, AxisIndex.of(points))
    return lattice, factors, points, dense, projections


def test_the_factors_are_those_of_the_jittered_kronecker_covariance():
    lattice = Lattice.over(BOUNDS, 30)
    assert lattice.shape == (4, 7) and lattice.size == 28
    Lx, Ly = lattice.factors(0.3, jitter=1e-6)
    Rx = torch.exp(-0.5 * (lattice.xs[:, None] - lattice.xs[None]) ** 2 / 0.09)
    Ry = torch.exp(-0.5 * (lattice.ys[:, None] - lattice.ys[None]) ** 2 / 0.09)
    expected = torch.kron(Ry + 1e-6 * torch.eye(4, dtype=D), Rx + 1e-6 * torch.eye(7, dtype=D))
    L = torch.kron(Ly, Lx)
    torch.testing.assert_close(L @ L.T, expected, atol=1e-14, rtol=0)
    # The lattice's points, y outer: point iy * nx + ix is (xs[ix], ys[iy]).
    Z = lattice.points()
    assert torch.equal(Z[8], torch.stack([lattice.xs[1], lattice.ys[1]]))
    assert Z[:, 0].min() == 0 and Z[:, 0].max() == 1 and Z[:, 1].max() == 0.7


@settings(max_examples=20, deadline=None)
@given(count=st.integers(1, 40), seed=st.integers(0, 2**16))
def test_every_product_equals_the_dense_one(count, seed):
    lattice, _, points, A, P = dense_case(count, seed)
    M, k = A.shape
    torch.testing.assert_close(P.dense(), A, atol=1e-10, rtol=1e-10)
    torch.testing.assert_close(P.sqnorms(), (A * A).sum(0), atol=1e-10, rtol=1e-10)
    g = torch.Generator().manual_seed(seed)
    v = torch.randn(M, dtype=D, generator=g)
    w = torch.rand(k, dtype=D, generator=g)
    C = torch.randn(M, M, dtype=D, generator=g)
    C = C @ C.T
    torch.testing.assert_close(P.contract(v), A.T @ v, atol=1e-10, rtol=1e-10)
    torch.testing.assert_close(P.weighted_sum(w), A @ w, atol=1e-10, rtol=1e-10)
    torch.testing.assert_close(P.gram(w), (A * w) @ A.T, atol=1e-10, rtol=1e-10)
    torch.testing.assert_close(P.quadratic(C), (A * (C @ A)).sum(0), atol=1e-9, rtol=1e-10)


def test_the_quadratic_form_in_blocks_equals_it_in_one(monkeypatch):
    _, _, _, A, P = dense_case(20, 3)
    C = torch.eye(A.shape[0], dtype=D) + 0.1
    whole = P.quadratic(C)
    monkeypatch.setattr("adaptsamp.models.sparse.lattice.QUADRATIC_BLOCK", 7)
    torch.testing.assert_close(P.quadratic(C), whole, atol=1e-13, rtol=0)


def test_each_point_on_its_own_is_differentiable_and_the_same():
    lattice, factors, points, A, _ = dense_case(16, 1)
    X = points.clone().requires_grad_(True)
    own = lattice.project(factors, 0.3, 1.7, AxisIndex.each(X)).dense()
    torch.testing.assert_close(own.detach(), A, atol=1e-10, rtol=1e-10)
    own.sum().backward()
    assert X.grad is not None and X.grad.abs().sum() > 0


def test_an_axis_too_ill_conditioned_is_an_error():
    with pytest.raises(np.linalg.LinAlgError):
        Lattice.over(BOUNDS, 100).factors(50.0, jitter=-1e-3)


def test_a_spaced_lattice_has_its_points_at_most_the_spacing_apart():
    bounds = np.array([[0.0, 0.0], [100.0, 40.0]])
    lattice = Lattice.spaced(bounds, 3.4, 10_000)
    assert lattice.shape == (13, 31)  # ceil(40 / 3.4) + 1 rows, ceil(100 / 3.4) + 1 columns
    for axis, side in ((lattice.xs, 100.0), (lattice.ys, 40.0)):
        assert float(axis[0]) == 0.0 and float(axis[-1]) == side
        assert float(torch.diff(axis).max()) <= 3.4
    # An exact multiple needs no extra point; too many points fall back to the most allowed.
    assert Lattice.spaced(np.array([[0.0, 0.0], [10.0, 10.0]]), 2.5, 100).shape == (5, 5)
    capped = Lattice.spaced(bounds, 0.5, 400)
    assert capped.shape == Lattice.over(bounds, 400).shape and capped.size <= 400
    assert Lattice.spaced(bounds, 1e3, 400).shape == (2, 2)  # the corners at least
