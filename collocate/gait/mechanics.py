"""Gait mechanics the solvers and the analyses share (docs/analysis.md): the :class:`Motion`, gait events,
landmarks, the walking surface and the direction of progression, knee moments and their peaks.

Everything works on a :class:`Motion`: time (s), coordinates q (rad / m) by name, and per-foot ground reactions
(force N, centre of pressure m — nan while unloaded, free moment N·m), all in the OpenSim **ground** frame
(Y up, X forward, Z right). Build one from a trial (:func:`collocate.gait.reference.trial_motion`) or from simulated
states and the contact model (:func:`motion_from_states`); the functions take a :class:`~collocate.model.Model`
and a Motion and never ask where it came from.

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

from ..conventions import DEFAULT_EVENT_THRESHOLD_N as DEFAULT_THRESHOLD_N
from ..conventions import GRAVITY, PELVIS_ROTATIONS, PELVIS_TRANSLATIONS, SIDE_SUFFIX, SIDES, UP, side_sign
from ..data.grf import cop_from_moment
from ..data.processing import detect_events, spline_derivatives
from ..data.trial import FootReaction
from ..errors import DataError, ModelError
from ..model.model import Model, point_load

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
        if self.side not in SIDES:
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


def motion_from_states(model: Model, time, q, qdot, side: str, qddot=None, floor_velocity=None) -> Motion:
    """A :class:`Motion` of simulated states (model coordinate order, rad / m and per s) with the ground
    reactions of the model's contact spheres, summed per foot (bodies ``*_r`` / ``*_l``) and reduced to CoP on
    the plane y = 0 plus free moment. ``floor_velocity``: treadmill belt velocity (m/s, ground frame)."""
    q, qdot = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(qdot, float))
    forces, points = model.sphere_loads(q, qdot, floor_velocity)  # N × sphere × 3
    feet = {}
    for foot in SIDES:
        idx = [k for k, s in enumerate(model.contact_spheres) if s.body.endswith("_" + SIDE_SUFFIX[foot])]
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


def body_frames(model: Model, q: np.ndarray):
    """Body origins (N, nbody, 3) m and rotations ground←body (N, nbody, 3, 3) at many configurations."""
    q = np.atleast_2d(q)
    origins, rotations, _ = model.kinematics_function.map(q.shape[0])(q.T)
    nb = len(model.body_names)
    origins = np.array(origins).reshape(3, q.shape[0], nb).transpose(1, 2, 0)
    rotations = np.array(rotations).reshape(9, q.shape[0], nb).transpose(1, 2, 0)
    return origins, rotations.reshape(q.shape[0], nb, 3, 3)


def body_points(model: Model, q, body: str, point_body=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Ground-frame position (N, 3) m of a point fixed in ``body`` (body-frame coordinates, m) at each q."""
    origins, rotations = body_frames(model, q)
    b = model.body_id(body)
    return origins[:, b] + rotations[:, b] @ np.asarray(point_body, float)


def joint_centre(model: Model, q, joint: str, body: str) -> np.ndarray:
    """A joint's centre (N, 3) m, ground frame: its anchor in ``body`` (the body's origin without the joint)."""
    found = next((j for j in model.joints if j.name == joint), None)
    anchor = np.zeros(3) if found is None else np.asarray(model.mjmodel.jnt_pos[found.joint_id], float)
    return body_points(model, q, body, anchor)


def knee_centre(model: Model, q, side: str) -> np.ndarray:
    """Knee joint centre (N, 3) m, ground frame: the ``knee_angle_<s>`` joint anchor in ``tibia_<s>``."""
    s = SIDE_SUFFIX[side]
    return joint_centre(model, q, f"knee_angle_{s}", f"tibia_{s}")


def hip_centre(model: Model, q, side: str) -> np.ndarray:
    """Hip joint centre (N, 3) m, ground frame: the ``hip_flexion_<s>`` joint anchor in ``femur_<s>``."""
    s = SIDE_SUFFIX[side]
    return joint_centre(model, q, f"hip_flexion_{s}", f"femur_{s}")


def ankle_centre(model: Model, q, side: str) -> np.ndarray:
    """Ankle joint centre (N, 3) m, ground frame: the ``talus_<s>`` origin."""
    return body_points(model, q, f"talus_{SIDE_SUFFIX[side]}")


TREADMILL_SPEED = 0.2  # m/s: a pelvis slower than this over the motion walks on a treadmill
BELT_STANCE = (0.2, 0.6)  # fractions of the stance over which the stance ankle's velocity gives the belt's


def pelvis_velocity(model: Model, motion: Motion) -> np.ndarray:
    """Mean horizontal velocity (3,) m/s of the pelvis origin over the motion."""
    ends = np.asarray(motion.q, float)[[0, -1]][:, motion.columns(model)]
    pelvis = body_points(model, ends, "pelvis")
    return horizontal(pelvis[1] - pelvis[0]) / (motion.time[-1] - motion.time[0])


def belt_velocity(model: Model, motion: Motion, threshold_n: float = DEFAULT_THRESHOLD_N) -> np.ndarray:
    """Velocity (3,) m/s, ground frame, of the surface under the feet. ``motion.belt_velocity`` when given;
    zero when the pelvis progresses (mean horizontal speed ≥ 0.2 m/s: overground); otherwise a treadmill, whose
    belt velocity is the mean horizontal velocity of the affected ankle centre over 20–60 % of its stance."""
    if motion.belt_velocity is not None:
        return np.asarray(motion.belt_velocity, float)
    if np.linalg.norm(pelvis_velocity(model, motion)) >= TREADMILL_SPEED:
        return np.zeros(3)
    hs, to = stance(motion, motion.side, threshold_n)
    t0, t1 = (hs + f * (to - hs) for f in BELT_STANCE)
    ankle = ankle_centre(model, np.stack([motion.model_q_at(model, t) for t in (t0, t1)]), motion.side)
    return horizontal(ankle[1] - ankle[0]) / (t1 - t0)


def progression_direction(model: Model, motion: Motion) -> np.ndarray:
    """Unit horizontal direction of progression (3,), ground frame: the pelvis origin's mean velocity relative
    to the walking surface (pelvis velocity − :func:`belt_velocity`), projected on the ground plane."""
    relative = pelvis_velocity(model, motion) - horizontal(belt_velocity(model, motion))
    speed = np.linalg.norm(relative)
    if speed < TREADMILL_SPEED / 10:
        raise DataError(f"the pelvis moves {speed:.2g} m/s relative to the walking surface: no direction of "
                        "progression")
    return relative / speed


def horizontal(v: np.ndarray) -> np.ndarray:
    """The horizontal part of a ground-frame vector (or of each row), m or m/s."""
    return v - (v @ UP)[..., None] * UP if np.ndim(v) > 1 else v - (v @ UP) * UP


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
    s = SIDE_SUFFIX[side]
    toward = {"flexion": np.array([-1.0, 0.0, 0.0]),
              "adduction": np.array([0.0, 0.0, -side_sign(side)])}[motion_kind]
    q = np.zeros((2, model.n))
    q[1, model.coordinate_index(coordinate)] = 0.1
    origins, rotations = body_frames(model, q)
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
    s = SIDE_SUFFIX[side]
    tau = np.atleast_2d(np.asarray(tau, float))
    out = {}
    for key, coordinate, kind in (("kam", f"knee_adduction_{s}", "adduction"), ("kfm", f"knee_angle_{s}", "flexion")):
        if coordinate not in model.coordinate_names:
            out[key] = np.full(tau.shape[0], np.nan)
            continue
        sign = coordinate_sign(model, coordinate, side, kind)
        out[key] = -sign * tau[:, model.coordinate_index(coordinate)]
    return out


def foot_wrenches(feet: dict) -> dict:
    """Per ``calcn_<s>`` body: the wrench (N, 6) of that foot's load (``feet``: foot → FootReaction; force at the
    CoP plus free moment; zero while unloaded), in :meth:`Model.inverse_dynamics` form (ground frame)."""
    out = {}
    for foot, r in feet.items():
        loaded = np.all(np.isfinite(r.cop), axis=1)[:, None]
        wrench = point_load(np.where(loaded, r.cop, 0.0), np.where(loaded, r.force, 0.0),
                            np.where(loaded, r.free_moment, 0.0))
        out[f"calcn_{SIDE_SUFFIX[foot]}"] = wrench
    return out


def external_knee_moments(model: Model, motion: Motion, side: str) -> dict:
    """External KAM and KFM (N·m) of ``side`` over ``motion.time``: ``{"kam": (N,), "kfm": (N,)}``.

    Inverse dynamics of the motion with both feet's ground reactions applied to ``calcn_*``, then
    :func:`external_knee_moments_from_forces`. A model without ``knee_adduction_<s>`` gets the KAM as the
    ground reactions' moment about the knee centre (:func:`grf_knee_adduction_moment`) instead.
    """
    q, qd, qdd = motion.model_states(model)
    return knee_moments_of(model, model.inverse_dynamics(q, qd, qdd, foot_wrenches(motion.feet)), motion, side)


def balancing_wrenches(model: Model, q, qd, qdd, wrenches: dict, body: str, frames) -> dict:
    """``wrenches`` (body → (N, 6) array: moment about the ground origin in N·m, then force in N; ground frame) with
    ``body``'s wrench, at the frames where ``frames`` (bool (N,)) is true, replaced by the one that makes the
    pelvis rows of the inverse dynamics of q, q̇, q̈ (N × n) vanish. With the other foot off the ground this is the
    stance foot's wrench that the kinematics alone imply: every residual-free motion with these kinematics has it,
    whatever its contact model. The pelvis rows are affine in the wrench; a 6 × 6 system per frame."""
    rows = [model.coordinate_index(c) for c in PELVIS_TRANSLATIONS + PELVIS_ROTATIONS]
    at = np.flatnonzero(np.asarray(frames, bool))
    out = {name: np.array(w, float) for name, w in wrenches.items()}
    out.setdefault(body, np.zeros((len(q), 6)))
    if at.size == 0:
        return out
    q, qd, qdd = (np.asarray(x, float)[at] for x in (q, qd, qdd))
    given = {name: w[at] for name, w in out.items()}
    residual = model.inverse_dynamics(q, qd, qdd, given)[:, rows]
    free = model.inverse_dynamics(q, qd, qdd)[:, rows]
    unit = np.stack([model.inverse_dynamics(q, qd, qdd, {body: np.eye(6)[j]})[:, rows] - free for j in range(6)],
                    axis=2)
    out[body][at] -= np.linalg.solve(unit, residual[:, :, None])[:, :, 0]
    return out


def knee_moments_of(model: Model, tau, motion: Motion, side: str) -> dict:
    """External KAM and KFM (N·m) of ``side`` from generalized forces ``tau`` (N, n) and the ``motion`` they
    belong to: :func:`external_knee_moments_from_forces`, except that a model without ``knee_adduction_<s>`` gets
    the KAM as the ground reactions' moment about the knee centre (:func:`grf_knee_adduction_moment`)."""
    moments = external_knee_moments_from_forces(model, tau, side)
    if f"knee_adduction_{SIDE_SUFFIX[side]}" not in model.coordinate_names:
        moments["kam"] = grf_knee_adduction_moment(model, motion, side)
    return moments


def grf_knee_adduction_moment(model: Model, motion: Motion, side: str) -> np.ndarray:
    """External KAM (N·m, (N,)) as the frontal component of the foot's ground reaction moment about the knee
    centre, in the tibia frame: s·[(CoP − K) × F + T_free]·x_tibia (x_tibia = the tibia's anterior axis).
    Neglects the weight and inertia of shank and foot (a few % of the moment in stance); 0 while unloaded."""
    s = SIDE_SUFFIX[side]
    q = np.asarray(motion.q, float)[:, motion.columns(model)]
    r = motion.foot(side)
    loaded = np.all(np.isfinite(r.cop), axis=1)
    moment = np.cross(np.where(loaded[:, None], r.cop, 0.0) - knee_centre(model, q, side), r.force) + r.free_moment
    x_tibia = body_frames(model, q)[1][:, model.body_id(f"tibia_{s}"), :, 0]
    return np.where(loaded, side_sign(side) * np.einsum("ij,ij->i", moment, x_tibia), 0.0)


def percent_bw_ht(moment_nm, mass_kg: float, height_m: float):
    """A moment (N·m) in % body weight × height: 100·M/(m·g·h), g = 9.80665 m/s²."""
    return 100.0 * np.asarray(moment_nm, float) / (mass_kg * GRAVITY * height_m)


def per_kg(moment_nm, mass_kg: float):
    """A moment (N·m) per kg body mass (N·m/kg)."""
    return np.asarray(moment_nm, float) / mass_kg


def peak_samples(time, curve, stance_start: float, stance_end: float) -> tuple[int, int]:
    """Indices of the maxima of ``curve`` over the first half [HS, HS + T/2] and the second half [HS + T/2, TO] of
    the stance (T = TO − HS; times in s)."""
    time, curve = np.asarray(time, float), np.asarray(curve, float)
    mid = 0.5 * (stance_start + stance_end)
    eps = 1e-9 * max(1.0, abs(stance_end))
    halves = [(time >= stance_start - eps) & (time <= mid + eps), (time >= mid - eps) & (time <= stance_end + eps)]
    if not all(h.any() for h in halves):
        raise DataError(f"no samples in one half of the stance {stance_start:g}–{stance_end:g} s")
    found = [np.flatnonzero(h)[np.argmax(curve[h])] for h in halves]
    return int(found[0]), int(found[1])


def peaks(time, curve, stance_start: float, stance_end: float) -> tuple[float, float]:
    """(first, second) peak: the maximum of ``curve`` over samples with time in the first half
    [HS, HS + T/2] resp. the second half [HS + T/2, TO] of the stance (T = TO − HS), s."""
    curve = np.asarray(curve, float)
    return tuple(float(curve[i]) for i in peak_samples(time, curve, stance_start, stance_end))


def peak_phases(time, curve, stance_start: float, stance_end: float) -> tuple[float, float]:
    """Where in the stance (% of HS → TO) the (first, second) peaks of :func:`peaks` lie. A peak at 50 % is the
    boundary of its half: the curve has no hump of its own there."""
    time = np.asarray(time, float)
    return tuple(float(100.0 * (time[i] - stance_start) / (stance_end - stance_start))
                 for i in peak_samples(time, curve, stance_start, stance_end))


