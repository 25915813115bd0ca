"""The direct-collocation formulation (paper 004): a :class:`~collocate.problem.Problem` resolved against its model
and trial, transcribed, inspectable, then solved.

:func:`build` loads the model (importing an .osim on the fly) and the trial, checks the problem against both,
chooses the window and mesh, calibrates the contact when asked, computes the trial's reference quantities (its
inverse dynamics, knee moments and pelvis residuals), binds the goals and bounds to them and transcribes the
tracking OCP. The :class:`CollocationProblem` it returns prints its sizes, goals and bounds (``print(built)``);
:meth:`CollocationProblem.solve` runs Ipopt and writes the outputs (:mod:`collocate.formulations.solution`).

A formulation is anything with this shape (docs/architecture.md): ``build(problem) -> built`` with
``built.describe()`` and ``built.solve(output_dir) -> Solution``.
"""

from __future__ import annotations

import copy
import functools
import os
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..gait import mechanics, trust
from ..problem.bounds import BoundContext
from .consistency import describe_trial_residuals, trial_residuals
from ..model.contact_calibration import fit_sphere_offsets, with_sphere_offsets
from ..conventions import GRAVITY, PELVIS_ROTATIONS, PELVIS_TRANSLATIONS
from ..data import DataWarning
from ..errors import DataError, display_path
from ..problem.goals import GoalContext
from .ipopt import peak_memory_mb, progress_line, run_ipopt
from ..model.model import Model
from ..problem.description import Problem, without_knee_penalties
from ..problem.file import (check_against_trial, load_problem_model, load_problem_trial, problem_error, resolve,
                            transient_warnings)
from .profile import build_profile, format_profile
from ..gait.reference import (kinematic_knee_moments, measured_foot_cops, measured_foot_forces, mid_single_support,
                         trial_excitations, trial_inverse_dynamics, trial_kinematics, trial_knee_moments,
                         trial_motion, trial_pelvis_loads)
from .schemes import scheme
from .solution import Solution, check_output_folder, load_points, write_outputs
from .transcription import Transcription, TrackingOCP, transcribe

DEFAULT_THREADS = max(1, min(4, os.cpu_count() or 1))
#: a mesh this many times finer than the problem's samples the trial's knee moments (the kfm_rule's peak, "pre")
REFERENCE_GRID_FACTOR = 10
#: the kinematics-implied knee moments use every this-th sample of the reference grid (half the mesh interval)
KINEMATIC_GRID_STEP = 5
#: s: without a filter, mid single support starts and ends this long from the other foot's contacts
KINEMATIC_MARGIN_S = 0.05


@dataclass
class CollocationProblem:
    """A problem resolved against its model and trial and transcribed (Moco's ``MocoProblemRep`` with its
    transcription): everything a solve needs, inspectable before :meth:`solve`.

    ``knee_moments_pre``: ``time`` (s) and the external ``kam``/``kfm`` (N·m) of the affected leg from the trial's
    inverse dynamics over the window on a grid :data:`REFERENCE_GRID_FACTOR` times finer than the mesh, and the
    affected ``stance`` (heel strike, toe-off; s); ``kfm_peak_nm``: the larger of its two KFM peaks."""

    problem: Problem
    model: Model
    trial: object
    start: float  # s
    end: float  # s
    intervals: int
    knee_moments_pre: dict
    kfm_peak_nm: float
    ocp: TrackingOCP
    transcription: Transcription
    stages: dict  # build stage → wall s
    contact_calibration: object = None  # a ContactCalibration when the problem asks for one
    trial_residuals: dict = field(default_factory=dict)  # consistency.trial_residuals of the trial over the window
    parallel: str = "thread"
    threads: int = DEFAULT_THREADS
    compile_kernels: bool | str | None = None  # model.kernels.kernel_mode
    warnings: list = field(default_factory=list)  # why a result may not be trusted (trial data, filter transient)

    @property
    def build_seconds(self) -> float:
        return sum(self.stages.values())

    def sizes(self) -> dict:
        """Variables, constraints, points, nonzeros of the NLP (:meth:`Transcription.sizes`)."""
        return self.transcription.sizes()

    def describe(self) -> str:
        """What will be solved: problem, model, window, mesh, NLP sizes, goals with weights, bounds."""
        p = self.problem
        lines = [f"problem {p.name}: {p.affected_side} leg, window {self.start:.3f}–{self.end:.3f} s "
                 f"({self.intervals} intervals of {p.mesh_interval_s * 1000:g} ms), {self.model!r}",
                 self.transcription.describe(), "goals:"]
        lines += [f"  {g.describe()}" for g in self.ocp.goals]
        coordinate_bounds = p.coordinate_bounds
        relative = [b for b in coordinate_bounds if b.relative]
        lines.append(f"bounds: {len(coordinate_bounds) - len(relative)} absolute and {len(relative)} around-data "
                     "coordinate bounds" + (f"; knee flexion moment ≤ {p.kfm_max_pct:g} % of the "
                                            f"{p.kfm_ceiling.reference.replace('_', ' ')}'s peaks"
                                            if p.kfm_ceiling is not None else ""))
        if self.contact_calibration is not None:
            lines.append(self.contact_calibration.describe())
        lines.append(describe_trial_residuals(self.trial_residuals, self.ocp.prescribed_loads is not None))
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.describe()

    def solve(self, output_dir: str | os.PathLike | None = None, *, verbose: bool = False,
              ipopt_output: bool = False, progress=False, overwrite: bool = False, warm_start: bool = True,
              profile: bool = False, simulated_baseline: bool | str | os.PathLike = True,
              initial_guess: dict | None = None) -> Solution:
        """Run Ipopt and return the :class:`Solution`. By default nothing is written and nothing printed:
        ``Solution.write(dir)`` writes the outputs (Ipopt's log kept in ``Solution.ipopt_log``). With
        ``output_dir`` the outputs go there (refused when it holds earlier outputs, unless ``overwrite``) and Ipopt's
        full log to ``output_dir/ipopt.log`` as it runs. ``ipopt_output``: Ipopt's own output on the terminal;
        ``progress``: True for one line per solve updated in place on stdout (iteration, objective,
        infeasibility, elapsed), None for that only when stdout is a terminal and Ipopt's output is off, or a
        callable ``progress(label, iteration, objective, infeasibility, elapsed_s)`` called after every
        iteration of every solve (label: "trapezoidal", "simulated baseline: trapezoidal", ...); ``verbose``:
        print the result line at the end. Hermite–Simpson starts from the trapezoidal solution on the same mesh
        (``warm_start``: from the IK guess it took 80–160 iterations on real data, against 9–48 for trapezoidal).
        ``profile``: print where the time went (always in ``Solution.profile``). ``simulated_baseline``: also
        solve the same OCP without the design's knee penalties (:meth:`solve_simulated_baseline`), so that every
        change is reported against the same model, contact and mesh as well as against the measured trial.
        ``initial_guess``: start from another solution on the same collocation points
        (:func:`solution.load_guess` of its ``solution.npz``; e.g. a neighbouring variant of a study) instead of
        the IK; ignored, with a warning in :attr:`warnings`, when its points differ. The simulated baseline keeps
        the default guess;
        ``simulated_baseline`` may name the ``simulated_baseline.npz`` of an earlier solve with the same baseline
        problem on the same points, which is then reused instead of solved. A knee-flexion-moment ceiling relative
        to the simulated baseline (``bounds.knee_flexion_moment_reference: simulated_baseline``) solves the
        baseline first and bounds the design by its KFM peaks.

        Times (s): ``Solution.solve_seconds`` the design's solve, ``Solution.simulated_baseline_seconds`` the
        simulated baseline's transcription and solve in this call (None when reused or not solved),
        ``Solution.total_seconds`` the build and this whole call, outputs written."""
        t_call = time.perf_counter()
        built_seconds = self.build_seconds  # the build's stages so far (this call adds solver setup and others)
        out = Path(output_dir) if output_dir is not None else None
        if out is not None:
            check_output_folder(out, overwrite)
            out.mkdir(parents=True, exist_ok=True)
        options = dict(self.problem.solver)
        if not ipopt_output:
            options.setdefault("print_level", 0)
        if progress is None:
            progress = sys.stdout.isatty() and not ipopt_output
        baseline = None
        ceiling = self.problem.kfm_ceiling
        relative = ceiling is not None and ceiling.reference == "simulated_baseline"
        start_there = self.problem.initial_states == "simulated_baseline"
        for name, needed in (("bounds.knee_flexion_moment_reference", relative),
                             ("initial_guess.states", start_there)):
            if needed and simulated_baseline is False:
                raise problem_error(self.problem, name, "simulated_baseline needs the simulated baseline solved, "
                                    "and it was turned off (drop --no-simulated-baseline, or set "
                                    "simulated_baseline: true in the study file)")
        baseline_seconds = None
        if relative or start_there:
            baseline, baseline_seconds = self._baseline(simulated_baseline, options, warm_start, progress)
        # this solve's own OCP and transcription: the built problem is left as it was (a second solve is the same)
        ocp, tr, stages = self.ocp, copy.copy(self.transcription), dict(self.stages)
        if relative:
            ocp, tr, stages = self._bound_by(baseline, ocp, tr, stages)
        if start_there and initial_guess is None and baseline is not None:
            initial_guess = {"times": baseline.times, "q": baseline.q, "u": baseline.u, "a": baseline.a,
                             "e": baseline.e}
        solve_warnings = []
        if initial_guess is not None:
            warm_start = self._use_guess(tr, initial_guess, solve_warnings) and warm_start
        with tempfile.TemporaryDirectory() as scratch:
            log = out / "ipopt.log" if out is not None else Path(scratch) / "ipopt.log"
            result, warm_seconds = self._run(ocp, tr, options, log, warm_start, progress)
            kept_log = "" if out is not None or not log.is_file() else log.read_text(encoding="utf-8", errors="replace")
        stages = {**stages, "solver setup": result.setup_seconds}
        timings = build_profile(stages, result.stats, result.solve_seconds, result.iterations, result.timing,
                                warm_seconds)
        result.solve_seconds += warm_seconds
        solution = Solution.from_result(self, tr, result, sum(stages.values()), peak_memory_mb(), timings)
        solution.ipopt_log = kept_log
        solution.solve_warnings = solve_warnings
        if simulated_baseline is not False and baseline is None:
            baseline, baseline_seconds = self._baseline(simulated_baseline, options, warm_start, progress)
        if simulated_baseline is not False:
            solution.simulated_baseline = baseline
        solution.simulated_baseline_seconds = baseline_seconds
        solution.clock_start_s = t_call - built_seconds  # when the build started (perf_counter), for total_seconds
        if out is not None:
            write_outputs(solution, out)
        solution.total_seconds = time.perf_counter() - solution.clock_start_s
        if verbose:
            print(solution.headline())
        if profile:
            print(format_profile(timings))
        return solution

    def _baseline(self, source, options: dict, warm_start: bool, progress: bool):
        """(the simulated baseline, the seconds its transcription and solve took): reused from ``source`` (a
        ``simulated_baseline.npz``; seconds None) or solved (None, None when the problem has no knee penalties)."""
        if isinstance(source, (str, os.PathLike)):
            return load_points(self, Path(source)), None
        t0 = time.perf_counter()
        baseline = self.solve_simulated_baseline(options, warm_start, progress)
        return baseline, None if baseline is None else time.perf_counter() - t0

    def _bound_by(self, baseline, ocp: TrackingOCP, tr: Transcription, stages: dict):
        """(OCP, transcription, stages) with the KFM ceiling taken from ``baseline``'s KFM peaks (N·m) in the two
        halves of the affected stance (the baseline is this problem's own when it has no knee penalties); those
        given when there is no baseline. The built problem itself is not changed."""
        if baseline is None:
            return ocp, tr, stages
        hs, to = self.knee_moments_pre["stance"]
        peaks = tuple(float(p) for p in mechanics.peaks(baseline.times, baseline.knee_moments()["kfm_post"], hs, to))
        t0 = time.perf_counter()
        ocp = replace(ocp, bound_context=replace(ocp.bound_context, kfm_peaks_nm=peaks))
        tr = transcribe(ocp, parallel=self.parallel, threads=self.threads, compile_kernels=self.compile_kernels)
        return ocp, tr, {**stages, "transcription (KFM ceiling from the simulated baseline)": time.perf_counter() - t0}

    def simulated_baseline_ocp(self) -> TrackingOCP | None:
        """The OCP of the simulated baseline: the same model, contact, window, mesh, scheme, tracking and bounds,
        without the design's knee penalties (every effort factor 1, no knee-flexion-moment ceiling); None when the
        problem has none (its own solution is then the baseline)."""
        goals, bounds = without_knee_penalties(self.ocp.goals, self.ocp.bounds)
        if goals == self.ocp.goals and bounds == self.ocp.bounds:
            return None
        return replace(self.ocp, goals=goals, bounds=bounds)

    def solve_simulated_baseline(self, options: dict, warm_start: bool = True, progress: bool = False):
        """The simulated baseline's :class:`Solution` (on the same collocation points), or None when the problem has
        no knee penalties. Its time is its own, not added to the design's."""
        ocp = self.simulated_baseline_ocp()
        if ocp is None:
            return None
        tr = transcribe(ocp, parallel=self.parallel, threads=self.threads, compile_kernels=self.compile_kernels)
        with tempfile.TemporaryDirectory() as scratch:
            result, warm_seconds = self._run(ocp, tr, options, Path(scratch) / "ipopt.log", warm_start, progress,
                                             "simulated baseline")
        result.solve_seconds += warm_seconds
        return Solution.from_result(self, tr, result, tr.build_seconds, peak_memory_mb())

    @staticmethod
    def _use_guess(tr: Transcription, guess: dict, notes: list) -> bool:
        """Set ``tr``'s initial point from ``guess`` (times, q, u, a, e at the collocation points); False when set
        (no trapezoidal warm start needed), True when the points differ (the guess is ignored, a line added to
        ``notes``)."""
        times = np.asarray(guess["times"], float)
        if times.shape != tr.times.shape or not np.allclose(times, tr.times, atol=1e-9):
            notes.append(f"initial guess ignored: its {times.size} collocation points are not this "
                         f"problem's {tr.times.size}")
            return True
        tr.x0 = _guess_vector(tr, guess)
        return False

    def _run(self, ocp: TrackingOCP, tr: Transcription, options: dict, log: Path, warm_start: bool, progress: bool,
             label: str = ""):
        """(IpoptResult, warm-start seconds) of ``tr``, started from the scheme's ``warm_start_scheme`` when it has
        one (Hermite–Simpson: trapezoidal) and ``warm_start``."""
        warm_seconds = 0.0
        tr.lam_g0 = tr.lam_x0 = None
        if ocp.scheme.warm_start_scheme is not None and warm_start:
            tr.x0, tr.lam_g0, tr.lam_x0, warm_seconds = _scheme_warm_start(self, ocp, tr, options, progress, label)
            if tr.lam_g0 is not None:
                options = {**WARM_MULTIPLIER_OPTIONS, **options}
        name = f"{label}: {ocp.scheme.name}" if label else ocp.scheme.name
        return run_ipopt(tr, options, log, progress=iteration_report(progress, name)), warm_seconds


def build(problem: Problem, *, parallel: str = "thread", threads: int = DEFAULT_THREADS,
          compile_kernels: bool | str | None = None, verbose: bool = False) -> CollocationProblem:
    """Resolve ``problem`` against its model and trial and transcribe it (see the module docstring).
    ``parallel``/``threads``: how the per-point kernels are mapped over the points; ``compile_kernels``: how the
    per-point derivative kernels are evaluated (:func:`~collocate.model.kernels.kernel_mode`: True,
    False or 'auto', 'vm', 'compiled'; default ``$COLLOCATE_KERNELS`` or 'auto', compiled C when the model family's
    kernels are cached, else the SX VM while they are built in the background); ``verbose``: print
    :meth:`CollocationProblem.describe`."""
    t0 = time.perf_counter()
    model = load_problem_model(problem)
    if not problem.resolved:
        problem = resolve(problem, model)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        trial = load_problem_trial(problem, model)
    for other in (w for w in caught if not issubclass(w.category, DataWarning)):
        warnings.warn_explicit(other.message, other.category, other.filename, other.lineno)
    start, end = check_against_trial(problem, trial)
    notes = [str(w.message) for w in caught if issubclass(w.category, DataWarning)]
    notes += transient_warnings(problem, trial, start, end)
    intervals = max(1, int(round((end - start) / problem.mesh_interval_s)))
    grid = np.linspace(start, end, REFERENCE_GRID_FACTOR * intervals + 1)
    floor_velocity = walking_surface_velocity(problem, model, trial, grid)
    calibration = None
    if problem.calibrate_contact:
        times = np.linspace(start, end, 2 * intervals + 1)  # half the mesh interval
        model, calibration = calibrate_contact(problem, model, trial, times, floor_velocity)
        notes += trust.calibration_limit_warnings(calibration.offsets, *problem.calibration_max_offset_m)
    tau = trial_inverse_dynamics(model, trial, grid, problem.filter)
    moments = trial_knee_moments(model, trial, grid, problem.filter, problem.affected_side, tau)
    residuals = trial_residuals(model, grid, tau, problem.mass_kg * GRAVITY, problem.height_m)
    stance = _stance_in(trial.events(problem.affected_side, problem.event_threshold_n).stances(), start, end)
    kfm_peaks = mechanics.peaks(grid, moments["kfm"], *stance)
    residuals["knee_moments_from_kinematics"] = _kinematic_agreement(problem, model, trial, grid, moments, stance)
    notes += trust.kinematic_moment_warnings(residuals["knee_moments_from_kinematics"])
    error = lambda field, message: problem_error(problem, field, message)  # noqa: E731
    reference = lambda times: trial_kinematics(trial, model, times, problem.filter)  # noqa: E731
    goal_context = GoalContext(model, reference, problem.mass_kg * GRAVITY, trial, max(kfm_peaks), error,
                               problem.event_threshold_n, problem.filter)
    bound_context = BoundContext(model, problem.affected_side, stance, kfm_peaks, error)
    for bound in problem.bounds:
        bound.check(bound_context)
    _check_goal_needs(problem, model)
    ocp = TrackingOCP(model=model, start=start, end=end, intervals=intervals, scheme=scheme(problem.transcription),
                      reference=reference, goals=problem.goals, goal_context=goal_context,
                      guess_excitation=_guess_excitation(problem, model, trial), mass_kg=problem.mass_kg,
                      bounds=problem.bounds, bound_context=bound_context, floor_velocity=floor_velocity)
    if problem.pelvis_loads == "trial_residuals":
        ocp = replace(ocp, prescribed_loads=_pelvis_loads(problem, model, trial))
    t1 = time.perf_counter()
    tr = transcribe(ocp, parallel=parallel, threads=threads, compile_kernels=compile_kernels)
    stages = {"problem and data": t1 - t0, "transcription": time.perf_counter() - t1}
    pre = {"time": grid, "kam": moments["kam"], "kfm": moments["kfm"], "stance": stance}
    built = CollocationProblem(problem, model, trial, start, end, intervals, pre, max(kfm_peaks), ocp, tr, stages,
                               calibration, residuals, parallel, threads, compile_kernels, notes)
    if verbose:
        print(built.describe())
    return built


def _kinematic_agreement(problem: Problem, model: Model, trial, grid, moments: dict, stance) -> dict:
    """How far the trial's knee moments from its plates (``moments`` on ``grid``, N·m) are from those its
    kinematics imply (:func:`reference.kinematic_knee_moments`) in mid single support
    (:func:`reference.mid_single_support`, half the filter's period from the other foot's contacts), on every
    :data:`KINEMATIC_GRID_STEP`-th sample of ``grid``: RMS and largest difference of the KAM and the KFM (N·m), the
    interval (s), and the plates' larger peak of each (N·m) for scale."""
    coarse = grid[::KINEMATIC_GRID_STEP]
    cutoff = problem.filter.cutoff_hz
    frames = mid_single_support(trial, problem.affected_side, coarse, problem.event_threshold_n,
                                0.5 / cutoff if cutoff else KINEMATIC_MARGIN_S)
    out = {"interval_s": None, "method": "the stance foot's wrench that zeroes the pelvis rows of the trial's "
                                         "inverse dynamics, against the plates', in mid single support"}
    if not frames.any() or not set(PELVIS_TRANSLATIONS + PELVIS_ROTATIONS) <= set(model.coordinate_names):
        return out  # no single support in the window, or no pelvis free joint to balance
    implied = kinematic_knee_moments(model, trial, coarse, problem.filter, problem.affected_side, frames)
    out["interval_s"] = [float(coarse[frames][0]), float(coarse[frames][-1])]
    for m in ("kam", "kfm"):
        difference = implied[m][frames] - moments[m][::KINEMATIC_GRID_STEP][frames]
        out[f"{m}_rms_nm"] = float(np.sqrt(np.mean(difference ** 2)))
        out[f"{m}_max_nm"] = float(np.max(np.abs(difference)))
        out[f"{m}_peak_nm"] = float(max(mechanics.peaks(grid, moments[m], *stance)))
    return out


def _pelvis_loads(problem: Problem, model: Model, trial):
    """``times -> (len(times), n)`` the trial's pelvis residual loads (:func:`reference.trial_pelvis_loads`; N,
    N·m), for ``dynamics.pelvis_loads: trial_residuals``; a :class:`ProblemError` when the model has no pelvis
    free joint to load."""
    missing = [c for c in PELVIS_TRANSLATIONS + PELVIS_ROTATIONS if c not in model.coordinate_names]
    if missing:
        raise problem_error(problem, "dynamics.pelvis_loads", f"trial_residuals loads the six pelvis coordinates, "
                            f"and the model lacks {', '.join(missing)}; use none")
    return functools.partial(trial_pelvis_loads, model, trial, spec=problem.filter)


def _check_goal_needs(problem: Problem, model: Model) -> None:
    """A goal that reads foot quantities needs a model with contact spheres."""
    for goal in problem.goals:
        if any(need.startswith("foot_") for need in goal.needs) and not model.feet:
            raise problem_error(problem, f"goals.{goal.key}", "the model has no contact spheres on its feet")


def calibrate_contact(problem: Problem, model: Model, trial, times, floor_velocity):
    """(calibrated model, ContactCalibration): the spheres fitted to the trial's IK and vertical GRF (and its CoP,
    by ``contact_calibration.cop_weight``) at ``times`` (s), the floor moving at ``floor_velocity`` (3,) m/s
    (:mod:`collocate.model.contact_calibration`)."""
    q, qd, _ = trial_kinematics(trial, model, times, problem.filter)
    horizontal, vertical = problem.calibration_max_offset_m
    calibration = fit_sphere_offsets(model, q, qd, measured_foot_forces(trial, model, times),
                                     problem.mass_kg * GRAVITY, floor_velocity, max_horizontal_m=horizontal,
                                     max_vertical_m=vertical, regularization=problem.calibration_regularization,
                                     measured_cop=measured_foot_cops(trial, model, times),
                                     cop_weight=problem.calibration_cop_weight,
                                     kinematics_weight=problem.calibration_kinematics_weight,
                                     frame_interval_s=float(np.mean(np.diff(times))) if len(times) > 1 else None)
    return with_sphere_offsets(model, calibration.offsets), calibration


#: a given belt velocity more than this far (m/s) from the trial's own estimate (:func:`mechanics.belt_velocity`),
#: and more than :data:`BELT_MISMATCH_FRACTION` of it, does not fit the trial
BELT_MISMATCH_M_S = 0.25
BELT_MISMATCH_FRACTION = 0.25


def walking_surface_velocity(problem: Problem, model: Model, trial, times) -> np.ndarray:
    """The walking surface's velocity (m/s, ground frame): given, detected ("auto"), or at rest. A given belt is
    checked against the trial's own estimate (overground: zero, the pelvis progresses; treadmill: the stance
    ankle's velocity): a belt given for an overground trial, or one far from the treadmill's estimate, is a
    :class:`ProblemError` at ``trial.belt_velocity_m_s``. A given belt is taken unchecked when ``times`` hold no
    complete stance of the affected leg to estimate it from (an explicit window that starts at a heel strike, or a
    designed motion over one stance)."""
    if problem.belt_velocity is None:
        return np.zeros(3)
    motion = trial_motion(model, trial, times, problem.filter, problem.affected_side)
    if problem.belt_velocity == "auto":
        return mechanics.belt_velocity(model, motion, problem.event_threshold_n)
    given = np.asarray(problem.belt_velocity, float)
    try:
        estimate = mechanics.belt_velocity(model, motion, problem.event_threshold_n)
    except DataError:  # no complete stance in the times: nothing to check the given belt against
        return given
    gap = float(np.linalg.norm(mechanics.horizontal(given - estimate)))
    if gap > max(BELT_MISMATCH_M_S, BELT_MISMATCH_FRACTION * float(np.linalg.norm(estimate))):
        pelvis = float(np.linalg.norm(mechanics.pelvis_velocity(model, motion)))
        fmt = lambda v: "[" + ", ".join(f"{x:.2f}" for x in v) + "]"  # noqa: E731
        what = (f"the pelvis progresses at {pelvis:.2f} m/s, so the trial is overground (belt 0)"
                if pelvis >= mechanics.TREADMILL_SPEED else
                f"the trial's stance ankle gives a belt of {fmt(estimate)} m/s (`auto`)")
        raise problem_error(problem, "trial.belt_velocity_m_s",
                            f"belt velocity {fmt(given)} m/s does not fit {display_path(problem.ik)}: {what}; give "
                            "null for overground, auto, or the treadmill's speed")
    return given


def _guess_excitation(problem: Problem, model: Model, trial):
    """guess(times) -> excitations (len × na): ID torque / optimal force (or zero), chosen actuators zero."""
    index = {a.name: j for j, a in enumerate(model.actuators)}

    def guess(times):
        if problem.initial_excitations == "zero":
            return np.zeros((len(times), len(model.actuators)))
        e = trial_excitations(model, trial, times, problem.filter)
        for name in problem.zero_initial_excitations:
            e[:, index[name]] = 0.0
        return e

    return guess


def _stance_in(stances, start, end) -> tuple[float, float]:
    """The stance (heel strike, toe-off; s) that lies in the window [start, end]."""
    for hs, to in stances:
        if hs >= start - 1e-9 and to <= end + 1e-9:
            return hs, to
    return start, end


#: Ipopt options for a solve started from another solve's multipliers: start on the path, near the solution
WARM_MULTIPLIER_OPTIONS = {"warm_start_init_point": "yes", "mu_init": 1e-5, "warm_start_bound_push": 1e-6,
                           "warm_start_mult_bound_push": 1e-6, "warm_start_slack_bound_push": 1e-6}


def iteration_report(progress, label: str):
    """The ``progress`` of :func:`run_ipopt` for one solve named ``label``: None when ``progress`` is falsy, the
    in-place terminal line when it is True, else ``progress(label, iteration, objective, infeasibility,
    elapsed_s)``."""
    if not progress:
        return None
    if progress is True:
        return progress_line(label)
    return lambda *values: progress(label, *values)


def _scheme_warm_start(built: CollocationProblem, ocp: TrackingOCP, tr: Transcription, options: dict,
                       progress, label: str = ""):
    """(initial guess, lam_g0, lam_x0, seconds) for a scheme with a ``warm_start_scheme``: that scheme solved on
    the same mesh, mapped onto this scheme's points and multipliers by ``Scheme.warm_start`` (the multipliers None
    when the warm start failed or the layouts differ). Its solve time is added to the scheme's own."""
    t0 = time.perf_counter()
    first_scheme = ocp.scheme.warm_start_scheme
    coarse = transcribe(replace(ocp, scheme=first_scheme), parallel=built.parallel, threads=built.threads,
                        compile_kernels=built.compile_kernels)
    name = f"{first_scheme.name} warm start"
    first = run_ipopt(coarse, {**options, "print_level": 0},
                      progress=iteration_report(progress, f"{label}: {name}" if label else name))
    if not first.success:
        return tr.x0, None, None, time.perf_counter() - t0
    values, lam_g0, lam_x0 = ocp.scheme.warm_start(coarse, first, tr)
    return _guess_vector(tr, values), lam_g0, lam_x0, time.perf_counter() - t0


def _guess_vector(tr: Transcription, values: dict) -> np.ndarray:
    """The scaled NLP point of ``values`` (q, u, a, e: points × n, SI), clipped to the variable bounds."""
    x0 = np.hstack([np.asarray(values[name], float) for name in ("q", "u", "a", "e")]) / tr.scale
    return np.clip(tr.reduce(x0), tr.lbx, tr.ubx)

