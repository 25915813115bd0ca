"""Direct-collocation transcription of a tracking optimal-control problem with implicit multibody dynamics
(Moco-style trapezoidal and Hermite–Simpson), into a CasADi NLP that can be printed, sized and timed.

States q (rad/m) and u = q̇, accelerations a = q̈ (algebraic variables at every collocation point, as Moco's
implicit mode), excitations e ∈ [−1, 1]. At every collocation point the inverse-dynamics residual with the
foot–ground contact forces equals the actuator torques, τ_ID(q, u, a) = B·diag(F_opt)·e, with unactuated rows
(the six pelvis coordinates) equal to zero: no residual actuators (or to known loads, ``prescribed_loads``).

The scheme (:mod:`collocate.formulations.schemes`) places the points, weights the cost and defines the defects; the
goals (:mod:`collocate.problem.goals`) give the cost integrand; the path bounds (:mod:`collocate.problem.bounds`)
narrow the boxes.

Scaling: variables are divided by per-coordinate scales (q: 1 rad or 1 m; u, a: from the reference motion);
defects are divided by the u/a scales, dynamics rows by body weight (slides), the optimal force (actuated rows)
or 100 N·m (unactuated rotations), so the NLP does not depend on units.
"""

from __future__ import annotations

import functools
import inspect
import json
import os
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..conventions import GRAVITY
from ..model.family import family_constants, symbolic_twin
from ..model.kernels import (build_in_background, cache_folder, compiled_lazily, compiler_available, kernel_key,
                             kernel_mode, library_path)
from ..model.model import Model
from ..problem.bounds import BoundContext, PathBound
from ..problem.goals import Goal, GoalContext, Point, integrand_sizes, split
from .schemes import Scheme

UNACTUATED_MOMENT_SCALE = 100.0  # N·m, scale of unactuated rotational residual rows
UNBOUNDED = 10.0  # rad or m: the box of coordinates without a range
DERIVATIVE_KERNELS = ("jacobian", "gradient", "hessian")
KERNEL_DESCRIPTIONS = {"compiled": "compiled (model family cache)", "vm": "on the SX virtual machine"}
#: compiler flags of the family kernels
FAMILY_FLAGS = tuple(os.environ.get("COLLOCATE_KERNEL_FLAGS", "-O1 -fPIC -shared").split())


@dataclass
class TrackingOCP:
    """A tracking optimal-control problem as arrays, callables and objects (built by a formulation).

    ``reference(times) -> (q, u, a)`` each (len(times), n) in rad/m (per s, per s²): the data to track, the initial
    guess and the variable scales; ``goals``: the cost terms with the ``goal_context`` they take their numbers
    from; ``bounds``: the path bounds with their ``bound_context`` (on top of the model's ranges and e ∈ [−1, 1]);
    ``guess_excitation(times)`` (len, na); ``floor_velocity`` (3,) m/s, ground frame (a treadmill belt);
    ``prescribed_loads(times) -> (len(times), n)``: known generalized forces (N, N·m) on unactuated coordinates
    besides the contact's (the trial's pelvis residuals, ``dynamics.pelvis_loads``), which the dynamics rows
    equal instead of zero; None: none.
    """

    model: Model
    start: float  # s
    end: float  # s
    intervals: int
    scheme: Scheme
    reference: object
    goals: tuple[Goal, ...]
    goal_context: GoalContext
    guess_excitation: object
    mass_kg: float
    bounds: tuple[PathBound, ...] = ()
    bound_context: BoundContext | None = None
    floor_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    prescribed_loads: object = None

    @property
    def goal_types(self) -> tuple[type, ...]:
        return tuple(type(g) for g in self.goals)

    def goal(self, key: str) -> Goal | None:
        """The goal with YAML key ``key``, or None."""
        return next((g for g in self.goals if g.key == key), None)

    def coordinate_limits(self, times) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) q (len(times), n; rad/m): the model's ranges narrowed by the bounds."""
        model = self.model
        lo = np.array([c.range[0] if c.range else -UNBOUNDED for c in model.coordinates])
        hi = np.array([c.range[1] if c.range else UNBOUNDED for c in model.coordinates])
        q_ref = self.reference(times)[0]
        lower, upper = np.tile(lo, (len(times), 1)), np.tile(hi, (len(times), 1))
        for bound in self.bounds:
            bound.coordinate_limits(model, q_ref, lower, upper)
        return lower, np.maximum(upper, lower)

    def excitation_limits(self, times) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) excitations (len(times), na): [−1, 1] narrowed by the bounds."""
        shape = (len(times), len(self.model.actuators))
        lower, upper = -np.ones(shape), np.ones(shape)
        for bound in self.bounds:
            bound.excitation_limits(self.bound_context, times, lower, upper)
        return np.clip(lower, -1, 1), np.clip(upper, -1, 1)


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
    cost_terms: ca.Function | None = None  # x -> one output per goal (its integral), named by the goal's key
    build_seconds: float = 0.0
    derivatives: dict = field(default_factory=dict)  # nlpsol's grad_f, jac_g, hess_lag (exact, assembled)
    kernels: str = "vm"  # how the per-point kernels ran: 'vm' or 'compiled' (model.kernels.KERNEL_MODES)
    # the scheme's reduction (Scheme.reduction): the NLP's variables are the point variables at ``keep``, ``P``
    # (scipy sparse) gives all of them; None when every point variable is an NLP variable
    keep: np.ndarray | None = None
    P: object = None
    # initial multipliers for Ipopt (constraint rows, variable bounds); None: Ipopt's own estimate
    lam_g0: np.ndarray | None = None
    lam_x0: np.ndarray | None = None

    @property
    def n(self) -> int:
        return self.ocp.model.n

    @property
    def ipopt_options(self) -> dict:
        """The scheme's Ipopt options (:attr:`Scheme.ipopt_options`), under the caller's."""
        return self.ocp.scheme.ipopt_options

    @property
    def na(self) -> int:
        return len(self.ocp.model.actuators)

    def expand(self, x) -> np.ndarray:
        """Every scaled point variable (point-major [q, u, a, e]/scale) from the NLP's decision vector."""
        x = np.asarray(x, dtype=float).ravel()
        return x if self.P is None else self.P @ x

    def reduce(self, x_points) -> np.ndarray:
        """The NLP's decision vector from every scaled point variable (the inverse of :meth:`expand` on its
        range)."""
        x_points = np.asarray(x_points, dtype=float).ravel()
        return x_points if self.keep is None else x_points[self.keep]

    def unpack(self, x) -> dict[str, np.ndarray]:
        """Unscaled q, u, a (points × n) and e (points × na) from a scaled decision vector."""
        X = self.expand(x).reshape(-1, self.scale.size).T * self.scale[:, None]
        n = self.n
        return {"q": X[:n].T, "u": X[n:2 * n].T, "a": X[2 * n:3 * n].T, "e": X[3 * n:].T}

    def sizes(self) -> dict:
        """Numbers of variables, constraints and nonzeros of the constraint Jacobian and Lagrangian Hessian."""
        x, g = self.nlp["x"], self.nlp["g"]
        sizes = {"variables": int(x.numel()), "constraints": int(g.numel()),
                 "points": int(self.times.size), "intervals": self.ocp.intervals, "scheme": self.ocp.scheme.name,
                 "kernels": self.kernels}
        if self.derivatives:
            sizes["jacobian_nonzeros"] = int(self.derivatives["jac_g"].sparsity_out(1).nnz())
            sizes["hessian_nonzeros"] = int(self.derivatives["hess_lag"].sparsity_out(0).nnz())
        return sizes

    def describe(self) -> str:
        s = self.sizes()
        return (f"{s['scheme']} transcription: {s['intervals']} intervals, {s['points']} collocation points, "
                f"{s['variables']:,} variables, {s['constraints']:,} equality constraints, "
                f"{s.get('jacobian_nonzeros', 0):,} Jacobian and {s.get('hessian_nonzeros', 0):,} Hessian nonzeros; "
                f"per-point kernels {KERNEL_DESCRIPTIONS[self.kernels]}"
                + ("" if self.kernels == "compiled" or compiler_available() else
                   " (no C compiler found to compile them: pip install 'collocate[compiler]')"))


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


def kernel_parameters(ocp: TrackingOCP, scale: np.ndarray, family: bool = False) -> np.ndarray:
    """The problem-specific numbers the per-point kernel takes as its ``par`` input (so that the kernel itself
    depends on the model and the goal types only, and a compiled kernel serves every problem on that model):
    variable scales (nx), dynamics row scales (n), the floor velocity (3, m/s, ground frame), the body weight (N),
    the contact sphere centres (3 x nsphere, m, body frames, column by column: a calibrated model shares its
    kernels with the uncalibrated one), then each goal's :meth:`~collocate.problem.goals.Goal.parameters`; for a
    ``family`` kernel, then the model's :func:`~collocate.model.family.family_constants`."""
    model = ocp.model
    return np.concatenate([scale, _row_scales(model, ocp.mass_kg), ocp.floor_velocity, [ocp.mass_kg * GRAVITY],
                           model.sphere_positions.ravel(order="F"),
                           *(g.parameters(ocp.goal_context) for g in ocp.goals),
                           family_constants(model) if family else np.zeros(0)])


def kernel_reference(ocp: TrackingOCP, times: np.ndarray) -> np.ndarray:
    """Each goal's reference values at the collocation points, side by side (len(times), Σ reference sizes)."""
    return np.hstack([np.zeros((len(times), 0)), *(g.reference(ocp.goal_context, times) for g in ocp.goals)])


def point_kernel(model: Model, goal_types: tuple = (), family: bool = False) -> ca.Function:
    """Per collocation point: the scaled dynamics rows (n) and one cost integrand per goal type.

    Inputs: the scaled point block x̃ = [q, u, a, e]/scale, the goals' reference values and the parameters of
    :func:`kernel_parameters`. A ``family`` kernel takes the model's family constants (body offsets, masses,
    inertias, couplings, sphere radii: :mod:`collocate.model.family`) as parameters too, so that it is the same
    function for every scaled member of the model's family (one compile serves them all); else they are
    constants (about 8 % fewer SX instructions).
    """
    n, na, ns = model.n, len(model.actuators), len(model.contact_spheres)
    nx = 3 * n + na
    ref_sizes, par_sizes = integrand_sizes(model, goal_types)
    nc = family_constants(model).size if family else 0
    xs, ref = ca.SX.sym("x", nx), ca.SX.sym("ref", sum(ref_sizes))
    par = ca.SX.sym("par", nx + n + 4 + 3 * ns + sum(par_sizes) + nc)
    scale, row_scale, v_floor, body_weight, spheres, goal_par, constants = ca.vertsplit(
        par, np.cumsum([0, nx, n, 3, 1, 3 * ns, sum(par_sizes), nc]).tolist())
    x = xs * scale
    q, u, a, e = x[:n], x[n:2 * n], x[2 * n:3 * n], x[3 * n:]
    spheres = ca.reshape(spheres, 3, ns)
    if family:
        model = symbolic_twin(model, constants)
        tau, force, moment = ca.cse(list(model.point_dynamics(q, u, a, v_floor, spheres)))
    else:
        tau, force, moment = model.point_dynamics_function(q, u, a, v_floor, spheres)
    rows = (tau - ca.mtimes(ca.DM(_actuation_matrix(model)), e)) / row_scale
    point = Point(q, u, a, e, force, moment, body_weight)
    terms = [g.integrand(model, point, r, p)
             for g, r, p in zip(goal_types, split(ref, ref_sizes), split(goal_par, par_sizes))]
    # one graph for the dynamics and the goals: a goal that recomputes the model's kinematics (the foot frames of
    # cop_in_foot_tracking) shares the dynamics' nodes instead of repeating them (RCNL, its point Hessian 555,409 →
    # 513,297 SX instructions; 504,516 without the goal)
    return ca.Function("point", [xs, ref, par], ca.cse([rows, *terms]), ["x", "ref", "par"],
                       ["dynamics", *(g.key for g in goal_types)])


def derivative_kernels(kernel: ca.Function) -> dict:
    """Per-point SX functions for the exact derivatives: dynamics and its Jacobian, cost integrand (the sum of the
    goals' integrands) and its gradient, and the upper triangle of the Hessian of σ·(integrand) + λᵀ·(dynamics)."""
    xs, ref, par = (ca.SX.sym(name, kernel.size1_in(i)) for i, name in enumerate(("x", "ref", "par")))
    lam, sigma = ca.SX.sym("lam", kernel.size1_out(0)), ca.SX.sym("sigma")
    dyn, *terms = kernel.call([xs, ref, par])
    integrand = sum(terms[1:], terms[0]) if terms else ca.SX(1, 1)  # goals in GOALS order
    return {
        "jacobian": ca.Function("point_jacobian", [xs, ref, par], [dyn, ca.jacobian(dyn, xs)]),
        "gradient": ca.Function("point_gradient", [xs, ref, par], [integrand, ca.gradient(integrand, xs)]),
        "hessian": ca.Function("point_hessian", [xs, ref, par, lam, sigma],
                               [ca.triu(ca.hessian(sigma * integrand + ca.dot(lam, dyn), xs)[0])]),
    }


@functools.lru_cache(maxsize=8)
def _vm_kernels(model: Model, goal_types: tuple) -> tuple[ca.Function, dict]:
    kernel = point_kernel(model, goal_types)
    return kernel, derivative_kernels(kernel)


@functools.lru_cache(maxsize=8)
def _family_kernel(model: Model, goal_types: tuple) -> tuple[ca.Function, str]:
    """The family point kernel and the key source of its derivative kernels: they follow from the kernel and
    :func:`derivative_kernels`' code."""
    kernel = point_kernel(model, goal_types, family=True)
    return kernel, kernel.serialize() + inspect.getsource(derivative_kernels)


def family_kernels_cached(model: Model, goal_types: tuple = ()) -> bool:
    """Whether the compiled derivative kernels of ``model``'s family and these goal types are in the cache."""
    source = _family_kernel(model, goal_types)[1]
    return all(library_path(f"point_{name}", source + name, FAMILY_FLAGS).is_file() for name in DERIVATIVE_KERNELS)


@functools.lru_cache(maxsize=8)
def compiled_family_kernels(model: Model, goal_types: tuple = ()) -> dict:
    """The family's compiled derivative kernels, built now where the cache misses (the large derivative SX
    functions are made only then)."""
    kernel, source = _family_kernel(model, goal_types)
    derived = functools.lru_cache(maxsize=None)(lambda: derivative_kernels(kernel))
    return {name: compiled_lazily(f"point_{name}", source + name, lambda name=name: derived()[name], FAMILY_FLAGS)
            for name in DERIVATIVE_KERNELS}


def start_family_build(model: Model, goal_types: tuple = ()) -> bool:
    """Build the family's compiled kernels in a background process (:mod:`.family_build`) unless one is running
    (or the model has neither a file nor MJCF text to rebuild it from); True when one was started."""
    source = model.xml if model.xml is not None else model.source
    if source is None:
        return False
    label = "family_" + kernel_key(_family_kernel(model, goal_types)[0])[:16]
    spec = cache_folder() / f"{label}.json"
    spec.parent.mkdir(parents=True, exist_ok=True)
    goals = [f"{g.__module__}:{g.__qualname__}" for g in goal_types]  # importable by the build process
    spec.write_text(json.dumps({"model": os.fspath(source), "goals": goals}))
    return build_in_background(label, ["collocate.formulations.family_build", os.fspath(spec)])


def model_kernels(model: Model, goal_types: tuple = (), mode: str = "vm") -> tuple[ca.Function, dict, str]:
    """The point kernel, its derivative kernels and how they run ('vm' or 'compiled'), for ``mode`` (one of
    ``model.kernels.KERNEL_MODES``). Each is built once per model, goal types and process: a second problem or scheme on
    the same model (Hermite–Simpson's trapezoidal warm start, a study) reuses it; compiled ones are shared by the
    model's whole family through the cache."""
    if mode == "compiled" or (mode == "auto" and family_kernels_cached(model, goal_types)):
        return _family_kernel(model, goal_types)[0], compiled_family_kernels(model, goal_types), "compiled"
    if mode == "auto" and compiler_available():
        start_family_build(model, goal_types)
    return (*_vm_kernels(model, goal_types), "vm")


def _map(fn: ca.Function, points: int, parallel: str, threads: int) -> ca.Function:
    return fn.map(points, "thread", threads) if parallel == "thread" and threads > 1 else fn.map(points)


def _block_diagonal(stacked, width: int):
    """Block-diagonal MX matrix from blocks stood side by side (each ``width`` columns)."""
    return ca.diagcat(*ca.horzsplit(stacked, width))


def transcribe(ocp: TrackingOCP, parallel: str = "serial", threads: int = 1,
               compile_kernels: bool | str | None = None) -> Transcription:
    """Build the NLP with hand-assembled exact derivatives: the constraint Jacobian is block-diagonal in the
    per-point dynamics plus the constant defect rows; the Lagrangian Hessian is block-diagonal per point.
    ``parallel``: how per-point kernels are mapped over the points ('serial', or 'thread' with ``threads``);
    ``compile_kernels``: how the per-point derivative kernels are evaluated (``kernels.kernel_mode``; default 'auto':
    compiled C when the model family's kernels are cached, :mod:`collocate.model.kernels`)."""
    t_start = time.perf_counter()
    model, scheme = ocp.model, ocp.scheme
    n, na = model.n, len(model.actuators)
    nx = 3 * n + na
    times = scheme.collocation_times(ocp.start, ocp.end, ocp.intervals)
    M = times.size
    q_ref, u_ref, a_ref = ocp.reference(times)
    scale = _variable_scales(model, q_ref, u_ref, a_ref, na)
    kernel, kernels, kind = model_kernels(model, ocp.goal_types, kernel_mode(compile_kernels))
    PAR = ca.DM(kernel_parameters(ocp, scale, family=kind == "compiled"))
    REF = ca.DM(kernel_reference(ocp, times).T)
    reduction = scheme.reduction(n, na, times, scale)
    keep, P = reduction if reduction is not None else (None, None)
    x = ca.MX.sym("x", nx * M if keep is None else keep.size)
    P_dm = None if P is None else _sparse_dm(P)
    X = ca.reshape(x if P is None else ca.mtimes(P_dm, x), nx, M)
    weights = scheme.quadrature_weights(times)
    dyn, *rows = _map(kernel, M, parallel, threads).call([X, REF, PAR])
    costs = [ca.mtimes(row, ca.DM(weights)) for row in rows]
    defects, defect_names = scheme.defects(X, scale, n, na, times)
    defects = ca.vertcat(*defects)
    g = ca.vertcat(ca.vec(dyn), defects)
    names = [f"dynamics[{model.coordinate_names[i]}]@{k}" for k in range(M) for i in range(n)] + defect_names
    nlp = {"x": x, "f": sum(costs[1:], costs[0]) if costs else ca.MX(1, 1), "g": g}
    derivatives = _derivative_functions(x, X, REF, PAR, defects, kernels, weights, n, nx, M, parallel, threads,
                                        P_dm)
    lbx, ubx = _bounds(ocp, times, u_ref, a_ref, scale)
    x0 = _guess(ocp, times, q_ref, u_ref, a_ref, scale)
    if keep is not None:
        lbx, ubx, x0 = lbx[keep], ubx[keep], x0[keep]
    goal_names = [g.key for g in ocp.goals]
    terms = ca.Function("cost_terms", [x], costs, ["x"], goal_names)
    zeros = np.zeros(g.numel())
    if ocp.prescribed_loads is not None:  # τ_ID(q, u, a) − B·e = the known loads, row by row
        zeros[:n * M] = (ocp.prescribed_loads(times) / _row_scales(model, ocp.mass_kg)).ravel()
    return Transcription(ocp, times, nlp, lbx, ubx, x0, zeros, zeros.copy(), scale, names, terms,
                         time.perf_counter() - t_start, derivatives, kind, keep, P)


def _sparse_dm(matrix) -> ca.DM:
    """A scipy sparse matrix as a CasADi sparse DM."""
    csc = sp.csc_matrix(matrix)
    sparsity = ca.Sparsity(csc.shape[0], csc.shape[1], csc.indptr.tolist(), csc.indices.tolist())
    return ca.DM(sparsity, csc.data)


def _derivative_functions(x, X, REF, PAR, defects, kernels, weights, n, nx, M, parallel, threads, P=None) -> dict:
    """CasADi functions in nlpsol's interface: grad_f (f, ∇f), jac_g (g, ∂g/∂x), hess_lag (triu ∇²L). With a
    reduction ``P`` (point variables = P·x) the per-point blocks are mapped by the chain rule: J·P, Pᵀ∇f and
    Pᵀ∇²L·P (the point variables enter linearly)."""
    p = ca.MX.sym("p", 0)
    dyn, J = _map(kernels["jacobian"], M, parallel, threads)(X, REF, PAR)
    D = ca.Function("defect_jacobian", [x], [ca.jacobian(defects, x)])(np.zeros(x.numel()))  # constant: linear
    J_dyn = _block_diagonal(J, nx) if P is None else ca.mtimes(_block_diagonal(J, nx), P)
    jac_g = ca.Function("nlp_jac_g", [x, p], [ca.vertcat(ca.vec(dyn), defects),
                                               ca.vertcat(J_dyn, ca.sparsify(D))],
                        ["x", "p"], ["g", "jac_g_x"])
    L, G = _map(kernels["gradient"], M, parallel, threads)(X, REF, PAR)
    w = ca.DM(weights)
    gradient = ca.vec(G * ca.repmat(w.T, nx, 1))
    grad_f = ca.Function("nlp_grad_f", [x, p], [ca.mtimes(L, w), gradient if P is None else ca.mtimes(P.T, gradient)],
                         ["x", "p"], ["f", "grad_f_x"])
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n * M + defects.numel())
    H = _map(kernels["hessian"], M, parallel, threads)(X, REF, PAR, ca.reshape(lam_g[:n * M], n, M), lam_f * w.T)
    H = _block_diagonal(H, nx)
    if P is not None:  # the blocks are upper triangles: the symmetric matrix, then its reduction's upper triangle
        H = ca.triu(ca.mtimes(P.T, ca.mtimes(H + H.T - ca.diag(ca.diag(H)), P)))
    hess = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [H],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return {"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess}


def _bounds(ocp, times, u_ref, a_ref, scale):
    n = ocp.model.n
    q_lo, q_hi = ocp.coordinate_limits(times)
    s_u, s_a = scale[n:2 * n], scale[2 * n:3 * n]
    u_lo, u_hi = u_ref.min(axis=0) - 3 * s_u, u_ref.max(axis=0) + 3 * s_u
    a_lo, a_hi = a_ref.min(axis=0) - 3 * s_a, a_ref.max(axis=0) + 3 * s_a
    M = times.size
    e_lo, e_hi = ocp.excitation_limits(times)
    lo = np.hstack([q_lo, np.tile(u_lo, (M, 1)), np.tile(a_lo, (M, 1)), e_lo])
    hi = np.hstack([q_hi, np.tile(u_hi, (M, 1)), np.tile(a_hi, (M, 1)), e_hi])
    return (lo / scale).ravel(), (hi / scale).ravel()


def _guess(ocp, times, q_ref, u_ref, a_ref, scale):
    e = np.clip(ocp.guess_excitation(times), *ocp.excitation_limits(times))
    return (np.hstack([q_ref, u_ref, a_ref, e]) / scale).ravel()
