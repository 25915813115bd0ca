"""Levenberg–Marquardt (collocate.formulations.least_squares) against SciPy's least_squares, and its two ways to
stop without a decrease: a zero-residual start (success) and a Jacobian that points the wrong way (a stall)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares

from collocate.formulations.least_squares import levenberg_marquardt


def _rosenbrock(x):
    return np.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]])


def _rosenbrock_jacobian(x):
    return np.array([[-20.0 * x[0], 10.0], [-1.0, 0.0]])


@pytest.mark.solve
def test_finds_scipys_minimum_of_a_nonlinear_problem():
    """Rosenbrock's residuals from (−1.2, 1): the minimum (1, 1) that SciPy's MINPACK finds."""
    x0 = np.array([-1.2, 1.0])
    out = levenberg_marquardt(lambda x: (_rosenbrock(x), _rosenbrock_jacobian(x)), _rosenbrock, x0)
    reference = least_squares(_rosenbrock, x0, jac=_rosenbrock_jacobian, method="lm", xtol=1e-12)
    assert out["success"], out["status"]
    np.testing.assert_allclose(out["x"], reference.x, atol=1e-6)


@pytest.mark.solve
@pytest.mark.parametrize("seed", [3, 4, 5])
def test_a_start_at_a_zero_residual_optimum_is_a_success(seed):
    """A linear system J x = b started at its solution, b off by 1e-12 (round-off size): ½|r|² ~ 3e-23 while
    |Jᵀr|∞ ~ 3e-8 is above the gradient test, and no step lowers the cost beyond round-off. Before ZERO_COST these
    seeds ended 'stalled: no decrease' here (measured), as the inverse formulation did at its own nominal motion."""
    rng = np.random.default_rng(seed)
    J = 3000.0 * rng.standard_normal((50, 5))
    solution = rng.standard_normal(5)
    b = J @ solution + 1e-12 * rng.standard_normal(50)
    residual = lambda x: J @ x - b  # noqa: E731
    assert 1e-24 < 0.5 * float(residual(solution) @ residual(solution)) < 1e-20
    out = levenberg_marquardt(lambda x: (residual(x), J), residual, solution)
    assert out["success"], out["status"]
    np.testing.assert_allclose(out["x"], solution, rtol=0, atol=1e-12)


@pytest.mark.solve
def test_a_jacobian_of_the_wrong_sign_is_a_stall():
    """r(x) = x − 1 with J = −I: every step raises the cost, which stays ½n; that is a failure."""
    residual = lambda x: x - 1.0  # noqa: E731
    out = levenberg_marquardt(lambda x: (residual(x), -np.eye(3)), residual, np.zeros(3))
    assert not out["success"] and out["status"] == "stalled: no decrease"
    assert out["cost"] == pytest.approx(1.5)
