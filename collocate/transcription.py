"""Direct-collocation transcription of a tracking optimal-control problem with implicit multibody dynamics
(Moco-style trapezoidal and Hermite–Simpson), into a CasADi NLP that can be printed, sized and timed.

States q (rad/m) and u = q̇, accelerations a = q̈ (algebraic variables at every collocation point, as Moco's
implicit mode), excitations e ∈ [−1, 1]. At every collocation point the inverse-dynamics residual with the
foot–ground contact forces equals the actuator torques, τ_ID(q, u, a) = B·diag(F_opt)·e, with unactuated rows
(the six pelvis coordinates) equal to zero: no residual actuators.

Defects, per interval of length h between mesh points k and k+1 (midpoint m for Hermite–Simpson):
* trapezoidal: (q₊ − q)/h = (u + u₊)/2, (u₊ − u)/h = (a + a₊)/2; cost by the trapezoidal rule;
* Hermite–Simpson (separated form): q_m = (q + q₊)/2 + h/8·(u − u₊), u_m = (u + u₊)/2 + h/8·(a − a₊),
  (q₊ − q)/h = (u + 4u_m + u₊)/6, (u₊ − u)/h = (a + 4a_m + a₊)/6, e_m = (e + e₊)/2; cost by Simpson's rule.

Scaling: variables are divided by per-coordinate scales (q: 1 rad or 1 m; u, a: from the reference motion);
defects are divided by the u/a scales, dynamics rows by body weight (slides), the optimal force (actuated rows)
or 100 N·m (unactuated rotations), so the NLP does not depend on units.
"""

from __future__ import annotations

import functools
import inspect
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .model import Model

GRAVITY = 9.80665  # m/s²
UNACTUATED_MOMENT_SCALE = 100.0  # N·m, scale of unactuated rotational residual rows


@dataclass
class TrackingOCP:
    """A tracking optimal-control problem as arrays and callables (built from a Problem and a Trial).

    ``reference(times) -> (q, u, a)`` each (len(times), n) in rad/m (per s, per s²), the data to track and the
    initial guess; ``weight_q``/``weight_u`` (n,) tracking weights per coordinate; ``effort_weight`` (na,) per
    actuator; ``q_bounds(times) -> (lower, upper)`` each (len(times), n); ``guess_excitation(times)`` (len, na).
    """

    model: Model
    start: float  # s
    end: float  # s
    intervals: int
    scheme: str
    reference: object
    weight_q: np.ndarray
    weight_u: np.ndarray
    effort_weight: np.ndarray
    q_bounds: object
    guess_excitation: object
    mass_kg: float
    grf_weight: float = 0.0  # weight of Σ_feet |F_model − F_measured|² / (body weight)²; 0 = off
    measured_grf: object = None  # measured_grf(times) -> (len, 3, nfeet) N, ground frame, feet as model.feet
    floor_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  # m/s, ground frame (treadmill belt)
    e_bounds: object = None  # e_bounds(times) -> (lower, upper) each (len, na), within [−1, 1]; None: [−1, 1]


def collocation_times(start: float, end: float, intervals: int, scheme: str) -> np.ndarray:
    """Times (s) of the collocation points: mesh points, with interval midpoints interleaved for Hermite–Simpson."""
    if scheme == "hermite-simpson":
        return np.linspace(start, end, 2 * intervals + 1)
    if scheme == "trapezoidal":
        return np.linspace(start, end, intervals + 1)
    raise ValueError(f"unknown transcription {scheme!r}")


def quadrature_weights(times: np.ndarray, scheme: str) -> np.ndarray:
    """Weights w with ∫ L dt ≈ Σ w_i L(t_i) for the scheme's points (trapezoidal or Simpson per interval)."""
    w = np.zeros(times.size)
    if scheme == "trapezoidal":
        h = np.diff(times)
        w[:-1] += h / 2
        w[1:] += h / 2
        return w
    h = times[2::2] - times[:-2:2]
    w[:-2:2] += h / 6
    w[1::2] += 4 * h / 6
    w[2::2] += h / 6
    return w


@dataclass
class Transcription:
    """The NLP of a :class:`TrackingOCP`: variables X (per-point blocks [q, u, a, e], scaled), bounds, guess."""

    ocp: TrackingOCP
    times: np.ndarray
    nlp: dict
    lbx: np.ndarray
    ubx: np.ndarray
    x0: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    scale: np.ndarray  # (nx,) per-point variable scales
    constraint_names: list = field(default_factory=list)
    cost_terms: ca.Function | None = None
    build_seconds: float = 0.0
    derivatives: dict = field(default_factory=dict)  # nlpsol's grad_f, jac_g, hess_lag (exact, assembled)
    warm_start_seconds: float = 0.0  # time spent computing x0 by another solve (Hermite–Simpson from trapezoidal)

    @property
    def n(self) -> int:
        return self.ocp.model.n

    @property
    def na(self) -> int:
        return len(self.ocp.model.actuators)

    def unpack(self, x) -> dict[str, np.ndarray]:
        """Unscaled q, u, a (points × n) and e (points × na) from a scaled decision vector."""
        X = np.asarray(x, dtype=float).reshape(-1, self.scale.size).T * self.scale[:, None]
        n = self.n
        return {"q": X[:n].T, "u": X[n:2 * n].T, "a": X[2 * n:3 * n].T, "e": X[3 * n:].T}

    def sizes(self) -> dict:
        """Numbers of variables, constraints and nonzeros of the constraint Jacobian and Lagrangian Hessian."""
        x, g = self.nlp["x"], self.nlp["g"]
        sizes = {"variables": int(x.numel()), "constraints": int(g.numel()),
                 "points": int(self.times.size), "intervals": self.ocp.intervals, "scheme": self.ocp.scheme}
        if self.derivatives:
            sizes["jacobian_nonzeros"] = int(self.derivatives["jac_g"].sparsity_out(1).nnz())
            sizes["hessian_nonzeros"] = int(self.derivatives["hess_lag"].sparsity_out(0).nnz())
        return sizes

    def describe(self) -> str:
        s = self.sizes()
        return (f"{s['scheme']} transcription: {s['intervals']} intervals, {s['points']} collocation points, "
                f"{s['variables']:,} variables, {s['constraints']:,} equality constraints, "
                f"{s.get('jacobian_nonzeros', 0):,} Jacobian and {s.get('hessian_nonzeros', 0):,} Hessian nonzeros")


def _row_scales(model: Model, mass_kg: float) -> np.ndarray:
    force = {a.coordinate: a.optimal_force for a in model.actuators}
    scales = []
    for c in model.coordinates:
        if c.kind == "slide":
            scales.append(force.get(c.name, mass_kg * GRAVITY))
        else:
            scales.append(force.get(c.name, UNACTUATED_MOMENT_SCALE))
    return np.asarray(scales)


def _actuation_matrix(model: Model) -> np.ndarray:
    B = np.zeros((model.n, len(model.actuators)))
    for j, a in enumerate(model.actuators):
        B[model.coordinate_index(a.coordinate), j] = a.optimal_force
    return B


def _variable_scales(model: Model, q_ref, u_ref, a_ref, na) -> np.ndarray:
    s_q = np.ones(model.n)
    s_u = np.maximum(np.max(np.abs(u_ref), axis=0), 1.0)
    s_a = np.maximum(np.max(np.abs(a_ref), axis=0), 10.0)
    return np.concatenate([s_q, s_u, s_a, np.ones(na)])


def kernel_parameters(ocp: TrackingOCP, scale: np.ndarray) -> np.ndarray:
    """The problem-specific numbers the per-point kernel takes as its ``par`` input (so that the kernel itself
    depends on the model only, and a compiled kernel serves every problem on that model): variable scales (nx),
    dynamics row scales (n), tracking weights of q and q̇ (n each), effort weights (na), the GRF-tracking weight,
    the floor velocity (3, m/s, ground frame), the body weight (N) and the contact sphere centres (3 x nsphere,
    m, body frames, column by column: a calibrated model shares its kernels with the uncalibrated one)."""
    model = ocp.model
    return np.concatenate([scale, _row_scales(model, ocp.mass_kg), ocp.weight_q, ocp.weight_u, ocp.effort_weight,
                           [ocp.grf_weight], ocp.floor_velocity, [ocp.mass_kg * GRAVITY],
                           model.sphere_positions.ravel(order="F")])


def point_kernel(model: Model) -> ca.Function:
    """Per collocation point: scaled dynamics rows (n) and the cost integrand terms (tracking, effort).

    Inputs: the scaled point block x̃ = [q, u, a, e]/scale, the reference (q_exp, u_exp, measured foot forces)
    and the parameters of :func:`kernel_parameters`.
    """
    n, na, nf, ns = model.n, len(model.actuators), len(model.feet), len(model.contact_spheres)
    nx = 3 * n + na
    xs, ref = ca.SX.sym("x", nx), ca.SX.sym("ref", 2 * n + 3 * nf)
    par = ca.SX.sym("par", nx + 3 * n + na + 5 + 3 * ns)
    scale, row_scale, w_q, w_u, w_e, w_grf, v_floor, body_weight, spheres = ca.vertsplit(
        par, np.cumsum([0, nx, n, n, n, na, 1, 3, 1, 3 * ns]).tolist())
    x = xs * scale
    q, u, a, e = x[:n], x[n:2 * n], x[2 * n:3 * n], x[3 * n:]
    tau, feet = model.residual_and_foot_forces_function(q, u, a, v_floor, ca.reshape(spheres, 3, ns))
    rows = (tau - ca.mtimes(ca.DM(_actuation_matrix(model)), e)) / row_scale
    tracking = ca.dot(w_q, (q - ref[:n]) ** 2) + ca.dot(w_u, (u - ref[n:2 * n]) ** 2)
    if nf:
        tracking = tracking + w_grf * ca.sumsqr((ca.vec(feet) - ref[2 * n:]) / body_weight)
    effort = ca.dot(w_e, e**2)
    return ca.Function("point", [xs, ref, par], [rows, tracking, effort], ["x", "ref", "par"],
                       ["dynamics", "tracking", "effort"])


def derivative_kernels(kernel: ca.Function) -> dict:
    """Per-point SX functions for the exact derivatives: dynamics and its Jacobian, cost integrand and its
    gradient, and the upper triangle of the Hessian of σ·(integrand) + λᵀ·(dynamics)."""
    xs, ref, par = (ca.SX.sym(name, kernel.size1_in(i)) for i, name in enumerate(("x", "ref", "par")))
    lam, sigma = ca.SX.sym("lam", kernel.size1_out(0)), ca.SX.sym("sigma")
    dyn, tracking, effort = kernel(xs, ref, par)
    integrand = tracking + effort
    return {
        "jacobian": ca.Function("point_jacobian", [xs, ref, par], [dyn, ca.jacobian(dyn, xs)]),
        "gradient": ca.Function("point_gradient", [xs, ref, par], [integrand, ca.gradient(integrand, xs)]),
        "hessian": ca.Function("point_hessian", [xs, ref, par, lam, sigma],
                               [ca.triu(ca.hessian(sigma * integrand + ca.dot(lam, dyn), xs)[0])]),
    }


@functools.lru_cache(maxsize=8)
def model_kernels(model: Model, compile_kernels: bool = False) -> tuple[ca.Function, dict]:
    """The point kernel and its derivative kernels (compiled when asked), built once per model and process: they
    depend on the model only, so a second problem or scheme on the same model (Hermite–Simpson's trapezoidal warm
    start, a study) reuses them."""
    kernel = point_kernel(model)
    if not compile_kernels:
        return kernel, derivative_kernels(kernel)
    from .kernels import compiled_lazily

    # the derivative kernels follow from the point kernel and derivative_kernels' code: key on those, and build
    # the (large) derivative SX functions only when the cache misses
    source = kernel.serialize() + inspect.getsource(derivative_kernels)
    derived = functools.lru_cache(maxsize=None)(lambda: derivative_kernels(kernel))
    return kernel, {name: compiled_lazily(f"point_{name}", source + name, lambda name=name: derived()[name])
                    for name in ("jacobian", "gradient", "hessian")}


def _map(fn: ca.Function, points: int, parallel: str, threads: int) -> ca.Function:
    return fn.map(points, "thread", threads) if parallel == "thread" and threads > 1 else fn.map(points)


def _block_diagonal(stacked, width: int):
    """Block-diagonal MX matrix from blocks stood side by side (each ``width`` columns)."""
    return ca.diagcat(*ca.horzsplit(stacked, width))


def transcribe(ocp: TrackingOCP, parallel: str = "serial", threads: int = 1,
               compile_kernels: bool = False) -> Transcription:
    """Build the NLP with hand-assembled exact derivatives: the constraint Jacobian is block-diagonal in the
    per-point dynamics plus the constant defect rows; the Lagrangian Hessian is block-diagonal per point.
    ``parallel``: how per-point kernels are mapped over the points ('serial', or 'thread' with ``threads``);
    ``compile_kernels``: evaluate the per-point derivative kernels as compiled C (:mod:`collocate.kernels`)."""
    t_start = time.perf_counter()
    model, scheme = ocp.model, ocp.scheme
    n, na = model.n, len(model.actuators)
    nx = 3 * n + na
    times = collocation_times(ocp.start, ocp.end, ocp.intervals, scheme)
    M = times.size
    q_ref, u_ref, a_ref = ocp.reference(times)
    scale = _variable_scales(model, q_ref, u_ref, a_ref, na)
    kernel, kernels = model_kernels(model, compile_kernels)
    PAR = ca.DM(kernel_parameters(ocp, scale))
    grf_ref = (ocp.measured_grf(times).reshape(M, -1, order="F") if ocp.grf_weight
               else np.zeros((M, 3 * len(model.feet))))
    REF = ca.DM(np.hstack([q_ref, u_ref, grf_ref]).T)
    x = ca.MX.sym("x", nx * M)
    X = ca.reshape(x, nx, M)
    weights = quadrature_weights(times, scheme)
    dyn, tracking, effort = _map(kernel, M, parallel, threads)(X, REF, PAR)
    cost_tracking = ca.mtimes(tracking, ca.DM(weights))
    cost_effort = ca.mtimes(effort, ca.DM(weights))
    defects, defect_names = _defects(X, scale, n, na, times, scheme)
    defects = ca.vertcat(*defects)
    g = ca.vertcat(ca.vec(dyn), defects)
    names = [f"dynamics[{model.coordinate_names[i]}]@{k}" for k in range(M) for i in range(n)] + defect_names
    nlp = {"x": x, "f": cost_tracking + cost_effort, "g": g}
    derivatives = _derivative_functions(x, X, REF, PAR, defects, kernels, weights, n, nx, M, parallel, threads)
    lbx, ubx = _bounds(ocp, times, q_ref, u_ref, a_ref, scale)
    x0 = _guess(ocp, times, q_ref, u_ref, a_ref, scale)
    terms = ca.Function("cost_terms", [x], [cost_tracking, cost_effort], ["x"], ["tracking", "effort"])
    zeros = np.zeros(g.numel())
    return Transcription(ocp, times, nlp, lbx, ubx, x0, zeros, zeros.copy(), scale, names, terms,
                         time.perf_counter() - t_start, derivatives)


def _derivative_functions(x, X, REF, PAR, defects, kernels, weights, n, nx, M, parallel, threads) -> dict:
    """CasADi functions in nlpsol's interface: grad_f (f, ∇f), jac_g (g, ∂g/∂x), hess_lag (triu ∇²L)."""
    p = ca.MX.sym("p", 0)
    dyn, J = _map(kernels["jacobian"], M, parallel, threads)(X, REF, PAR)
    D = ca.Function("defect_jacobian", [x], [ca.jacobian(defects, x)])(np.zeros(x.numel()))  # constant: linear
    jac_g = ca.Function("nlp_jac_g", [x, p], [ca.vertcat(ca.vec(dyn), defects),
                                               ca.vertcat(_block_diagonal(J, nx), ca.sparsify(D))],
                        ["x", "p"], ["g", "jac_g_x"])
    L, G = _map(kernels["gradient"], M, parallel, threads)(X, REF, PAR)
    w = ca.DM(weights)
    grad_f = ca.Function("nlp_grad_f", [x, p], [ca.mtimes(L, w), ca.vec(G * ca.repmat(w.T, nx, 1))],
                         ["x", "p"], ["f", "grad_f_x"])
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n * M + defects.numel())
    H = _map(kernels["hessian"], M, parallel, threads)(X, REF, PAR, ca.reshape(lam_g[:n * M], n, M), lam_f * w.T)
    hess = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [_block_diagonal(H, nx)],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return {"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess}


def _defects(X, scale, n, na, times, scheme):
    """Scaled collocation defects (list of MX) and their names."""
    s = ca.DM(scale)
    Xu = X * ca.repmat(s, 1, X.shape[1])  # unscaled
    Q, U, A, E = Xu[:n, :], Xu[n:2 * n, :], Xu[2 * n:3 * n, :], Xu[3 * n:, :]
    su, sa = ca.repmat(s[n:2 * n], 1, 1), ca.repmat(s[2 * n:3 * n], 1, 1)
    if scheme == "trapezoidal":
        h = ca.DM(np.diff(times)).T
        K = X.shape[1] - 1
        hq = ca.repmat(h, n, 1)
        dq = ((Q[:, 1:] - Q[:, :-1]) / hq - (U[:, 1:] + U[:, :-1]) / 2) / ca.repmat(su, 1, K)
        du = ((U[:, 1:] - U[:, :-1]) / hq - (A[:, 1:] + A[:, :-1]) / 2) / ca.repmat(sa, 1, K)
        names = [f"defect_{v}[{i}]@{k}" for v in ("q", "u") for k in range(K) for i in range(n)]
        return [ca.vec(dq), ca.vec(du)], names
    K = (X.shape[1] - 1) // 2
    k0, km, k1 = slice(0, -2, 2), slice(1, None, 2), slice(2, None, 2)
    h = ca.repmat(ca.DM(times[2::2] - times[:-2:2]).T, n, 1)
    q0, qm, q1 = Q[:, k0], Q[:, km], Q[:, k1]
    u0, um, u1 = U[:, k0], U[:, km], U[:, k1]
    a0, am, a1 = A[:, k0], A[:, km], A[:, k1]
    su_k, sa_k = ca.repmat(su, 1, K), ca.repmat(sa, 1, K)
    mid_q = (qm - (q0 + q1) / 2 - h / 8 * (u0 - u1)) / h / su_k
    mid_u = (um - (u0 + u1) / 2 - h / 8 * (a0 - a1)) / h / sa_k
    dq = ((q1 - q0) / h - (u0 + 4 * um + u1) / 6) / su_k
    du = ((u1 - u0) / h - (a0 + 4 * am + a1) / 6) / sa_k
    mid_e = E[:, km] - (E[:, k0] + E[:, k1]) / 2
    parts = [mid_q, mid_u, dq, du, mid_e]
    labels = ["midpoint_q", "midpoint_u", "defect_q", "defect_u", "midpoint_e"]
    names = [f"{lab}[{i}]@{k}" for lab, p in zip(labels, parts) for k in range(K) for i in range(p.shape[0])]
    return [ca.vec(p) for p in parts], names


def _bounds(ocp, times, q_ref, u_ref, a_ref, scale):
    n = ocp.model.n
    q_lo, q_hi = ocp.q_bounds(times)
    s_u, s_a = scale[n:2 * n], scale[2 * n:3 * n]
    u_lo, u_hi = u_ref.min(axis=0) - 3 * s_u, u_ref.max(axis=0) + 3 * s_u
    a_lo, a_hi = a_ref.min(axis=0) - 3 * s_a, a_ref.max(axis=0) + 3 * s_a
    M = times.size
    e_lo, e_hi = _excitation_bounds(ocp, times)
    lo = np.hstack([q_lo, np.tile(u_lo, (M, 1)), np.tile(a_lo, (M, 1)), e_lo])
    hi = np.hstack([q_hi, np.tile(u_hi, (M, 1)), np.tile(a_hi, (M, 1)), e_hi])
    return (lo / scale).ravel(), (hi / scale).ravel()


def _excitation_bounds(ocp, times):
    """(lower, upper) excitations (len(times), na): [−1, 1], narrowed by ``ocp.e_bounds``."""
    shape = (times.size, len(ocp.model.actuators))
    if ocp.e_bounds is None:
        return -np.ones(shape), np.ones(shape)
    lo, hi = ocp.e_bounds(times)
    return np.clip(lo, -1, 1), np.clip(hi, -1, 1)


def _guess(ocp, times, q_ref, u_ref, a_ref, scale):
    e = np.clip(ocp.guess_excitation(times), *_excitation_bounds(ocp, times))
    return (np.hstack([q_ref, u_ref, a_ref, e]) / scale).ravel()
