"""`collocate demo`: a synthetic participant from project-owned data, and the KAM-reduction problem solved on it.

1. **Normative walking** (:func:`normative_motion`): the joint-angle curves of ``demo_data/normative_gait.yaml``
   (collocate's own Fourier coefficients, textbook shapes) on ``models/gait3d.xml``; the left leg is the right leg
   half a cycle later. The pelvis translations are placed so that the stance foot rests on the floor: pelvis_ty
   puts the lowest contact sphere :data:`PENETRATION_M` into the floor, pelvis_tx and pelvis_tz cancel the
   horizontal velocity of the stance foot's lowest sphere (least squares over the stance, smooth Fourier series).
2. **Dynamically consistent** (:func:`synthesize`): a tracking solve of those curves over one right stance
   (heel strike − :data:`SYNTHESIS_MARGIN_S` … toe-off + :data:`SYNTHESIS_MARGIN_S`) with the contact model and
   no residual actuators, pulled towards a textbook GRF per foot (:func:`target_grf`: no impact,
   no swing contact); its states are the synthetic "IK" and its contact forces the synthetic "GRF", written
   as OpenSim files (``synthetic_ik.mot`` in degrees, ``synthetic_grf.mot`` + ``synthetic_grf_external_loads.xml``).
3. **KAM problem** (:func:`write_problem`): ``problems/kam_reduction.yaml``'s settings (``--problem gupta2022``:
   paper 004's) on the synthetic files (``demo_problem.yaml``), solved with :func:`collocate.solve` into ``kam/``.
4. **Headline** (:func:`headline`): KAM and KFM peaks against the simulated baseline (the same OCP without knee
   penalties) and against the synthetic trial's inverse dynamics ("measured"), solve times.

No file of ``../shared`` is read. Units: s, m, rad (degrees only in the YAML curves and the IK file), N, N·m;
frame: OpenSim ground (X forward, Y up, Z right).
"""

from __future__ import annotations

import copy
import json
import os
import sys
import time
from dataclasses import dataclass, field
from typing import ClassVar
from pathlib import Path

import casadi as ca
import numpy as np
import yaml

from .formulations import collocation
from .problem.bounds import CoordinateBound
from .conventions import GRAVITY
from .data import Table, grf_table, write_external_loads, write_storage
from .problem.goals import CoordinateTracking, Effort, Goal, GoalContext, TrackingGroup
from .formulations.ipopt import run_ipopt
from .gait.mechanics import body_points, motion_from_states
from .model.model import Model, load_model
from .problem.file import load_problem
from .formulations.schemes import TRAPEZOIDAL
from .formulations.transcription import TrackingOCP, transcribe

#: the demo's package data (in a source checkout, links to models/gait3d.xml and problems/…; copies in a wheel)
DEMO_DATA = Path(__file__).resolve().parent / "demo_data"
NORMATIVE_FILE = DEMO_DATA / "normative_gait.yaml"
MODEL_FILE = DEMO_DATA / "gait3d.xml"
GUPTA_PROBLEM = DEMO_DATA / "gupta2022_kam_reduction.yaml"
#: the problems the demo can pose on its synthetic participant (``collocate demo --problem``): the recommended one
#: (the default) and paper 004's as published
DEMO_PROBLEMS = {"recommended": DEMO_DATA / "kam_reduction.yaml", "gupta2022": GUPTA_PROBLEM}
#: how the written problem file and its description name each of :data:`DEMO_PROBLEMS`
DEMO_PROBLEM_NAMES = {"recommended": "the recommended problem", "gupta2022": "Gupta 2022, paper 004"}
#: the sections the demo takes from the problem file (the participant, trial and model are its own)
PROBLEM_SECTIONS = ("contact_calibration", "dynamics", "window", "mesh", "transcription", "design_space", "goals",
                    "bounds", "initial_guess", "solver")
PENETRATION_M = 0.022  # m: depth of the lowest contact sphere below the floor in the normative motion (mean
# vertical contact force over the cycle ≈ body weight with the Falisse 2019 spheres)
SYNTHESIS_MARGIN_S = 0.10  # s: the synthesis spans right heel strike − margin … right toe-off + margin
#: s: extra time solved before the written trial and dropped: the free initial state lets the optimum start in
#: a near-flight phase (GRF ≪ body weight) that is no part of walking
SYNTHESIS_LEAD_IN_S = 0.15
#: N: gait-event threshold of the demo problem: method.md's 20 N (the Gupta problem's). The synthetic swing feet
#: stay below ~6 N (docs/demo.md), so it finds the real heel strikes and toe-offs.
DEMO_EVENT_THRESHOLD_N = 20.0
SYNTHESIS_MESH_S = 0.01  # s: mesh interval of the synthesis tracking solve (also the IK/GRF sampling)
HEIGHT_M = 1.75  # m: the synthetic participant's height (gait3d's standing head top is at 1.78 m)
STANCE_FIT = (0.02, 0.56)  # fractions of the cycle over which the right foot's slip is cancelled
IK_FILE, GRF_FILE, LOADS_FILE, PROBLEM_FILE = ("synthetic_ik.mot", "synthetic_grf.mot",
                                               "synthetic_grf_external_loads.xml", "demo_problem.yaml")
SIDES = ("r", "l")


# ---- 1. normative walking --------------------------------------------------------------------------------------

@dataclass
class Fourier:
    """``mean + Σ_k cos[k−1]·cos(2πk·t/T) + sin[k−1]·sin(2πk·t/T)`` (value unit per the caller)."""

    mean: float
    cos: tuple
    sin: tuple

    def derivatives(self, times, period_s: float):
        """Value, first and second time derivative (unit, unit/s, unit/s²) at ``times`` (s)."""
        t = np.asarray(times, float)
        v, d1, d2 = np.full(t.shape, float(self.mean)), np.zeros(t.shape), np.zeros(t.shape)
        for k, (a, b) in enumerate(zip(self.cos, self.sin), start=1):
            w = 2 * np.pi * k / period_s
            c, s = np.cos(w * t), np.sin(w * t)
            v += a * c + b * s
            d1 += w * (-a * s + b * c)
            d2 += -w * w * (a * c + b * s)
        return v, d1, d2


@dataclass
class NormativeGait:
    """Joint-angle curves (degrees, from right heel strike) of one gait cycle: model coordinate → curve."""

    stride_s: float
    toe_off_s: float  # right toe-off of the curves (s after right heel strike)
    curves: dict  # coordinate name → (Fourier in degrees, sign, time shift in s)
    source: str = ""


def load_normative(path=NORMATIVE_FILE) -> NormativeGait:
    """Read ``normative_gait.yaml``: leg curves for both sides (left = right shifted by half a stride)."""
    data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    stride = float(data["stride_s"])
    curves = {}
    for spec in data["legs"].values():
        f = Fourier(spec["mean"], tuple(spec["cos"]), tuple(spec["sin"]))
        for side, shift in zip(SIDES, (0.0, stride / 2)):
            curves[f"{spec['coordinate']}_{side}"] = (f, float(spec["sign"]), shift)
    for name, spec in data["body"].items():
        curves[name] = (Fourier(spec["mean"], tuple(spec["cos"]), tuple(spec["sin"])), 1.0, 0.0)
    return NormativeGait(stride, stride * float(data["toe_off_percent"]) / 100, curves, os.path.basename(path))


def joint_angles(gait: NormativeGait, model: Model, times):
    """q, q̇, q̈ (len(times) × n; rad, rad/s, rad/s²) of the curves; pelvis translations and unlisted coordinates 0."""
    out = [np.zeros((len(times), model.n)) for _ in range(3)]
    for name, (curve, sign, shift) in gait.curves.items():
        i = model.coordinate_index(name)
        for arr, values in zip(out, curve.derivatives(np.asarray(times) - shift, gait.stride_s)):
            arr[:, i] = sign * np.radians(values)
    return tuple(out)


def sphere_centres(model: Model, q) -> np.ndarray:
    """Contact-sphere centres (N, nsphere, 3) m, ground frame, at configurations q (N, n)."""
    return np.stack([body_points(model, q, s.body, s.position) for s in model.contact_spheres], axis=1)


def _fourier_design(t, period_s, harmonics, derivative=0):
    """Columns cos/sin(2πk t/T) (or their ``derivative``-th time derivative) for k in ``harmonics``."""
    cols = []
    for k in harmonics:
        w = 2 * np.pi * k / period_s
        c, s = np.cos(w * t), np.sin(w * t)
        cols += [c, s] if derivative == 0 else [-w * s, w * c]
    return np.column_stack(cols)


@dataclass
class PelvisPath:
    """Pelvis translations (m, ground frame): ``speed·t + Fourier`` forward, Fourier up and sideways."""

    speed_m_s: float
    tx: Fourier
    ty: Fourier
    tz: Fourier

    def derivatives(self, times, period_s):
        tx = list(self.tx.derivatives(times, period_s))
        tx[0], tx[1] = tx[0] + self.speed_m_s * np.asarray(times), tx[1] + self.speed_m_s
        return [tx, self.ty.derivatives(times, period_s), self.tz.derivatives(times, period_s)]


def _as_fourier(mean, coef, harmonics) -> Fourier:
    cos, sin = np.zeros(max(harmonics)), np.zeros(max(harmonics))
    for j, k in enumerate(harmonics):
        cos[k - 1], sin[k - 1] = coef[2 * j], coef[2 * j + 1]
    return Fourier(float(mean), tuple(cos), tuple(sin))


def place_pelvis(gait: NormativeGait, model: Model, frames: int = 220) -> PelvisPath:
    """Pelvis translations that keep the stance foot on the floor (see the module docstring).

    Symmetric gait: forward and vertical paths repeat every half stride (even harmonics), the sideways path
    alternates (odd harmonics). Fitted on the right stance; the left follows by symmetry.
    """
    T = gait.stride_s
    t = np.linspace(0.0, T, frames, endpoint=False)
    q = joint_angles(gait, model, t)[0]
    centres = sphere_centres(model, q)
    radius = np.array([s.radius for s in model.contact_spheres])
    lowest_y = np.min(centres[:, :, 1] - radius, axis=1)
    ty_coef, *_ = np.linalg.lstsq(np.column_stack([np.ones(frames), _fourier_design(t, T, (2, 4, 6))]),
                                  -PENETRATION_M - lowest_y, rcond=None)
    right = [k for k, s in enumerate(model.contact_spheres) if s.body.endswith("_r")]
    step = T / frames
    velocity = (np.roll(centres, -1, axis=0) - np.roll(centres, 1, axis=0)) / (2 * step)
    lowest = np.array(right)[np.argmin(centres[:, right, 1], axis=1)]
    slip = velocity[np.arange(frames), lowest]  # stance sphere's velocity with the pelvis at rest (m/s)
    stance = (t >= STANCE_FIT[0] * T) & (t <= STANCE_FIT[1] * T)
    dx = np.column_stack([np.ones(stance.sum()), _fourier_design(t[stance], T, (2, 4), derivative=1)])
    x_coef, *_ = np.linalg.lstsq(dx, -slip[stance, 0], rcond=None)
    z_coef, *_ = np.linalg.lstsq(_fourier_design(t[stance], T, (1, 3), derivative=1), -slip[stance, 2], rcond=None)
    return PelvisPath(float(x_coef[0]), _as_fourier(0.0, x_coef[1:], (2, 4)),
                      _as_fourier(ty_coef[0], ty_coef[1:], (2, 4, 6)), _as_fourier(0.0, z_coef, (1, 3)))


def normative_motion(gait: NormativeGait, model: Model, pelvis: PelvisPath | None = None):
    """reference(times) -> (q, q̇, q̈) of the whole normative motion (rad/m), times in s from right heel strike."""
    pelvis = pelvis or place_pelvis(gait, model)

    def reference(times):
        q, qd, qdd = joint_angles(gait, model, times)
        for name, values in zip(("pelvis_tx", "pelvis_ty", "pelvis_tz"), pelvis.derivatives(times, gait.stride_s)):
            i = model.coordinate_index(name)
            q[:, i], qd[:, i], qdd[:, i] = values
        return q, qd, qdd

    return reference


# ---- 2. dynamically consistent synthetic trial -----------------------------------------------------------------

#: Tracking weights of the synthesis: the groups and ratios of problems/gupta2022_kam_reduction.yaml (paper 004
#: Eq. 1), SI units, times :data:`SYNTHESIS_WEIGHT_FACTOR`. With the Gupta weights themselves the optimum left
#: the curves (a flight phase at the window start, ~3.6 BW impacts): effort was cheaper than tracking.
SYNTHESIS_WEIGHT_FACTOR = 100.0
SYNTHESIS_WEIGHTS = {"pelvis": 1000.0 * SYNTHESIS_WEIGHT_FACTOR, "trunk_and_left_leg": 500.0 * SYNTHESIS_WEIGHT_FACTOR,
                     "right_leg": 100.0 * SYNTHESIS_WEIGHT_FACTOR}
VELOCITY_FACTOR = 0.2
EFFORT_WEIGHT = 10.0
AROUND_DATA = (np.radians(30.0), 0.2)  # rad, m: ± bounds around the normative motion (as the Gupta problem)


#: Textbook ground reaction of one foot over its stance (collocate's own numbers with the shapes of Winter 2009 /
#: Perry 1992), as fractions of body weight. Vertical: GRF_PEAK_BW at the end of the loading double support and
#: at the start of the push-off double support, GRF_VALLEY_BW at mid-stance; in double support the two feet's
#: targets add up to GRF_PEAK_BW (smoothstep hand-over: no impact); 0 in swing. Fore-aft: a half sine of
#: −GRF_FORE_AFT_BW (braking) over the first half of the stance and +GRF_FORE_AFT_BW (propulsion) over the second.
GRF_PEAK_BW, GRF_VALLEY_BW, GRF_FORE_AFT_BW = 1.1, 0.78, 0.2
#: weight of Σ_feet |F_xy − target|²/BW² in the synthesis: 1e3 left the ~2 BW impacts, 1e5 removes them
GRF_WEIGHT = 1.0e5
#: factor on that weight while the foot swings (per the curves): without it the swing heel glided on the floor
#: with ~30 N for 100 ms before heel strike (the floor's friction braking the swinging leg was cheaper than effort)
GRF_SWING_FACTOR = 30.0


def target_grf(gait: NormativeGait, times, feet=("right", "left"), body_weight_n: float = 1.0) -> np.ndarray:
    """Target (fore-aft, vertical) GRF per foot and its weight factor: len(times) × 3·len(feet), columns x, y (in
    units of ``body_weight_n``) and factor (1 in stance, :data:`GRF_SWING_FACTOR` in swing) of each foot in turn,
    at ``times`` (s from right heel strike); the right foot in stance from 0 to the curves' toe-off, the left half
    a stride later. Parameters: :data:`GRF_PEAK_BW`, :data:`GRF_VALLEY_BW`, :data:`GRF_FORE_AFT_BW`."""
    T, stance = gait.stride_s, gait.toe_off_s
    d = (stance - T / 2) / stance  # double support as a fraction of the stance
    out = np.zeros((len(times), 3 * len(feet)))
    for j, foot in enumerate(feet):
        s = ((np.asarray(times, float) - (0.0 if foot == "right" else T / 2)) % T) / stance
        x = np.clip(np.minimum(s, 1 - s) / d, 0, 1)
        edge = GRF_PEAK_BW * x * x * (3 - 2 * x)
        mid = GRF_PEAK_BW - (GRF_PEAK_BW - GRF_VALLEY_BW) * np.sin(np.pi * np.clip((s - d) / (1 - 2 * d), 0, 1)) ** 2
        fore_aft = -GRF_FORE_AFT_BW * np.sin(2 * np.pi * np.clip(s, 0, 1))
        out[:, 3 * j] = np.where(s > 1, 0.0, fore_aft) * body_weight_n
        out[:, 3 * j + 1] = np.where(s > 1, 0.0, np.where(x < 1, edge, mid)) * body_weight_n
        out[:, 3 * j + 2] = np.where(s > 1, GRF_SWING_FACTOR, 1.0)
    return out


@dataclass(frozen=True)
class TargetGrf(Goal):
    """weight·Σ_feet factor·|F_xy − target|² / (body weight)²: the synthesis's pull towards :func:`target_grf`
    (fore-aft and vertical components; the sideways one is free)."""

    weight: float = GRF_WEIGHT
    gait: object = None

    key: ClassVar[str] = "target_grf"
    needs: ClassVar[tuple[str, ...]] = ("foot_force",)

    @classmethod
    def parameter_count(cls, model):
        return 1

    @classmethod
    def reference_count(cls, model):
        return 3 * len(model.feet)

    @classmethod
    def integrand(cls, model, point, ref, par):
        ref = ca.reshape(ref, 3, len(model.feet))
        miss = (point.foot_force[:2, :] - ref[:2, :]) / point.body_weight
        return par[0] * ca.sum2(ref[2, :] * ca.sum1(miss ** 2))

    def parameters(self, ctx):
        return np.array([self.weight])

    def reference(self, ctx, times):
        return target_grf(self.gait, times, ctx.model.feet, ctx.body_weight_n)


def _group_of(name: str) -> str:
    if name.startswith("pelvis_"):
        return "pelvis"
    return "right_leg" if name.endswith("_r") else "trunk_and_left_leg"


def synthesis_ocp(model: Model, gait: NormativeGait, mesh_s: float = SYNTHESIS_MESH_S) -> TrackingOCP:
    """The tracking OCP of the normative motion over right HS − margin … right TO + margin (times from right
    heel strike, s): Gupta weights (:data:`SYNTHESIS_WEIGHTS`), effort, ± :data:`AROUND_DATA` around the curves,
    no GRF to track, zero initial excitations."""
    start = -SYNTHESIS_MARGIN_S - SYNTHESIS_LEAD_IN_S
    intervals = int(np.ceil((gait.toe_off_s + 2 * SYNTHESIS_MARGIN_S + SYNTHESIS_LEAD_IN_S) / mesh_s - 1e-9))
    end = start + intervals * mesh_s  # whole mesh intervals: the IK sampling equals the mesh interval
    reference = normative_motion(gait, model)
    groups = tuple(TrackingGroup(name, tuple(c for c in model.coordinate_names if _group_of(c) == name), weight,
                                 VELOCITY_FACTOR) for name, weight in SYNTHESIS_WEIGHTS.items())
    bounds = tuple(CoordinateBound(c.name, -w, w, relative=True) for c in model.coordinates
                   for w in [AROUND_DATA[1] if c.kind == "slide" else AROUND_DATA[0]])
    na = len(model.actuators)
    return TrackingOCP(model=model, start=start, end=end, intervals=intervals, scheme=TRAPEZOIDAL, reference=reference,
                       goals=(CoordinateTracking(groups), TargetGrf(GRF_WEIGHT, gait), Effort(EFFORT_WEIGHT)),
                       goal_context=GoalContext(model, reference, model.total_mass * GRAVITY),
                       guess_excitation=lambda times: np.zeros((len(times), na)), mass_kg=model.total_mass,
                       bounds=bounds)


@dataclass
class Synthesis:
    """The synthetic trial: states (rad/m) and contact ground reactions (N, m, N·m; ground frame) on ``time``
    (s from the start of the synthetic trial), and how the tracking solve went."""

    time: np.ndarray
    q: np.ndarray
    u: np.ndarray
    feet: dict  # "right"/"left" → (force, cop, free moment)
    status: str
    success: bool
    iterations: int
    seconds: float
    tracking_rms_deg: float  # joint-angle RMS difference synthetic − normative (deg)


def synthesize(model: Model, gait: NormativeGait, mesh_s: float = SYNTHESIS_MESH_S, verbose: bool = False,
               progress=False) -> Synthesis:
    """Solve the synthesis OCP; its states and contact forces are the synthetic participant's data. ``verbose``:
    Ipopt's own output; ``progress``: as :meth:`CollocationProblem.solve`'s (True: a line updated in place,
    labelled "synthesis"; a callable; False: nothing)."""
    t0 = time.perf_counter()
    ocp = synthesis_ocp(model, gait, mesh_s)
    tr = transcribe(ocp)
    result = run_ipopt(tr, {"print_level": 5 if verbose else 0},
                       progress=collocation.iteration_report(progress, "synthesis"))
    values = tr.unpack(result.x)
    motion = motion_from_states(model, tr.times, values["q"], values["u"], "right")
    feet = {side: (r.force, r.cop, r.free_moment) for side, r in motion.feet.items()}
    hinge = [i for i, c in enumerate(model.coordinates) if c.kind == "hinge"]
    rms = float(np.degrees(np.sqrt(np.mean((values["q"] - ocp.reference(tr.times)[0])[:, hinge] ** 2))))
    keep = tr.times >= tr.times[0] + SYNTHESIS_LEAD_IN_S - 1e-9
    feet = {side: tuple(v[keep] for v in f) for side, f in feet.items()}
    return Synthesis(tr.times[keep] - tr.times[keep][0], values["q"][keep], values["u"][keep], feet, result.status,
                     result.success, result.iterations, time.perf_counter() - t0, rms)


def write_trial(synthesis: Synthesis, model: Model, folder: Path) -> dict:
    """Write the synthetic IK (degrees, OpenSim coordinate names) and GRF (``ground_force_{r,l}_*``) with its
    ExternalLoads XML into ``folder``; returns the file names."""
    q = synthesis.q.copy()
    hinge = [i for i, c in enumerate(model.coordinates) if c.kind == "hinge"]
    q[:, hinge] = np.degrees(q[:, hinge])
    write_storage(folder / IK_FILE, Table(synthesis.time, list(model.coordinate_names), q, in_degrees=True),
                  name="synthetic_ik (collocate demo)")
    write_storage(folder / GRF_FILE, grf_table(synthesis.time, synthesis.feet), name="synthetic_grf (collocate demo)")
    write_external_loads(folder / LOADS_FILE, GRF_FILE)
    return {"ik": IK_FILE, "grf": GRF_FILE, "external_loads": LOADS_FILE}


# ---- 3. the KAM problem on the synthetic participant ------------------------------------------------------------

PROBLEM_HEADER = """\
# Written by `collocate demo`: the KAM-reduction problem of problems/{source} ({what}; its goals, bounds, design
# space, contact calibration, dynamics, window, mesh and solver copied) on collocate's synthetic
# participant: gait3d.xml (generic gait2392 frames and masses, copied here) walking the normative curves of
# collocate/demo_data/normative_gait.yaml, made dynamically consistent by a tracking solve with the contact model.
# The synthetic IK is a smooth collocation solution, so it is not filtered again (trial.filter.cutoff_hz: null).
# Rerun it with `collocate solve demo_problem.yaml`.
"""


def problem_data(model: Model, transcription: str, problem: str = "recommended") -> dict:
    """The demo problem as YAML-ready data (paths relative to the output folder): the sections of
    :data:`DEMO_PROBLEMS` [``problem``] on the synthetic participant."""
    source = yaml.safe_load(DEMO_PROBLEMS[problem].read_text(encoding="utf-8"))
    what = DEMO_PROBLEM_NAMES[problem]
    data = {"name": "demo_kam_reduction",
            "description": f"collocate demo: {what} KAM reduction on a synthetic participant",
            "model": MODEL_FILE.name,
            "participant": {"mass_kg": round(model.total_mass, 4), "height_m": HEIGHT_M, "affected_side": "right"},
            "trial": {"ik": IK_FILE, "grf": GRF_FILE, "mapping": "r=right,l=left", "filter": {"cutoff_hz": None},
                      "event_threshold_n": DEMO_EVENT_THRESHOLD_N}}
    for key in PROBLEM_SECTIONS:
        if key in source:
            data[key] = copy.deepcopy(source[key])
    data["transcription"] = transcription
    return data


def write_problem(model: Model, folder: Path, transcription: str = "trapezoidal",
                  problem: str = "recommended") -> Path:
    """Copy the model into ``folder`` and write ``demo_problem.yaml`` there (:func:`problem_data`); returns the
    problem file's path."""
    (folder / MODEL_FILE.name).write_text(MODEL_FILE.read_text(encoding="utf-8"), encoding="utf-8")
    path = folder / PROBLEM_FILE
    text = yaml.safe_dump(problem_data(model, transcription, problem), sort_keys=False, allow_unicode=True)
    header = PROBLEM_HEADER.format(source=DEMO_PROBLEMS[problem].name, what=DEMO_PROBLEM_NAMES[problem])
    path.write_text(header + "\n" + text, encoding="utf-8")
    return path


# ---- 4. the whole demo ------------------------------------------------------------------------------------------

@dataclass
class DemoResult:
    """What ``collocate demo`` did: output folder, synthesis record, the KAM solution, timings (s)."""

    folder: Path
    synthesis: dict
    solution: object
    seconds: dict = field(default_factory=dict)  # "synthesis", "kam_build", "kam_solve", "total"
    #: kam/summary.json's "simulated_baseline" peaks (N·m, [first, second]) and "outcome" (vs_simulated, vs_measured)
    baseline: dict = field(default_factory=dict)
    outcome: dict = field(default_factory=dict)

    def peaks(self) -> dict:
        return self.solution.peak_summary()


def _synthesis_record(s: Synthesis, mesh_s: float) -> dict:
    return {"status": s.status, "success": s.success, "iterations": s.iterations, "seconds": s.seconds,
            "mesh_interval_s": mesh_s, "joint_angle_rms_vs_normative_deg": s.tracking_rms_deg,
            "weights": SYNTHESIS_WEIGHTS, "effort_weight": EFFORT_WEIGHT, "target_grf_weight": GRF_WEIGHT,
            "target_grf_swing_factor": GRF_SWING_FACTOR, "normative_file": NORMATIVE_FILE.name}


def build_participant(folder: Path, model: Model, mesh_s: float = SYNTHESIS_MESH_S, verbose: bool = False,
                      progress=False) -> dict:
    """Steps 1–2: synthesize the participant's IK and GRF files into ``folder``; returns the synthesis record."""
    synthesis = synthesize(model, load_normative(), mesh_s, verbose, progress)
    write_trial(synthesis, model, folder)
    record = _synthesis_record(synthesis, mesh_s)
    (folder / "synthesis.json").write_text(json.dumps(record, indent=2), encoding="utf-8")
    return record


def run_demo(folder="collocate-demo", transcription: str = "trapezoidal", verbose: bool = False,
             reuse: bool = False, progress=False, describe: bool = False,
             problem: str = "recommended") -> DemoResult:
    """The whole demo into ``folder``; ``reuse`` keeps a synthetic participant already there. What it prints
    follows ``collocate solve``: ``verbose``, Ipopt's own output of every solve; ``progress``, a progress line per
    solve (synthesis, simulated baseline, design) as :meth:`CollocationProblem.solve`'s (None: when stdout is a
    terminal and Ipopt's output is off); ``describe``, the built KAM problem (:meth:`CollocationProblem.describe`).
    By default nothing is printed. ``problem``: "recommended" (problems/kam_reduction.yaml's settings) or
    "gupta2022" (paper 004's file)."""
    t0 = time.perf_counter()
    if progress is None:
        progress = sys.stdout.isatty() and not verbose
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    model = load_model(MODEL_FILE)
    record_file = folder / "synthesis.json"
    if reuse and record_file.is_file() and (folder / IK_FILE).is_file() and (folder / GRF_FILE).is_file():
        record = {**json.loads(record_file.read_text(encoding="utf-8")), "reused": True}
    else:
        record = build_participant(folder, model, verbose=verbose, progress=progress)
    t1 = time.perf_counter()
    posed = load_problem(write_problem(model, folder, transcription, problem))
    # the demo folder is the demo's own: a rerun replaces its outputs (docs/demo.md)
    solution = collocation.build(posed, verbose=describe).solve(folder / "kam", ipopt_output=verbose,
                                                                  progress=progress, overwrite=True)
    seconds = {"synthesis": 0.0 if record.get("reused") else t1 - t0, "kam_build": solution.build_seconds,
               "kam_solve": solution.solve_seconds, "total": time.perf_counter() - t0}
    kam = json.loads((folder / "kam" / "summary.json").read_text(encoding="utf-8"))
    baseline = {k: kam["simulated_baseline"][k] for k in ("kam_peaks_nm", "kfm_peaks_nm")} \
        if "simulated_baseline" in kam else {}
    result = DemoResult(folder, record, solution, seconds, baseline, kam.get("outcome", {}))
    (folder / "demo_summary.json").write_text(json.dumps(demo_summary(result), indent=2, default=float),
                                              encoding="utf-8")
    return result


def demo_summary(result: DemoResult) -> dict:
    """JSON-ready summary: synthesis record, KAM status, peaks (N·m) before/after, timings (s)."""
    return {"synthesis": result.synthesis,
            "kam_status": "success" if result.solution.success else result.solution.status,
            "kam_iterations": result.solution.iterations, **result.peaks(), "simulated_baseline": result.baseline,
            "outcome": result.outcome, "seconds": result.seconds}


def headline(result: DemoResult) -> str:
    """The outcome against the simulated baseline (the same OCP without knee penalties; kam/summary.json
    ``outcome.vs_simulated``), then against the synthetic trial's own inverse dynamics ("measured",
    ``outcome.vs_measured``): KAM and KFM first/second peaks before → after (N·m, % change); then the times."""
    p = result.peaks()
    post = {m: p[f"{m}_peaks_nm"]["post"] for m in ("kam", "kfm")}

    def versus(label, pre, outcome):
        changes = {"kam": [-r for r in outcome["kam_reduction_pct"]], "kfm": outcome["kfm_change_pct"]}
        parts = [f"{m.upper()} " + ", ".join(f"{which} {a:.1f} → {b:.1f} N·m ({c:+.0f} %)" for which, a, b, c in
                                             zip(("1st", "2nd"), pre[m], post[m], changes[m])) for m in ("kam", "kfm")]
        met = "met" if outcome["met"] else "not met"
        return f"{label}: {'; '.join(parts)} (paper 004's outcome {met})"

    lines = []
    if result.baseline and "vs_simulated" in result.outcome:
        lines.append(versus("KAM peaks vs the simulated baseline (same OCP, knee penalties off)",
                            {m: result.baseline[f"{m}_peaks_nm"] for m in ("kam", "kfm")},
                            result.outcome["vs_simulated"]))
    lines.append(versus("KAM peaks vs the synthetic trial (measured, its inverse dynamics)",
                        {m: p[f"{m}_peaks_nm"]["pre"] for m in ("kam", "kfm")}, result.outcome["vs_measured"]))
    s = result.seconds
    status = "success" if result.solution.success else result.solution.status
    lines.append(f"{status}: synthesis {s['synthesis']:.0f} s, KAM solve {s['kam_solve']:.0f} s "
                 f"(build {s['kam_build']:.0f} s, {result.solution.iterations} iterations), total {s['total']:.0f} s")
    return "\n".join(lines)
