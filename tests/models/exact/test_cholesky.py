"""Rank-one changes of a Cholesky factor equal a fresh factorisation."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adaptsamp.models.exact.cholesky import append, solve_factor, update_diagonal

PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def kernel(X: np.ndarray, noise: np.ndarray, lengthscale: float = 0.4) -> np.ndarray:
    sq = ((X[:, None] - X[None]) ** 2).sum(-1)
    return 1.3 * np.exp(-0.5 * sq / lengthscale**2) + np.diag(noise)


@given(
    st.integers(0, 2**16),
    st.integers(2, 40),
    st.lists(st.integers(0, 39), max_size=60),
    st.floats(1e-4, 1.0),
)
@PROPERTY
def test_appends_and_replicates_equal_a_fresh_factor(seed, n, visits, noise):
    # A sequence of samples: n new points in turn, and replicates at points
    # already seen (each one lowers that point's noise s^2 / n_i).
    rng = np.random.default_rng(seed)
    X = rng.uniform(0, 1, (n, 2))
    counts = np.zeros(n)
    L = np.zeros((0, 0))
    events = [("new", j) for j in range(n)]
    for k, v in enumerate(visits):
        events.insert(min(len(events), 2 * k + 1), ("again", v))
    seen = 0
    for kind, j in events:
        if kind == "new":
            counts[seen] = 1
            A = kernel(X[: seen + 1], noise / counts[: seen + 1])
            L, _ = append(L, A[seen, :seen], A[seen, seen])
            seen += 1
        elif seen:
            i = j % seen
            delta = noise * (1 / (counts[i] + 1) - 1 / counts[i])
            counts[i] += 1
            L = update_diagonal(L, i, delta)
        fresh = np.linalg.cholesky(kernel(X[:seen], noise / counts[:seen])) if seen else L
        np.testing.assert_allclose(L, fresh, atol=1e-8, rtol=0)


def test_a_diagonal_update_changes_rows_from_its_own_on_and_keeps_the_old_factor():
    rng = np.random.default_rng(3)
    A = kernel(rng.uniform(0, 1, (12, 2)), np.full(12, 0.05))
    L = np.linalg.cholesky(A)
    before = L.copy()
    for i, delta in [(0, -0.025), (7, 0.3), (11, -0.02)]:
        A[i, i] += delta
        new = update_diagonal(L, i, delta)
        np.testing.assert_array_equal(new[:i], L[:i])
        np.testing.assert_allclose(new, np.linalg.cholesky(A), atol=1e-12)
        np.testing.assert_array_equal(L, before)  # a new array; the old one is intact
        L = before = new.copy()


def test_solve_factor_and_refusals():
    rng = np.random.default_rng(4)
    A = kernel(rng.uniform(0, 1, (9, 2)), np.full(9, 0.1))
    L = np.linalg.cholesky(A)
    b = rng.normal(size=9)
    np.testing.assert_allclose(solve_factor(L, b), np.linalg.solve(A, b), atol=1e-10)
    with pytest.raises(np.linalg.LinAlgError):
        update_diagonal(L, 2, -A[2, 2] * 10)  # would leave a negative pivot
    with pytest.raises(np.linalg.LinAlgError):
        append(L, A[0], A[0, 0])  # a copy of point 0 without noise of its own: singular
