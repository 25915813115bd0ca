"""Post-hoc gait analyses (docs/method.md §3, defined in docs/analysis.md), the same code for a trial and a solution.

Everything works on a :class:`Motion`: time (s), coordinates q (rad / m) by name, and per-foot ground reactions
(force N, centre of pressure m — nan while unloaded, free moment N·m), all in the OpenSim **ground** frame
(Y up, X forward, Z right). Build one from a trial (:func:`motion_from_trial`) or from simulated states and the
contact model (:func:`motion_from_states`); the analysis functions take a :class:`~collocate.model.Model` and a
Motion and never ask where it came from.

Landmarks (body origins of the gait2392 frames, docs/mjcf-conventions.md): ankle joint centre = ``talus_<s>``
origin; knee joint centre = the ``knee_angle_<s>`` joint anchor (the ``tibia_<s>`` origin in gait2392 / gait3d);
foot long axis = ``calcn_<s>`` origin → ``toes_<s>`` origin. Direction of progression = horizontal velocity of
the ``pelvis`` origin over the motion relative to the walking surface (a treadmill belt is detected when the
pelvis stays put: :func:`belt_velocity`). Side sign ``s`` = +1 right, −1 left (lateral = s·(progression × up)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .data.processing import DEFAULT_THRESHOLD_N, detect_events, spline_derivatives
from .data.grf import cop_from_moment
from .data.trial import FootReaction, GRAVITY, is_translational
from .errors import DataError, ModelError
from .model import Model, point_load

FEET = ("right", "left")
SUFFIX = {"right": "r", "left": "l"}
UP = np.array([0.0, 1.0, 0.0])  # ground-frame vertical
STANCE_POINTS = 101  # samples of a curve over 0–100 % stance


# ---- the input -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Motion:
    """A motion with its ground reactions, ground frame.

    ``time`` (N,) s; ``coordinate_names`` (n,); ``q`` (N, n) rad / m; ``feet``: ``"right"``/``"left"`` →
    :class:`~collocate.data.FootReaction` (force N, CoP m nan unloaded, free moment N·m) on ``time``;
    ``side``: the affected leg. ``qdot`` (per s) and ``qddot`` (per s²) are optional: when missing they come
    from a quintic interpolating spline of ``q`` (resp. ``qdot``). ``belt_velocity`` (3,) m/s, ground frame:
    the velocity of the walking surface (a treadmill belt); None = detect it (:func:`belt_velocity`).
    """

    time: np.ndarray
    coordinate_names: tuple
    q: np.ndarray
    feet: dict
    side: str
    qdot: np.ndarray | None = None
    qddot: np.ndarray | None = None
    belt_velocity: np.ndarray | None = None
    notes: list = field(default_factory=list)

    def __post_init__(self):
        if self.side not in FEET:
            raise DataError(f"affected side {self.side!r}: expected 'right' or 'left'")
        if np.shape(self.q) != (len(self.time), len(self.coordinate_names)):
            raise DataError(f"q has shape {np.shape(self.q)}, expected ({len(self.time)}, "
                            f"{len(self.coordinate_names)}) (time × coordinates)")

    def columns(self, model: Model) -> np.ndarray:
        """Indices of the model's coordinates among :attr:`coordinate_names`."""
        missing = [c for c in model.coordinate_names if c not in self.coordinate_names]
        if missing:
            raise DataError(f"motion lacks the model's coordinate(s) {', '.join(missing[:5])}")
        return np.array([list(self.coordinate_names).index(c) for c in model.coordinate_names])

    def model_states(self, model: Model):
        """(q, q̇, q̈), each (N, model.n), in the model's coordinate order."""
        cols = self.columns(model)
        q = np.asarray(self.q, float)[:, cols]
        if self.qdot is None:
            _, qd, qdd = spline_derivatives(self.time, q, self.time)
            return q, qd, (qdd if self.qddot is None else np.asarray(self.qddot, float)[:, cols])
        qd = np.asarray(self.qdot, float)[:, cols]
        qdd = spline_derivatives(self.time, qd, self.time)[1] if self.qddot is None else \
            np.asarray(self.qddot, float)[:, cols]
        return q, qd, qdd

    def model_q_at(self, model: Model, time_s: float) -> np.ndarray:
        """Model coordinates (rad / m) at one time (s), linear interpolation."""
        q = np.asarray(self.q, float)[:, self.columns(model)]
        return np.array([np.interp(time_s, self.time, col) for col in q.T])

    def foot(self, foot: str) -> FootReaction:
        if foot not in self.feet:
            raise DataError(f"motion has no ground reaction for the {foot} foot")
        return self.feet[foot]


def motion_from_trial(trial, times, side: str, names=None, belt_velocity=None) -> Motion:
    """A :class:`Motion` of a :class:`~collocate.data.Trial` on ``times`` (s): filtered-spline kinematics
    (``Trial.kinematics``) and linearly resampled ground reactions of both feet."""
    kin = trial.kinematics(times, names)
    feet = {f: trial.ground_reaction(f, times) for f in FEET if f in trial.feet}
    return Motion(np.asarray(times, float), tuple(kin.names), kin.q, feet, side, kin.qdot, kin.qddot,
                  None if belt_velocity is None else np.asarray(belt_velocity, float))


def motion_from_states(model: Model, time, q, qdot, side: str, qddot=None, floor_velocity=None) -> Motion:
    """A :class:`Motion` of simulated states (model coordinate order, rad / m and per s) with the ground
    reactions of the model's contact spheres, summed per foot (bodies ``*_r`` / ``*_l``) and reduced to CoP on
    the plane y = 0 plus free moment. ``floor_velocity``: treadmill belt velocity (m/s, ground frame)."""
    q, qdot = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(qdot, float))
    forces, points = model.sphere_loads(q, qdot, floor_velocity)  # N × sphere × 3
    feet = {}
    for foot in FEET:
        idx = [k for k, s in enumerate(model.contact_spheres) if s.body.endswith("_" + SUFFIX[foot])]
        if idx:
            force = forces[:, idx].sum(axis=1)
            moment = np.cross(points[:, idx], forces[:, idx]).sum(axis=1)
            cop, free = cop_from_moment(force, moment, np.zeros(3))
            feet[foot] = FootReaction(foot, np.asarray(time, float), force, cop, free)
    return Motion(np.asarray(time, float), model.coordinate_names, q, feet, side, qdot,
                  None if qddot is None else np.asarray(qddot, float),
                  None if floor_velocity is None else np.asarray(floor_velocity, float))


# ---- events, landmarks, directions ---------------------------------------------------------------------
def stance(motion: Motion, foot: str, threshold_n: float = DEFAULT_THRESHOLD_N) -> tuple[float, float]:
    """First complete stance (heel strike, toe-off) in s of ``foot``: vertical GRF above ``threshold_n``."""
    r = motion.foot(foot)
    found = detect_events(motion.time, r.force[:, 1], threshold_n).stances()
    if not found:
        raise DataError(f"no complete stance of the {foot} foot (vertical GRF > {threshold_n:g} N) in the motion "
                        f"({motion.time[0]:g}–{motion.time[-1]:g} s)")
    return found[0]


def heel_strikes(motion: Motion, foot: str, threshold_n: float = DEFAULT_THRESHOLD_N) -> np.ndarray:
    """Heel-strike times (s) of ``foot``."""
    return detect_events(motion.time, motion.foot(foot).force[:, 1], threshold_n).heel_strike


def _body_frames(model: Model, q: np.ndarray):
    """Body origins (N, nbody, 3) m and rotations ground←body (N, nbody, 3, 3) at many configurations."""
    q = np.atleast_2d(q)
    origins, rotations, _ = model.kinematics_function.map(q.shape[0])(q.T)
    nb = len(model.body_names)
    origins = np.array(origins).reshape(3, q.shape[0], nb).transpose(1, 2, 0)
    rotations = np.array(rotations).reshape(9, q.shape[0], nb).transpose(1, 2, 0)
    return origins, rotations.reshape(q.shape[0], nb, 3, 3)


def body_points(model: Model, q, body: str, point_body=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Ground-frame position (N, 3) m of a point fixed in ``body`` (body-frame coordinates, m) at each q."""
    origins, rotations = _body_frames(model, q)
    b = model.body_id(body)
    return origins[:, b] + rotations[:, b] @ np.asarray(point_body, float)


def knee_centre(model: Model, q, side: str) -> np.ndarray:
    """Knee joint centre (N, 3) m, ground frame: the ``knee_angle_<s>`` joint anchor in ``tibia_<s>``."""
    s = SUFFIX[side]
    joint = next((j for j in model.joints if j.name == f"knee_angle_{s}"), None)
    anchor = np.zeros(3) if joint is None else np.asarray(model.mjmodel.jnt_pos[joint.joint_id], float)
    return body_points(model, q, f"tibia_{s}", anchor)


def ankle_centre(model: Model, q, side: str) -> np.ndarray:
    """Ankle joint centre (N, 3) m, ground frame: the ``talus_<s>`` origin."""
    return body_points(model, q, f"talus_{SUFFIX[side]}")


TREADMILL_SPEED = 0.2  # m/s: a pelvis slower than this over the motion walks on a treadmill
BELT_STANCE = (0.2, 0.6)  # fractions of the stance over which the stance ankle's velocity gives the belt's


def _pelvis_velocity(model: Model, motion: Motion) -> np.ndarray:
    """Mean horizontal velocity (3,) m/s of the pelvis origin over the motion."""
    ends = np.asarray(motion.q, float)[[0, -1]][:, motion.columns(model)]
    pelvis = body_points(model, ends, "pelvis")
    return _horizontal(pelvis[1] - pelvis[0]) / (motion.time[-1] - motion.time[0])


def belt_velocity(model: Model, motion: Motion, threshold_n: float = DEFAULT_THRESHOLD_N) -> np.ndarray:
    """Velocity (3,) m/s, ground frame, of the surface under the feet. ``motion.belt_velocity`` when given;
    zero when the pelvis progresses (mean horizontal speed ≥ 0.2 m/s: overground); otherwise a treadmill, whose
    belt velocity is the mean horizontal velocity of the affected ankle centre over 20–60 % of its stance."""
    if motion.belt_velocity is not None:
        return np.asarray(motion.belt_velocity, float)
    if np.linalg.norm(_pelvis_velocity(model, motion)) >= TREADMILL_SPEED:
        return np.zeros(3)
    hs, to = stance(motion, motion.side, threshold_n)
    t0, t1 = (hs + f * (to - hs) for f in BELT_STANCE)
    ankle = ankle_centre(model, np.stack([motion.model_q_at(model, t) for t in (t0, t1)]), motion.side)
    return _horizontal(ankle[1] - ankle[0]) / (t1 - t0)


def progression_direction(model: Model, motion: Motion) -> np.ndarray:
    """Unit horizontal direction of progression (3,), ground frame: the pelvis origin's mean velocity relative
    to the walking surface (pelvis velocity − :func:`belt_velocity`), projected on the ground plane."""
    relative = _pelvis_velocity(model, motion) - _horizontal(belt_velocity(model, motion))
    speed = np.linalg.norm(relative)
    if speed < TREADMILL_SPEED / 10:
        raise DataError(f"the pelvis moves {speed:.2g} m/s relative to the walking surface: no direction of "
                        "progression")
    return relative / speed


def _horizontal(v: np.ndarray) -> np.ndarray:
    return v - (v @ UP)[..., None] * UP if np.ndim(v) > 1 else v - (v @ UP) * UP


def side_sign(side: str) -> float:
    """+1 for the right leg, −1 for the left (the mirror of every medio-lateral quantity)."""
    return 1.0 if side == "right" else -1.0


def lateral_direction(direction: np.ndarray, side: str) -> np.ndarray:
    """Unit horizontal axis pointing lateral of ``side`` leg: s·(progression × up) (right of travel for +1)."""
    return side_sign(side) * np.cross(direction, UP)


# ---- knee moments ---------------------------------------------------------------------------------------
def coordinate_sign(model: Model, coordinate: str, side: str, motion_kind: str) -> float:
    """+1 when increasing ``coordinate`` moves the ankle (talus origin) the anatomical way ``motion_kind``
    relative to the femur, −1 otherwise; from the model's kinematics at q = 0.

    ``motion_kind``: ``"flexion"`` (ankle posterior, femur −x) or ``"adduction"`` (ankle medial, femur −s·z).
    gait2392 / gait3d: knee_angle → −1 (flexion is negative), knee_adduction → +1 on both sides.
    """
    s = SUFFIX[side]
    toward = {"flexion": np.array([-1.0, 0.0, 0.0]),
              "adduction": np.array([0.0, 0.0, -side_sign(side)])}[motion_kind]
    q = np.zeros((2, model.n))
    q[1, model.coordinate_index(coordinate)] = 0.1
    origins, rotations = _body_frames(model, q)
    femur, talus = model.body_id(f"femur_{s}"), model.body_id(f"talus_{s}")
    rel = [rotations[k, femur].T @ (origins[k, talus] - origins[k, femur]) for k in range(2)]
    moved = float((rel[1] - rel[0]) @ toward)
    if abs(moved) < 1e-6:
        raise ModelError(f"{coordinate} does not move the ankle {motion_kind}-wise relative to femur_{s}")
    return math.copysign(1.0, moved)


def external_knee_moments_from_forces(model: Model, tau, side: str) -> dict:
    """External KAM and KFM (N·m, (N,) each) from internal generalized forces ``tau`` (N, n) (inverse dynamics
    or actuator torques): KAM = −a·τ[knee_adduction_<s>], KFM = −f·τ[knee_angle_<s>], with a, f the signs of
    :func:`coordinate_sign` (+1 when the coordinate increases in adduction / flexion). Positive = varus
    (adducting) resp. flexing external moment. A model without the coordinate gets NaN for that moment (use
    :func:`grf_knee_adduction_moment` for models without knee adduction)."""
    s = SUFFIX[side]
    tau = np.atleast_2d(np.asarray(tau, float))
    out = {}
    for key, coordinate, kind in (("kam", f"knee_adduction_{s}", "adduction"), ("kfm", f"knee_angle_{s}", "flexion")):
        if coordinate not in model.coordinate_names:
            out[key] = np.full(tau.shape[0], np.nan)
            continue
        sign = coordinate_sign(model, coordinate, side, kind)
        out[key] = -sign * tau[:, model.coordinate_index(coordinate)]
    return out


def foot_wrenches(motion: Motion) -> dict:
    """Per ``calcn_<s>`` body: the wrench (N, 6) of that foot's measured load (force at the CoP plus free
    moment; zero while unloaded), in :meth:`Model.inverse_dynamics` form."""
    out = {}
    for foot, r in motion.feet.items():
        loaded = np.all(np.isfinite(r.cop), axis=1)[:, None]
        wrench = point_load(np.where(loaded, r.cop, 0.0), np.where(loaded, r.force, 0.0),
                            np.where(loaded, r.free_moment, 0.0))
        out[f"calcn_{SUFFIX[foot]}"] = wrench
    return out


def external_knee_moments(model: Model, motion: Motion, side: str) -> dict:
    """External KAM and KFM (N·m) of ``side`` over ``motion.time``: ``{"kam": (N,), "kfm": (N,)}``.

    Inverse dynamics of the motion with both feet's ground reactions applied to ``calcn_*``, then
    :func:`external_knee_moments_from_forces`. A model without ``knee_adduction_<s>`` gets the KAM as the
    ground reactions' moment about the knee centre (:func:`grf_knee_adduction_moment`) instead.
    """
    q, qd, qdd = motion.model_states(model)
    return knee_moments_of(model, model.inverse_dynamics(q, qd, qdd, foot_wrenches(motion)), motion, side)


def knee_moments_of(model: Model, tau, motion: Motion, side: str) -> dict:
    """External KAM and KFM (N·m) of ``side`` from generalized forces ``tau`` (N, n) and the ``motion`` they
    belong to: :func:`external_knee_moments_from_forces`, except that a model without ``knee_adduction_<s>`` gets
    the KAM as the ground reactions' moment about the knee centre (:func:`grf_knee_adduction_moment`)."""
    moments = external_knee_moments_from_forces(model, tau, side)
    if f"knee_adduction_{SUFFIX[side]}" not in model.coordinate_names:
        moments["kam"] = grf_knee_adduction_moment(model, motion, side)
    return moments


def grf_knee_adduction_moment(model: Model, motion: Motion, side: str) -> np.ndarray:
    """External KAM (N·m, (N,)) as the frontal component of the foot's ground reaction moment about the knee
    centre, in the tibia frame: s·[(CoP − K) × F + T_free]·x_tibia (x_tibia = the tibia's anterior axis).
    Neglects the weight and inertia of shank and foot (a few % of the moment in stance); 0 while unloaded."""
    s = SUFFIX[side]
    q = np.asarray(motion.q, float)[:, motion.columns(model)]
    r = motion.foot(side)
    loaded = np.all(np.isfinite(r.cop), axis=1)
    moment = np.cross(np.where(loaded[:, None], r.cop, 0.0) - knee_centre(model, q, side), r.force) + r.free_moment
    x_tibia = _body_frames(model, q)[1][:, model.body_id(f"tibia_{s}"), :, 0]
    return np.where(loaded, side_sign(side) * np.einsum("ij,ij->i", moment, x_tibia), 0.0)


def percent_bw_ht(moment_nm, mass_kg: float, height_m: float):
    """A moment (N·m) in % body weight × height: 100·M/(m·g·h), g = 9.80665 m/s²."""
    return 100.0 * np.asarray(moment_nm, float) / (mass_kg * GRAVITY * height_m)


def per_kg(moment_nm, mass_kg: float):
    """A moment (N·m) per kg body mass (N·m/kg)."""
    return np.asarray(moment_nm, float) / mass_kg


def peaks(time, curve, stance_start: float, stance_end: float) -> tuple[float, float]:
    """(first, second) peak: the maximum of ``curve`` over samples with time in the first half
    [HS, HS + T/2] resp. the second half [HS + T/2, TO] of the stance (T = TO − HS), s."""
    time, curve = np.asarray(time, float), np.asarray(curve, float)
    mid = 0.5 * (stance_start + stance_end)
    eps = 1e-9 * max(1.0, abs(stance_end))
    halves = [(time >= stance_start - eps) & (time <= mid + eps), (time >= mid - eps) & (time <= stance_end + eps)]
    if not all(h.any() for h in halves):
        raise DataError(f"no samples in one half of the stance {stance_start:g}–{stance_end:g} s")
    return float(np.max(curve[halves[0]])), float(np.max(curve[halves[1]]))


def peak_changes(pre, post) -> dict:
    """Change of (first, second) peaks pre → post: ``{"first"|"second": {"pre", "post", "change",
    "change_percent"}}``; change = post − pre (unit of the peaks), percent = 100·change/|pre| (nan if pre = 0)."""
    out = {}
    for name, a, b in zip(("first", "second"), pre, post):
        out[name] = {"pre": float(a), "post": float(b), "change": float(b - a),
                     "change_percent": 100.0 * (b - a) / abs(a) if a else float("nan")}
    return out


def over_stance(motion: Motion, curve, side: str, points: int = STANCE_POINTS,
                threshold_n: float = DEFAULT_THRESHOLD_N) -> tuple[np.ndarray, np.ndarray]:
    """(% stance 0–100, curve) of ``side``'s first stance, linear interpolation onto ``points`` samples."""
    hs, to = stance(motion, side, threshold_n)
    percent = np.linspace(0.0, 100.0, points)
    return percent, np.interp(hs + percent / 100.0 * (to - hs), motion.time, np.asarray(curve, float))


# ---- critical coordinates -------------------------------------------------------------------------------
def critical_coordinates(names, q_pre, q_post, rotational=None, ddof: int = 0) -> dict:
    """Critical coordinates (method.md §3) of one trial.

    ``q_pre``, ``q_post``: (N, n) on the same normalised time grid, rad for rotations. Only rotational
    coordinates take part (``rotational``: (n,) booleans; default: names not ``*_tx/ty/tz``). Δᵢ = mean over time
    of (q_post − q_pre) in degrees; i is critical when |Δᵢ| > |mean_j Δⱼ| + SD_j(Δⱼ). SD with ``ddof`` = 0
    (the population SD: the Δⱼ are the whole set of the model's rotational coordinates, not a sample of a larger set).

    Returns ``{"delta_deg": {name: Δ}, "threshold_deg": float, "critical": [names, in input order]}``.
    """
    names = list(names)
    keep = np.array([not is_translational(n) for n in names] if rotational is None else rotational, dtype=bool)
    diff = np.asarray(q_post, float)[:, keep] - np.asarray(q_pre, float)[:, keep]
    delta = np.degrees(diff.mean(axis=0))
    threshold = float(abs(delta.mean()) + delta.std(ddof=ddof))
    kept = [n for n, k in zip(names, keep) if k]
    return {"delta_deg": {n: float(d) for n, d in zip(kept, delta)}, "threshold_deg": threshold,
            "critical": [n for n, d in zip(kept, delta) if abs(d) > threshold]}


def consistent_critical_coordinates(critical_sets, threshold: float = 0.8) -> list:
    """Coordinates critical in at least ``threshold`` (fraction, default 0.8 = 4 of 5) of a participant's trials.

    ``critical_sets``: one iterable of names per trial. Order: first appearance."""
    sets = [set(s) for s in critical_sets]
    if not sets:
        return []
    needed = math.ceil(threshold * len(sets) - 1e-9)
    order = list(dict.fromkeys(n for s in critical_sets for n in s))
    return [n for n in order if sum(n in s for s in sets) >= needed]


# ---- step parameters, foot progression ------------------------------------------------------------------
def step_parameters(model: Model, motion: Motion, side: str, threshold_n: float = DEFAULT_THRESHOLD_N) -> dict:
    """Step from the first heel strike of ``side`` (affected) to the next heel strike of the other leg.

    Ankle joint centres (talus origins) each at its own heel strike, in the frame of the walking surface (ground
    frame overground; moved by −v_belt·t on a treadmill, :func:`belt_velocity`); d = direction of progression,
    m = d × up (pointing right of travel). Returns ``step_length_m`` = (p_other − p_side)·d,
    ``step_width_m`` = (p_right − p_left)·m (positive when the right foot lies right of the left; negative for a
    cross-over), ``step_time_s`` = t_other − t_side.
    """
    other = "left" if side == "right" else "right"
    t_side = stance(motion, side, threshold_n)[0]
    later = heel_strikes(motion, other, threshold_n)
    later = later[later > t_side]
    if not later.size:
        raise DataError(f"no {other} heel strike after the {side} heel strike at {t_side:g} s")
    t_other = float(later[0])
    belt = belt_velocity(model, motion, threshold_n)  # footfalls in the surface's frame: p − v_belt·t
    p_side = ankle_centre(model, motion.model_q_at(model, t_side), side)[0] - belt * t_side
    p_other = ankle_centre(model, motion.model_q_at(model, t_other), other)[0] - belt * t_other
    d = progression_direction(model, motion)
    right_minus_left = (p_side - p_other) * side_sign(side)
    return {"step_length_m": float((p_other - p_side) @ d), "step_width_m": float(right_minus_left @ np.cross(d, UP)),
            "step_time_s": t_other - t_side}


def foot_progression_angle(model: Model, motion: Motion, side: str, time: float | None = None,
                           threshold_n: float = DEFAULT_THRESHOLD_N) -> float:
    """Foot progression angle (deg) of ``side`` at ``time`` (s; default its first heel strike): the angle from
    the direction of progression d to the foot's long axis (calcn origin → toes origin) projected on the ground
    plane; positive = toe-out (toe rotated lateral, +Z for the right foot and −Z for the left walking along +X)."""
    if time is None:
        time = stance(motion, side, threshold_n)[0]
    q = motion.model_q_at(model, time)
    s = SUFFIX[side]
    axis = _horizontal(body_points(model, q, f"toes_{s}")[0] - body_points(model, q, f"calcn_{s}")[0])
    d = progression_direction(model, motion)
    return math.degrees(math.atan2(axis @ lateral_direction(d, side), axis @ d))


# ---- lever arms -----------------------------------------------------------------------------------------
def grf_lever_arm(model: Model, motion: Motion, side: str, threshold_n: float = DEFAULT_THRESHOLD_N) -> dict:
    """Lever arms (m) of ``side``'s resultant ground reaction about its knee centre, mean over its first stance.

    Per loaded stance sample: the moment of the force F at the CoP about the knee centre K on the plane's normal
    axis divided by the magnitude of F projected on the plane = the distance from K to the line of action in that
    plane. Frontal plane ⟂ d (progression), signed positive when the line passes **medial** of K (varus-producing):
    s·[(CoP − K) × F]·d / |F_frontal|. Sagittal plane ⟂ m = d × up, signed positive when the line passes
    **posterior** of K (flexion-producing): −[(CoP − K) × F]·m / |F_sagittal|. The free moment does not move the
    line of action. Returns signed means and means of the absolute values: ``frontal_m``, ``frontal_abs_m``,
    ``sagittal_m``, ``sagittal_abs_m``.
    """
    hs, to = stance(motion, side, threshold_n)
    r = motion.foot(side)
    frames = (motion.time >= hs) & (motion.time < to) & np.all(np.isfinite(r.cop), axis=1)
    q = np.asarray(motion.q, float)[frames][:, motion.columns(model)]
    force = r.force[frames]
    moment = np.cross(r.cop[frames] - knee_centre(model, q, side), force)
    d = progression_direction(model, motion)
    m = np.cross(d, UP)
    frontal = side_sign(side) * (moment @ d) / _in_plane(force, d)
    sagittal = -(moment @ m) / _in_plane(force, m)
    return {"frontal_m": float(frontal.mean()), "frontal_abs_m": float(np.abs(frontal).mean()),
            "sagittal_m": float(sagittal.mean()), "sagittal_abs_m": float(np.abs(sagittal).mean())}


def _in_plane(force: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """|force projected on the plane with unit ``normal``| (N), per row."""
    return np.linalg.norm(force - (force @ normal)[:, None] * normal, axis=1)


# ---- summaries ------------------------------------------------------------------------------------------
def knee_moment_summary(model: Model, motion: Motion, side: str, mass_kg: float, height_m: float,
                        threshold_n: float = DEFAULT_THRESHOLD_N) -> dict:
    """First and second peaks of the external KAM and KFM of one motion in N·m, %BW·Ht and N·m/kg."""
    moments = external_knee_moments(model, motion, side)
    hs, to = stance(motion, side, threshold_n)
    out = {}
    for key, curve in moments.items():
        values = dict(zip(("first", "second"), peaks(motion.time, curve, hs, to)))
        out[key] = {}
        for unit, scale in (("nm", 1.0), ("pct_bw_ht", percent_bw_ht(1.0, mass_kg, height_m)),
                            ("nm_per_kg", per_kg(1.0, mass_kg))):
            out[key].update({f"{p}_peak_{unit}": float(v * scale) for p, v in values.items()})
    return out


def _normalised_q(model: Model, motion: Motion, points: int = STANCE_POINTS) -> np.ndarray:
    """Model coordinates on ``points`` samples spanning the motion's time (0–100 % of the window)."""
    q = np.asarray(motion.q, float)[:, motion.columns(model)]
    grid = np.linspace(motion.time[0], motion.time[-1], points)
    return np.stack([np.interp(grid, motion.time, col) for col in q.T], axis=1)


def _pre_post_change(pre: dict, post: dict) -> dict:
    return {"pre": pre, "post": post, "change": {k: post[k] - pre[k] for k in pre}}


def summarize(model: Model, motion_pre: Motion, motion_post: Motion, side: str, height_m: float,
              mass_kg: float, threshold_n: float = DEFAULT_THRESHOLD_N) -> dict:
    """Every §3 analysis of one trial, pre (experiment) vs post (simulation), JSON-ready (units in the keys).

    Keys: ``kam``/``kfm`` (peaks pre/post in N·m, %BW·Ht, N·m/kg and their changes, ``change_percent`` of the
    N·m peaks), ``critical_coordinates`` (over the two motions' windows, each normalised to 101 samples),
    ``step`` and ``lever_arm`` (pre, post, change), ``foot_progression_angle_deg`` (pre, post, change).
    """
    moments = {k: knee_moment_summary(model, m, side, mass_kg, height_m, threshold_n) for k, m in
               (("pre", motion_pre), ("post", motion_post))}
    out = {"side": side, "mass_kg": mass_kg, "height_m": height_m}
    for key in ("kam", "kfm"):
        pre, post = moments["pre"][key], moments["post"][key]
        pair = lambda d: (d["first_peak_nm"], d["second_peak_nm"])  # noqa: E731
        changes = peak_changes(pair(pre), pair(post))
        out[key] = {**_pre_post_change(pre, post),
                    "change_percent": {p: changes[p]["change_percent"] for p in ("first", "second")}}
    rotational = [c.kind == "hinge" for c in model.coordinates]
    out["critical_coordinates"] = critical_coordinates(model.coordinate_names, _normalised_q(model, motion_pre),
                                                       _normalised_q(model, motion_post), rotational)
    out["step"] = _pre_post_change(step_parameters(model, motion_pre, side, threshold_n),
                                   step_parameters(model, motion_post, side, threshold_n))
    fpa = [foot_progression_angle(model, m, side, threshold_n=threshold_n) for m in (motion_pre, motion_post)]
    out["foot_progression_angle_deg"] = {"pre": fpa[0], "post": fpa[1], "change": fpa[1] - fpa[0]}
    out["lever_arm"] = _pre_post_change(grf_lever_arm(model, motion_pre, side, threshold_n),
                                        grf_lever_arm(model, motion_post, side, threshold_n))
    return out


def flatten(summary: dict, prefix: str = "") -> dict:
    """Numeric leaves of a nested summary as ``{"kam.pre.first_peak_nm": value}``."""
    out = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[name] = float(value)
    return out


def participant_table(summaries, threshold: float = 0.8) -> list:
    """One row per numeric metric of :func:`summarize` over a participant's trials: ``{"metric", "mean", "sd",
    "n"}`` (sample SD, ddof = 1: the trials sample the participant's gait; None for one trial), then one row
    ``{"metric": "consistent_critical_coordinates", "names": [...], "n"}`` (≥ ``threshold`` of the trials)."""
    flat = [flatten(s) for s in summaries]
    metrics = list(dict.fromkeys(k for f in flat for k in f))
    rows = []
    for metric in metrics:
        values = np.array([f[metric] for f in flat if metric in f], float)
        rows.append({"metric": metric, "mean": float(np.mean(values)),
                     "sd": float(np.std(values, ddof=1)) if values.size > 1 else None, "n": int(values.size)})
    sets = [s["critical_coordinates"]["critical"] for s in summaries if "critical_coordinates" in s]
    rows.append({"metric": "consistent_critical_coordinates", "names": consistent_critical_coordinates(sets, threshold),
                 "n": len(sets)})
    return rows
