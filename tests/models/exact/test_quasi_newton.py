"""Box-constrained BFGS: convergence, bounds, and the GP loss's optimum."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from adaptsamp.models.exact.quasi_newton import minimize_bfgs, projected_gradient

INF = np.full(3, np.inf)


def quadratic(Q: np.ndarray, b: np.ndarray):
    def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
        return float(0.5 * x @ Q @ x - b @ x), Q @ x - b

    return fun


@pytest.fixture
def problem() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    M = rng.standard_normal((3, 3))
    return M @ M.T + 0.5 * np.eye(3), rng.standard_normal(3)


def test_unconstrained_quadratic_reaches_the_solution(problem):
    Q, b = problem
    res = minimize_bfgs(quadratic(Q, b), np.zeros(3), -INF, INF, np.eye(3), gtol=1e-10)
    assert res.converged
    np.testing.assert_allclose(res.x, np.linalg.solve(Q, b), atol=1e-8)


def test_exact_inverse_hessian_takes_one_newton_step(problem):
    Q, b = problem
    res = minimize_bfgs(quadratic(Q, b), np.ones(3), -INF, INF, np.linalg.inv(Q), gtol=1e-10)
    # One evaluation at the start, one at the Newton point, which is exact.
    assert res.converged and res.evaluations == 2
    np.testing.assert_allclose(res.x, np.linalg.solve(Q, b), atol=1e-10)


def test_active_bound_matches_scipy(problem):
    Q, b = problem
    x_free = np.linalg.solve(Q, b)
    lower = np.array([x_free[0] + 0.5, -np.inf, -np.inf])  # cuts off the free optimum
    upper = INF
    start = np.array([lower[0] + 1.0, 0.0, 0.0])
    res = minimize_bfgs(quadratic(Q, b), start, lower, upper, np.eye(3), gtol=1e-9)
    ref = minimize(
        quadratic(Q, b),
        start,
        jac=True,
        method="L-BFGS-B",
        bounds=list(zip(lower, upper, strict=True)),
        options={"gtol": 1e-12, "ftol": 1e-15},
    )
    assert res.converged
    assert res.x[0] == lower[0]
    np.testing.assert_allclose(res.x, ref.x, atol=1e-6)
    assert np.abs(projected_gradient(res.x, res.grad, lower, upper)).max() < 1e-9


def test_stops_unconverged_at_the_iteration_cap():
    # Rosenbrock from far away does not converge in 3 steps.
    def rosenbrock(x: np.ndarray) -> tuple[float, np.ndarray]:
        a, c = x[0], x[1]
        f = (1 - a) ** 2 + 100 * (c - a * a) ** 2
        g = np.array([-2 * (1 - a) - 400 * a * (c - a * a), 200 * (c - a * a)])
        return float(f), g

    res = minimize_bfgs(
        rosenbrock, np.array([-1.5, 2.0]), -INF[:2], INF[:2], np.eye(2), max_iterations=3
    )
    assert not res.converged
    assert res.fun < rosenbrock(np.array([-1.5, 2.0]))[0]  # but each step went downhill


def test_failed_region_is_backed_out_of(problem):
    # A loss that is "failed" (huge, zero gradient) beyond x0 > 1, as a non-PD
    # covariance is for the GP: the line search backs off into the valid part.
    Q, b = problem
    inner = quadratic(Q, b)

    def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
        return (1e25, np.zeros(3)) if x[0] > 1.0 else inner(x)

    res = minimize_bfgs(fun, np.array([0.9, 0.0, 0.0]), -INF, INF, 100 * np.eye(3))
    assert res.x[0] <= 1.0 and res.fun < 1e25
