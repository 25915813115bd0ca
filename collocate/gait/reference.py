"""The trial as a reference for a model: filtered kinematics, the :class:`~collocate.gait.mechanics.Motion`, the
measured wrenches, the trial's inverse dynamics and its knee moments — one function each, for every caller (the
collocation formulation, its solution, the baseline, the report, the demo).

Each function takes a trial (:class:`~collocate.data.Trial`), a model, times (s) and a small
:class:`~collocate.data.processing.FilterSpec` (never a whole problem). Everything is in the OpenSim ground frame; q in
rad (hinges) and m (slides), generalized forces in N·m and N, knee moments external (+ varus, + flexion) in N·m.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..conventions import FOOT_BODY, PELVIS_ROTATIONS, PELVIS_TRANSLATIONS, SIDES, VERTICAL_AXIS, other_side
from ..data import Table
from ..data import processing as proc
from ..data.processing import FilterSpec
from .mechanics import Motion, balancing_wrenches, foot_wrenches, knee_moments_of
from ..model.model import Model


def opensim_prefiltered(trial, cutoff_hz: float):
    """A copy of ``trial`` whose coordinates are filtered the OpenSim way (to be splined without a filter)."""
    table = trial.coordinates
    data = proc.opensim_lowpass(table.time, table.data, cutoff_hz, table.source)
    filtered = Table(table.time, table.labels, data, table.in_degrees, dict(table.header), table.name, table.source)
    return dataclasses.replace(trial, coordinates=filtered)


def trial_kinematics(trial, model: Model, times, spec: FilterSpec = FilterSpec()):
    """q, q̇, q̈ (each len(times) × model.n; rad or m, per s, per s²) of the model's coordinates from the trial;
    coordinates the trial lacks are 0."""
    cutoff = spec.cutoff_hz
    if spec.kind == "opensim" and cutoff is not None:
        trial, cutoff = opensim_prefiltered(trial, cutoff), None
    present = [c for c in model.coordinate_names if c in trial.coordinate_names]
    kin = trial.kinematics(times, present, cutoff_hz=cutoff, order=spec.order)
    out = [np.zeros((len(times), model.n)) for _ in range(3)]
    for k, name in enumerate(present):
        i = model.coordinate_index(name)
        out[0][:, i], out[1][:, i], out[2][:, i] = kin.q[:, k], kin.qdot[:, k], kin.qddot[:, k]
    return tuple(out)


def trial_reactions(trial, times) -> dict:
    """The measured ground reaction of each foot the trial has (``FootReaction`` on ``times``, ground frame)."""
    return {side: trial.ground_reaction(side, times) for side in SIDES if side in trial.feet}


def trial_motion(model: Model, trial, times, spec: FilterSpec = FilterSpec(), side: str = "right",
                 belt_velocity=None) -> Motion:
    """The trial as a :class:`~collocate.gait.mechanics.Motion` on the model's coordinates (absent ones 0), with the
    measured ground reactions; ``side`` is the affected leg, ``belt_velocity`` (3,) m/s the walking surface's."""
    q, qd, qdd = trial_kinematics(trial, model, times, spec)
    return Motion(np.asarray(times, float), model.coordinate_names, q, trial_reactions(trial, times), side, qd, qdd,
                  None if belt_velocity is None else np.asarray(belt_velocity, float))


def measured_wrenches(trial, times) -> dict:
    """Measured ground reactions as wrenches on each foot's calcaneus (``calcn_<s>`` → (len(times), 6): moment
    about the ground origin N·m, force N; ground frame): force at the CoP plus free moment, zero while unloaded."""
    return foot_wrenches(trial_reactions(trial, times))


def measured_foot_forces(trial, model: Model, times) -> np.ndarray:
    """(len(times), 3, nfeet) measured ground reaction forces (N, ground frame) of the model's feet."""
    return np.stack([trial.ground_reaction(side, times).force for side in model.feet], axis=2)


def measured_foot_cops(trial, model: Model, times) -> np.ndarray:
    """(len(times), 3, nfeet) measured centres of pressure (m, ground frame; NaN unloaded) of the model's feet."""
    return np.stack([trial.ground_reaction(side, times).cop for side in model.feet], axis=2)


def trial_inverse_dynamics(model: Model, trial, times, spec: FilterSpec = FilterSpec()) -> np.ndarray:
    """Generalized forces (len(times) × n; N·m / N) of the trial's motion with its measured ground reactions."""
    q, qd, qdd = trial_kinematics(trial, model, times, spec)
    return model.inverse_dynamics(q, qd, qdd, measured_wrenches(trial, times))


def trial_excitations(model: Model, trial, times, spec: FilterSpec = FilterSpec()) -> np.ndarray:
    """Each actuator's share of the trial's own inverse dynamics (len(times) × actuators, dimensionless): the
    generalized force at its coordinate (:func:`trial_inverse_dynamics`, N·m or N) / its optimal force."""
    tau = trial_inverse_dynamics(model, trial, times, spec)
    columns = [model.coordinate_index(a.coordinate) for a in model.actuators]
    return tau[:, columns] / np.array([a.optimal_force for a in model.actuators])


def trial_pelvis_loads(model: Model, trial, times, spec: FilterSpec = FilterSpec()) -> np.ndarray:
    """The trial's pelvis residual loads (len(times) × n; N on pelvis_tx/ty/tz along the ground axes, N·m on the
    pelvis rotations, 0 on every other coordinate): the pelvis rows of :func:`trial_inverse_dynamics`, the loads the
    trial's motion needs on the pelvis beyond its measured ground reactions."""
    tau = trial_inverse_dynamics(model, trial, times, spec)
    out = np.zeros_like(tau)
    pelvis = [model.coordinate_index(c) for c in PELVIS_TRANSLATIONS + PELVIS_ROTATIONS
              if c in model.coordinate_names]
    out[:, pelvis] = tau[:, pelvis]
    return out


def mid_single_support(trial, side: str, times, threshold_n: float, margin_s: float) -> np.ndarray:
    """Where (bool per time) ``side`` is alone on the ground and stays so for ``margin_s`` (s) either way: the other
    foot's plate reads at most ``threshold_n`` (N, vertical) at every time within ``margin_s``. Away from the other
    foot's heel strike and toe-off, whose transients a zero-lag filter spreads over about half its period."""
    times = np.asarray(times, float)
    other = other_side(side)
    if other not in trial.feet:
        return np.ones(len(times), bool)
    loaded = times[trial.ground_reaction(other, times).force[:, VERTICAL_AXIS] > threshold_n]
    if loaded.size == 0:
        return np.ones(len(times), bool)
    gap = np.min(np.abs(times[:, None] - loaded[None, :]), axis=1)
    return gap > margin_s


def kinematic_knee_moments(model: Model, trial, times, spec: FilterSpec, side: str, frames) -> dict:
    """External KAM and KFM (N·m, ``{"kam", "kfm"}``) of ``side`` from the trial's inverse dynamics with the
    stance foot's wrench at ``frames`` (bool per time; single support) replaced by the one the trial's kinematics
    imply (:func:`~collocate.gait.mechanics.balancing_wrenches`): the knee moments a residual-free motion with
    exactly these kinematics would have there; the plates' elsewhere."""
    q, qd, qdd = trial_kinematics(trial, model, times, spec)
    wrenches = balancing_wrenches(model, q, qd, qdd, measured_wrenches(trial, times), FOOT_BODY[side], frames)
    tau = model.inverse_dynamics(q, qd, qdd, wrenches)
    return knee_moments_of(model, tau, trial_motion(model, trial, times, spec, side), side)


def trial_knee_moments(model: Model, trial, times, spec: FilterSpec, side: str, generalized_forces=None) -> dict:
    """External KAM and KFM (N·m, ``{"kam", "kfm"}``) of ``side`` from the trial's inverse dynamics at ``times``
    (computed, or given as ``generalized_forces``, len(times) × n); see :func:`mechanics.knee_moments_of`."""
    tau = trial_inverse_dynamics(model, trial, times, spec) if generalized_forces is None else generalized_forces
    return knee_moments_of(model, tau, trial_motion(model, trial, times, spec, side), side)
