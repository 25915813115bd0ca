"""A solved (or failed) problem as tables with named columns, and the files a solve writes.

Outputs of ``collocate solve`` (all OpenSim formats, ground frame, SI units):
``states.sto`` (q in rad/m and q̇ per coordinate: columns ``<coordinate>`` and ``<coordinate>_speed``),
``controls.sto`` (excitations per actuator, dimensionless), ``grf.mot`` + ``grf_external_loads.xml`` (the contact
model's ground reactions per foot: force N, CoP m, free moment N·m), ``knee_moments.sto`` (external KAM/KFM of the
affected leg, pre = inverse dynamics of the trial, post = simulation, sim_pre = the simulated baseline),
``summary.json``, ``ipopt.log`` and ``solution.npz`` (times s and q, q̇, q̈, e at every collocation point, SI: the
initial guess of a warm-started solve, :func:`load_guess`; :func:`save_points`),
with ``simulated_baseline.npz`` likewise for the simulated baseline (reused by a study's variants).
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import mujoco
import numpy as np

from .. import __version__
from ..gait import cues, mechanics, summaries, trust
from .consistency import consistency_check
from ..conventions import COP_MIN_LOAD_N, GRAVITY
from ..data import Table, grf_table, write_external_loads, write_storage
from ..errors import CollocateError
from ..problem.description import problem_hash, problem_to_dict
from ..gait.reference import trial_knee_moments, trial_motion

MESH_LABEL = "mesh"


@dataclass
class Solution:
    """States, accelerations and excitations at every collocation point (mesh points and, for
    Hermite–Simpson, interval midpoints), with the solver's status and timings."""

    setup: object
    transcription: object
    times: np.ndarray  # s
    q: np.ndarray  # points × n, rad / m
    u: np.ndarray  # points × n, per s
    a: np.ndarray  # points × n, per s²
    e: np.ndarray  # points × na, excitations
    status: str
    success: bool
    iterations: int
    objective: float
    terms: dict
    build_seconds: float
    solve_seconds: float
    peak_memory_mb: float
    violated: list = field(default_factory=list)
    profile: dict = field(default_factory=dict)  # where the time went (collocate.formulations.profile.build_profile)
    #: the same OCP without the design's knee penalties, on the same points (a Solution; None: not solved or the
    #: problem has no knee penalties)
    simulated_baseline: object = None
    solver_message: str = ""  # Ipopt's own last words (its log's EXIT line; why it stopped when it failed)
    ipopt_log: str = field(default="", repr=False)  # Ipopt's full log when the solve had no output folder
    solve_warnings: list = field(default_factory=list)  # this solve's own (an initial guess ignored, ...)
    #: s: the simulated baseline's transcription and solve in the same solve() call (None: reused or not solved)
    simulated_baseline_seconds: float | None = None
    #: s: the build and the whole solve() call, outputs written (None: not known, e.g. a solution read back)
    total_seconds: float | None = None
    #: perf_counter when the build started (None: not known); summary.json's seconds.total counts from it
    clock_start_s: float | None = field(default=None, repr=False)
    _memo: dict = field(default_factory=dict, repr=False, compare=False)  # derived tables, computed once

    def write(self, out: str | os.PathLike, overwrite: bool = False) -> Path:
        """Write every output file (module docstring) into the folder ``out``, created if needed; refused when it
        holds earlier outputs, unless ``overwrite``. Ipopt's log goes to ``out/ipopt.log`` when the solve kept it
        (``solve()`` without an output folder). Returns the folder."""
        out = Path(out)
        check_output_folder(out, overwrite)
        out.mkdir(parents=True, exist_ok=True)
        if self.ipopt_log:
            (out / "ipopt.log").write_text(self.ipopt_log, encoding="utf-8")
        write_outputs(self, out)
        return out

    def _once(self, key: str, compute):
        if key not in self._memo:
            self._memo[key] = compute()
        return self._memo[key]

    @classmethod
    def from_result(cls, setup, tr, result, build_seconds, peak_memory_mb, profile=None):
        values = tr.unpack(result.x)
        terms = {name: float(v) for name, v in tr.cost_terms(x=result.x).items()}  # per goal
        g = np.array(ca.Function("g", [tr.nlp["x"]], [tr.nlp["g"]])(result.x)).ravel() - tr.lbg  # equalities
        worst = np.argsort(-np.abs(g))[:10]
        violated = [{"constraint": tr.constraint_names[i], "value": float(g[i])} for i in worst
                    if abs(g[i]) > 1e-4] if not result.success else []
        return cls(setup, tr, tr.times, values["q"], values["u"], values["a"], values["e"], result.status,
                   result.success, result.iterations, result.objective,
                   terms, build_seconds, result.solve_seconds, peak_memory_mb,
                   violated, profile or {}, solver_message=result.message)

    @property
    def model(self):
        return self.setup.model

    def prescribed_loads(self, times) -> np.ndarray | None:
        """The known loads on the unactuated coordinates at ``times`` (len × n; N, N·m; ``dynamics.pelvis_loads``),
        or None when there are none."""
        loads = self.transcription.ocp.prescribed_loads
        return None if loads is None else loads(np.asarray(times, float))

    @property
    def warnings(self) -> list:
        """Why the result may not be trusted, as sentences: the build's (:attr:`CollocationProblem.warnings`: trial
        data, filter transient, contact calibration at its limits), then the result's (stance-foot GRF or CoP far
        from the plates, the largest change in a coordinate the IK lacks, a simulated baseline that did not converge,
        a simulated knee-moment peak at another phase of the stance than the trial's;
        :mod:`collocate.gait.trust`)."""
        return list(self.setup.warnings) + list(self.solve_warnings) + self._once("result_warnings",
                                                                                   self._result_warnings)

    def _result_warnings(self) -> list:
        side = self.setup.problem.affected_side
        hinge = [i for i, c in enumerate(self.model.coordinates) if c.kind == "hinge"]
        change = np.degrees(np.mean(self.q[:, hinge] - self.setup.ocp.reference(self.times)[0][:, hinge], axis=0))
        names = [self.model.coordinate_names[i] for i in hinge]
        problem = self.setup.problem
        return (trust.grf_fit_warnings(self.tracking_quality(), side)
                + trust.untracked_change_warnings(names, change, self.setup.trial.measured_coordinate_names())
                + trust.design_space_warnings(names, self._change_vs_baseline_deg(hinge), self.attribution(),
                                              problem.design_space.held_coordinates(problem.bounds),
                                              cues.knee_alignment_coordinates(side),
                                              problem.design_space.knee_alignment)
                + trust.unfinished_baseline_warnings(self.simulated_baseline)
                + trust.peak_phase_warnings(self.peak_phases()))

    def _change_vs_baseline_deg(self, hinge) -> np.ndarray | None:
        """Mean change design − simulated baseline (deg) of the coordinates ``hinge`` (None without a baseline)."""
        if self.simulated_baseline is None:
            return None
        return np.degrees(np.mean(self.q[:, hinge] - self.simulated_baseline.q[:, hinge], axis=0))

    def kam_peak_samples(self) -> tuple[int, int]:
        """Indices of the collocation points of the (first, second) KAM peak over the trial's affected stance."""
        hs, to = self.setup.knee_moments_pre["stance"]
        return mechanics.peak_samples(self.times, self.knee_moments()["kam_post"], hs, to)

    def attribution(self) -> list | None:
        """Where the KAM peaks' change against the simulated baseline comes from
        (:func:`collocate.gait.cues.kam_attribution`; ``summary.json["attribution"]``); None without a
        simulated baseline."""
        return self._once("attribution", self._attribution_or_none)

    def _attribution(self) -> list | None:
        base = self.simulated_baseline
        if base is None:
            return None
        side = self.setup.problem.affected_side
        inputs = []
        for solution in (base, self):
            foot = solution.motion().foot(side)
            inputs.append({"q": solution.q, "u": solution.u, "a": solution.a, "force": foot.force,
                           "cop": foot.cop,
                           "peaks": solution.kam_peak_samples()})
        change = np.subtract(self.peak_summary()["kam_peaks_nm"]["post"], base.peak_summary()["kam_peaks_nm"]["post"])
        return cues.kam_attribution(self.model, side, inputs[0], inputs[1], change)

    def _attribution_or_none(self) -> list | None:
        try:
            return self._attribution()
        except CollocateError:  # a motion without both halves of the stance
            return None

    def cues(self, measured, threshold_n: float) -> dict:
        """``summary.json["cues"]`` (:func:`collocate.gait.cues.cue_table`): the cues of the measured trial
        (``measured``, a Motion on the solution's times), the simulated baseline and the design, with
        ``threshold_n`` (N) the analyses' event threshold."""
        side = self.setup.problem.affected_side
        pre = self.setup.knee_moments_pre
        first_pre = pre["time"][mechanics.peak_samples(pre["time"], pre["kam"], *pre["stance"])[0]]

        def values(motion, solution=None):
            at = first_pre if solution is None else solution.times[solution.kam_peak_samples()[0]]
            return _cues_or_none(self.model, motion, side, threshold_n, float(at))

        base = self.simulated_baseline
        return cues.cue_table(values(measured), None if base is None else values(base.motion(), base),
                              values(self.motion(), self) or {})

    @property
    def mesh(self) -> np.ndarray:
        """Indices of the mesh points among the collocation points."""
        return self.transcription.ocp.scheme.mesh_indices(self.times.size)

    @property
    def floor_velocity(self) -> np.ndarray:
        """Velocity of the walking surface (m/s, ground frame) the solve assumed."""
        return self.transcription.ocp.floor_velocity

    def motion(self):
        """The solution as an :class:`~collocate.gait.mechanics.Motion` with the contact model's
        ground reactions."""
        return self._once("motion", lambda: mechanics.motion_from_states(
            self.model, self.times, self.q, self.u, self.setup.problem.affected_side, self.a, self.floor_velocity))

    def trial_motion(self):
        """The measured trial on the solution's times (filtered IK, the plates' reactions) as a Motion."""
        problem = self.setup.problem
        return self._once("trial_motion", lambda: trial_motion(self.model, self.setup.trial, self.times,
                                                               problem.filter, problem.affected_side,
                                                               belt_velocity=self.floor_velocity))

    def foot_reactions(self) -> dict:
        """Per foot: (force N, CoP m — nan while unloaded, free moment N·m) of the contact model, ground frame."""
        return {foot: (r.force, r.cop, r.free_moment) for foot, r in self.motion().feet.items()}

    def actuator_torques(self) -> np.ndarray:
        """Actuator torques (points × na; N·m or N) = excitation × optimal force."""
        return self.e * np.array([a.optimal_force for a in self.model.actuators])

    def generalized_forces(self) -> np.ndarray:
        """Actuator torques placed on the coordinates (points × n); unactuated coordinates 0."""
        tau = np.zeros((self.times.size, self.model.n))
        torques = self.actuator_torques()
        for j, a in enumerate(self.model.actuators):
            tau[:, self.model.coordinate_index(a.coordinate)] += torques[:, j]
        return tau

    def knee_moments(self) -> dict:
        """External KAM/KFM (N·m) of the affected leg at the points: pre (trial ID) and post (simulation)."""
        return self._once("knee_moments", self._knee_moments)

    def _knee_moments(self) -> dict:
        side = self.setup.problem.affected_side
        problem = self.setup.problem
        pre = trial_knee_moments(self.model, self.setup.trial, self.times, problem.filter, side)
        post = mechanics.knee_moments_of(self.model, self.generalized_forces(), self.motion(), side)
        out = {"kam_pre": pre["kam"], "kam_post": post["kam"], "kfm_pre": pre["kfm"], "kfm_post": post["kfm"]}
        if self.simulated_baseline is not None:  # same collocation points
            base = self.simulated_baseline.knee_moments()
            out.update({"kam_sim_pre": base["kam_post"], "kfm_sim_pre": base["kfm_post"]})
        return out

    def peak_summary(self) -> dict:
        """First/second peaks (N·m) pre and post, and their % changes, over the affected leg's stance.

        Pre peaks come from the trial's inverse dynamics on a grid ten times finer than the mesh (as the
        kfm_rule uses), post peaks from the solution at its collocation points."""
        moments = self.knee_moments()
        pre_curves = self.setup.knee_moments_pre
        hs, to = pre_curves["stance"]
        out = {}
        for name in ("kam", "kfm"):
            pre = list(mechanics.peaks(pre_curves["time"], pre_curves[name], hs, to))
            post = list(mechanics.peaks(self.times, moments[f"{name}_post"], hs, to))
            change = [100.0 * (b - a) / abs(a) if a else float("nan") for a, b in zip(pre, post)]
            out[f"{name}_peaks_nm"] = {"pre": pre, "post": post, "change_pct": change}
        return out

    def peak_phases(self) -> dict:
        """Where in the affected stance (%, heel strike → toe-off) each peak of :meth:`peak_summary` lies:
        ``{"kam"|"kfm": {"pre": [first, second], "post": [first, second]}}``."""
        moments = self.knee_moments()
        pre_curves = self.setup.knee_moments_pre
        hs, to = pre_curves["stance"]
        return {name: {"pre": list(mechanics.peak_phases(pre_curves["time"], pre_curves[name], hs, to)),
                       "post": list(mechanics.peak_phases(self.times, moments[f"{name}_post"], hs, to))}
                for name in ("kam", "kfm")}

    def tracking_quality(self) -> dict:
        """How far the solution is from the trial, over the collocation points: joint-angle RMS (deg, hinges),
        pelvis translation RMS (mm), and per foot the vertical and horizontal GRF RMS differences (% body weight)
        and the CoP's horizontal RMS distance (mm, ground frame; :func:`grf_fit`)."""
        q_ref = self.setup.ocp.reference(self.times)[0]
        hinge = [i for i, c in enumerate(self.model.coordinates) if c.kind == "hinge"]
        slide = [i for i, c in enumerate(self.model.coordinates) if c.kind == "slide"]
        fit = {side: grf_fit(sim, self.setup.trial.ground_reaction(side, self.times),
                             self.setup.problem.mass_kg * GRAVITY) for side, sim in self.motion().feet.items()}
        vertical = {side: f["vertical_pct_bw"] for side, f in fit.items()}
        return {"joint_angle_rms_deg": float(np.degrees(np.sqrt(np.mean((self.q - q_ref)[:, hinge] ** 2)))),
                "translation_rms_mm": float(1000 * np.sqrt(np.mean((self.q - q_ref)[:, slide] ** 2))) if slide else 0.0,
                "vertical_grf_rms_pct_bw": vertical,
                "vertical_grf_rms_pct_bw_mean": float(np.mean(list(vertical.values()))) if fit else float("nan"),
                "horizontal_grf_rms_pct_bw": {side: f["horizontal_pct_bw"] for side, f in fit.items()},
                "cop_rms_mm": {side: f["cop_mm"] for side, f in fit.items()}}

    def versus_simulated(self) -> dict | None:
        """Peaks (N·m) with the simulated baseline as ``pre``: ``{"kam_peaks_nm"|"kfm_peaks_nm": {"pre", "post"}}``;
        None without a simulated baseline."""
        if self.simulated_baseline is None:
            return None
        base, peaks = self.simulated_baseline.peak_summary(), self.peak_summary()
        return {f"{m}_peaks_nm": {"pre": base[f"{m}_peaks_nm"]["post"], "post": peaks[f"{m}_peaks_nm"]["post"]}
                for m in ("kam", "kfm")}

    def headline(self, in_all_s: float | None = None) -> str:
        """The result line: status, iterations, times (:func:`time_words`; ``in_all_s``: the whole command's
        seconds, where the caller knows them, instead of :attr:`total_seconds`); the KAM and KFM peaks against the
        simulated baseline (same model, contact and mesh, knee penalties off) with the measured trial beside them,
        and paper 004's outcome against the simulated baseline (against the measured trial without one)."""
        peaks = self.peak_summary()
        fmt = lambda p: f"{p['pre'][0]:.1f}/{p['pre'][1]:.1f} → {p['post'][0]:.1f}/{p['post'][1]:.1f} N·m"  # noqa: E731
        versus = self.versus_simulated()
        result = paper_outcome(versus or peaks)
        verdict = outcome_words(result, "the simulated baseline" if versus is not None else "the trial")
        if not all(result["kfm_peaks_within_5_pct"]) and self.setup.problem.kfm_max_pct is None:
            verdict += " (bounds.knee_flexion_moment_max_pct bounds the KFM peaks)"
        head = f"{self.status} after {self.iterations} iterations in {time_words(self, in_all_s)}"
        if not self.success:
            why = f" ({self.solver_message})" if self.solver_message else ""
            verdict = f"no solution{why}: the outputs are Ipopt's last iterate, not a result"
        measured = f"KAM {fmt(peaks['kam_peaks_nm'])}, KFM {fmt(peaks['kfm_peaks_nm'])}"
        if versus is None:
            return f"{head}; against the measured trial: {measured}; {verdict}"
        sources = (f"; the KAM change from the simulated baseline's comes mostly from "
                   f"{cues.describe_sources(self.attribution())}") \
            if self.success and self.attribution() else ""
        return (f"{head}; against the simulated baseline (same model, contact and mesh, knee penalties off): KAM "
                f"{fmt(versus['kam_peaks_nm'])}, KFM {fmt(versus['kfm_peaks_nm'])}; {verdict}{sources}; against the "
                f"measured trial: {measured}")


def time_words(solution, in_all_s: float | None = None) -> str:
    """The times of the result line: "6.6 s (simulated baseline 30.6 s, build 9.2 s; 51.5 s in all)": the design's
    solve, the simulated baseline's (when solved in the same call), the build and everything (``in_all_s``, else
    the solution's ``total_seconds`` when known)."""
    parts = []
    baseline = getattr(solution, "simulated_baseline_seconds", None)
    if baseline is not None:
        parts.append(f"simulated baseline {baseline:.1f} s")
    parts.append(f"build {solution.build_seconds:.1f} s")
    total = in_all_s if in_all_s is not None else getattr(solution, "total_seconds", None)
    return f"{solution.solve_seconds:.1f} s ({', '.join(parts)}" + (f"; {total:.1f} s in all)" if total is not None
                                                                      else ")")


def seconds_summary(solution) -> dict:
    """``summary.json["seconds"]`` (s): ``build`` (the build's stages and the solver setup), ``simulated_baseline``
    (its transcription and solve in the same call; None when reused or not solved), ``design`` (the design's
    solve, its warm start included) and ``total`` (from the build's start to the outputs written; None when not
    known). ``collocate solve`` adds ``command``: the whole command, from its process start."""
    start = getattr(solution, "clock_start_s", None)
    return {"build": solution.build_seconds, "simulated_baseline": solution.simulated_baseline_seconds,
            "design": solution.solve_seconds, "total": None if start is None else time.perf_counter() - start}


def _cues_or_none(model, motion, side: str, threshold_n: float, first_peak_s: float) -> dict | None:
    """:func:`collocate.gait.cues.cue_values`, or None when the motion lacks a gait event a cue needs."""
    try:
        return cues.cue_values(model, motion, side, threshold_n, first_peak_s)
    except CollocateError:
        return None


KFM_TOLERANCE = 1.05  # paper 004 / issue 5: no KFM peak more than 5 % above the trial's


def outcome_words(result: dict, reference: str) -> str:
    """Paper 004's outcome (:func:`paper_outcome`) in the result line's words, naming its ``reference`` ("the
    simulated baseline", "the trial", "the nominal fit")."""
    if result["met"]:
        return f"both KAM peaks below {reference}'s, KFM peaks within +5 % of {reference}'s"
    return f"not paper 004's outcome against {reference}"


def paper_outcome(peaks: dict) -> dict:
    """Paper 004's outcome from :meth:`Solution.peak_summary`-style peaks (N·m): per peak whether the KAM fell
    below the trial's and whether the KFM stayed within 5 % of it, and ``met`` = all four."""
    kam, kfm = peaks["kam_peaks_nm"], peaks["kfm_peaks_nm"]
    lower = [post < pre for pre, post in zip(kam["pre"], kam["post"])]
    within = [post <= KFM_TOLERANCE * pre for pre, post in zip(kfm["pre"], kfm["post"])]
    return {"kam_peaks_lower": lower, "kfm_peaks_within_5_pct": within, "met": all(lower + within)}


def reference_outcome(solution: Solution) -> dict:
    """``summary.json["paper_outcome"]``: :func:`paper_outcome` against the simulated baseline (``reference``:
    ``"simulated_baseline"``) with the one against the measured trial beside it (``vs_measured``); against the
    measured trial alone (``reference``: ``"measured"``) when there is no simulated baseline."""
    measured = paper_outcome(solution.peak_summary())
    versus = solution.versus_simulated()
    if versus is None:
        return {"reference": "measured", **measured}
    return {"reference": "simulated_baseline", **paper_outcome(versus), "vs_measured": measured}


def grf_fit(simulated, measured, body_weight_n: float) -> dict:
    """RMS differences of one foot's ground reaction, simulated vs measured (:class:`FootReaction` s on the same
    times, OpenSim ground frame, Y up): vertical and horizontal force (% body weight), CoP horizontal distance (mm;
    points where both loads exceed :data:`~collocate.conventions.COP_MIN_LOAD_N`, nan if none)."""
    difference = simulated.force - measured.force
    loaded = (simulated.force[:, 1] > COP_MIN_LOAD_N) & (measured.force[:, 1] > COP_MIN_LOAD_N)
    cop = (simulated.cop - measured.cop)[loaded][:, [0, 2]]
    return {"vertical_pct_bw": float(100 * np.sqrt(np.mean(difference[:, 1] ** 2)) / body_weight_n),
            "horizontal_pct_bw": float(100 * np.sqrt(np.mean(np.sum(difference[:, [0, 2]] ** 2, axis=1)))
                                       / body_weight_n),
            "cop_mm": float(1000 * np.sqrt(np.mean(np.sum(cop ** 2, axis=1)))) if loaded.any() else float("nan")}


def _table(times, labels, columns) -> Table:
    return Table(time=np.asarray(times, float), labels=list(labels), data=np.column_stack(columns),
                 in_degrees=False)


#: the files that mark a folder as holding a solve's outputs
OUTPUT_MARKERS = ("summary.json", "states.sto", "knee_moments.sto")


def save_points(solution: Solution, path: Path) -> None:
    """``path`` (.npz): times (s) and q, q̇, q̈, e at every collocation point (SI), and the solver's figures (JSON
    ``meta``): what :func:`load_points` needs to stand in for the solve on the same points."""
    meta = {"status": solution.status, "success": bool(solution.success), "iterations": int(solution.iterations),
            "objective": float(solution.objective), "terms": solution.terms,
            "build_seconds": float(solution.build_seconds), "solve_seconds": float(solution.solve_seconds),
            "peak_memory_mb": float(solution.peak_memory_mb), "solver_message": solution.solver_message}
    np.savez(path, times=solution.times, q=solution.q, u=solution.u, a=solution.a, e=solution.e,
             meta=np.array(json.dumps(meta)))


def load_guess(path) -> dict:
    """An initial guess from a solve's ``solution.npz`` (times s; q, u, a, e at the collocation points, SI)."""
    with np.load(path) as data:
        return {k: data[k] for k in ("times", "q", "u", "a", "e")}


def load_points(setup, path: Path) -> Solution:
    """The :class:`Solution` saved by :func:`save_points`, on ``setup`` (a ``CollocationProblem`` with the same
    collocation points; a :class:`CollocateError` when they differ)."""
    arrays = load_guess(path)
    with np.load(path) as data:
        meta = json.loads(str(data["meta"]))
    points = setup.transcription.times
    if arrays["times"].shape != points.shape or not np.allclose(arrays["times"], points, atol=1e-9):
        raise CollocateError(f"its {arrays['times'].size} collocation points are not this problem's {points.size}",
                             source=str(path))
    return Solution(setup, setup.transcription, arrays["times"], arrays["q"], arrays["u"], arrays["a"], arrays["e"],
                    meta["status"], meta["success"], meta["iterations"], meta["objective"], meta["terms"],
                    meta["build_seconds"], meta["solve_seconds"], meta["peak_memory_mb"],
                    solver_message=meta.get("solver_message", ""))


def check_output_folder(out: Path, overwrite: bool = False) -> None:
    """Refuse to write into a folder that holds earlier outputs (:data:`OUTPUT_MARKERS`), unless ``overwrite``."""
    found = [name for name in OUTPUT_MARKERS if (Path(out) / name).is_file()]
    if found and not overwrite:
        raise CollocateError(f"the output folder holds earlier outputs ({', '.join(found)}); choose another -o, or "
                             "give --overwrite to replace them", source=str(out))


def write_outputs(solution: Solution, out: Path) -> None:
    """Write every output file of a solve into ``out`` (see the module docstring)."""
    model = solution.model
    write_states(out / "states.sto", model, solution.times, solution.q, solution.u)
    write_storage(out / "controls.sto", _table(solution.times, [a.name for a in model.actuators], [solution.e]),
                  name="controls")
    save_points(solution, out / "solution.npz")
    if solution.simulated_baseline is not None:
        save_points(solution.simulated_baseline, out / "simulated_baseline.npz")
    write_grf(out, solution.times, solution.foot_reactions())
    write_knee_moments(out / "knee_moments.sto", solution.times, solution.knee_moments(), solution.setup.problem)
    summary = summary_dict(solution, out / "ipopt.log")
    summary["consistency"] = consistency_check(solution)
    summary["analysis"] = write_reproduction(solution, out)
    summary["outcome"] = {"vs_measured": outcome(summary, summary["analysis"])}
    base = solution.simulated_baseline
    if base is not None:
        base_peaks = base.peak_summary()
        summary["simulated_baseline"] = {
            "status": "success" if base.success else base.status, "iterations": base.iterations,
            "objective": base.objective, "objective_terms": base.terms, "solve_seconds": base.solve_seconds,
            "kam_peaks_nm": base_peaks["kam_peaks_nm"]["post"], "kfm_peaks_nm": base_peaks["kfm_peaks_nm"]["post"],
            "tracking_quality": base.tracking_quality(),
            "analysis": analysis_or_error(solution.model, base.motion(), solution.motion(), solution.setup.problem,
                                           {m: base_peaks[f"{m}_peaks_nm"]["post"] for m in ("kam", "kfm")},
                                           {m: summary[f"{m}_peaks_nm"]["post"] for m in ("kam", "kfm")})}
        versus = {f"{m}_peaks_nm": {"pre": base_peaks[f"{m}_peaks_nm"]["post"],
                                    "post": summary[f"{m}_peaks_nm"]["post"]} for m in ("kam", "kfm")}
        summary["outcome"]["vs_simulated"] = outcome(versus, summary["simulated_baseline"]["analysis"])
        summary["attribution"] = solution.attribution()
    summary["design_space"] = solution.setup.problem.design_space.summary(solution.setup.problem.bounds)
    summary["cues"] = solution.cues(solution.trial_motion(),
                                    (summary["analysis"] or {}).get("event_threshold_n",
                                                                    solution.setup.problem.event_threshold_n))
    summary["seconds"] = seconds_summary(solution)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))


def write_states(path: Path, model, times, q, qdot, name: str = "states") -> None:
    """``states.sto``: q (rad / m) and q̇ (per s) of every coordinate, columns ``<c>`` and ``<c>_speed``."""
    names = list(model.coordinate_names)
    write_storage(path, _table(times, names + [f"{c}_speed" for c in names], [q, qdot]), name=name)


def write_grf(out: Path, times, feet: dict, name: str = "grf") -> None:
    """``<name>.mot`` (per foot: force N, CoP m, free moment N·m; ground frame) and ``<name>_external_loads.xml``."""
    write_storage(out / f"{name}.mot", grf_table(times, feet), name=name)
    write_external_loads(out / f"{name}_external_loads.xml", f"{name}.mot")


def write_knee_moments(path: Path, times, moments: dict, problem) -> None:
    """``knee_moments.sto``: every curve of ``moments`` (N·m) and, as ``<curve>_pct_bwht``, in % BW·Ht."""
    bwht = problem.mass_kg * GRAVITY * problem.height_m / 100.0
    values = np.column_stack(list(moments.values()))
    write_storage(path, _table(times, list(moments) + [f"{k}_pct_bwht" for k in moments], [values, values / bwht]),
                  name="knee_moments")


def write_trial(out: Path, model, pre) -> None:
    """The trial over the solution's times (``pre``, a Motion): ``trial_states.sto`` and ``trial_grf.mot``."""
    write_states(out / "trial_states.sto", model, pre.time, pre.q, pre.qdot, name="trial_states")
    write_storage(out / "trial_grf.mot", grf_table(pre.time, {f: (r.force, r.cop, r.free_moment)
                                                              for f, r in pre.feet.items()}), name="trial_grf")


def write_model_and_problem(out: Path, model, problem) -> None:
    """``model.xml`` (the MJCF solved) and ``problem.json`` (:func:`~collocate.problem.problem_to_dict`)."""
    if model.xml is not None:
        (out / "model.xml").write_text(model.xml)
    else:
        shutil.copyfile(model.source, out / "model.xml")
    (out / "problem.json").write_text(json.dumps(problem_to_dict(problem), indent=2))


def write_reproduction(solution: Solution, out: Path) -> dict:
    """Write what reproduces the solve's analyses without the problem file: ``model.xml`` (the MJCF),
    ``problem.json`` (:func:`~collocate.problem.problem_to_dict`), and the trial over the window on the solution's
    times (``trial_states.sto``, ``trial_grf.mot``); return :func:`collocate.gait.summaries.summarize` of the trial
    (pre) vs the solution (post), or ``{"error": ...}`` when the window lacks a gait event it needs."""
    model, problem = solution.model, solution.setup.problem
    write_model_and_problem(out, model, problem)
    pre = solution.trial_motion()
    write_trial(out, model, pre)
    peaks = solution.peak_summary()
    return analysis_or_error(model, pre, solution.motion(), problem,
                             {m: peaks[f"{m}_peaks_nm"]["pre"] for m in ("kam", "kfm")},
                             {m: peaks[f"{m}_peaks_nm"]["post"] for m in ("kam", "kfm")})


def analysis_or_error(model, pre, post, problem, pre_peaks_nm: dict | None = None,
                      post_peaks_nm: dict | None = None) -> dict:
    """:func:`_analysis`, or ``{"error": ...}`` when a motion lacks a gait event it needs."""
    try:
        return _analysis(model, pre, post, problem, pre_peaks_nm, post_peaks_nm)
    except CollocateError as exc:
        return {"error": str(exc)}


def outcome(peaks: dict, analysis: dict) -> dict:
    """Paper 004's whole outcome of a design against one reference: ``peaks`` with ``kam_peaks_nm`` and
    ``kfm_peaks_nm`` as ``{"pre": reference [first, second], "post": design}`` (N·m), ``analysis`` the
    :func:`collocate.gait.summaries.summarize` of reference (pre) → design (post). ``kam_reduction_pct`` per
    peak (paper: ≥ 80), ``kfm_change_pct`` (paper: ≤ +5), ``step_width_change_m``, ``lever_arm_change_pct`` of the
    frontal |lever arm| (paper: ≤ −30), ``met``: both KAM peaks lower and both KFM peaks within +5 %."""
    kam, kfm = peaks["kam_peaks_nm"], peaks["kfm_peaks_nm"]
    pct = lambda a, b: 100.0 * (b - a) / abs(a) if a else float("nan")  # noqa: E731
    lever = (analysis.get("lever_arm") or {})
    before, after = (lever.get(k, {}).get("frontal_abs_m") for k in ("pre", "post"))
    return {"kam_reduction_pct": [-pct(a, b) for a, b in zip(kam["pre"], kam["post"])],
            "kfm_change_pct": [pct(a, b) for a, b in zip(kfm["pre"], kfm["post"])],
            "step_width_change_m": (analysis.get("step") or {}).get("change", {}).get("step_width_m"),
            "lever_arm_change_pct": pct(before, after) if before is not None and after is not None else None,
            "met": paper_outcome(peaks)["met"]}


def _analysis(model, pre, post, problem, pre_peaks_nm: dict | None = None, post_peaks_nm: dict | None = None) -> dict:
    """``summaries.summarize`` at the problem's event threshold; when either motion's affected foot is already
    loaded above it at the window's first point (a contact model touching early has no heel strike in the
    window), the threshold is raised for both motions to the next 5 N above that load, and recorded.
    ``pre_peaks_nm``, ``post_peaks_nm``: the solve's own knee-moment peaks (N·m; summary.json's ``kam_peaks_nm``
    and ``kfm_peaks_nm``, over the trial's stance), so that every peak of a solve is one number: recomputed here from
    the post motion, over the stance its own contact gives, they differed (issue 43 item 5: the demo's report gave
    its second KFM peak after the design as 36.83 N·m in the headline and 38.59 N·m in the table)."""
    side, threshold = problem.affected_side, problem.event_threshold_n
    start_load = max(float(m.foot(side).force[0, 1]) for m in (pre, post))
    used = threshold if start_load <= threshold else 5.0 * math.floor(start_load / 5.0 + 1.0)
    out = summaries.summarize(model, pre, post, side, problem.height_m, problem.mass_kg, used, pre_peaks_nm,
                              post_peaks_nm)
    out["event_threshold_n"] = used
    if used != threshold:
        out["note"] = (f"event threshold raised from {threshold:g} N to {used:g} N: the {side} foot carries "
                       f"{start_load:.0f} N at the window start")
    return out


def summary_dict(solution: Solution, log: Path | None = None) -> dict:
    """The JSON-ready summary of a solve (see docs/architecture.md for the keys)."""
    sizes = solution.transcription.sizes()
    peaks = solution.peak_summary()
    return {
        "status": "success" if solution.success else solution.status,
        "warnings": solution.warnings,
        "solver_status": solution.status,
        "solver_message": solution.solver_message,
        "iterations": solution.iterations,
        "objective": solution.objective,
        "objective_terms": solution.terms,
        **peaks,
        "peak_phases_pct_stance": solution.peak_phases(),
        "paper_outcome": reference_outcome(solution),
        "kfm_peak_experimental_nm": solution.setup.kfm_peak_nm,
        "kfm_ceiling": _kfm_ceiling(solution),
        "tracking_quality": solution.tracking_quality(),
        "trial_residuals": solution.setup.trial_residuals,
        "pelvis_loads": solution.setup.problem.pelvis_loads,  # dynamics.pelvis_loads: trial_residuals prescribes them
        "floor_velocity_m_s": [float(v) for v in solution.floor_velocity],
        "window_s": [solution.setup.start, solution.setup.end],
        "stance_s": [float(t) for t in solution.setup.knee_moments_pre["stance"]],  # the trial's affected stance
        "contact_calibration": (None if solution.setup.contact_calibration is None
                                else solution.setup.contact_calibration.summary()),
        "transcription": sizes,
        "build_seconds": solution.build_seconds,
        "solve_seconds": solution.solve_seconds,
        "peak_memory_mb": solution.peak_memory_mb,
        "profile": solution.profile,
        "violated_constraints": solution.violated,
        "versions": versions(log),
        "problem_hash": problem_hash(solution.setup.problem),
    }


def _kfm_ceiling(solution: Solution) -> dict | None:
    """The knee-flexion-moment ceiling a design was bounded by: ``max_pct``, ``reference`` and the reference's
    KFM peaks (N·m) of the two halves of the stance; None without one."""
    ceiling = solution.setup.problem.kfm_ceiling
    if ceiling is None:
        return None
    return {"max_pct": ceiling.max_pct, "reference": ceiling.reference,
            "reference_peaks_nm": [float(p) for p in solution.transcription.ocp.bound_context.kfm_peaks_nm]}


def versions(log: Path | None = None) -> dict:
    """Versions of collocate, CasADi, Ipopt (from its log when given), MuJoCo and Python."""
    return {"collocate": __version__, "casadi": ca.__version__, "ipopt": _ipopt_version(log),
            "mujoco": mujoco.__version__, "python": platform.python_version()}


def _ipopt_version(log: Path | None) -> str:
    """Ipopt's version from its log ('This is Ipopt version 3.14.x, ...'), else the casadi bundle."""
    if log is not None and log.is_file():
        for line in log.read_text(errors="replace").splitlines()[:20]:
            if line.startswith("This is Ipopt version"):
                return line.split("version", 1)[1].split(",")[0].strip()
    return "bundled with casadi " + ca.__version__
