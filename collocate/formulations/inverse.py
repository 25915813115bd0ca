"""The inverse-dynamics optimization (papers 002, 001, 003; method.md §4), a sibling of the collocation formulation
on the same model, trial, reference and outputs.

Over one gait cycle of the affected leg (heel strike to the next heel strike, ``inverse.frames`` frames), every
curve is a cubic polynomial plus Fourier harmonics (:mod:`collocate.formulations.fourier`); velocities and
accelerations are its analytic derivatives. Varied: pelvis vertical translation and every other coordinate except
the pelvis horizontal translations and arms (prescribed: their fitted curves), and each foot's ground reaction —
force (3, N), centre of pressure (x, z; m) and free moment (vertical, N·m) — held at zero on frames where the
trial's foot is unloaded. No contact model. Inverse dynamics at every frame (the model's exact CasADi dynamics)
gives the joint torques and the pelvis residual loads; the cost is paper 002's Eq. 1 (:mod:`collocate.problem.
inverse`), a residual vector solved by Levenberg–Marquardt with its exact Jacobian (or Ipopt on the same residuals).

The nominal motion is the fit of the trial's curves (filtered IK, measured ground reactions): every reality penalty
is a change from it, so the design is reported against the nominal (the same formulation without the design) and
against the measured trial.
"""

from __future__ import annotations

import fnmatch
import functools
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.optimize import least_squares

from ..gait import mechanics
from .consistency import trial_residuals
from ..conventions import GRAVITY, PELVIS_ROTATIONS, PELVIS_TRANSLATIONS, SIDE_SUFFIX, SIDES
from ..data.trial import FootReaction
from ..model.kernels import compiled
from ..model.model import Model
from ..problem.description import Problem, problem_hash
from ..problem.file import load_problem_model, load_problem_trial, problem_error, resolve
from ..gait.foot_path import direction_of, shifted_path
from ..problem.goals import FootPath, TorqueTracking
from ..problem.inverse import WEIGHT_KEYS
from ..gait.reference import trial_kinematics, trial_knee_moments, trial_reactions
from .collocation import walking_surface_velocity
from .fourier import PolynomialFourier
from .least_squares import levenberg_marquardt
from .solution import (analysis_or_error, check_output_folder, outcome, outcome_words, paper_outcome, versions,
                       write_grf, write_knee_moments, write_model_and_problem, write_states, write_trial)

#: coordinates whose curves are always prescribed (fitted, not varied): the arms
ARM_PREFIXES = ("arm_", "elbow_", "pro_sup_", "wrist_")
#: the control torques of paper 002 (hip 3, knee flexion, ankle 2), per side
CONTROL = ("hip_flexion_{s}", "hip_adduction_{s}", "hip_rotation_{s}", "knee_angle_{s}", "ankle_angle_{s}",
           "subtalar_angle_{s}")
#: per foot: the varied ground-reaction curves (force N; CoP x, z m; free moment about the vertical N·m)
REACTION_CURVES = ("force_x", "force_y", "force_z", "cop_x", "cop_z", "free_moment_y")
MM, DEG = 1000.0, 180.0 / math.pi
#: the outputs of the per-frame quantities function
QUANTITIES = ("tau", "foot_position", "foot_rotation", "trunk_rotation", "cop_in_foot")
SWING_WEIGHT = 0.01  # of the unloaded feet's reaction curves' change (N, mm, N·m)
SWING_FIT_WEIGHT = 0.02  # of the unloaded frames in the fit of the reaction curves
RANGE_WEIGHT = 10.0  # of a coordinate's excess beyond its range (deg, mm), as the foot path's
THREADS = max(1, min(4, os.cpu_count() or 1))  # threads over the frames


@dataclass(frozen=True)
class Curves:
    """What the coefficient vector holds: the model's coordinates (fitted, ``varied`` of them changed) and the
    ground-reaction curves of each foot (:data:`REACTION_CURVES`, right then left), all varied."""

    coordinates: tuple[str, ...]
    varied: tuple[int, ...]  # indices into coordinates
    feet: tuple[str, ...]

    @property
    def reactions(self) -> int:
        return len(REACTION_CURVES) * len(self.feet)

    def names(self) -> list[str]:
        return ([self.coordinates[i] for i in self.varied]
                + [f"{foot}_{c}" for foot in self.feet for c in REACTION_CURVES])


@dataclass
class InverseProblem:
    """A problem resolved for the inverse formulation: model, trial, the cycle and its frames, the basis, the fit
    of the nominal curves and its RMS per class, the per-frame residual function with its Jacobian."""

    problem: Problem
    model: Model
    trial: object
    start: float  # s, the affected heel strike
    end: float  # s, the next one
    times: np.ndarray  # frames, s
    basis: PolynomialFourier
    curves: Curves
    coefficients: np.ndarray  # (ncoordinates + nreactions, size): the nominal fit
    loaded: np.ndarray  # (frames, nfeet) 0/1: the trial's foot carries more than the event threshold
    cop_height: np.ndarray  # (nfeet,) m: each foot's CoP height on the floor
    nominal: dict  # per-frame nominal quantities (parameters of the residual function)
    fit_rms: dict
    stance: tuple[float, float]  # the affected stance in the cycle (s)
    floor_velocity: np.ndarray  # (3,) m/s ground frame: the walking surface (a treadmill belt), checked on the trial
    frame_function: ca.Function  # (x, p) -> (r, dr/dx) per frame
    frame_quantities: ca.Function  # (x, p) -> (tau, foot positions, foot rotations, trunk rotation, CoP in foot)
    rows: dict  # cost term -> slice of a frame's residual rows
    stages: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    threads: int = THREADS
    symbolic_frame_function: ca.Function | None = None  # the SX one when frame_function is compiled (Ipopt's MX graph)

    @property
    def build_seconds(self) -> float:
        return sum(self.stages.values())

    @property
    def x0(self) -> np.ndarray:
        """The nominal coefficients of the varied curves (the initial guess)."""
        return self._varied_rows(self.coefficients).ravel()

    def _varied_rows(self, full: np.ndarray) -> np.ndarray:
        n = len(self.curves.coordinates)
        return np.vstack([full[list(self.curves.varied)], full[n:]])

    def full_coefficients(self, c) -> np.ndarray:
        """All curves' coefficients with the varied ones from ``c``."""
        full = self.coefficients.copy()
        k, n = self.basis.size, len(self.curves.coordinates)
        varied = np.asarray(c, float).reshape(-1, k)
        full[list(self.curves.varied)] = varied[:len(self.curves.varied)]
        full[n:] = varied[len(self.curves.varied):]
        return full

    def frame_inputs(self, c) -> np.ndarray:
        """(frames, 3n + nreactions): q, q̇, q̈ and the raw ground-reaction curves at every frame."""
        full = self.full_coefficients(c)
        n = len(self.curves.coordinates)
        b = self._basis_at_frames
        return np.hstack([b[0] @ full[:n].T, b[1] @ full[:n].T, b[2] @ full[:n].T, b[0] @ full[n:].T])

    @functools.cached_property
    def _basis_at_frames(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The basis and its first and second time derivatives at the frames (frames × coefficients each)."""
        return tuple(self.basis.matrix(self.times, d) for d in (0, 1, 2))

    @functools.cached_property
    def _nominal_inputs(self) -> np.ndarray:
        """:meth:`frame_inputs` of the nominal fit."""
        return self.frame_inputs(self.x0)

    def parameters(self, weights: dict | None = None) -> np.ndarray:
        """(frames, np): per frame the loaded flags, the CoP heights, the nominal reaction curves, √weights and the
        nominal quantities."""
        w = {**self.problem.inverse.weights, **(weights or {})}
        root = np.sqrt([w[k] for k in WEIGHT_KEYS])
        frames = self.times.size
        n = len(self.curves.coordinates)
        nominal_reactions = self._nominal_inputs[:, 3 * n:]
        nominal_q = self._nominal_inputs[:, :n]
        return np.hstack([self.loaded, np.tile(self.cop_height, (frames, 1)), nominal_reactions, nominal_q,
                          np.tile(root, (frames, 1)), self.nominal["tau"], self.nominal["foot_position"],
                          self.nominal["foot_rotation"], self.nominal["trunk_rotation"], self.nominal["cop_in_foot"]])

    def residuals(self, c, weights: dict | None = None) -> np.ndarray:
        r, _ = self._evaluate(c, weights, jacobian=False)
        return r

    def _evaluate(self, c, weights=None, jacobian: bool = True):
        x, p = self.frame_inputs(c), self.parameters(weights)
        if not jacobian:
            return self._mapped("residual")(x, p)[0].ravel(), None
        r, jx = self._mapped("jacobian")(x, p)
        return r.ravel(), self._chain(jx)

    def _mapped(self, which: str) -> _FrameEvaluator:
        """The per-frame function over all frames (built once): "residual" (r) or "jacobian" (r, dr/dx)."""
        key = f"_mapped_{which}"
        if key not in self.__dict__:
            outputs = {"residual": [0], "jacobian": [0, 1]}[which]
            f = self.frame_function.slice(which, [0, 1], outputs)
            self.__dict__[key] = _FrameEvaluator(f.map(self.times.size, "thread", self.threads))
        return self.__dict__[key]

    def jacobian(self, c, weights: dict | None = None) -> np.ndarray:
        return self._evaluate(c, weights)[1]

    def _chain(self, jx: np.ndarray) -> np.ndarray:
        """d(residuals)/d(varied coefficients) from the per-frame d(residuals)/d(q, q̇, q̈, reaction curves)
        (frames, m, nx): the basis and its derivatives on each varied curve."""
        n, varied = len(self.curves.coordinates), list(self.curves.varied)
        b = self._basis_at_frames
        frames, m = jx.shape[:2]
        kin = sum(np.einsum("fmv,fk->fmvk", jx[:, :, d * n:(d + 1) * n][:, :, varied], b[d]) for d in range(3))
        reactions = np.einsum("fmj,fk->fmjk", jx[:, :, 3 * n:], b[0])
        return np.concatenate([kin.reshape(frames * m, -1), reactions.reshape(frames * m, -1)], axis=1)

    def describe(self) -> str:
        p, s = self.problem, self.problem.inverse
        k = self.basis.size
        nvar = len(self.curves.names())
        lines = [f"problem {p.name} (inverse-dynamics optimization, papers 002/001/003): {p.affected_side} gait cycle "
                 f"{self.start:.3f}–{self.end:.3f} s, {self.times.size} frames, {self.model!r}",
                 f"curves: cubic + {s.harmonics} harmonics ({k} coefficients); {nvar} varied "
                 f"({len(self.curves.varied)} coordinates, {self.curves.reactions} ground-reaction curves) = "
                 f"{nvar * k} design variables; residuals {self.times.size} × {self.rows['total']} = "
                 f"{self.times.size * self.rows['total']}",
                 "prescribed (fitted, not varied): " + (", ".join(
                     c for i, c in enumerate(self.curves.coordinates) if i not in self.curves.varied) or "none"),
                 "fit of the trial's curves (RMS): " + ", ".join(f"{key} {value:.3g}"
                                                                for key, value in self.fit_rms.items()),
                 "cost (weight × squared error, mm / deg / N / N·m): " + ", ".join(
                     f"{key} {s.weights[key]:g}" for key in WEIGHT_KEYS) + f"; knees: {s.knees}",
                 f"solver: {s.solver}, at most {s.max_iterations} iterations, tolerance {s.tolerance:g}"]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.describe()

    def solve(self, output_dir: str | os.PathLike | None = None, *, verbose: bool = False, overwrite: bool = False,
              weights: dict | None = None, initial_coefficients=None, solver: str | None = None, **_ignored):
        """Minimize the cost from the nominal fit (or ``initial_coefficients``); write the outputs into
        ``output_dir`` when given (refused when it holds earlier outputs, unless ``overwrite``). ``weights``
        override the problem's for this solve; ``solver``: "levenberg-marquardt" or "ipopt" (default: the
        problem's). Options of the collocation solve that do not apply here (its progress line, simulated
        baseline, initial guess of states) are ignored: the nominal fit is this formulation's baseline. Prints
        the result line only when ``verbose``; ``InverseSolution.write(dir)`` writes the outputs later."""
        out = Path(output_dir) if output_dir is not None else None
        if out is not None:
            check_output_folder(out, overwrite)
            out.mkdir(parents=True, exist_ok=True)
        c0 = self.x0 if initial_coefficients is None else np.asarray(initial_coefficients, float)
        method = solver or self.problem.inverse.solver
        t0 = time.perf_counter()
        run = {**SOLVERS[method](self, c0, weights), "solver": method}
        seconds = time.perf_counter() - t0
        solution = InverseSolution.from_coefficients(self, run["x"], run, seconds, weights)
        if out is not None:
            solution.write(out)
        if verbose:
            print(solution.headline())
        return solution


class _FrameEvaluator:
    """A function mapped over the frames, called on NumPy arrays through CasADi's buffers (no DM copies): inputs
    (frames, nx) and (frames, np); outputs (frames, m) and, for a Jacobian, (frames, m, nx) dense."""

    def __init__(self, mapped: ca.Function):
        self.buffer, self.run = mapped.buffer()
        self.shapes = [mapped.sparsity_out(i) for i in range(mapped.n_out())]
        self.nx = mapped.size1_in(0)  # a frame's inputs
        self.index = []
        for i, sp in enumerate(self.shapes):
            rows, cols = (np.asarray(v) for v in sp.get_triplet())
            m = sp.size1()
            if i == 0:
                self.index.append(None)
                continue
            frame, column = cols // self.nx, cols % self.nx
            self.index.append(((frame * m + rows) * self.nx + column, m))

    def __call__(self, x: np.ndarray, p: np.ndarray) -> list[np.ndarray]:
        x, p = np.ascontiguousarray(x, float), np.ascontiguousarray(p, float)
        frames = x.shape[0]
        outputs = [np.zeros(sp.nnz()) for sp in self.shapes]
        self.buffer.set_arg(0, memoryview(x))
        self.buffer.set_arg(1, memoryview(p))
        for i, out in enumerate(outputs):
            self.buffer.set_res(i, memoryview(out))
        self.run()
        result = [outputs[0].reshape(frames, -1)]  # dense: column-major (m, frames) = row-major (frames, m)
        for out, entry in zip(outputs[1:], self.index[1:]):
            index, m = entry
            dense = np.zeros(frames * m * self.nx)
            dense[index] = out
            result.append(dense.reshape(frames, m, self.nx))
        return result


def _levenberg_marquardt(built: InverseProblem, c0, weights) -> dict:
    """Levenberg–Marquardt on the normal equations with the exact Jacobian (:mod:`.least_squares`)."""
    s = built.problem.inverse
    return levenberg_marquardt(lambda c: built._evaluate(c, weights), lambda c: built.residuals(c, weights), c0,
                               max_iterations=s.max_iterations, tolerance=s.tolerance)


def _minpack(built: InverseProblem, c0, weights) -> dict:
    """SciPy's MINPACK Levenberg–Marquardt (QR of the Jacobian) with the exact Jacobian, Jacobian-scaled."""
    s = built.problem.inverse
    cache: dict = {}

    def evaluate(c):
        key = c.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = built._evaluate(c, weights)
        return cache[key]

    result = least_squares(lambda c: evaluate(c)[0], c0, jac=lambda c: evaluate(c)[1], method="lm", x_scale="jac",
                           ftol=s.tolerance, xtol=s.tolerance, gtol=1e-12, max_nfev=s.max_iterations * 10)
    status = {0: "maximum iterations", -1: "improper input"}.get(result.status, "success")
    return {"x": result.x, "success": result.status > 0, "status": status, "message": result.message,
            "iterations": int(result.njev), "evaluations": int(result.nfev)}


def _ipopt(built: InverseProblem, c0, weights) -> dict:
    """Ipopt on ½·|r|² of the same residuals (CasADi MX graph of the frames: exact gradient, limited-memory Hessian;
    with the exact Hessian, CasADi's construction of it did not finish in 10 minutes here)."""
    s = built.problem.inverse
    k, n = built.basis.size, len(built.curves.coordinates)
    c = ca.MX.sym("c", c0.size)
    varied = ca.reshape(c, k, -1).T
    full = ca.MX(ca.DM(built.coefficients))
    rows = list(built.curves.varied)
    kin = ca.vertcat(*[varied[rows.index(i), :] if i in rows else full[i, :] for i in range(n)])
    reactions = varied[len(rows):, :]
    b = [ca.DM(built.basis.matrix(built.times, d).T) for d in (0, 1, 2)]
    x = ca.vertcat(ca.mtimes(kin, b[0]), ca.mtimes(kin, b[1]), ca.mtimes(kin, b[2]), ca.mtimes(reactions, b[0]))
    frame = built.symbolic_frame_function if built.symbolic_frame_function is not None else built.frame_function
    residual = frame.map(built.times.size)(x, ca.DM(built.parameters(weights).T))[0]
    solver = ca.nlpsol("inverse", "ipopt", {"x": c, "f": 0.5 * ca.sumsqr(residual)},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": s.tolerance,
                        "ipopt.max_iter": s.max_iterations, "ipopt.hessian_approximation": "limited-memory",
                        "ipopt.sb": "yes"})
    result = solver(x0=c0)
    stats = solver.stats()
    return {"x": np.array(result["x"]).ravel(), "success": bool(stats["success"]),
            "status": "success" if stats["success"] else stats["return_status"], "message": stats["return_status"],
            "iterations": int(stats["iter_count"]), "evaluations": int(stats["iter_count"])}


SOLVERS = {"levenberg-marquardt": _levenberg_marquardt, "minpack": _minpack, "ipopt": _ipopt}


# ---- build ---------------------------------------------------------------------------------------------------

def cycle_times(problem: Problem, trial) -> tuple[float, float]:
    """The optimization window (s): the affected leg's gait cycle (heel strike to the next heel strike) that starts
    at stance ``window.stance``; or an explicit ``window.start_s``/``end_s`` as given (for a trial without a whole
    cycle: the curves need not be periodic), which must hold a complete affected stance."""
    side, threshold = problem.affected_side, problem.event_threshold_n
    events = trial.events(side, threshold)
    if problem.window.start is not None:
        start, end = float(problem.window.start), float(problem.window.end)
        if not any(hs >= start - 1e-9 and to <= end + 1e-9 for hs, to in events.stances()):
            raise problem_error(problem, "window.start_s", f"the window {start:g}–{end:g} s holds no complete {side} "
                                f"stance (complete stances: {_stances(events)})")
        lo, hi = trial.span
        if start < lo - 1e-9 or end > hi + 1e-9:
            raise problem_error(problem, "window.start_s" if start < lo - 1e-9 else "window.end_s",
                                f"the window {start:g}–{end:g} s is not inside the data {lo:g}–{hi:g} s")
        return start, end
    strikes = [hs for hs, _ in events.stances()]
    strikes += [float(t) for t in events.heel_strike if float(t) > strikes[-1]] if strikes else []
    cycles = list(zip(strikes[:-1], strikes[1:]))
    index = problem.window.stance
    if not -len(cycles) <= index < len(cycles):
        raise problem_error(problem, "window.stance", f"the {side} leg has {len(cycles)} complete gait cycle(s) "
                            f"(heel strike to heel strike, {threshold:g} N) in the trial; cycle {index} requested "
                            f"(complete stances: {_stances(events)}). A trial without a whole cycle can be optimized "
                            "over an explicit window holding one stance: --set 'window={start_s: …, end_s: …}'")
    return cycles[index]


def _stances(events) -> str:
    return ", ".join(f"{hs:.3f}–{to:.3f} s" for hs, to in events.stances()) or "none"


def _check_model(problem: Problem, model: Model) -> None:
    names = set(model.coordinate_names)
    s = SIDE_SUFFIX[problem.affected_side]
    if f"knee_adduction_{s}" not in names:
        raise problem_error(problem, "model", f"the inverse formulation needs a knee_adduction_{s} coordinate (its "
                            "generalized force is the knee adduction torque); for an .osim give "
                            "model.add_knee_dofs: true")
    missing = [b for b in ("torso", "calcn_r", "calcn_l") if b not in model.body_names]
    if missing:
        raise problem_error(problem, "model", f"the inverse formulation needs the bodies {', '.join(missing)} "
                            "(trunk orientation and foot paths)")


def build(problem: Problem, verbose: bool = True, compile_kernels: bool | str | None = False,
          threads: int | None = None, **_ignored) -> InverseProblem:
    """Load, resolve and check the problem; fit the trial's curves over the cycle; build the residual function
    (``compile_kernels``: as compiled C, :mod:`collocate.model.kernels`: ~20 s once per model, then cached; ~5×
    faster evaluations). ``threads``: over the frames (default: the cores, at most 4). Options of the collocation
    build that do not apply (parallel, mesh options) are ignored."""
    t0 = time.perf_counter()
    if problem.pelvis_loads != "none":  # before any loading: a setting of the other formulation
        raise problem_error(problem, "dynamics.pelvis_loads", f"{problem.pelvis_loads} is for the collocation "
                            "formulation; the inverse formulation's ground reactions are varied and its pelvis "
                            "residuals penalized (inverse.weights.pelvis_residual_*): leave it at none")
    if any(isinstance(g, TorqueTracking) for g in problem.goals):
        raise problem_error(problem, "goals.torque_tracking", "a goal of the collocation formulation; the inverse "
                            "formulation tracks the nominal torques with inverse.weights.control_torques")
    model = load_problem_model(problem)
    trial = load_problem_trial(problem, model)
    problem = resolve(problem, model)
    _check_model(problem, model)
    settings = problem.inverse
    start, end = cycle_times(problem, trial)
    times = np.linspace(start, end, settings.frames)
    basis = PolynomialFourier(start, end - start, settings.harmonics)
    feet = tuple(side for side in SIDES if side in trial.feet)
    names = model.coordinate_names
    prescribed = _prescribed(problem, names)
    varied = tuple(i for i, c in enumerate(names) if c not in prescribed and not c.startswith(ARM_PREFIXES))
    curves = Curves(names, varied, feet)
    q, _, _ = trial_kinematics(trial, model, times, problem.filter)
    reactions = trial_reactions(trial, times)
    loaded = np.column_stack([reactions[f].force[:, 1] > problem.event_threshold_n for f in feet]).astype(float)
    cop_height = np.array([np.nanmean(reactions[f].cop[reactions[f].force[:, 1] > problem.event_threshold_n, 1])
                           for f in feet])
    data = np.column_stack([np.column_stack([np.nan_to_num(reactions[f].force) * loaded[:, [j]],
                                             _bridged(reactions[f].cop[:, [0, 2]], loaded[:, j] > 0),
                                             np.nan_to_num(reactions[f].free_moment[:, 1]) * loaded[:, j]])
                            for j, f in enumerate(feet)])
    mask = np.repeat(loaded, len(REACTION_CURVES), axis=1)
    # unloaded frames count SWING_FIT_WEIGHT in the fit (toward zero force, the bridged CoP): they keep the fit
    # well-conditioned (the loaded frames alone leave near-free coefficient directions) and barely move it
    fit_weights = mask + SWING_FIT_WEIGHT * (1 - mask)
    coefficients = np.vstack([basis.fit(times, q).T, basis.fit(times, data, fit_weights).T])
    t1 = time.perf_counter()
    symbolic, frame_quantities, rows = _frame_function(model, problem, feet, varied)
    frame_function = compiled(symbolic) if compile_kernels in (True, "compiled") else symbolic
    built = InverseProblem(problem, model, trial, start, end, times, basis, curves, coefficients, loaded, cop_height,
                           {}, {}, _stance_in_cycle(problem, trial, start, end),
                           walking_surface_velocity(problem, model, trial, _with_lead_in(trial, start, end)),
                           frame_function, frame_quantities,
                           rows, threads=threads or THREADS, symbolic_frame_function=symbolic)
    built.fit_rms = _fit_rms(built, q, data, mask)
    built.nominal = _with_foot_offsets(built, _nominal(built))
    built.stages = {"problem, data and fit": t1 - t0, "residual function": time.perf_counter() - t1}
    if verbose:
        print(built.describe())
    return built


def _bridged(cop, loaded) -> np.ndarray:
    """A foot's CoP (frames × 2, m) with its unloaded frames filled by linear interpolation between the loaded
    ones: the curve fitted over the whole cycle (the fit on the loaded frames alone is ill-conditioned; the CoP of
    an unloaded foot has no effect)."""
    frames, cop = np.arange(len(loaded)), np.asarray(cop, float)
    known = loaded & np.all(np.isfinite(cop), axis=1)
    return np.column_stack([np.interp(frames, frames[known], column[known]) for column in cop.T])


def _prescribed(problem: Problem, names) -> set:
    """The coordinates ``inverse.prescribed`` names (patterns; each must match one) and those the design space
    holds (``design_space``: the knee's alignment unless freed, and ``design_space.held``), which keep their fit."""
    out = set()
    listed = [(p, f"inverse.prescribed[{i}]", True) for i, p in enumerate(problem.inverse.prescribed)]
    for pattern, where, required in problem.design_space.patterns() + listed:
        hits = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        if required and not hits:
            raise problem_error(problem, where, f"{pattern!r} matches no coordinate of the model ({', '.join(names)})")
        out.update(hits)
    return out


def _with_lead_in(trial, start: float, end: float, lead_s: float = 0.1) -> np.ndarray:
    """Times (s) over the cycle with up to ``lead_s`` before its heel strike, so that it holds the complete
    affected stance the belt estimate needs."""
    return np.linspace(max(trial.span[0], start - lead_s), end, 201)


def _stance_in_cycle(problem: Problem, trial, start: float, end: float) -> tuple[float, float]:
    """The affected stance (heel strike, toe-off; s) that starts in the window."""
    for hs, to in trial.events(problem.affected_side, problem.event_threshold_n).stances():
        if start - 1e-9 <= hs < end:
            return hs, min(to, end)
    return start, end


def _fit_rms(built: InverseProblem, q, data, mask) -> dict:
    """RMS of the nominal fit against the trial's curves over the frames, per class (papers: 0.26 mm, 0.17°,
    4.1 N, 0.75 N·m): coordinate translations (mm) and rotations (deg); loaded frames for the forces (N),
    CoP (mm) and free moments (N·m)."""
    x = built.frame_inputs(built.x0)
    n = len(built.curves.coordinates)
    slides = np.array([c.kind == "slide" for c in built.model.coordinates])
    dq = x[:, :n] - q
    dr = (x[:, 3 * n:] - data).reshape(len(built.times), -1, len(REACTION_CURVES))
    m = mask.reshape(dr.shape).astype(bool)
    rms = lambda values: float(np.sqrt(np.mean(np.square(values)))) if np.size(values) else float("nan")  # noqa: E731
    return {"translations_mm": MM * rms(dq[:, slides]), "rotations_deg": DEG * rms(dq[:, ~slides]),
            "forces_n": rms(dr[..., 0:3][m[..., 0:3]]), "cop_mm": MM * rms(dr[..., 3:5][m[..., 3:5]]),
            "free_moments_nm": rms(dr[..., 5][m[..., 5]])}


# ---- the per-frame residual ------------------------------------------------------------------------------------

def _rotation_change(R, R_nominal):
    """Small rotation (rad, lab axes) taking R_nominal to R: the axis × sin(angle) of R·R_nominalᵀ."""
    A = ca.mtimes(R, R_nominal.T)
    return 0.5 * ca.vertcat(A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1])


def _range_excess(model: Model, q, varied):
    """Not a paper term: how far (deg for hinges, mm for slides) each varied coordinate with a range lies outside
    it, weighted :data:`RANGE_WEIGHT` — the model's joint ranges, which the collocation formulation imposes as
    bounds."""
    rows = []
    for i in varied:
        c = model.coordinates[i]
        if c.range is None:
            continue
        scale = DEG if c.kind == "hinge" else MM
        lower, upper = c.range
        rows.append(scale * (ca.fmax(0, q[i] - upper) + ca.fmax(0, lower - q[i])))
    return RANGE_WEIGHT * ca.vertcat(*rows)


def _frame_function(model: Model, problem: Problem, feet, varied) -> tuple[ca.Function, ca.Function, dict]:
    """(x, p) -> (r, dr/dx) at one frame, with x = (q, q̇, q̈, ground-reaction curves) and p the parameters of
    :meth:`InverseProblem.parameters`; (x, p) -> the quantities the residuals are changes of; and the rows of r
    per cost term."""
    n, nf = model.n, len(feet)
    index = model.coordinate_index
    q, qd, qdd = (ca.SX.sym(k, n) for k in ("q", "qd", "qdd"))
    g = ca.SX.sym("reactions", len(REACTION_CURVES) * nf)
    tau_nom, foot_pos_nom = ca.SX.sym("tau_nom", n), ca.SX.sym("foot_pos_nom", 3 * nf)
    foot_rot_nom, trunk_rot_nom = ca.SX.sym("foot_rot_nom", 9 * nf), ca.SX.sym("trunk_rot_nom", 9)
    cop_nom, loaded = ca.SX.sym("cop_nom", 2 * nf), ca.SX.sym("loaded", nf)
    height, root = ca.SX.sym("cop_height", nf), ca.SX.sym("root_w", len(WEIGHT_KEYS))
    g_nom = ca.SX.sym("reactions_nom", len(REACTION_CURVES) * nf)
    q_nom = ca.SX.sym("q_nom", n)
    angles = [i for i in varied if model.coordinates[i].kind == "hinge"]
    w = dict(zip(WEIGHT_KEYS, ca.vertsplit(root)))
    wrench = ca.SX.zeros(6, len(model.body_names))
    origins, rotations, _ = model.kinematics_function(q)
    rot = lambda column: ca.reshape(column, 3, 3).T  # noqa: E731  (row-major ground←body)
    cop_in_foot, foot_pos, foot_rot = [], [], []
    for j, foot in enumerate(feet):
        force = loaded[j] * g[6 * j:6 * j + 3]
        cop = ca.vertcat(g[6 * j + 3], height[j], g[6 * j + 4])
        free = loaded[j] * g[6 * j + 5]
        b = model.body_id(f"calcn_{SIDE_SUFFIX[foot]}")
        wrench[0:3, b] = ca.cross(cop, force) + ca.vertcat(0, free, 0)
        wrench[3:6, b] = force
        R = rot(rotations[:, b])
        cop_in_foot.append(ca.mtimes(R.T, cop - origins[:, b])[[0, 2]])
        foot_pos.append(origins[:, b])
        foot_rot.append(R)
    tau = model.inverse_dynamics_function(q, qd, qdd, wrench)
    knees = SIDES if problem.inverse.knees == "both" else (problem.affected_side,)
    kam = [-mechanics.coordinate_sign(model, f"knee_adduction_{SIDE_SUFFIX[s]}", s, "adduction")
           * tau[index(f"knee_adduction_{SIDE_SUFFIX[s]}")] for s in knees]
    control = [index(c.format(s=s)) for s in ("r", "l") for c in CONTROL if c.format(s=s) in model.coordinate_names]
    pelvis_f = [index(c) for c in PELVIS_TRANSLATIONS if c in model.coordinate_names]
    pelvis_m = [index(c) for c in PELVIS_ROTATIONS if c in model.coordinate_names]
    trunk = rot(rotations[:, model.body_id("torso")])
    terms = {
        "knee_adduction": w["knee_adduction"] * ca.vertcat(*kam),
        "control_torques": w["control_torques"] * (tau[control] - tau_nom[control]),
        "center_of_pressure": w["center_of_pressure"] * MM * ca.vertcat(*[
            loaded[j] * (cop_in_foot[j] - cop_nom[2 * j:2 * j + 2]) for j in range(nf)]),
        "foot_path": w["foot_path"] * ca.vertcat(*[ca.vertcat(
            MM * (foot_pos[j] - foot_pos_nom[3 * j:3 * j + 3]),
            DEG * _rotation_change(foot_rot[j], rot(foot_rot_nom[9 * j:9 * j + 9]))) for j in range(nf)]),
        "trunk_orientation": w["trunk_orientation"] * DEG * _rotation_change(trunk, rot(trunk_rot_nom)),
        "pelvis_residual_forces": w["pelvis_residual_forces"] * (tau[pelvis_f] - tau_nom[pelvis_f]),
        "pelvis_residual_torques": w["pelvis_residual_torques"] * (tau[pelvis_m] - tau_nom[pelvis_m]),
        # not a paper term: an unloaded foot's reaction curves have no effect on that frame; this keeps them at
        # their nominal there so that no coefficient direction is free (N, mm, N·m; negligible weight)
        "swing_reactions": SWING_WEIGHT * ca.vertcat(*[(1 - loaded[j]) * (g[6 * j:6 * j + 6] - g_nom[6 * j:6 * j + 6])
                                                       * ca.DM([1, 1, 1, MM, MM, 1]) for j in range(nf)]),
        "joint_angles": w["joint_angles"] * DEG * (q[angles] - q_nom[angles]),
        "joint_ranges": _range_excess(model, q, varied),
    }
    rows, at = {}, 0
    for key, expression in terms.items():
        rows[key] = slice(at, at + expression.numel())
        at += expression.numel()
    rows["total"] = at
    r = ca.vertcat(*terms.values())
    x = ca.vertcat(q, qd, qdd, g)
    p = ca.vertcat(loaded, height, g_nom, q_nom, root, tau_nom, foot_pos_nom, foot_rot_nom, trunk_rot_nom, cop_nom)
    quantities = ca.Function("frame_quantities", [x, p], [tau, ca.vertcat(*foot_pos),
                                                          ca.vertcat(*[ca.reshape(R.T, 9, 1) for R in foot_rot]),
                                                          ca.reshape(trunk.T, 9, 1), ca.vertcat(*cop_in_foot)])
    function = ca.Function("inverse_frame", [x, p], [r, ca.jacobian(r, x)], ["x", "p"], ["r", "drdx"])
    return function, quantities, rows


def _nominal(built: InverseProblem) -> dict:
    """The per-frame quantities of the nominal fit (what every reality penalty is a change from)."""
    x = built.frame_inputs(built.x0)
    frames = built.times.size
    p = np.zeros((frames, built.frame_function.size1_in(1)))
    nf = len(built.curves.feet)
    p[:, :nf], p[:, nf:2 * nf] = built.loaded, built.cop_height  # the rest does not enter the quantities
    outputs = built.frame_quantities.map(frames)(x.T, p.T)
    return {k: v.full().T for k, v in zip(QUANTITIES, outputs)}


def _with_foot_offsets(built: InverseProblem, nominal: dict) -> dict:
    """The nominal quantities with each foot's path (its ``foot_position`` and ``foot_rotation``) moved by the
    offsets of the problem's ``goals.foot_path`` (paper 000's target; the term's weight stays
    ``inverse.weights.foot_path``); unchanged without that goal."""
    goal = next((g for g in built.problem.goals if isinstance(g, FootPath)), None)
    if goal is None:
        return nominal
    frames, feet, model, trial = built.times.size, built.curves.feet, built.model, built.trial
    offsets = goal.offsets_for(model, trial, built.problem.mass_kg * GRAVITY, built.times,
                               threshold_n=built.problem.event_threshold_n, spec=built.problem.filter)
    q = built.frame_inputs(built.x0)[:, :model.n]
    direction = direction_of(model, built.times, q, trial, built.problem.affected_side)
    positions = nominal["foot_position"].reshape(frames, len(feet), 3).copy()
    rotations = nominal["foot_rotation"].reshape(frames, len(feet), 3, 3).copy()  # row-major ground←calcaneus
    for j, foot in enumerate(feet):
        positions[:, j], rotations[:, j] = shifted_path(positions[:, j], rotations[:, j], built.loaded[:, j] > 0,
                                                        offsets, foot, direction)
    return {**nominal, "foot_position": positions.reshape(frames, -1), "foot_rotation": rotations.reshape(frames, -1)}


# ---- the solution --------------------------------------------------------------------------------------------

@dataclass
class InverseSolution:
    """The optimized curves at the frames (q rad / m, q̇, q̈; ground reactions per foot), their inverse dynamics,
    the cost and its terms, and the solver's figures."""

    setup: InverseProblem
    coefficients: np.ndarray
    times: np.ndarray
    q: np.ndarray
    u: np.ndarray
    a: np.ndarray
    reactions: dict  # foot -> FootReaction (force N, CoP m nan unloaded, free moment N·m), ground frame
    tau: np.ndarray  # frames × n generalized forces (N·m / N), pelvis rows = residual loads
    status: str
    success: bool
    iterations: int
    evaluations: int
    objective: float
    terms: dict
    solve_seconds: float
    solver: str

    @classmethod
    def from_coefficients(cls, setup: InverseProblem, c, run: dict, seconds: float, weights=None):
        x = setup.frame_inputs(c)
        n = setup.model.n
        tau = setup.frame_quantities.map(setup.times.size)(x.T, setup.parameters(weights).T)[0].full().T
        r = setup.residuals(c, weights).reshape(setup.times.size, -1)
        terms = {k: float(np.sum(r[:, setup.rows[k]] ** 2)) for k in setup.rows if k != "total"}
        return cls(setup, np.asarray(c, float), setup.times, x[:, :n], x[:, n:2 * n], x[:, 2 * n:3 * n],
                   _reactions(setup, x[:, 3 * n:]), tau, run["status"], run["success"], run["iterations"],
                   run["evaluations"], float(sum(terms.values())), terms, seconds,
                   run.get("solver", setup.problem.inverse.solver))

    @property
    def model(self) -> Model:
        return self.setup.model

    @property
    def warnings(self) -> list:
        """Why the result may not be trusted (the build's warnings; a solve that did not converge)."""
        return list(self.setup.warnings) + ([] if self.success else [f"the solver stopped: {self.status}"])

    @property
    def problem(self) -> Problem:
        return self.setup.problem

    def motion(self) -> mechanics.Motion:
        return mechanics.Motion(self.times, self.model.coordinate_names, self.q, self.reactions,
                                self.problem.affected_side, self.u, self.a, self.setup.floor_velocity)

    def nominal(self) -> InverseSolution:
        """The nominal fit as a solution (the inverse formulation's own baseline)."""
        run = {"status": "nominal fit", "success": True, "iterations": 0, "evaluations": 0, "solver": "none"}
        return InverseSolution.from_coefficients(self.setup, self.setup.x0, run, 0.0)

    def knee_moments(self) -> dict:
        """External KAM/KFM (N·m) of the affected leg at the frames: pre (the trial's ID), sim_pre (the nominal fit)
        and post (the design)."""
        side = self.problem.affected_side
        pre = trial_knee_moments(self.model, self.setup.trial, self.times, self.problem.filter, side)
        post = mechanics.external_knee_moments_from_forces(self.model, self.tau, side)
        base = mechanics.external_knee_moments_from_forces(self.model, self.nominal().tau, side)
        return {"kam_pre": pre["kam"], "kam_post": post["kam"], "kfm_pre": pre["kfm"], "kfm_post": post["kfm"],
                "kam_sim_pre": base["kam"], "kfm_sim_pre": base["kfm"]}

    def peaks(self) -> dict:
        """First/second peaks (N·m) over the affected stance: ``pre`` (trial), ``nominal`` and ``post``."""
        moments, (hs, to) = self.knee_moments(), self.setup.stance
        out = {}
        for m in ("kam", "kfm"):
            pre, base, post = (list(mechanics.peaks(self.times, moments[f"{m}_{k}"], hs, to))
                               for k in ("pre", "sim_pre", "post"))
            out[m] = {"pre": pre, "nominal": base, "post": post}
        return out

    def peak_phases(self) -> dict:
        """Where in the affected stance (% of heel strike → toe-off) each KAM and KFM peak of :meth:`peaks` lies:
        ``pre`` (the trial) and ``post``."""
        moments, (hs, to) = self.knee_moments(), self.setup.stance
        return {m: {k: list(mechanics.peak_phases(self.times, moments[f"{m}_{k}"], hs, to)) for k in ("pre", "post")}
                for m in ("kam", "kfm")}

    def residual_loads(self) -> dict:
        """The design's pelvis residual loads (:func:`consistency.trial_residuals` form: RMS and peak, N and N·m)
        and their RMS change from the nominal fit."""
        p = self.problem
        out = trial_residuals(self.model, self.times, self.tau, p.mass_kg * GRAVITY, p.height_m)
        out["method"] = "inverse dynamics of the design's curves with its ground reactions; pelvis rows"
        index = [self.model.coordinate_index(c) for c in PELVIS_TRANSLATIONS + PELVIS_ROTATIONS]
        change = self.tau[:, index] - self.nominal().tau[:, index]
        out["change_rms_n"] = float(np.sqrt(np.mean(change[:, :3] ** 2)))
        out["change_rms_nm"] = float(np.sqrt(np.mean(change[:, 3:] ** 2)))
        return out

    def quantities(self) -> dict:
        """Per frame: ``tau`` (n; N·m / N), ``foot_position`` (3 per foot, m, ground frame), ``foot_rotation`` (9
        per foot, row-major ground←calcaneus), ``trunk_rotation`` (9) and ``cop_in_foot`` (x, z per foot, m,
        calcaneus frame) of the design — the quantities the reality penalties are changes of."""
        x, p = self.setup.frame_inputs(self.coefficients), self.setup.parameters()
        outputs = self.setup.frame_quantities.map(self.times.size)(x.T, p.T)
        return {k: v.full().T for k, v in zip(QUANTITIES, outputs)}

    def reality(self) -> dict:
        """RMS change from the nominal of each reality term (papers' units: mm, deg, N, N·m; unweighted)."""
        nominal = self.setup.parameters({k: 1.0 for k in WEIGHT_KEYS})
        x = self.setup.frame_inputs(self.coefficients)
        r = self.setup.frame_function.map(self.times.size)(x.T, nominal.T)[0].full().T
        rms = lambda key: float(np.sqrt(np.mean(r[:, self.setup.rows[key]] ** 2)))  # noqa: E731
        return {k: rms(k) for k in WEIGHT_KEYS}

    def headline(self) -> str:
        """The result line: status, iterations, times; the KAM and KFM peaks against the nominal fit (the
        formulation without the design) and paper 004's outcome against it, the KAM against the measured trial."""
        peaks = self.peaks()
        fmt = lambda p, a, b: f"{p[a][0]:.1f}/{p[a][1]:.1f} → {p[b][0]:.1f}/{p[b][1]:.1f} N·m"  # noqa: E731
        versus = {f"{m}_peaks_nm": {"pre": peaks[m]["nominal"], "post": peaks[m]["post"]} for m in peaks}
        verdict = outcome_words(paper_outcome(versus), "the nominal fit") if self.success else \
            f"no solution ({self.status}): the outputs are the solver's last iterate, not a result"
        return (f"{self.status} after {self.iterations} iterations in {self.solve_seconds:.1f} s "
                f"(build {self.setup.build_seconds:.1f} s, {self.solver}); against the nominal fit: KAM "
                f"{fmt(peaks['kam'], 'nominal', 'post')}, KFM {fmt(peaks['kfm'], 'nominal', 'post')}; {verdict}; "
                f"against the measured trial: KAM {fmt(peaks['kam'], 'pre', 'post')}")

    def summary(self) -> dict:
        """summary.json: the collocation solve's keys (status, peaks, paper_outcome, analysis, outcome,
        floor_velocity_m_s, ...) plus ``formulation``, ``fit_rms``, ``residual_loads``, ``reality_rms`` and
        ``nominal`` (the baseline)."""
        peaks, p = self.peaks(), self.problem
        change = lambda a, b: [100.0 * (y - x) / abs(x) if x else float("nan") for x, y in zip(a, b)]  # noqa: E731
        measured = {f"{m}_peaks_nm": {"pre": peaks[m]["pre"], "post": peaks[m]["post"],
                                      "change_pct": change(peaks[m]["pre"], peaks[m]["post"])} for m in peaks}
        versus = {f"{m}_peaks_nm": {"pre": peaks[m]["nominal"], "post": peaks[m]["post"]} for m in peaks}
        return {
            "formulation": "inverse",
            "status": "success" if self.success else self.status,
            "warnings": self.warnings,
            "solver_status": self.status,
            "solver": self.solver,
            "iterations": self.iterations,
            "function_evaluations": self.evaluations,
            "objective": self.objective,
            "objective_terms": self.terms,
            **measured,
            "peak_phases_pct_stance": self.peak_phases(),
            "paper_outcome": {"reference": "simulated_baseline", **paper_outcome(versus),
                              "vs_measured": paper_outcome(measured)},
            "nominal": {"kam_peaks_nm": peaks["kam"]["nominal"], "kfm_peaks_nm": peaks["kfm"]["nominal"],
                        "what": "the fit of the trial's curves: the same formulation without the design"},
            "fit_rms": self.setup.fit_rms,
            "reality_rms": self.reality(),
            "residual_loads": self.residual_loads(),
            "floor_velocity_m_s": [float(v) for v in self.setup.floor_velocity],
            "window_s": [self.setup.start, self.setup.end],
            "stance_s": [float(t) for t in self.setup.stance],
            "frames": int(self.times.size),
            "design_variables": int(self.coefficients.size),
            "build_seconds": self.setup.build_seconds,
            "solve_seconds": self.solve_seconds,
            "versions": versions(),
            "problem_hash": problem_hash(p),
        }

    def write(self, out: str | os.PathLike, overwrite: bool = False) -> Path:
        """The outputs of a collocation solve (states.sto, grf.mot, knee_moments.sto, summary.json, model.xml,
        problem.json, trial_states.sto, trial_grf.mot) plus coefficients.npz, into the folder ``out`` (created;
        refused when it holds earlier outputs, unless ``overwrite``). Returns the folder."""
        out = Path(out)
        check_output_folder(out, overwrite)
        out.mkdir(parents=True, exist_ok=True)
        model, p = self.model, self.problem
        write_states(out / "states.sto", model, self.times, self.q, self.u)
        write_grf(out, self.times, {f: (r.force, r.cop, r.free_moment) for f, r in self.reactions.items()})
        write_knee_moments(out / "knee_moments.sto", self.times, self.knee_moments(), p)
        write_model_and_problem(out, model, p)
        pre = _trial_motion(self.setup)
        write_trial(out, model, pre)
        np.savez(out / "coefficients.npz", coefficients=self.coefficients, nominal=self.setup.x0,
                 names=np.array(self.setup.curves.names()), times=self.times)
        summary = self.summary()
        peaks = self.peaks()
        post = {m: peaks[m]["post"] for m in ("kam", "kfm")}  # the solve's own peaks, stated once
        summary["analysis"] = analysis_or_error(model, pre, self.motion(), p,
                                                {m: peaks[m]["pre"] for m in ("kam", "kfm")}, post)
        nominal = self.nominal()
        nominal_analysis = analysis_or_error(model, nominal.motion(), self.motion(), p,
                                             {m: peaks[m]["nominal"] for m in ("kam", "kfm")}, post)
        summary["outcome"] = {
            "vs_measured": outcome({f"{m}_peaks_nm": {"pre": peaks[m]["pre"], "post": peaks[m]["post"]}
                                    for m in ("kam", "kfm")}, summary["analysis"]),
            "vs_simulated": outcome({f"{m}_peaks_nm": {"pre": peaks[m]["nominal"], "post": peaks[m]["post"]}
                                     for m in ("kam", "kfm")}, nominal_analysis)}
        summary["nominal"]["analysis"] = nominal_analysis
        (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
        return out


def _reactions(setup: InverseProblem, g: np.ndarray) -> dict:
    """Per foot the FootReaction of the ground-reaction curves (zero force and nan CoP on unloaded frames)."""
    out = {}
    for j, foot in enumerate(setup.curves.feet):
        on = setup.loaded[:, j]
        block = g[:, 6 * j:6 * j + 6]
        force = block[:, 0:3] * on[:, None]
        cop = np.column_stack([block[:, 3], np.full(len(on), setup.cop_height[j]), block[:, 4]])
        cop[on == 0] = np.nan
        free = np.zeros((len(on), 3))
        free[:, 1] = block[:, 5] * on
        out[foot] = FootReaction(foot, setup.times, force, cop, free)
    return out


def _trial_motion(setup: InverseProblem) -> mechanics.Motion:
    p = setup.problem
    q, qd, qdd = trial_kinematics(setup.trial, setup.model, setup.times, p.filter)
    return mechanics.Motion(setup.times, setup.model.coordinate_names, q, trial_reactions(setup.trial, setup.times),
                            p.affected_side, qd, qdd, setup.floor_velocity)

