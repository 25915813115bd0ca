"""Post-hoc gait analyses (docs/method.md §3, defined in docs/analysis.md), the same code for a trial and a
solution: peak changes, critical coordinates, step parameters, foot progression angle, GRF lever arms, and the
summaries of one trial and of a participant. The mechanics they stand on (the
:class:`~collocate.gait.mechanics.Motion`, events, landmarks, knee moments) are in
:mod:`collocate.gait.mechanics`. Frames and units as there: OpenSim ground frame, rad / m, N, N·m.
"""

from __future__ import annotations

import math

import numpy as np

from ..conventions import DEFAULT_EVENT_THRESHOLD_N as DEFAULT_THRESHOLD_N
from ..conventions import SIDE_SUFFIX, UP
from ..data.trial import is_translational
from ..errors import DataError
from .mechanics import (Motion, ankle_centre, belt_velocity, body_points, external_knee_moments, heel_strikes,
                        horizontal, knee_centre, lateral_direction, peaks, per_kg, percent_bw_ht,
                        progression_direction, side_sign, stance)
from ..model.model import Model

STANCE_POINTS = 101  # samples of a curve over 0–100 % stance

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
    s = SIDE_SUFFIX[side]
    axis = horizontal(body_points(model, q, f"toes_{s}")[0] - body_points(model, q, f"calcn_{s}")[0])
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
                        threshold_n: float = DEFAULT_THRESHOLD_N, peaks_nm: dict | None = None) -> dict:
    """First and second peaks of the external KAM and KFM of one motion in N·m, %BW·Ht and N·m/kg; ``peaks_nm``
    (``{"kam": (first, second), "kfm": ...}``, N·m): peaks computed already (a solve's "pre"), used as they are."""
    if peaks_nm is None:
        moments = external_knee_moments(model, motion, side)
        hs, to = stance(motion, side, threshold_n)
        peaks_nm = {key: peaks(motion.time, curve, hs, to) for key, curve in moments.items()}
    out = {}
    for key, found in peaks_nm.items():
        values = dict(zip(("first", "second"), found))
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
              mass_kg: float, threshold_n: float = DEFAULT_THRESHOLD_N, pre_peaks_nm: dict | None = None,
              post_peaks_nm: dict | None = None) -> dict:
    """Every §3 analysis of one trial, pre (experiment) vs post (simulation), JSON-ready (units in the keys).

    Keys: ``kam``/``kfm`` (peaks pre/post in N·m, %BW·Ht, N·m/kg and their changes, ``change_percent`` of the
    N·m peaks), ``critical_coordinates`` (over the two motions' windows, each normalised to 101 samples),
    ``step`` and ``lever_arm`` (pre, post, change), ``foot_progression_angle_deg`` (pre, post, change).
    ``pre_peaks_nm``, ``post_peaks_nm``: the pre / post knee-moment peaks when computed already (a solve's own,
    over the trial's stance; see :func:`knee_moment_summary`), so that a solve states each peak once.
    """
    moments = {"pre": knee_moment_summary(model, motion_pre, side, mass_kg, height_m, threshold_n, pre_peaks_nm),
               "post": knee_moment_summary(model, motion_post, side, mass_kg, height_m, threshold_n, post_peaks_nm)}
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
