"""Foot paths and their offsets (paper 000, method.md §5): each foot segment's pose in the lab over a stance, moved
by constant offsets — a heading rotation about the vertical (toe-out / toe-in), medio-lateral and antero-posterior
translations — or offsets fitted by least squares to another trial's foot path.

Frames and units: OpenSim ground frame (Y up), m, rad inside; offsets in deg and m. ``d`` is the horizontal
direction of progression; ``lateral`` = ±(d × up), pointing away from the body's midline for each foot
(:func:`collocate.gait.mechanics.lateral_direction`). A positive heading turns the foot's toes lateral
(toe-out) for either foot, as the foot progression angle counts it
(:func:`collocate.gait.summaries.foot_progression_angle`); a positive medio-lateral offset moves a foot
lateral (wider stance), a positive antero-posterior offset forward along d.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .mechanics import (Motion, body_frames, horizontal, lateral_direction, progression_direction,
                                  side_sign)
from ..conventions import DEFAULT_EVENT_THRESHOLD_N, FOOT_BODY, UP
from ..data.processing import FilterSpec
from ..errors import DataError
from .reference import trial_kinematics, trial_reactions

STANCE_SAMPLES = 51  # samples of a stance when offsets are fitted (0–100 % stance)


@dataclass(frozen=True)
class FootOffsets:
    """Constant offsets of a foot path: ``heading_deg`` (+ = toe-out), ``mediolateral_m`` (+ = lateral),
    ``anteroposterior_m`` (+ = forward)."""

    heading_deg: float = 0.0
    mediolateral_m: float = 0.0
    anteroposterior_m: float = 0.0


def vertical_rotation(angle_rad: float) -> np.ndarray:
    """Rotation matrix (3 x 3, ground frame) by ``angle_rad`` about the vertical (right-handed about +Y)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    cross = np.array([[0.0, -UP[2], UP[1]], [UP[2], 0.0, -UP[0]], [-UP[1], UP[0], 0.0]])
    return c * np.eye(3) + s * cross + (1 - c) * np.outer(UP, UP)


def foot_frames(model, q, side: str) -> tuple[np.ndarray, np.ndarray]:
    """(origins (N, 3) m, rotations ground←foot (N, 3, 3)) of ``side``'s foot segment at the configurations q."""
    origins, rotations = body_frames(model, q)
    b = model.body_id(FOOT_BODY[side])
    return origins[:, b], rotations[:, b]


def direction_of(model, times, q, trial, side: str) -> np.ndarray:
    """The horizontal direction of progression (3,) of the trial over ``times`` (q: its model coordinates)."""
    return progression_direction(model, Motion(np.asarray(times, float), model.coordinate_names, q,
                                               trial_reactions(trial, times), side))


def footfall_pivots(origins, loaded) -> np.ndarray:
    """Per sample (in time order), the point (m) a heading turns the foot about: the mean origin of the footfall
    (run of ``loaded`` samples) it belongs to; between two footfalls (swing) moving linearly, sample by sample, from
    one footfall's to the next; before the first footfall and after the last, theirs; the mean of all samples when
    none is loaded. A window holds two footfalls of the other foot (the end of one stance, the start of the next,
    a step length apart): one pivot for both would move them sideways by ± half a step length × sin(heading)."""
    origins, loaded = np.asarray(origins, float), np.asarray(loaded, bool)
    if not loaded.any():
        return np.repeat(origins.mean(axis=0)[None], len(origins), axis=0)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], loaded.astype(int), [0]])))
    knots, values = [], []
    for start, end in zip(edges[::2], edges[1::2]):  # footfall samples start … end − 1
        mean = origins[start:end].mean(axis=0)
        knots += [start, end - 1]
        values += [mean, mean]
    values = np.array(values)
    samples = np.arange(len(origins))
    return np.column_stack([np.interp(samples, knots, values[:, k]) for k in range(origins.shape[1])])


def shifted_path(origins, rotations, loaded, offsets: FootOffsets, side: str, direction) -> tuple:
    """The foot path (samples in time order) moved by ``offsets``: the heading turns each footfall (positions and
    orientations) about the vertical axis through its own mean origin (:func:`footfall_pivots`); the translations
    follow. Returns (origins (N, 3) m, rotations (N, 3, 3))."""
    origins, rotations = np.asarray(origins, float), np.asarray(rotations, float)
    pivots = footfall_pivots(origins, loaded)
    turn = vertical_rotation(-side_sign(side) * math.radians(offsets.heading_deg))  # + heading: toes lateral
    shift = (offsets.mediolateral_m * lateral_direction(direction, side)
             + offsets.anteroposterior_m * np.asarray(direction, float))
    return pivots + (origins - pivots) @ turn.T + shift, turn @ rotations


def stance_in(trial, side: str, start: float, end: float, threshold_n: float = DEFAULT_EVENT_THRESHOLD_N):
    """(heel strike, toe-off) s of ``side``'s first complete stance inside [start, end], or None."""
    for hs, to in trial.events(side, threshold_n).stances():
        if start - 1e-9 <= hs and to <= end + 1e-9:
            return float(hs), float(to)
    return None


def loaded_side(trial, times, threshold_n: float = DEFAULT_EVENT_THRESHOLD_N) -> str:
    """The foot with a complete stance inside ``times`` (s); of several, the one loaded at the middle time."""
    feet = [s for s in trial.feet if stance_in(trial, s, times[0], times[-1], threshold_n)]
    if not feet:
        raise DataError(f"no foot has a complete stance in {times[0]:.3f}–{times[-1]:.3f} s")
    middle = float(np.median(times))
    return max(feet, key=lambda s: float(trial.ground_reaction(s, [middle]).force[0, 1]))


def _stance_path(model, trial, side: str, stance, spec: FilterSpec) -> tuple[np.ndarray, np.ndarray]:
    """Over 0–100 % of ``stance`` (hs, to): the foot origin relative to the pelvis' mean origin, in (forward,
    lateral) components (m), and the foot's heading from the direction of progression (rad, + = toes lateral;
    the foot segment's x axis projected on the floor)."""
    times = np.linspace(*stance, STANCE_SAMPLES)
    q = trial_kinematics(trial, model, times, spec)[0]
    d = direction_of(model, times, q, trial, side)
    lateral = lateral_direction(d, side)
    origins, rotations = body_frames(model, q)
    foot = origins[:, model.body_id(FOOT_BODY[side])] - origins[:, model.body_id("pelvis")].mean(axis=0)
    foot = horizontal(foot)
    axis = horizontal(rotations[:, model.body_id(FOOT_BODY[side]), :, 0])
    heading = np.arctan2(axis @ lateral, axis @ d)
    return np.stack([foot @ d, foot @ lateral], axis=1), heading


def fit_offsets(model, trial, other, side: str, stance, threshold_n: float = DEFAULT_EVENT_THRESHOLD_N,
                spec: FilterSpec = FilterSpec()) -> FootOffsets:
    """Least-squares offsets taking ``trial``'s foot path over ``stance`` (hs, to s) to ``other``'s over its first
    complete stance of ``side``, both over 0–100 % stance and relative to each trial's mean pelvis position (the
    place of the walk in the lab drops out): the heading minimises the squared heading differences (their mean),
    then the translations the squared position differences of the turned path."""
    found = next(iter(other.events(side, threshold_n).stances()), None)
    if found is None:
        raise DataError(f"no complete {side} stance to fit the foot-path offsets to", source=other.sources.get("grf"))
    own, own_heading = _stance_path(model, trial, side, stance, spec)
    target, target_heading = _stance_path(model, other, side, found, spec)
    heading = float(np.mean(target_heading - own_heading))
    c, s = math.cos(heading), math.sin(heading)  # (forward, lateral) plane: + turns forward toward lateral
    pivot = own.mean(axis=0)
    turned = pivot + (own - pivot) @ np.array([[c, -s], [s, c]]).T
    forward, lateral = (target - turned).mean(axis=0)
    return FootOffsets(math.degrees(heading), float(lateral), float(forward))


__all__ = ["FootOffsets", "vertical_rotation", "foot_frames", "direction_of", "footfall_pivots", "shifted_path",
           "stance_in", "loaded_side", "fit_offsets"]
