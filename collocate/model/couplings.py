"""Couplings: a dependent MuJoCo joint driven by a function of an independent coordinate.

Every coupling is a MuJoCo joint equality (``polycoef``, a quartic: what MuJoCo itself simulates). Where the
quartic is not exact — OpenSim's knee and patella splines — the importer also stores the exact piecewise cubic
in a ``<custom><numeric name="collocate_coupling_DEPENDENT" data="…"/>`` element, and collocate uses that
instead (``docs/mjcf-conventions.md``). Values in the dependent joint's unit (rad or m), argument in the
independent's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

#: prefix of the ``<numeric>`` custom element that holds a coupling's exact piecewise cubic
SPLINE_PREFIX = "collocate_coupling_"
#: jumps of value, slope and curvature below this are rounding (C2 splines jump only in the third derivative)
JUMP_ROUNDING = 1e-10


def _positive_part(x):
    return ca.fmax(x, 0) if isinstance(x, (ca.SX, ca.MX, ca.DM)) else np.maximum(x, 0.0)


@dataclass(frozen=True)
class PiecewiseCubic:
    """``f(x) = Σ_j base[j]·(x − x0)^j + Σ_k Σ_j jumps[k, j]·max(x − knots[k], 0)^j`` (j = 0…3): a piecewise
    cubic in truncated-power form (``jumps[k]`` = the change of the Taylor coefficients at ``knots[k]``).

    Data layout of the MJCF ``<numeric>`` element: ``x0 base0 base1 base2 base3`` then ``knot jump0 … jump3``
    per knot.
    """

    x0: float
    base: tuple[float, float, float, float]
    knots: tuple[float, ...]
    jumps: tuple[tuple[float, float, float, float], ...]

    @classmethod
    def from_data(cls, data) -> PiecewiseCubic:
        data = np.asarray(data, float).ravel()
        if data.size < 5 or (data.size - 5) % 5:
            raise ValueError(f"expected 5 + 5·(number of knots) numbers, got {data.size}")
        rows = data[5:].reshape(-1, 5)
        if np.any(np.diff(rows[:, 0]) <= 0):
            raise ValueError("knots must increase")
        return cls(float(data[0]), tuple(data[1:5]), tuple(rows[:, 0]), tuple(tuple(r) for r in rows[:, 1:]))

    @classmethod
    def interpolate(cls, f, breaks, lo: float, hi: float) -> PiecewiseCubic:
        """The piecewise cubic equal to ``f`` (a NumPy function, cubic between ``breaks`` and beyond the outer
        ones), recovered from four samples per piece."""
        knots = np.unique(np.asarray(breaks, float))
        if knots.size == 0:
            knots = np.array([0.5 * (lo + hi)])
        span = max(hi - lo, knots[-1] - knots[0], 1.0)
        edges = np.concatenate([[knots[0] - span], knots, [knots[-1] + span]])
        pieces = []
        for a, b in zip(edges[:-1], edges[1:]):
            x = a + (b - a) * np.array([0.1, 0.4, 0.6, 0.9])
            pieces.append(np.polyfit(x - a, f(x), 3)[::-1])  # Taylor coefficients about a
        taylor = [_shift(pieces[0], knots[0] - edges[0])]  # piece left of knots[0], about knots[0]
        jumps = []
        for k, x_k in enumerate(knots):
            right = _shift(pieces[k + 1], x_k - edges[k + 1])
            left = _shift(pieces[k], x_k - edges[k])
            jump = right - left
            jump[:3][np.abs(jump[:3]) < JUMP_ROUNDING] = 0.0  # continuous value, slope (and curvature): zeros
            jumps.append(tuple(float(v) for v in jump))
        return cls(float(knots[0]), tuple(float(v) for v in taylor[0]), tuple(float(v) for v in knots),
                   tuple(jumps))

    @property
    def data(self) -> list[float]:
        """The numbers of the MJCF ``<numeric>`` element."""
        return [self.x0, *self.base, *(v for k, j in zip(self.knots, self.jumps) for v in (k, *j))]

    def derivative(self, x, order: int = 0):
        """d^order f / dx^order at ``x`` (NumPy array or CasADi expression)."""
        total = _power_series(self.base, x - self.x0, order)
        for knot, jump in zip(self.knots, self.jumps):
            total = total + _power_series(jump, _positive_part(x - knot), order, truncated=True)
        return total


def _shift(coefficients: np.ndarray, d: float) -> np.ndarray:
    """Taylor coefficients (powers 0…3) of the same cubic about a point ``d`` to the right."""
    c0, c1, c2, c3 = coefficients
    return np.array([c0 + d * (c1 + d * (c2 + d * c3)), c1 + d * (2 * c2 + 3 * d * c3), c2 + 3 * d * c3, c3])


def _power_series(c, t, order: int, truncated: bool = False):
    """d^order/dx^order of Σ_j c[j]·t^j, t = x − const, or t = max(x − const, 0) when ``truncated`` (the
    derivative of t^j of the same order j is then j!·step)."""
    out = 0
    for j in range(order, 4):
        if not isinstance(c[j], ca.SX) and c[j] == 0.0:
            continue
        factor = float(math.perm(j, order))
        if j > order:
            out = out + factor * c[j] * t ** (j - order)
        else:
            out = out + factor * c[j] * (_step(t) if truncated else 1.0)
    return out


def _step(t):
    """1 where the truncated argument is positive (t = max(x − knot, 0)), else 0."""
    return ca.if_else(t > 0, 1, 0) if isinstance(t, (ca.SX, ca.MX, ca.DM)) else (np.asarray(t) > 0).astype(float)


@dataclass(frozen=True)
class Coupling:
    """``dependent − dependent_ref = Σ_k polycoef[k]·(independent − independent_ref)^k`` (MuJoCo joint equality),
    or ``dependent = spline(independent)`` where the model carries the exact piecewise cubic."""

    dependent: str
    independent: str
    polycoef: tuple[float, float, float, float, float]
    dependent_ref: float
    independent_ref: float
    spline: PiecewiseCubic | None = None

    def value(self, x):
        """Dependent value at independent value ``x`` (any CasADi or NumPy type)."""
        if self.spline is not None:
            return self.spline.derivative(x, 0)
        dx = x - self.independent_ref
        a = self.polycoef
        return self.dependent_ref + a[0] + dx * (a[1] + dx * (a[2] + dx * (a[3] + dx * a[4])))

    def slope(self, x):
        """d(dependent)/d(independent) at ``x``."""
        if self.spline is not None:
            return self.spline.derivative(x, 1)
        dx = x - self.independent_ref
        a = self.polycoef
        return a[1] + dx * (2 * a[2] + dx * (3 * a[3] + dx * 4 * a[4]))

    def curvature(self, x):
        """d²(dependent)/d(independent)² at ``x``."""
        if self.spline is not None:
            return self.spline.derivative(x, 2)
        dx = x - self.independent_ref
        a = self.polycoef
        return 2 * a[2] + dx * (6 * a[3] + dx * 12 * a[4])
