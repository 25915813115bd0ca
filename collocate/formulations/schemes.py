"""Collocation schemes as objects (Moco's ``CasOCTrapezoidal`` / ``CasOCHermiteSimpson`` of one transcription):
where the collocation points lie, how the cost integral is weighted, the defects that tie the points together,
and how states between points are interpolated. The transcription, the independent consistency check and the
Hermite–Simpson warm start all ask the scheme; none repeats its formulas.

Per interval of length h between mesh points k and k+1 (midpoint m for Hermite–Simpson):

* trapezoidal: (q₊ − q)/h = (u + u₊)/2, (u₊ − u)/h = (a + a₊)/2; cost by the trapezoidal rule;
* Hermite–Simpson: q_m = (q + q₊)/2 + h/8·(u − u₊), u_m = (u + u₊)/2 + h/8·(a − a₊), e_m = (e + e₊)/2,
  (q₊ − q)/h = (u + 4u_m + u₊)/6, (u₊ − u)/h = (a + 4a_m + a₊)/6; cost by Simpson's rule. All but the q
  defect are linear in one midpoint variable, so by default they are not constraints: the midpoint q, u and e are
  those expressions of the mesh variables and a_m = (6 (u₊ − u)/h − a − a₊)/4 the u defect solved for it
  (:meth:`Scheme.reduction`; "condensed"). The midpoints then have no variables of their own, only their dynamics
  rows; the q defect is the one defect left. Against the separated form the NLP has half the variables and
  rows (RCNL, 76 intervals: 14,382 → 7,238 variables, 12,869 → 5,725 constraints; denser blocks: 419,025 against
  190,332 Hessian nonzeros) with the same optimum, and Ipopt needs fewer iterations (docs/benchmarks.md, issue
  21). ``HermiteSimpson(condensed=False)`` keeps them as constraints (the separated form; midpoint boxes on q, u,
  a and e then hold too).

Times in s; q in rad/m, u = q̇, a = q̈, e excitations. Defects are divided by the u and a scales (per coordinate).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sp


def hermite_midpoint(x0, x1, d0, d1, h):
    """Value at the midpoint of a cubic Hermite segment with end values x0, x1 and slopes d0, d1 over length h
    (NumPy arrays or CasADi expressions)."""
    return 0.5 * (x0 + x1) + h / 8.0 * (d0 - d1)


def midpoint_states(times, q, u, a, e):
    """States halfway between consecutive points (times (s), q, u, a, e with one row per point): cubic Hermite
    for q (slope u) and u (slope a), linear for a and e. Returns (times, q, u, a, e) at the midpoints."""
    h = np.diff(times)[:, None]
    qm = hermite_midpoint(q[:-1], q[1:], u[:-1], u[1:], h)
    um = hermite_midpoint(u[:-1], u[1:], a[:-1], a[1:], h)
    return 0.5 * (times[:-1] + times[1:]), qm, um, 0.5 * (a[:-1] + a[1:]), 0.5 * (e[:-1] + e[1:])


class Scheme:
    """One transcription scheme. Subclasses define the collocation points, the quadrature and the defects."""

    name: str = ""
    points_per_interval: int = 1  # collocation points per mesh interval, the interval's end excluded
    #: Ipopt options that suit this scheme's KKT systems (read-only; a problem file's ``solver.ipopt`` wins)
    ipopt_options: dict = {}

    def collocation_times(self, start: float, end: float, intervals: int) -> np.ndarray:
        """Times (s) of the collocation points over [start, end] with ``intervals`` equal mesh intervals."""
        return np.linspace(start, end, self.points_per_interval * intervals + 1)

    def mesh_indices(self, points: int) -> np.ndarray:
        """Indices of the mesh points among ``points`` collocation points."""
        return np.arange(0, points, self.points_per_interval)

    def quadrature_weights(self, times: np.ndarray) -> np.ndarray:
        """Weights w with ∫ L dt ≈ Σ w_i L(t_i) over the collocation points ``times`` (s)."""
        raise NotImplementedError

    def defects(self, X, scale, n: int, na: int, times: np.ndarray) -> tuple[list, list]:
        """Scaled defects (a list of CasADi column vectors) and a name per row, from the scaled variables ``X``
        (one column [q, u, a, e]/scale per collocation point) and the per-point ``scale`` (nx,)."""
        raise NotImplementedError

    def reduction(self, n: int, na: int, times: np.ndarray, scale: np.ndarray):
        """None, or (keep, P) when some point variables are linear functions of the others: the NLP's variables
        are the scaled point variables at indices ``keep`` (of the point-major vector [q, u, a, e]/scale per
        point), and ``P`` (scipy sparse, all × kept) gives every point variable from them."""
        return None

    #: the scheme whose solution on the same mesh starts this one (None: this scheme starts from the guess)
    warm_start_scheme = None

    def warm_start(self, coarse, result, tr) -> tuple[dict, np.ndarray | None, np.ndarray | None]:
        """The warm start from ``result``, the :attr:`warm_start_scheme`'s solution of transcription ``coarse`` on
        the same mesh: (``{"q", "u", "a", "e"}`` at this scheme's points of transcription ``tr``, lam_g0, lam_x0),
        the multipliers None when they cannot be mapped."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def _unscaled(X, scale, n: int):
    s = ca.DM(scale)
    Xu = X * ca.repmat(s, 1, X.shape[1])
    return Xu[:n, :], Xu[n:2 * n, :], Xu[2 * n:3 * n, :], Xu[3 * n:, :], s[n:2 * n], s[2 * n:3 * n]


class Trapezoidal(Scheme):
    """Trapezoidal collocation: one point per mesh point, second order."""

    name = "trapezoidal"
    points_per_interval = 1
    #: MUMPS with AMD ordering: its KKT solves 15-26 % faster than with MUMPS's automatic choice on three of four
    #: shared trials, same iterations and optimum (docs/benchmarks.md, issue 21)
    ipopt_options = {"mumps_pivot_order": 0}

    def quadrature_weights(self, times):
        w = np.zeros(times.size)
        h = np.diff(times)
        w[:-1] += h / 2
        w[1:] += h / 2
        return w

    def defects(self, X, scale, n, na, times):
        Q, U, A, _, su, sa = _unscaled(X, scale, n)
        K = X.shape[1] - 1
        hq = ca.repmat(ca.DM(np.diff(times)).T, n, 1)
        dq = ((Q[:, 1:] - Q[:, :-1]) / hq - (U[:, 1:] + U[:, :-1]) / 2) / ca.repmat(su, 1, K)
        du = ((U[:, 1:] - U[:, :-1]) / hq - (A[:, 1:] + A[:, :-1]) / 2) / ca.repmat(sa, 1, K)
        names = [f"defect_{v}[{i}]@{k}" for v in ("q", "u") for k in range(K) for i in range(n)]
        return [ca.vec(dq), ca.vec(du)], names


class HermiteSimpson(Scheme):
    """Hermite–Simpson collocation: mesh points and interval midpoints, fourth order; ``condensed`` (default):
    the midpoint q, u and e are the Hermite and linear interpolants of the mesh variables and a_m the u defect
    solved for it (:meth:`reduction`), not variables; else the separated form."""

    name = "hermite-simpson"
    points_per_interval = 2

    def __init__(self, condensed: bool = True):
        self.condensed = condensed

    def __repr__(self) -> str:
        return f"HermiteSimpson(condensed={self.condensed})"

    def reduction(self, n, na, times, scale):
        if not self.condensed:
            return None
        nx, M = 3 * n + na, times.size
        K = (M - 1) // 2
        h = times[2::2] - times[:-2:2]
        s_q, s_u, s_a = scale[:n], scale[n:2 * n], scale[2 * n:3 * n]
        index = np.arange(nx * M).reshape(M, nx)  # index[point, variable]
        q, u, a, e = (slice(0, n), slice(n, 2 * n), slice(2 * n, 3 * n), slice(3 * n, nx))
        midpoint = np.zeros((M, nx), bool)
        midpoint[1::2, :] = True  # no midpoint variable is left
        keep = index[~midpoint]
        column = np.full(nx * M, -1)
        column[keep] = np.arange(keep.size)
        rows, cols, vals = [keep], [np.arange(keep.size)], [np.ones(keep.size)]

        def add(target, source, weight):  # target (scaled) += weight (per coordinate) × source (scaled)
            rows.append(target.ravel())
            cols.append(column[source].ravel())
            vals.append(np.broadcast_to(weight, target.shape).ravel())

        for k in range(K):
            i0, im, i1 = 2 * k, 2 * k + 1, 2 * k + 2
            for block, slope, s_x, s_d in ((q, u, s_q, s_u), (u, a, s_u, s_a)):  # Hermite midpoints
                target = index[im, block]
                add(target, index[i0, block], 0.5)
                add(target, index[i1, block], 0.5)
                add(target, index[i0, slope], h[k] / 8 * s_d / s_x)
                add(target, index[i1, slope], -h[k] / 8 * s_d / s_x)
            # the Simpson defect of u solved for a_m: a_m = (6 (u₊ − u)/h − a − a₊)/4
            add(index[im, a], index[i1, u], 1.5 / h[k] * s_u / s_a)
            add(index[im, a], index[i0, u], -1.5 / h[k] * s_u / s_a)
            add(index[im, a], index[i0, a], -0.25)
            add(index[im, a], index[i1, a], -0.25)
            add(index[im, e], index[i0, e], 0.5 * np.ones(na))  # linear excitation
            add(index[im, e], index[i1, e], 0.5 * np.ones(na))
        P = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(nx * M, keep.size))
        return keep, P

    def quadrature_weights(self, times):
        w = np.zeros(times.size)
        h = times[2::2] - times[:-2:2]
        w[:-2:2] += h / 6
        w[1::2] += 4 * h / 6
        w[2::2] += h / 6
        return w

    def defects(self, X, scale, n, na, times):
        Q, U, A, E, su, sa = _unscaled(X, scale, n)
        K = (X.shape[1] - 1) // 2
        k0, km, k1 = slice(0, -2, 2), slice(1, None, 2), slice(2, None, 2)
        h = ca.repmat(ca.DM(times[2::2] - times[:-2:2]).T, n, 1)
        q0, qm, q1 = Q[:, k0], Q[:, km], Q[:, k1]
        u0, um, u1 = U[:, k0], U[:, km], U[:, k1]
        a0, am, a1 = A[:, k0], A[:, km], A[:, k1]
        su_k, sa_k = ca.repmat(su, 1, K), ca.repmat(sa, 1, K)
        mid_q = (qm - hermite_midpoint(q0, q1, u0, u1, h)) / h / su_k
        mid_u = (um - hermite_midpoint(u0, u1, a0, a1, h)) / h / sa_k
        dq = ((q1 - q0) / h - (u0 + 4 * um + u1) / 6) / su_k
        du = ((u1 - u0) / h - (a0 + 4 * am + a1) / 6) / sa_k
        mid_e = E[:, km] - (E[:, k0] + E[:, k1]) / 2
        parts = [mid_q, mid_u, dq, du, mid_e]
        labels = ["midpoint_q", "midpoint_u", "defect_q", "defect_u", "midpoint_e"]
        if self.condensed:  # the midpoint rows and the u defect hold by construction (reduction)
            parts, labels = parts[2:3], labels[2:3]
        names = [f"{lab}[{i}]@{k}" for lab, p in zip(labels, parts) for k in range(K) for i in range(p.shape[0])]
        return [ca.vec(p) for p in parts], names

    @property
    def warm_start_scheme(self):
        """Trapezoidal on the same mesh: from the IK guess Hermite–Simpson took 80–160 iterations on real data,
        against 9–48 for trapezoidal."""
        return TRAPEZOIDAL

    def warm_start(self, coarse, result, tr):
        """The trapezoidal solution with q̈ re-derived from q̇, midpoints by this scheme's interpolants (cubic
        Hermite for q and q̇, linear for q̈ and e), and its multipliers (:meth:`_multipliers`)."""
        v = coarse.unpack(result.x)
        # the trapezoidal rule constrains only q̈_k + q̈_{k+1}, so its q̈ can carry a free odd–even zig-zag (OpenCap
        # walking1: ±260 rad/s²) that the Hermite midpoint q̇ would amplify (HS cost 18.6 at the start instead of
        # 8.6, then 470+ cycling iterations), while linear midpoint q̇ break the midpoint defects (diverged). So
        # q̈ is re-derived from q̇ (central differences) at mesh points and midpoints follow the scheme from it.
        v["a"] = np.gradient(v["u"], coarse.times, axis=0)
        _, qm, um, am, em = midpoint_states(coarse.times, v["q"], v["u"], v["a"], v["e"])
        return (self.interleave(v, {"q": qm, "u": um, "a": am, "e": em}), *self._multipliers(coarse, result, tr))

    def _multipliers(self, trap, result, tr):
        """(lam_g0, lam_x0) for the condensed Hermite–Simpson NLP ``tr`` from the trapezoidal solution ``result``
        on the same mesh, or (None, None) when the layouts differ. The dynamics rows' multipliers are a quadrature
        weight times a multiplier density: the trapezoidal density at the mesh points, its mean at the midpoints,
        times the Simpson weights; the q defects and the variables' bounds (the mesh points' variables, in the same
        order) keep theirs."""
        n, M = trap.n, trap.times.size
        rows = n * (2 * M - 1) + n * (M - 1)
        if tr.keep is None or tr.lbg.size != rows or tr.lbx.size != trap.lbx.size:
            return None, None
        density = result.lam_g[:n * M].reshape(M, n) / TRAPEZOIDAL.quadrature_weights(trap.times)[:, None]
        midpoint = 0.5 * (density[:-1] + density[1:])
        full = self.interleave({"d": density}, {"d": midpoint})["d"]
        dynamics = full * self.quadrature_weights(tr.times)[:, None]
        q_defects = result.lam_g[n * M:n * M + n * (M - 1)]
        return np.concatenate([dynamics.ravel(), q_defects]), result.lam_x.copy()

    @staticmethod
    def interleave(mesh_values: dict, midpoint_values: dict) -> dict:
        """Per variable, the rows of mesh points and midpoints interleaved (mesh, mid, mesh, …, mesh)."""
        out = {}
        for name, mesh in mesh_values.items():
            full = np.empty((2 * mesh.shape[0] - 1, mesh.shape[1]))
            full[0::2], full[1::2] = mesh, midpoint_values[name]
            out[name] = full
        return out


TRAPEZOIDAL, HERMITE_SIMPSON = Trapezoidal(), HermiteSimpson()
SCHEMES = {s.name: s for s in (TRAPEZOIDAL, HERMITE_SIMPSON)}


def scheme(name: str) -> Scheme:
    """The scheme called ``name`` (``"trapezoidal"`` or ``"hermite-simpson"``)."""
    try:
        return SCHEMES[name]
    except KeyError:
        raise ValueError(f"unknown transcription {name!r}; expected one of {', '.join(SCHEMES)}") from None
