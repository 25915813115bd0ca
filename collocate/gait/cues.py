"""The cues of a gait and where a design's KAM change comes from (docs/walkable-designs.md).

**Cues** are the quantities gait retraining coaches, computed the same way for the measured trial, the simulated
baseline and a design (ground frame, OpenSim axes; d = direction of progression, lateral = s·(d × up)):

* ``foot_progression_angle`` (deg, + = toe-out) and ``step_width`` (m) as
  :func:`collocate.gait.summaries.foot_progression_angle` / :func:`~collocate.gait.summaries.step_parameters`
  (at the affected leg's heel strike; the next heel strike of the other leg);
* ``trunk_lean`` (deg): the torso's long axis in the frontal plane, from vertical, + toward the stance (affected)
  leg; the peak over the affected stance;
* ``medial_thrust`` (m): the knee centre's medial distance from the line through the hip and ankle centres, at the
  first KAM peak;
* ``pelvis_list`` (deg): the pelvis_list coordinate, mean over the affected stance;
* ``gait_speed`` (m/s): the pelvis origin's mean horizontal speed relative to the walking surface over the window;
* ``knee_alignment`` (deg): the affected knee's frontal angle (the knee_adduction coordinate), mean over the stance
  (None for a model without one).

**Attribution** (:func:`kam_attribution`) splits each KAM peak's change, design − simulated baseline (N·m), into
sources whose sum is that change. At each peak's sample the external KAM is close to the frontal moment of the
stance foot's ground reaction about the knee centre K, s·[(CoP − K) × F]·x (x = the tibia's anterior axis). With
the hip centre H, ankle centre A, pelvis origin P, the foot's rotation R (calcn frame), v = Rᵀ(CoP − A),
λ = (K − H)·(A − H)/|A − H|² and δ = K − H − λ(A − H) (the knee's offset from the hip–ankle line), the lever is

    CoP − K = R v + (1 − λ)[(A − P) − (H − P)] − δ,

and each source is the change of one group of inputs, baseline → design:

* ``cop_in_foot``: v, the CoP in the foot;
* ``foot_progression_angle``: R's heading (and the tibia's turn about the vertical, below);
* ``foot_placement``: A − P, the stance ankle relative to the pelvis, and the rest of R (the foot's tilt);
* ``trunk_pelvis``: H − P, the pelvis's orientation;
* ``knee_alignment``: the part of δ's change that the knee's frontal and transverse coordinates make (forward
  kinematics on the baseline's pose with those coordinates at the design's values);
* ``hip``: the rest of the knee's move relative to the hip–ankle line (off it and along it: the hip and the knee's
  flexion; medial thrust);
* ``grf_magnitude``: |F|; ``grf_direction``: F/|F|.

Every product's change is split at the midpoint (Δ(ab) = ā·Δb + Δa·b̄: lever terms take the mean force, force terms
the mean lever, about the mean tibia axis), so the sources add up to the moment's change exactly; the force's
change is Δ|F|·u + min(|F_b|, |F_d|)·Δu with u the larger force's direction (a force near zero has no direction
worth crediting), and an unloaded foot's CoP is taken where the other motion's is in the foot. The tibia's turn
changes the moment's projection on its axis (M̄·Δx): the knee's alignment coordinates' share goes to
``knee_alignment``, the rest of the turn about the vertical to ``foot_progression_angle`` (the leg turned in or out
with the foot), its tilt to ``hip``. ``segment_dynamics`` is the change of the part of the model's KAM that moves
the shank and foot themselves (their weight and inertia: the inverse dynamics of the motion with no ground
reaction, at the knee's adduction coordinate), which the ground reaction's moment does not hold; it matters near
toe-off. ``remainder`` is what is left: the closure error of the split against the model's own KAM (the knee
joint's axis and anchor against the tibia's axis and knee centre used here, the free moment, the solve's
constraint tolerance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..conventions import SIDE_SUFFIX, UP, side_sign
from .mechanics import (Motion, belt_velocity, body_frames, external_knee_moments_from_forces, hip_centre, horizontal,
                        knee_centre, lateral_direction, pelvis_velocity, progression_direction, stance)
from . import summaries

#: cue → unit of its value
CUE_UNITS = {"foot_progression_angle": "deg", "step_width": "m", "trunk_lean": "deg", "medial_thrust": "m",
             "pelvis_list": "deg", "gait_speed": "m/s", "knee_alignment": "deg"}
#: attribution source ids, in the order they are reported
SOURCES = ("foot_placement", "foot_progression_angle", "trunk_pelvis", "hip", "knee_alignment", "cop_in_foot",
           "grf_direction", "grf_magnitude", "segment_dynamics", "remainder")
#: words for the result line and the report
SOURCE_WORDS = {"foot_placement": "foot placement", "foot_progression_angle": "foot progression angle",
                "trunk_pelvis": "trunk and pelvis", "hip": "hip (knee off the hip–ankle line)",
                "knee_alignment": "knee alignment", "cop_in_foot": "centre of pressure in the foot",
                "grf_direction": "GRF direction", "grf_magnitude": "GRF magnitude",
                "segment_dynamics": "the shank's and foot's weight and inertia", "remainder": "remainder"}


def knee_alignment_coordinates(side: str) -> tuple[str, str]:
    """The knee's frontal and transverse coordinates of ``side`` (those ``add_knee_dofs`` adds)."""
    s = SIDE_SUFFIX[side]
    return f"knee_adduction_{s}", f"knee_rotation_{s}"


# ---- landmarks -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Leg:
    """Landmarks of one leg at N configurations, ground frame (m): pelvis origin, hip, knee and ankle centres,
    the foot's (calcn) rotation ground←calcn (N, 3, 3) and the tibia's anterior axis (N, 3)."""

    pelvis: np.ndarray
    hip: np.ndarray
    knee: np.ndarray
    ankle: np.ndarray
    foot_rotation: np.ndarray
    tibia_axis: np.ndarray

    @property
    def line_fraction(self) -> np.ndarray:
        """λ: the knee's projection on the hip → ankle line, as a fraction of its length (N,)."""
        leg = self.ankle - self.hip
        return np.einsum("ij,ij->i", self.knee - self.hip, leg) / np.einsum("ij,ij->i", leg, leg)

    @property
    def knee_offset(self) -> np.ndarray:
        """δ: the knee centre's offset from the hip–ankle line (N, 3) m."""
        return self.knee - self.hip - self.line_fraction[:, None] * (self.ankle - self.hip)


def leg_landmarks(model, q, side: str) -> Leg:
    """:class:`Leg` of ``side`` at configurations ``q`` (N, n; rad / m, model order)."""
    q = np.atleast_2d(np.asarray(q, float))
    s = SIDE_SUFFIX[side]
    origins, rotations = body_frames(model, q)
    return Leg(pelvis=origins[:, model.body_id("pelvis")],
               hip=hip_centre(model, q, side),
               knee=knee_centre(model, q, side), ankle=origins[:, model.body_id(f"talus_{s}")],
               foot_rotation=rotations[:, model.body_id(f"calcn_{s}")],
               tibia_axis=rotations[:, model.body_id(f"tibia_{s}"), :, 0])


# ---- cues ----------------------------------------------------------------------------------------------
def medial_thrust_m(model, q, side: str, direction: np.ndarray) -> np.ndarray:
    """The knee centre's medial distance (m, (N,)) from the hip–ankle line, medial = −lateral of ``side``."""
    return -leg_landmarks(model, q, side).knee_offset @ lateral_direction(direction, side)


def trunk_lean_deg(model, q, side: str, direction: np.ndarray) -> np.ndarray:
    """The torso's long axis (body y) in the frontal plane ⟂ ``direction``, from vertical, + toward ``side``
    (deg, (N,))."""
    axis = body_frames(model, np.atleast_2d(q))[1][:, model.body_id("torso"), :, 1]
    return np.degrees(np.arctan2(axis @ lateral_direction(direction, side), axis @ UP))


def _stance_mask(motion: Motion, side: str, threshold_n: float) -> np.ndarray:
    hs, to = stance(motion, side, threshold_n)
    return (motion.time >= hs) & (motion.time <= to)


def cue_values(model, motion: Motion, side: str, threshold_n: float, kam_first_peak_s: float) -> dict:
    """Every cue of :data:`CUE_UNITS` of one motion (``kam_first_peak_s``: when its first KAM peak is, s)."""
    d = progression_direction(model, motion)
    q = np.asarray(motion.q, float)[:, motion.columns(model)]
    in_stance = _stance_mask(motion, side, threshold_n)
    knee = knee_alignment_coordinates(side)[0]
    out = {"foot_progression_angle": summaries.foot_progression_angle(model, motion, side, threshold_n=threshold_n),
           "step_width": summaries.step_parameters(model, motion, side, threshold_n)["step_width_m"],
           "trunk_lean": float(np.max(trunk_lean_deg(model, q[in_stance], side, d))),
           "medial_thrust": float(medial_thrust_m(model, motion.model_q_at(model, kam_first_peak_s)[None], side,
                                                  d)[0]),
           "pelvis_list": (float(np.degrees(q[in_stance, model.coordinate_index("pelvis_list")].mean()))
                           if "pelvis_list" in model.coordinate_names else None),
           "gait_speed": float(np.linalg.norm(pelvis_velocity(model, motion)
                                              - horizontal(belt_velocity(model, motion, threshold_n)))),
           "knee_alignment": (float(np.degrees(q[in_stance, model.coordinate_index(knee)].mean()))
                              if knee in model.coordinate_names else None)}
    return {k: (None if v is None else float(v)) for k, v in out.items()}


def cue_table(measured: dict | None, baseline: dict | None, design: dict) -> dict:
    """``{cue: {"measured", "simulated_baseline", "design", "change_vs_baseline", "unit"}}`` from three
    :func:`cue_values` (None where a motion was not there)."""
    out = {}
    for name, unit in CUE_UNITS.items():
        m = None if measured is None else measured.get(name)
        b = None if baseline is None else baseline.get(name)
        x = design.get(name)
        out[name] = {"measured": m, "simulated_baseline": b, "design": x,
                     "change_vs_baseline": None if b is None or x is None else x - b, "unit": unit}
    return out


# ---- attribution ---------------------------------------------------------------------------------------
def _heading(rotation: np.ndarray) -> float:
    """Heading (rad) about up of the foot's long axis (calcn x) projected on the ground."""
    return _vector_heading(rotation[:, 0])


def _vector_heading(vector: np.ndarray) -> float:
    """Heading (rad) about up of a vector projected on the ground: rotation about +Y from +X toward −Z."""
    axis = horizontal(np.asarray(vector, float))
    return math.atan2(-axis[2], axis[0])


def _about_up(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass(frozen=True)
class PeakInputs:
    """What the KAM at one peak depends on: the leg (:class:`Leg` at one configuration, arrays of one row), the
    stance foot's force F (3,) N and centre of pressure (3,) m, ground frame, and δ with the knee's alignment
    coordinates at the design's values and the rest of the pose at the baseline's (3,) m, and the tibia's anterior
    axis in that pose (None: no such coordinates, or the baseline itself)."""

    leg: Leg
    force: np.ndarray
    cop: np.ndarray
    knee_offset_alignment_only: np.ndarray | None = None
    tibia_axis_alignment_only: np.ndarray | None = None
    dynamics_nm: float = 0.0


def lever_sources(base: PeakInputs, design: PeakInputs) -> dict:
    """The change of the lever CoP − K (m, (3,)) per source (see the module docstring); each product's change is
    split at the midpoint (Δ(ab) = ā·Δb + Δa·b̄), so that the sources add up to the lever's change exactly."""
    b, x = base.leg, design.leg
    lam_b, lam_x = float(b.line_fraction[0]), float(x.line_fraction[0])
    rot_b, rot_x = b.foot_rotation[0], x.foot_rotation[0]
    v_b, v_x = rot_b.T @ (base.cop - b.ankle[0]), rot_x.T @ (design.cop - x.ankle[0])
    v_mid = 0.5 * (v_b + v_x)
    turn = (_about_up(_heading(rot_x) - _heading(rot_b)) - np.eye(3)) @ rot_b  # the heading's share of ΔR
    line_b = (b.ankle[0] - b.pelvis[0]) - (b.hip[0] - b.pelvis[0])
    line_x = (x.ankle[0] - x.pelvis[0]) - (x.hip[0] - x.pelvis[0])
    keep = 1.0 - 0.5 * (lam_b + lam_x)
    alignment = (np.zeros(3) if design.knee_offset_alignment_only is None
                 else design.knee_offset_alignment_only - b.knee_offset[0])
    along = (lam_x - lam_b) * 0.5 * (line_b + line_x)  # the knee moved along the hip–ankle line
    return {"cop_in_foot": 0.5 * (rot_b + rot_x) @ (v_x - v_b),
            "foot_progression_angle": turn @ v_mid,
            "foot_placement": (keep * ((x.ankle[0] - x.pelvis[0]) - (b.ankle[0] - b.pelvis[0]))
                               + (rot_x - rot_b - turn) @ v_mid),
            "trunk_pelvis": -keep * ((x.hip[0] - x.pelvis[0]) - (b.hip[0] - b.pelvis[0])),
            "knee_alignment": -alignment,
            "hip": -(x.knee_offset[0] - b.knee_offset[0] - alignment) - along}


def frontal_moment(lever, force, axis, side: str) -> float:
    """s·(lever × force)·axis (N·m): the external frontal-plane knee moment of a force at a lever."""
    return float(side_sign(side) * np.cross(lever, force) @ axis)


def attribute_peak(base: PeakInputs, design: PeakInputs, kam_change_nm: float, side: str) -> dict:
    """One peak's ``kam_change_nm`` (design − baseline, N·m) split into :data:`SOURCES` (N·m each): the change of
    s·[(CoP − K) × F]·x with each motion's own tibia axis x, exactly, and the rest of the change as ``remainder``."""
    axis = 0.5 * (base.leg.tibia_axis[0] + design.leg.tibia_axis[0])
    force_b, force_x = np.asarray(base.force, float), np.asarray(design.force, float)
    lever = 0.5 * ((base.cop - base.leg.knee[0]) + (design.cop - design.leg.knee[0]))
    force = 0.5 * (force_b + force_x)
    out = {name: frontal_moment(change, force, axis, side) for name, change in lever_sources(base, design).items()}
    # the tibia's turn: the moment's projection on the axis changes with it (knee alignment's share by forward
    # kinematics on the baseline's pose, then the rest's heading, then its tilt)
    moment = 0.5 * (np.cross(base.cop - base.leg.knee[0], force_b) + np.cross(design.cop - design.leg.knee[0], force_x))
    x_b, x_x = base.leg.tibia_axis[0], design.leg.tibia_axis[0]
    x_a = x_b if design.tibia_axis_alignment_only is None else design.tibia_axis_alignment_only
    x_t = _about_up(_vector_heading(x_x) - _vector_heading(x_a)) @ x_a  # the rest of the turn's heading
    out["knee_alignment"] += float(side_sign(side) * moment @ (x_a - x_b))
    out["foot_progression_angle"] += float(side_sign(side) * moment @ (x_t - x_a))
    out["hip"] += float(side_sign(side) * moment @ (x_x - x_t))
    size_b, size_x = np.linalg.norm(force_b), np.linalg.norm(force_x)
    unit_b, unit_x = force_b / size_b, force_x / size_x
    # ΔF = Δ|F|·u + min(|F|)·Δu, u the larger force's direction: exact, and a turn of a force near zero counts little
    unit, smaller = (unit_b, size_x) if size_x < size_b else (unit_x, size_b)
    out["grf_magnitude"] = frontal_moment(lever, (size_x - size_b) * unit, axis, side)
    out["grf_direction"] = frontal_moment(lever, smaller * (unit_x - unit_b), axis, side)
    out["segment_dynamics"] = float(design.dynamics_nm - base.dynamics_nm)
    out["remainder"] = kam_change_nm - sum(out.values())
    return {name: out[name] for name in SOURCES}


def peak_inputs(model, q, force, cop, side: str, baseline_q=None, dynamics_nm: float = 0.0) -> PeakInputs:
    """:class:`PeakInputs` at one configuration ``q`` (n,) with the stance foot's ``force`` and ``cop``; with
    ``baseline_q``, also δ with the knee's alignment coordinates of ``q`` on ``baseline_q``."""
    leg = leg_landmarks(model, q, side)
    alignment = axis = None
    names = [c for c in knee_alignment_coordinates(side) if c in model.coordinate_names]
    if baseline_q is not None and names:
        mixed = np.array(baseline_q, float)
        for name in names:
            i = model.coordinate_index(name)
            mixed[i] = q[i]
        mixed_leg = leg_landmarks(model, mixed, side)
        alignment, axis = mixed_leg.knee_offset[0], mixed_leg.tibia_axis[0]
    return PeakInputs(leg, np.asarray(force, float), np.asarray(cop, float), alignment, axis, float(dynamics_nm))


def segment_dynamics_kam(model, q, u, a, side: str) -> np.ndarray:
    """The part (N·m, (N,)) of the external KAM that moves the shank and foot themselves: the inverse dynamics of
    q, q̇, q̈ with no ground reaction, at the knee's adduction coordinate (external sign)."""
    tau = model.inverse_dynamics(np.atleast_2d(q), np.atleast_2d(u), np.atleast_2d(a))
    return external_knee_moments_from_forces(model, tau, side)["kam"]


def _loaded_cops(model, side: str, q_b, cop_b, q_x, cop_x) -> tuple[np.ndarray, np.ndarray]:
    """The two CoPs (m), an unloaded foot's (NaN: its force is too small to place one) taken at the other's place
    in the foot (so that no source is credited with a lever of no force), or at the ankle when both are unloaded."""
    found = [np.asarray(c, float) for c in (cop_b, cop_x)]
    if all(np.all(np.isfinite(c)) for c in found):
        return found[0], found[1]
    legs = [leg_landmarks(model, q, side) for q in (q_b, q_x)]
    if not any(np.all(np.isfinite(c)) for c in found):
        return legs[0].ankle[0], legs[1].ankle[0]
    k = 0 if np.all(np.isfinite(found[0])) else 1
    in_foot = legs[k].foot_rotation[0].T @ (found[k] - legs[k].ankle[0])
    found[1 - k] = legs[1 - k].ankle[0] + legs[1 - k].foot_rotation[0] @ in_foot
    return found[0], found[1]


def kam_attribution(model, side: str, base: dict, design: dict, kam_change_nm) -> list:
    """``summary.json["attribution"]``: ``[{"source", "kam_change_nm": [first, second]}]`` over :data:`SOURCES`.

    ``base`` / ``design``: ``{"q", "u", "a": (points, n), "force", "cop": (points, 3), "peaks": (i1, i2)}``: the
    states and accelerations and the stance foot's ground reaction at the collocation points (CoP NaN while
    unloaded), and the samples of the two KAM peaks; ``kam_change_nm``: (first, second) design − baseline (N·m)."""
    per_peak = []
    for k in range(2):
        i, j = base["peaks"][k], design["peaks"][k]
        dyn = [segment_dynamics_kam(model, m["q"][n], m["u"][n], m["a"][n], side)[0]
               for m, n in ((base, i), (design, j))]
        cop_b, cop_x = _loaded_cops(model, side, base["q"][i], base["cop"][i], design["q"][j], design["cop"][j])
        b = peak_inputs(model, base["q"][i], base["force"][i], cop_b, side, dynamics_nm=dyn[0])
        x = peak_inputs(model, design["q"][j], design["force"][j], cop_x, side, base["q"][i], dyn[1])
        per_peak.append(attribute_peak(b, x, float(kam_change_nm[k]), side))
    return [{"source": name, "kam_change_nm": [per_peak[0][name], per_peak[1][name]]} for name in SOURCES]


def largest_sources(attribution: list, count: int = 2, include_remainder: bool = False) -> list:
    """The ``count`` sources with the largest |first| + |second| (N·m), largest first."""
    rows = [r for r in attribution if include_remainder or r["source"] != "remainder"]
    return sorted(rows, key=lambda r: -(abs(r["kam_change_nm"][0]) + abs(r["kam_change_nm"][1])))[:count]


def remainder_within_limit(attribution: list, kam_change_nm, fraction: float = 0.10, floor_nm: float = 1.0) -> bool:
    """The remainder at most ``fraction`` of each peak's change or ``floor_nm``, whichever is larger."""
    rest = next(r["kam_change_nm"] for r in attribution if r["source"] == "remainder")
    return all(abs(r) <= max(fraction * abs(c), floor_nm) for r, c in zip(rest, kam_change_nm))


def describe_sources(attribution: list, count: int = 2) -> str:
    """The ``count`` largest sources in words, with their changes (N·m, first/second peak)."""
    return ", ".join(f"{SOURCE_WORDS[r['source']]} {r['kam_change_nm'][0]:+.1f}/{r['kam_change_nm'][1]:+.1f} N·m"
                     for r in largest_sources(attribution, count))
