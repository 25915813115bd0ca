"""Quadrature and collocation defects on analytic trajectories (exact for the polynomial degrees of each scheme)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from collocate.formulations.schemes import scheme


@pytest.mark.parametrize("name,degree", [("trapezoidal", 1), ("hermite-simpson", 3)])
def test_quadrature_is_exact_up_to_the_scheme_degree(name, degree):
    t = scheme(name).collocation_times(0.2, 1.0, 8)
    w = scheme(name).quadrature_weights(t)
    for k in range(degree + 1):  # ∫ t^k dt = (b^{k+1} − a^{k+1}) / (k + 1)
        assert w @ t**k == pytest.approx((1.0 ** (k + 1) - 0.2 ** (k + 1)) / (k + 1), rel=1e-12)
    assert w @ t ** (degree + 1) != pytest.approx((1.0 ** (degree + 2) - 0.2 ** (degree + 2)) / (degree + 2), rel=1e-9)


def _defect_values(name, q_of_t, u_of_t, a_of_t, n=2, na=1):
    """The scaled defects of scheme ``name`` (or a Scheme) at the motion's values at every collocation point."""
    the_scheme = scheme(name) if isinstance(name, str) else name
    t = the_scheme.collocation_times(0.0, 0.5, 5)
    X = np.vstack([q_of_t(t), u_of_t(t), a_of_t(t), np.zeros((na, t.size))])
    scale = np.concatenate([np.ones(n), 2 * np.ones(n), 3 * np.ones(n), np.ones(na)])
    Xs = ca.MX.sym("X", X.shape[0], X.shape[1])
    parts, names = the_scheme.defects(Xs, scale, n, na, t)
    values = ca.Function("d", [Xs], [ca.vertcat(*parts)])(X / scale[:, None])
    assert len(names) == values.numel()
    return np.array(values).ravel()


def test_trapezoidal_defects_vanish_for_quadratic_motion():
    q = lambda t: np.vstack([1 + 2 * t + 3 * t**2, -t**2])  # noqa: E731
    u = lambda t: np.vstack([2 + 6 * t, -2 * t])  # noqa: E731
    a = lambda t: np.vstack([6 + 0 * t, -2 + 0 * t])  # noqa: E731
    assert np.max(np.abs(_defect_values("trapezoidal", q, u, a))) < 1e-12
    q3 = lambda t: np.vstack([t**3, t**3])  # noqa: E731  a cubic is not integrated exactly
    u3 = lambda t: np.vstack([3 * t**2, 3 * t**2])  # noqa: E731
    a3 = lambda t: np.vstack([6 * t, 6 * t])  # noqa: E731
    assert np.max(np.abs(_defect_values("trapezoidal", q3, u3, a3))) > 1e-4


def test_hermite_simpson_defects_vanish_for_cubic_motion():
    """In the separated form (the midpoint rows are constraints; the condensed form builds them in)."""
    from collocate.formulations.schemes import HermiteSimpson

    separated = HermiteSimpson(condensed=False)
    q = lambda t: np.vstack([t**3 - t, 2 * t**3 + t**2])  # noqa: E731
    u = lambda t: np.vstack([3 * t**2 - 1, 6 * t**2 + 2 * t])  # noqa: E731
    a = lambda t: np.vstack([6 * t, 12 * t + 2])  # noqa: E731
    assert np.max(np.abs(_defect_values(separated, q, u, a))) < 1e-12
    assert np.max(np.abs(_defect_values("hermite-simpson", q, u, a))) < 1e-12
    q4 = lambda t: np.vstack([t**4, t**4])  # noqa: E731
    u4 = lambda t: np.vstack([4 * t**3, 4 * t**3])  # noqa: E731
    a4 = lambda t: np.vstack([12 * t**2, 12 * t**2])  # noqa: E731
    assert np.max(np.abs(_defect_values(separated, q4, u4, a4))) > 1e-5


def test_condensed_hermite_simpson_reduction_satisfies_the_separated_midpoint_rows():
    """The reduction P (scipy, written from the interpolation formulas and the u defect solved for a_m) and the
    separated form's rows (CasADi, written from the same formulas separately) agree: at any kept variables r, the
    points P·r make every midpoint row and every u defect vanish, not the q defects; and P reproduces a cubic
    motion's midpoint q, u and a exactly."""
    from collocate.formulations.schemes import HermiteSimpson

    n, na = 2, 1
    t = scheme("hermite-simpson").collocation_times(0.0, 0.5, 5)
    scale = np.concatenate([np.ones(n), 2 * np.ones(n), 3 * np.ones(n), np.ones(na)])
    keep, P = HermiteSimpson().reduction(n, na, t, scale)
    nx = 3 * n + na
    Xs = ca.MX.sym("X", nx, t.size)
    parts, names = HermiteSimpson(condensed=False).defects(Xs, scale, n, na, t)
    rows = [i for i, name in enumerate(names) if name.startswith(("midpoint", "defect_u"))]
    q_defects = [i for i, name in enumerate(names) if name.startswith("defect_q")]
    separated = ca.Function("d", [Xs], [ca.vertcat(*parts)])
    r = np.random.default_rng(4).normal(size=keep.size)
    values = np.array(separated((P @ r).reshape(t.size, nx).T)).ravel()
    assert keep.size == nx * 6  # the mesh points' variables only
    assert len(rows) == (3 * n + na) * 5 and np.max(np.abs(values[rows])) < 1e-12
    assert len(q_defects) == n * 5 and np.min(np.abs(values[q_defects])) > 1e-6  # constraints, not identities
    q = np.vstack([t**3 - t, 2 * t**3 + t**2])
    u = np.vstack([3 * t**2 - 1, 6 * t**2 + 2 * t])
    a = np.vstack([6 * t, 12 * t + 2])
    X = (np.vstack([q, u, a, np.zeros((na, t.size))]) / scale[:, None]).T.ravel()
    np.testing.assert_allclose(P @ X[keep], X, atol=1e-12)
