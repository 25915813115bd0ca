"""OpenSim one-argument functions (as used by TransformAxis and CoordinateCouplerConstraint) and quartic fits.

Evaluation follows OpenSim 4's C++ implementations: ``SimmSpline`` and (despite its name) ``NaturalCubicSpline``
are the Forsythe–Malcolm–Moler cubic spline (end third derivatives from divided differences), both
extrapolated linearly with the end slopes; ``PiecewiseLinearFunction`` extrapolates its end
segments; ``PolynomialFunction`` coefficients run from the highest power down; ``MultiplierFunction`` is
``scale * f``. Values are in the unit of the driven quantity (rad or m) and the argument in the coordinate's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .osimxml import OsimXml

_TINY = 1e-7  # OpenSim's TINY_NUMBER


@dataclass(frozen=True)
class Function:
    """f(x) for an array x; ``linear`` is (slope, intercept) when f is exactly affine, else ``None``;
    ``breaks`` the breakpoints (argument's unit) when f is a piecewise cubic polynomial — cubic between them and
    beyond the ends (OpenSim's splines extrapolate linearly) —, ``()`` for one cubic, ``None`` otherwise."""

    kind: str
    evaluate: Callable[[np.ndarray], np.ndarray]
    linear: tuple[float, float] | None = None
    breaks: tuple[float, ...] | None = None

    def __call__(self, x):
        return self.evaluate(np.asarray(x, dtype=float))

    def then(self, outer: "Function") -> "Function":
        """``outer(self(x))``."""
        linear, breaks = None, None
        if self.linear is not None and outer.linear is not None:
            (a, b), (c, d) = self.linear, outer.linear
            linear = (c * a, c * b + d)
        if outer.linear is not None:  # an affine map of a piecewise cubic keeps its breakpoints
            breaks = self.breaks
        elif self.linear is not None and outer.breaks is not None:  # a piecewise cubic of an affine argument
            a, b = self.linear
            breaks = () if a == 0 else tuple(sorted((x - b) / a for x in outer.breaks))
        return Function(f"{outer.kind}∘{self.kind}", lambda x: outer.evaluate(self.evaluate(x)), linear, breaks)


def constant(value: float) -> Function:
    return Function("Constant", lambda x: np.full(np.shape(x), float(value)), (0.0, float(value)), ())


def affine(slope: float, intercept: float) -> Function:
    return Function("LinearFunction", lambda x: slope * x + intercept, (float(slope), float(intercept)), ())


def _cubic_piecewise(x, y, b, c, d) -> Callable[[np.ndarray], np.ndarray]:
    """Evaluate y_k + b_k dx + c_k dx² + d_k dx³ inside, linear with the end slopes outside."""

    def evaluate(q):
        k = np.clip(np.searchsorted(x, q, side="right") - 1, 0, len(x) - 2)
        dx = q - x[k]
        inside = y[k] + dx * (b[k] + dx * (c[k] + dx * d[k]))
        below = y[0] + (q - x[0]) * b[0]
        above = y[-1] + (q - x[-1]) * b[-1]
        return np.where(q < x[0], below, np.where(q > x[-1], above, inside))

    return evaluate


def simm_spline(x: np.ndarray, y: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """OpenSim ``SimmSpline::calcCoefficients`` (FMM end conditions), transcribed."""
    n = len(x)
    if n == 2:
        slope = (y[1] - y[0]) / max(_TINY, x[1] - x[0])
        return lambda q: y[0] + (q - x[0]) * slope
    b, c, d = np.zeros(n), np.zeros(n), np.zeros(n)
    nm1, nm2 = n - 1, n - 2
    d[0] = max(_TINY, x[1] - x[0])
    c[1] = (y[1] - y[0]) / d[0]
    for i in range(1, nm1):
        d[i] = max(_TINY, x[i + 1] - x[i])
        b[i] = 2.0 * (d[i - 1] + d[i])
        c[i + 1] = (y[i + 1] - y[i]) / d[i]
        c[i] = c[i + 1] - c[i]
    b[0], b[nm1] = -d[0], -d[nm2]
    c[0] = c[nm1] = 0.0
    if n > 3:
        d31, d20 = max(_TINY, x[3] - x[1]), max(_TINY, x[2] - x[0])
        d1, d2 = max(_TINY, x[nm1] - x[n - 3]), max(_TINY, x[nm2] - x[n - 4])
        d30, d3 = max(_TINY, x[3] - x[0]), max(_TINY, x[nm1] - x[n - 4])
        c[0] = (c[2] / d31 - c[1] / d20) * d[0] * d[0] / d30
        c[nm1] = -(c[nm2] / d1 - c[n - 3] / d2) * d[nm2] * d[nm2] / d3
    for i in range(1, n):
        t = d[i - 1] / b[i - 1]
        b[i] -= t * d[i - 1]
        c[i] -= t * c[i - 1]
    c[nm1] /= b[nm1]
    for i in range(nm2, -1, -1):
        c[i] = (c[i] - d[i] * c[i + 1]) / b[i]
    b[nm1] = (y[nm1] - y[nm2]) / d[nm2] + d[nm2] * (c[nm2] + 2.0 * c[nm1])
    for i in range(nm1):
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i])
        d[i] = (c[i + 1] - c[i]) / d[i]
        c[i] *= 3.0
    c[nm1] *= 3.0
    d[nm1] = d[nm2]
    return _cubic_piecewise(x, y, b, c, d)


def natural_cubic_spline(x: np.ndarray, y: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """OpenSim's ``NaturalCubicSpline``: despite its name, ``NaturalCubicSpline::calcCoefficients`` is the same
    Forsythe–Malcolm–Moler algorithm as ``SimmSpline`` (end third derivatives from divided differences, not zero
    end curvature), so it is evaluated the same way."""
    return simm_spline(x, y)


def piecewise_linear(x: np.ndarray, y: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    slopes = np.diff(y) / np.maximum(np.diff(x), _TINY)
    b = np.append(slopes, slopes[-1])
    zeros = np.zeros(len(x))
    return _cubic_piecewise(x, y, b, zeros, zeros)


def parse_function(doc: OsimXml, el) -> Function:
    """The OpenSim function element ``el`` (``<SimmSpline>``, ``<LinearFunction>``, …) as a :class:`Function`.

    Anything else (GCVSpline, Sine, multi-argument functions, …) is a ModelError naming the element and line.
    """
    tag = el.tag
    if tag == "Constant":
        return constant(doc.floats(el, "value", 1)[0])
    if tag == "LinearFunction":
        slope, intercept = doc.floats(el, "coefficients", 2)
        return affine(slope, intercept)
    if tag == "PolynomialFunction":
        coefficients = doc.floats(el, "coefficients")  # highest power first
        if coefficients.size == 0:
            raise doc.error(el, "PolynomialFunction without coefficients")
        linear = None
        nonzero = np.flatnonzero(coefficients)
        degree = coefficients.size - 1 - (nonzero[0] if nonzero.size else coefficients.size - 1)
        if degree <= 1:
            linear = (float(coefficients[-2]) if coefficients.size > 1 else 0.0, float(coefficients[-1]))
        return Function(tag, lambda q, c=coefficients: np.polyval(c, q), linear, () if degree <= 3 else None)
    if tag in ("SimmSpline", "NaturalCubicSpline", "PiecewiseLinearFunction"):
        x, y = doc.floats(el, "x"), doc.floats(el, "y")
        if x.size != y.size or x.size < 2 or np.any(np.diff(x) <= 0):
            raise doc.error(el, f"{tag} needs at least 2 points with increasing x and as many y as x")
        if x.size == 2:  # every spline type is the straight line through two points
            slope = (y[1] - y[0]) / (x[1] - x[0])
            return affine(slope, y[0] - slope * x[0])
        builder = {"SimmSpline": simm_spline, "NaturalCubicSpline": natural_cubic_spline,
                   "PiecewiseLinearFunction": piecewise_linear}[tag]
        return Function(tag, builder(x, y), None, tuple(float(v) for v in x))
    if tag == "MultiplierFunction":
        inner = _only_child(doc, el, "function")
        scale = doc.floats(el, "scale", 1, default="1")[0]
        return parse_function(doc, inner).then(affine(scale, 0.0))
    raise doc.error(el, f"unsupported OpenSim function type {tag} (supported: Constant, LinearFunction, SimmSpline, "
                        "NaturalCubicSpline, PiecewiseLinearFunction, PolynomialFunction, MultiplierFunction)")


def _only_child(doc: OsimXml, el, container: str):
    holder = el.find(container)
    children = list(holder) if holder is not None else []
    if len(children) != 1:
        raise doc.error(el, f"<{container}> must hold exactly one function")
    return children[0]


def function_child(doc: OsimXml, el, names=("function",)):
    """The function element of ``el``: a child named ``function`` (OpenSim 4 ``name='function'``)."""
    for child in el:
        if child.get("name") in names or child.tag in ("Constant", "LinearFunction", "SimmSpline",
                                                       "NaturalCubicSpline", "PiecewiseLinearFunction",
                                                       "PolynomialFunction", "MultiplierFunction"):
            return child
    candidates = [c for c in el if c.tag not in ("coordinates", "axis")]
    if len(candidates) > 1:
        raise doc.error(el, "more than one function")
    return candidates[0] if candidates else None


@dataclass(frozen=True)
class QuarticFit:
    """y(x) - y(0) ≈ a0 + a1 x + … + a4 x⁴ over [lo, hi] (x the independent coordinate, ref 0).

    ``max_error`` is the largest |error| on a dense grid over the range, in y's unit (rad or m).
    """

    coefficients: np.ndarray
    max_error: float
    lo: float
    hi: float

    def __call__(self, x):
        return np.polyval(self.coefficients[::-1], np.asarray(x, dtype=float))


def fit_quartic(f: Callable[[np.ndarray], np.ndarray], lo: float, hi: float, y0: float) -> QuarticFit:
    """Near-minimax quartic for ``f(x) - y0`` on [lo, hi]: least squares at Chebyshev nodes, then a few
    Lawson reweightings."""
    k = np.arange(400)
    nodes = 0.5 * (lo + hi) + 0.5 * (hi - lo) * np.cos(np.pi * (k + 0.5) / k.size)
    target = f(nodes) - y0
    basis = np.vander(nodes, 5, increasing=True)
    weights = np.ones_like(nodes)
    best = None
    for _ in range(30):
        sw = np.sqrt(weights)
        coefficients = np.linalg.lstsq(basis * sw[:, None], target * sw, rcond=None)[0]
        residual = np.abs(basis @ coefficients - target)
        if best is None or residual.max() < best[1]:
            best = (coefficients, residual.max())
        weights = weights * (residual + 1e-300)
        weights /= weights.sum()
    coefficients = best[0]
    grid = np.linspace(lo, hi, 4001)
    max_error = float(np.max(np.abs(np.polyval(coefficients[::-1], grid) - (f(grid) - y0))))
    return QuarticFit(coefficients, max_error, lo, hi)
