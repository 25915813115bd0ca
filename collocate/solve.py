"""Set up and solve a :class:`~collocate.problem.Problem`: load the model (importing an .osim on the fly) and the
trial, choose the window and mesh, build the tracking OCP (reference, weights, bounds, initial guess), transcribe
it, run Ipopt, and hand the result to :mod:`collocate.solution` for outputs.
"""

from __future__ import annotations

import os
import resource
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np


from .consistency import describe_trial_residuals, trial_residuals
from .model import Model, load_model
from .problem import Problem
from .transcription import GRAVITY, Transcription, TrackingOCP, transcribe

#: Ipopt defaults (Moco's: convergence and constraint tolerance 1e-4); MUMPS without its own scaling/permuting
#: halved linear-solver time in the feasibility prototype (performance-notes.md). No NLP rescaling by Ipopt: the
#: transcription scales every variable and row itself, and Ipopt's gradient-based rescaling on top of it made
#: OpenCap unfiltered walking4 wander (91 iterations, objective up to 400; 27 without), leaving the other eleven
#: shared trials as they were (benchmarks/solve.py --trials all, docs/benchmarks.md).
IPOPT_DEFAULTS = {"tol": 1e-4, "constr_viol_tol": 1e-4, "max_iter": 1000, "mu_strategy": "adaptive",
                  "linear_solver": "mumps", "mumps_permuting_scaling": 0, "mumps_scaling": 0,
                  "nlp_scaling_method": "none", "hessian_approximation": "exact", "print_level": 5}
FOOT_BODY = {"right": "calcn_r", "left": "calcn_l"}
SIDE_SUFFIX = {"right": "r", "left": "l"}
UNBOUNDED = 10.0  # rad or m: the box used for coordinates without a range


@dataclass
class Setup:
    """Everything prepared from a problem before the NLP: model, trial, window, pre-simulation inverse dynamics."""

    problem: Problem
    model: Model
    trial: object
    start: float  # s
    end: float  # s
    intervals: int
    knee_moments_pre: dict  # "time" (s), "kam"/"kfm" (N·m, external) of the affected leg over the window
    kfm_peak_nm: float
    ocp: TrackingOCP
    notes: list = field(default_factory=list)
    contact_calibration: object = None  # a ContactCalibration when the problem asks for one
    trial_residuals: dict = field(default_factory=dict)  # consistency.trial_residuals of the trial over the window


def load_problem_model(problem: Problem) -> Model:
    """The problem's model: an MJCF, or an .osim imported with the problem's import options."""
    if str(problem.model).lower().endswith(".osim"):
        from .osim_import import import_osim

        report = import_osim(problem.model, **problem.import_options)
        return load_model(report.mjcf)
    return load_model(problem.model)


def trial_kinematics(trial, model: Model, times, problem: Problem):
    """q, q̇, q̈ (len(times) × n, rad/m) of the model's coordinates from the trial; absent coordinates are 0."""
    present = [c for c in model.coordinate_names if c in trial.coordinate_names]
    kin = trial.kinematics(times, present, cutoff_hz=problem.filter_cutoff_hz, order=problem.filter_order)
    out = [np.zeros((len(times), model.n)) for _ in range(3)]
    for k, name in enumerate(present):
        i = model.coordinate_index(name)
        out[0][:, i], out[1][:, i], out[2][:, i] = kin.q[:, k], kin.qdot[:, k], kin.qddot[:, k]
    return tuple(out)


def trial_motion(model: Model, trial, times, problem: Problem):
    """The trial as an :class:`~collocate.analysis.Motion` on the model's coordinates (absent ones at 0)."""
    from .analysis import Motion

    q, qd, qdd = trial_kinematics(trial, model, times, problem)
    feet = {side: trial.ground_reaction(side, times) for side in trial.feet}
    return Motion(np.asarray(times, float), model.coordinate_names, q, feet, problem.affected_side, qd, qdd)


def measured_wrenches(trial, times) -> dict:
    """Measured ground reactions as body wrenches (ground frame) on each foot's calcaneus, on ``times``: force
    at the CoP plus free moment, zero while the foot is unloaded (CoP undefined)."""
    from .analysis import Motion, foot_wrenches

    times = np.asarray(times, float)
    feet = {side: trial.ground_reaction(side, times) for side in trial.feet}
    side = next(iter(feet))
    return foot_wrenches(Motion(times, (), np.zeros((len(times), 0)), feet, side))


def inverse_dynamics_of_trial(model: Model, trial, times, problem: Problem) -> np.ndarray:
    """Generalized forces (len(times) × n; N·m / N) of the trial's motion with its measured ground reactions."""
    q, qd, qdd = trial_kinematics(trial, model, times, problem)
    return model.inverse_dynamics(q, qd, qdd, measured_wrenches(trial, times))


def knee_moments_of_trial(model: Model, trial, times, problem: Problem, generalized_forces=None) -> dict:
    """External KAM and KFM (N·m) of the affected leg from the trial's inverse dynamics at ``times`` (computed,
    or given as ``generalized_forces``, len(times) × n). Without a ``knee_adduction`` coordinate (an .osim
    imported without --add-knee-dofs) the KAM is the ground reactions' frontal moment about the knee centre
    (:func:`analysis.grf_knee_adduction_moment`), as the baseline reports."""
    from . import analysis

    tau = inverse_dynamics_of_trial(model, trial, times, problem) if generalized_forces is None else generalized_forces
    return analysis.knee_moments_of(model, tau, trial_motion(model, trial, times, problem), problem.affected_side)


def _effort_weights(problem: Problem, model: Model, kfm_peak_nm: float) -> np.ndarray:
    weights = []
    for a in model.actuators:
        factor = problem.effort.factors.get(a.name, 1.0)
        if factor == "kfm_rule":
            factor = (100.0 / kfm_peak_nm) ** 2
        weights.append(problem.effort.weight * float(factor))
    return np.asarray(weights)


def _tracking_weights(problem: Problem, model: Model) -> tuple[np.ndarray, np.ndarray]:
    wq, wu = np.zeros(model.n), np.zeros(model.n)
    for group in problem.tracking:
        for name in group.coordinates:
            i = model.coordinate_index(name)
            wq[i], wu[i] = group.weight, group.weight * group.velocity_factor
    return wq, wu


def _bounds_function(problem: Problem, model: Model, reference):
    """q_bounds(times) -> (lower, upper): the model's ranges intersected with the problem's absolute and
    data-relative bounds (rad / m)."""
    lo = np.array([c.range[0] if c.range else -UNBOUNDED for c in model.coordinates])
    hi = np.array([c.range[1] if c.range else UNBOUNDED for c in model.coordinates])

    def q_bounds(times):
        q_ref = reference(times)[0]
        lower, upper = np.tile(lo, (len(times), 1)), np.tile(hi, (len(times), 1))
        for b in problem.bounds:
            i = model.coordinate_index(b.coordinate)
            base = q_ref[:, i] if b.relative else 0.0
            lower[:, i] = np.maximum(lower[:, i], base + b.lower)
            upper[:, i] = np.minimum(upper[:, i], base + b.upper)
        return lower, np.maximum(upper, lower)

    return q_bounds


def _measured_grf(trial, model: Model):
    """measured_grf(times) -> (len, 3, nfeet) ground reaction forces (N, ground frame) of the model's feet."""
    return lambda times: np.stack([trial.ground_reaction(side, times).force for side in model.feet], axis=2)


def prepare(problem: Problem) -> Setup:
    """Load and check everything a solve needs (problem-file stages 2 and 3); build the tracking OCP."""
    from . import analysis
    from .problem_file import check_against_trial, load_problem_trial, problem_error, resolve

    model = load_problem_model(problem)
    if not problem.resolved:
        problem = resolve(problem, model)
    trial = load_problem_trial(problem)
    start, end = check_against_trial(problem, trial)
    intervals = max(1, int(round((end - start) / problem.mesh_interval_s)))
    grid = np.linspace(start, end, 10 * intervals + 1)
    floor_velocity = _floor_velocity(problem, model, trial, grid)
    calibration = None
    if problem.calibrate_contact:
        times = np.linspace(start, end, 2 * intervals + 1)  # half the mesh interval
        model, calibration = calibrate_contact(problem, model, trial, times, floor_velocity)
    reference = lambda times: trial_kinematics(trial, model, times, problem)  # noqa: E731
    tau = inverse_dynamics_of_trial(model, trial, grid, problem)
    moments = knee_moments_of_trial(model, trial, grid, problem, tau)
    residuals = trial_residuals(model, grid, tau, problem.mass_kg * GRAVITY, problem.height_m)
    hs, to = _stance_in(trial.events(problem.affected_side, problem.event_threshold_n).stances(), start, end)
    kfm_peaks = analysis.peaks(grid, moments["kfm"], hs, to)
    kfm_peak = max(kfm_peaks)
    uses_rule = "kfm_rule" in problem.effort.factors.values()
    if uses_rule and not kfm_peak > 0:
        raise problem_error(problem, "goals.effort.factors", f"the trial's peak external knee flexion moment is "
                            f"{kfm_peak:.3g} N·m; the kfm_rule needs a positive peak")
    wq, wu = _tracking_weights(problem, model)
    ocp = TrackingOCP(model=model, start=start, end=end, intervals=intervals, scheme=problem.transcription,
                      reference=reference, weight_q=wq, weight_u=wu,
                      effort_weight=_effort_weights(problem, model, kfm_peak),
                      q_bounds=_bounds_function(problem, model, reference),
                      guess_excitation=_guess_excitation(problem, model, trial), mass_kg=problem.mass_kg,
                      grf_weight=problem.grf_tracking_weight, measured_grf=_measured_grf(trial, model),
                      floor_velocity=floor_velocity, e_bounds=_kfm_ceiling(problem, model, (hs, to), kfm_peaks))
    pre = {"time": grid, "kam": moments["kam"], "kfm": moments["kfm"], "stance": (hs, to)}
    return Setup(problem, model, trial, start, end, intervals, pre, kfm_peak, ocp, contact_calibration=calibration,
                 trial_residuals=residuals)


def calibrate_contact(problem: Problem, model: Model, trial, times, floor_velocity):
    """(calibrated model, ContactCalibration): the spheres fitted to the trial's IK and vertical GRF at ``times``
    (s), the floor moving at ``floor_velocity`` (3,) m/s (:mod:`collocate.contact_calibration`)."""
    from .contact_calibration import fit_sphere_offsets, with_sphere_offsets

    q, qd, _ = trial_kinematics(trial, model, times, problem)
    horizontal, vertical = problem.calibration_max_offset_m
    calibration = fit_sphere_offsets(model, q, qd, _measured_grf(trial, model)(times), problem.mass_kg * GRAVITY,
                                     floor_velocity, max_horizontal_m=horizontal, max_vertical_m=vertical,
                                     regularization=problem.calibration_regularization)
    return with_sphere_offsets(model, calibration.offsets), calibration


def _floor_velocity(problem: Problem, model: Model, trial, times) -> np.ndarray:
    """The walking surface's velocity (m/s, ground frame): given, detected ("auto"), or at rest."""
    from . import analysis

    if problem.belt_velocity is None:
        return np.zeros(3)
    if problem.belt_velocity == "auto":
        return analysis.belt_velocity(model, trial_motion(model, trial, times, problem), problem.event_threshold_n)
    return np.asarray(problem.belt_velocity, float)


def _guess_excitation(problem: Problem, model: Model, trial):
    """guess(times) -> excitations (len × na): ID torque / optimal force (or zero), chosen actuators zero."""
    index = {a.name: j for j, a in enumerate(model.actuators)}
    force = np.array([a.optimal_force for a in model.actuators])
    coord_of = [model.coordinate_index(a.coordinate) for a in model.actuators]

    def guess(times):
        if problem.initial_excitations == "zero":
            return np.zeros((len(times), len(force)))
        e = inverse_dynamics_of_trial(model, trial, times, problem)[:, coord_of] / force
        for name in problem.zero_initial_excitations:
            e[:, index[name]] = 0.0
        return e

    return guess


#: excitation: ``bounds.knee_flexion_moment_max_pct`` is tightened by this much so that Ipopt's bound relaxation
#: (bound_relax_factor 1e-8) cannot put the moment above the limit (it did by 2e-6 N·m without it)
KFM_BOUND_MARGIN = 1e-7


def _kfm_ceiling(problem: Problem, model: Model, stance: tuple[float, float], kfm_peaks_nm):
    """e_bounds(times) for ``bounds.knee_flexion_moment_max_pct``, or None when it is off: the affected knee's
    external flexion moment −s·F·e (s = the knee_angle coordinate's flexion sign, F = the actuator's optimal
    force, N·m) at most peak + (pct − 100) % of |peak| in each half of the stance, with the trial's peaks (N·m)
    of those halves; no bound outside the stance."""
    from . import analysis
    from .problem_file import problem_error

    if problem.kfm_max_pct is None:
        return None
    side = problem.affected_side
    coordinate = f"knee_angle_{analysis.SUFFIX[side]}"
    actuators = [j for j, a in enumerate(model.actuators) if a.coordinate == coordinate]
    if not actuators:
        raise problem_error(problem, "bounds.knee_flexion_moment_max_pct",
                            f"the model has no actuator on {coordinate} to bound")
    j, force = actuators[0], model.actuators[actuators[0]].optimal_force
    sign = analysis.coordinate_sign(model, coordinate, side, "flexion")
    ceilings = [p + (problem.kfm_max_pct - 100.0) / 100.0 * abs(p) for p in kfm_peaks_nm]  # N·m
    hs, to = stance
    mid = 0.5 * (hs + to)

    def e_bounds(times):
        times = np.asarray(times, float)
        lo, hi = -np.ones((times.size, len(model.actuators))), np.ones((times.size, len(model.actuators)))
        ceiling = np.full(times.size, np.inf)
        ceiling[(times >= hs) & (times <= mid)] = ceilings[0]
        second = (times >= mid) & (times <= to)
        ceiling[second] = np.minimum(ceiling[second], ceilings[1])
        limit = ceiling / force - KFM_BOUND_MARGIN  # excitation of the largest allowed moment
        if sign > 0:  # KFM = −F·e ≤ ceiling  ⇔  e ≥ −ceiling / F
            lo[:, j] = np.maximum(-1.0, -limit)
        else:
            hi[:, j] = np.minimum(1.0, limit)
        return lo, hi

    return e_bounds


def _stance_in(stances, start, end) -> tuple[float, float]:
    """The stance (heel strike, toe-off; s) that lies in the window [start, end]."""
    for hs, to in stances:
        if hs >= start - 1e-9 and to <= end + 1e-9:
            return hs, to
    return start, end


@dataclass
class IpoptResult:
    """What Ipopt returned: scaled solution vector, status text, success flag, iterations, timings (s)."""

    x: np.ndarray
    status: str
    success: bool
    iterations: int
    solve_seconds: float
    objective: float
    stats: dict
    setup_seconds: float = 0.0  # building the nlpsol (Ipopt interface, derivative functions)
    timing: dict = field(default_factory=dict)  # Ipopt's timing statistics (collocate.profile.ipopt_timing)


def run_ipopt(tr: Transcription, options: dict | None = None, log_file: str | os.PathLike | None = None,
              print_time: bool = False) -> IpoptResult:
    """Solve the transcribed NLP with Ipopt (exact Hessian by default). With a ``log_file`` the full Ipopt log,
    timing statistics included, is written there and read back into ``IpoptResult.timing``."""
    from .profile import ipopt_timing

    # MUMPS's BLAS (CasADi's OpenBLAS, loaded with the Ipopt plugin) threads spin on this machine's 2 cores: one
    # BLAS thread made the RCNL trapezoidal solve 1.40 s instead of 1.62-1.87 s. Set before the first Ipopt of
    # the process (OpenBLAS reads it when it loads); an explicit OPENBLAS_NUM_THREADS wins.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    ipopt = {**IPOPT_DEFAULTS, **(options or {})}
    if log_file is not None:
        ipopt["output_file"] = os.fspath(log_file)
        ipopt["file_print_level"] = 5
        ipopt.setdefault("print_timing_statistics", "yes")
    t_setup = time.perf_counter()
    solver = ca.nlpsol("solver", "ipopt", tr.nlp, {**tr.derivatives, "ipopt": ipopt, "print_time": print_time})
    t0 = time.perf_counter()
    sol = solver(x0=tr.x0, lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
    elapsed = time.perf_counter() - t0
    stats = solver.stats()
    return IpoptResult(np.array(sol["x"]).ravel(), stats.get("return_status", "unknown"),
                       bool(stats.get("success", False)), int(stats.get("iter_count", -1)), elapsed,
                       float(sol["f"]), stats, t0 - t_setup, ipopt_timing(log_file) if log_file else {})


def peak_memory_mb() -> float:
    """Peak resident memory of this process (MB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


DEFAULT_THREADS = max(1, min(4, os.cpu_count() or 1))


def _trapezoidal_warm_start(setup: Setup, tr: Transcription, options: dict, parallel: str, threads: int,
                            compile_kernels: bool = False):
    """Initial guess for Hermite–Simpson: the trapezoidal solution on the same mesh with q̈ re-derived from q̇,
    midpoints by the scheme's interpolants (cubic Hermite for q and q̇, linear for q̈ and e). Its solve time is
    added to the HS time."""
    from dataclasses import replace

    from .consistency import midpoint_states

    t0 = time.perf_counter()
    trap = transcribe(replace(setup.ocp, scheme="trapezoidal"), parallel=parallel, threads=threads,
                      compile_kernels=compile_kernels)
    first = run_ipopt(trap, {**options, "print_level": 0})
    tr.warm_start_seconds = time.perf_counter() - t0
    if not first.success:
        return tr.x0
    v = trap.unpack(first.x)
    # the trapezoidal rule constrains only q̈_k + q̈_{k+1}, so its q̈ can carry a free odd–even zig-zag (OpenCap
    # walking1: ±260 rad/s²) that the Hermite midpoint q̇ would amplify (HS cost 18.6 at the start instead of
    # 8.6, then 470+ cycling iterations), while linear midpoint q̇ break the midpoint defects (diverged). So
    # q̈ is re-derived from q̇ (central differences) at mesh points and midpoints follow the scheme from it.
    v["a"] = np.gradient(v["u"], trap.times, axis=0)
    _, qm, um, am, em = midpoint_states(trap.times, v["q"], v["u"], v["a"], v["e"])
    blocks = []
    for name, mid in (("q", qm), ("u", um), ("a", am), ("e", em)):
        full = np.empty((tr.times.size, v[name].shape[1]))
        full[0::2], full[1::2] = v[name], mid
        blocks.append(full)
    return np.clip(np.hstack(blocks) / tr.scale, tr.lbx.reshape(tr.times.size, -1), tr.ubx.reshape(tr.times.size, -1)).ravel()


def solve(problem: Problem, output_dir: str | os.PathLike | None = None, *, parallel: str = "thread",
          threads: int = DEFAULT_THREADS, verbose: bool = True, warm_start: bool = True,
          compile_kernels: bool = False, profile: bool = False):
    """Solve ``problem``; write the outputs to ``output_dir`` when given. Returns a :class:`Solution`.

    Hermite–Simpson starts from the trapezoidal solution on the same mesh (``warm_start``): from the IK guess
    it took 80–160 iterations on real data, against 9–48 for trapezoidal. ``compile_kernels``: evaluate the
    per-point derivative kernels as compiled C, built once per model and cached (:mod:`collocate.kernels`).
    ``profile``: print where the time went (:mod:`collocate.profile`; always in ``Solution.profile``)."""
    from .profile import build_profile, format_profile
    from .solution import Solution, write_outputs

    t0 = time.perf_counter()
    setup = prepare(problem)
    t1 = time.perf_counter()
    tr = transcribe(setup.ocp, parallel=parallel, threads=threads, compile_kernels=compile_kernels)
    stages = {"problem and data": t1 - t0, "transcription": time.perf_counter() - t1}
    if verbose:
        if setup.contact_calibration is not None:
            print(setup.contact_calibration.describe())
        print(describe_trial_residuals(setup.trial_residuals))
        print(tr.describe())
    out = Path(output_dir) if output_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    options = dict(problem.solver)
    if not verbose:
        options.setdefault("print_level", 0)
    if setup.ocp.scheme == "hermite-simpson" and warm_start:
        tr.x0 = _trapezoidal_warm_start(setup, tr, options, parallel, threads, compile_kernels)
    with tempfile.TemporaryDirectory() as scratch:
        log = out / "ipopt.log" if out is not None else Path(scratch) / "ipopt.log"
        result = run_ipopt(tr, options, log)
    stages["solver setup"] = result.setup_seconds
    timings = build_profile(stages, result.stats, result.solve_seconds, result.iterations, result.timing,
                            tr.warm_start_seconds)
    result.solve_seconds += tr.warm_start_seconds
    solution = Solution.from_result(setup, tr, result, sum(stages.values()), peak_memory_mb(), timings)
    if out is not None:
        write_outputs(solution, out)
    if verbose:
        print(solution.headline())
    if profile:
        print(format_profile(timings))
    return solution


def solve_problem(problem, output_dir=None, overrides=(), **options):
    """``collocate.solve``: solve a :class:`Problem` or a problem file (path, with optional ``--set``-style
    ``overrides``); outputs go to ``output_dir`` when given. Returns the :class:`~collocate.solution.Solution`."""
    if not isinstance(problem, Problem):
        from .problem_file import load_problem

        problem = load_problem(problem, overrides)
    return solve(problem, output_dir, **options)
