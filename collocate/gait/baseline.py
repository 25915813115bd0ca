"""Baseline inverse dynamics of an experimental trial (docs/baseline.md).

The trial's kinematics (filtered, splined) and its measured ground reactions (force at the centre of pressure
plus free moment, on each foot's ``calcn_*`` body, ground frame) give every generalized force of the model
(N·m for hinges, N for slides) at the IK file's own samples, and from them the external knee adduction and
flexion moments of both legs (:mod:`collocate.gait.mechanics`) with their first and second peaks in each complete
stance.

Filtering: a :class:`~collocate.data.processing.FilterSpec`, as problem files give it (``kind="solver"``, the
default) or OpenSim's inverse dynamics tool's (``kind="opensim"``), for comparisons with ID files OpenSim wrote.
The kinematics, ground reactions and knee moments come from :mod:`collocate.gait.reference`, as in a solve.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import mechanics
from ..conventions import SIDE_SUFFIX, SIDES
from ..data import Table, write_storage
from ..data import processing as proc
from ..data.processing import FilterSpec
from ..errors import DataError, ModelError
from ..model.model import Model, load_model
from ..osim.importer import import_osim
from .reference import trial_inverse_dynamics, trial_motion


@dataclass
class Baseline:
    """Result of :func:`baseline_inverse_dynamics`.

    ``time`` (N,) s; ``generalized_forces`` (N, n) N·m / N, internal (what the joints must supply), in the
    order of ``coordinate_names`` with ``translational`` flags; ``knee_moments``: ``kam_r``, ``kam_l``,
    ``kfm_r``, ``kfm_l`` → (N,) external moments in N·m (+ varus, + flexion); ``stances``: one dict per complete
    stance (``side``, ``start``/``end`` s, ``kam_peaks_nm``/``kfm_peaks_nm`` [first, second]), by start time."""

    time: np.ndarray
    coordinate_names: tuple
    translational: tuple
    generalized_forces: np.ndarray
    knee_moments: dict
    stances: list
    mass_kg: float
    height_m: float | None
    notes: list = field(default_factory=list)


# ---- model ------------------------------------------------------------------------------------------------
def load_baseline_model(path, add_knee_dofs: bool = True) -> tuple[Model, str]:
    """The model and its MJCF text: an MJCF file as is, an .osim imported (``add_knee_dofs``, default locks)."""
    path = Path(path)
    if not path.is_file():
        raise ModelError("model file not found", path)
    if path.suffix.lower() == ".osim":
        report = import_osim(path, add_knee_dofs=add_knee_dofs)
        return load_model(report.mjcf, origin=path), report.mjcf
    return load_model(path), path.read_text(encoding="utf-8")


# ---- kinematics -------------------------------------------------------------------------------------------
def analysis_times(trial) -> np.ndarray:
    """The IK file's own sample times (s) inside the span covered by both IK and ground reactions."""
    t0, t1 = trial.span
    time = trial.coordinates.time
    eps = 1e-9 * max(1.0, abs(t1))
    return time[(time >= t0 - eps) & (time <= t1 + eps)]


# ---- inverse dynamics and knee moments -------------------------------------------------------------------
def knee_moments(model: Model, motion: mechanics.Motion, tau) -> dict:
    """External KAM / KFM (N·m) per leg: ``kam_r``, ``kam_l``, ``kfm_r``, ``kfm_l`` (legs the model has).

    KAM from the ``knee_adduction_<s>`` generalized force when the model has that coordinate, else the frontal
    component of the foot's ground-reaction moment about the knee (:func:`mechanics.grf_knee_adduction_moment`)."""
    out = {}
    for side in SIDES:
        s = SIDE_SUFFIX[side]
        if f"knee_angle_{s}" not in model.coordinate_names:
            continue
        moments = mechanics.knee_moments_of(model, tau, motion, side)
        out[f"kam_{s}"], out[f"kfm_{s}"] = moments["kam"], moments["kfm"]
    return {key: out[key] for key in sorted(out, key=lambda k: (k[:3], k[-1] == "l"))}


def stance_peaks(trial, time, moments: dict, threshold_n: float = proc.DEFAULT_THRESHOLD_N) -> list:
    """First/second KAM and KFM peaks (N·m) of every complete stance inside ``time``, sorted by start."""
    stances = []
    for side in SIDES:
        s = SIDE_SUFFIX[side]
        if side not in trial.feet or f"kam_{s}" not in moments:
            continue
        for hs, to in trial.events(side, threshold_n).stances():
            if hs < time[0] or to > time[-1]:
                continue
            stances.append({"side": side, "start": float(hs), "end": float(to),
                            "kam_peaks_nm": list(mechanics.peaks(time, moments[f"kam_{s}"], hs, to)),
                            "kfm_peaks_nm": list(mechanics.peaks(time, moments[f"kfm_{s}"], hs, to))})
    return sorted(stances, key=lambda st: st["start"])


def baseline_inverse_dynamics(model: Model, trial, settings: FilterSpec = FilterSpec(),
                              mass_kg: float | None = None, height_m: float | None = None,
                              threshold_n: float = proc.DEFAULT_THRESHOLD_N) -> Baseline:
    """Inverse dynamics of ``trial`` with its measured ground reactions (see the module docstring).

    ``mass_kg`` defaults to the model's total mass; ``height_m`` (m) is needed for %BW·Ht only."""
    times = analysis_times(trial)
    if len(times) < 6:
        raise DataError(f"only {len(times)} IK samples inside the span covered by IK and GRF "
                        f"({trial.span[0]:g}–{trial.span[1]:g} s); need at least 6", source=trial.sources.get("ik"))
    motion = trial_motion(model, trial, times, settings)
    tau = trial_inverse_dynamics(model, trial, times, settings)
    moments = knee_moments(model, motion, tau)
    notes = [] if mass_kg is not None else [f"mass {model.total_mass:.4g} kg = the model's total mass"]
    return Baseline(times, model.coordinate_names, tuple(c.kind == "slide" for c in model.coordinates), tau,
                    moments, stance_peaks(trial, times, moments, threshold_n),
                    float(model.total_mass if mass_kg is None else mass_kg), height_m, notes)


# ---- outputs ----------------------------------------------------------------------------------------------
def generalized_force_labels(result: Baseline) -> list:
    """OpenSim's ID column names: ``<coordinate>_moment`` (N·m, hinge) / ``<coordinate>_force`` (N, slide)."""
    return [f"{c}_{'force' if slide else 'moment'}" for c, slide in zip(result.coordinate_names, result.translational)]


def knee_moment_columns(result: Baseline) -> dict:
    """``kam_r`` … in N·m, the same with ``_pct_bwht`` (%BW·Ht, when the height is known) and ``_nm_per_kg``."""
    columns = dict(result.knee_moments)
    if result.height_m is not None:
        columns.update({f"{k}_pct_bwht": mechanics.percent_bw_ht(v, result.mass_kg, result.height_m)
                        for k, v in result.knee_moments.items()})
    columns.update({f"{k}_nm_per_kg": mechanics.per_kg(v, result.mass_kg) for k, v in result.knee_moments.items()})
    return columns


def summary(result: Baseline) -> dict:
    """``summary.json``: ``{"stances": [{"side", "start", "end", "kam_peaks_nm", "kfm_peaks_nm"}, ...]}``."""
    return {"stances": [dict(st) for st in result.stances]}


def write_outputs(result: Baseline, mjcf: str, out_dir) -> dict:
    """Write ``id.sto``, ``knee_moments.sto``, ``summary.json`` and ``model.xml`` into ``out_dir``; their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {k: out / name for k, name in (("id", "id.sto"), ("knee_moments", "knee_moments.sto"),
                                           ("summary", "summary.json"), ("model", "model.xml"))}
    write_storage(paths["id"], Table(result.time, generalized_force_labels(result), result.generalized_forces,
                                     False), name="Inverse Dynamics Generalized Forces")
    columns = knee_moment_columns(result)
    write_storage(paths["knee_moments"], Table(result.time, list(columns), np.column_stack(list(columns.values())),
                                               False), name="External knee moments")
    paths["summary"].write_text(json.dumps(summary(result), indent=1) + "\n", encoding="utf-8")
    paths["model"].write_text(mjcf, encoding="utf-8")
    return paths


def stance_lines(result: Baseline) -> list:
    """One human-readable line per stance: side, times (s), KAM and KFM peaks (N·m, and %BW·Ht when known)."""
    def fmt(p):
        text = f"{p[0]:.1f}, {p[1]:.1f} N·m"
        if result.height_m is not None:
            pct = mechanics.percent_bw_ht(np.asarray(p), result.mass_kg, result.height_m)
            text += f" ({pct[0]:.2f}, {pct[1]:.2f} %BW·Ht)"
        return text

    return [f"{st['side']} stance {st['start']:.3f}–{st['end']:.3f} s: KAM peaks {fmt(st['kam_peaks_nm'])}; "
            f"KFM peaks {fmt(st['kfm_peaks_nm'])}" for st in result.stances] or ["no complete stance in the trial"]


def parse_belt_velocity(text: str | None):
    """``auto`` / None → None; ``vx,vy,vz`` → (3,) m/s, ground frame."""
    if text is None or text.strip().lower() == "auto":
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise DataError(f"belt velocity {text!r}: expected auto or vx,vy,vz in m/s (e.g. -1.2,0,0)",
                        where="--belt-velocity")
    return np.asarray(values)


__all__ = ["Baseline", "FilterSpec", "baseline_inverse_dynamics", "load_baseline_model", "write_outputs",
           "summary", "stance_lines", "parse_belt_velocity"]
