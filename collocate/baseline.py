"""Baseline inverse dynamics of an experimental trial (docs/baseline.md).

The trial's kinematics (filtered, splined) and its measured ground reactions (force at the centre of pressure
plus free moment, on each foot's ``calcn_*`` body, ground frame) give every generalized force of the model
(N·m for hinges, N for slides) at the IK file's own samples, and from them the external knee adduction and
flexion moments of both legs (:mod:`collocate.analysis`) with their first and second peaks in each complete
stance.

Filtering: ``filter="solver"`` is the solver's (``Trial.kinematics``: Butterworth of ``order`` forward and
backward with ``scipy.signal.filtfilt``'s short default padding); ``filter="opensim"`` is OpenSim's inverse
dynamics tool (``Storage::pad(N/2)`` with an odd reflection, then a 3rd-order Butterworth forward and backward,
``Signal::LowpassIIR``), for comparisons with ID files OpenSim wrote.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import signal

from . import analysis
from .data import Table, write_storage
from .data import processing as proc
from .errors import DataError, ModelError
from .model import Model, load_model

SIDES = ("right", "left")
SUFFIX = {"right": "r", "left": "l"}
FILTERS = ("solver", "opensim")
OPENSIM_FILTER_ORDER = 3  # Signal::LowpassIIR: 3rd-order Butterworth, run forward and backward


@dataclass(frozen=True)
class FilterSettings:
    """Kinematics filter, with the attribute names :func:`collocate.solve.trial_kinematics` reads.

    ``filter_cutoff_hz``: Hz, None = no filter; ``filter_order``: Butterworth order (each pass);
    ``kind``: ``"solver"`` or ``"opensim"`` (see the module docstring)."""

    filter_cutoff_hz: float | None = proc.DEFAULT_CUTOFF_HZ
    filter_order: int = proc.DEFAULT_ORDER
    kind: str = "solver"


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
        from .osim_import import import_osim

        report = import_osim(path, add_knee_dofs=add_knee_dofs)
        return load_model(report.mjcf), report.mjcf
    return load_model(path), path.read_text(encoding="utf-8")


# ---- kinematics -------------------------------------------------------------------------------------------
def opensim_lowpass(time, values, cutoff_hz: float, source=None) -> np.ndarray:
    """OpenSim's ID-tool filter: pad N//2 samples each end (odd reflection), 3rd-order Butterworth forward and
    backward. ``values`` (N, M) on uniform ``time`` (s)."""
    fs = 1.0 / proc.uniform_step(time, source)
    if not 0 < cutoff_hz < fs / 2:
        raise DataError(f"cutoff {cutoff_hz} Hz must lie in (0, {fs / 2:g}) Hz (half the sampling rate)", source=source)
    b, a = signal.butter(OPENSIM_FILTER_ORDER, cutoff_hz, btype="low", fs=fs)
    values = np.asarray(values, float)
    return signal.filtfilt(b, a, values, axis=0, padtype="odd", padlen=min(len(values) // 2, len(values) - 1))


def prefiltered(trial, cutoff_hz: float):
    """A copy of ``trial`` whose coordinates are already filtered the OpenSim way (then splined unfiltered)."""
    table = trial.coordinates
    data = opensim_lowpass(table.time, table.data, cutoff_hz, table.source)
    filtered = Table(table.time, table.labels, data, table.in_degrees, dict(table.header), table.name, table.source)
    return dataclasses.replace(trial, coordinates=filtered)


def baseline_kinematics(model: Model, trial, times, settings: FilterSettings):
    """(q, q̇, q̈), each (len(times), model.n) in rad / m; coordinates absent from the trial are 0."""
    from .solve import trial_kinematics

    if settings.kind not in FILTERS:
        raise DataError(f"filter {settings.kind!r}: expected one of {', '.join(FILTERS)}")
    if settings.kind == "opensim" and settings.filter_cutoff_hz is not None:
        trial = prefiltered(trial, settings.filter_cutoff_hz)
        settings = dataclasses.replace(settings, filter_cutoff_hz=None)
    return trial_kinematics(trial, model, times, settings)


def analysis_times(trial) -> np.ndarray:
    """The IK file's own sample times (s) inside the span covered by both IK and ground reactions."""
    t0, t1 = trial.span
    time = trial.coordinates.time
    eps = 1e-9 * max(1.0, abs(t1))
    return time[(time >= t0 - eps) & (time <= t1 + eps)]


# ---- inverse dynamics and knee moments -------------------------------------------------------------------
def trial_motion(model: Model, trial, times, settings: FilterSettings) -> analysis.Motion:
    """The trial as a :class:`~collocate.analysis.Motion` on the model's coordinates (absent ones 0)."""
    q, qd, qdd = baseline_kinematics(model, trial, times, settings)
    feet = {side: trial.ground_reaction(side, times) for side in SIDES if side in trial.feet}
    return analysis.Motion(np.asarray(times, float), model.coordinate_names, q, feet, "right", qd, qdd)


def knee_moments(model: Model, motion: analysis.Motion, tau) -> dict:
    """External KAM / KFM (N·m) per leg: ``kam_r``, ``kam_l``, ``kfm_r``, ``kfm_l`` (legs the model has).

    KAM from the ``knee_adduction_<s>`` generalized force when the model has that coordinate, else the frontal
    component of the foot's ground-reaction moment about the knee (:func:`analysis.grf_knee_adduction_moment`)."""
    out = {}
    for side in SIDES:
        s = SUFFIX[side]
        if f"knee_angle_{s}" not in model.coordinate_names:
            continue
        moments = analysis.knee_moments_of(model, tau, motion, side)
        out[f"kam_{s}"], out[f"kfm_{s}"] = moments["kam"], moments["kfm"]
    return {key: out[key] for key in sorted(out, key=lambda k: (k[:3], k[-1] == "l"))}


def stance_peaks(trial, time, moments: dict, threshold_n: float = proc.DEFAULT_THRESHOLD_N) -> list:
    """First/second KAM and KFM peaks (N·m) of every complete stance inside ``time``, sorted by start."""
    stances = []
    for side in SIDES:
        s = SUFFIX[side]
        if side not in trial.feet or f"kam_{s}" not in moments:
            continue
        for hs, to in trial.events(side, threshold_n).stances():
            if hs < time[0] or to > time[-1]:
                continue
            stances.append({"side": side, "start": float(hs), "end": float(to),
                            "kam_peaks_nm": list(analysis.peaks(time, moments[f"kam_{s}"], hs, to)),
                            "kfm_peaks_nm": list(analysis.peaks(time, moments[f"kfm_{s}"], hs, to))})
    return sorted(stances, key=lambda st: st["start"])


def baseline_inverse_dynamics(model: Model, trial, settings: FilterSettings = FilterSettings(),
                              mass_kg: float | None = None, height_m: float | None = None,
                              threshold_n: float = proc.DEFAULT_THRESHOLD_N) -> Baseline:
    """Inverse dynamics of ``trial`` with its measured ground reactions (see the module docstring).

    ``mass_kg`` defaults to the model's total mass; ``height_m`` (m) is needed for %BW·Ht only."""
    times = analysis_times(trial)
    if len(times) < 6:
        raise DataError(f"only {len(times)} IK samples inside the span covered by IK and GRF "
                        f"({trial.span[0]:g}–{trial.span[1]:g} s); need at least 6", source=trial.sources.get("ik"))
    motion = trial_motion(model, trial, times, settings)
    q, qd, qdd = motion.model_states(model)
    tau = model.inverse_dynamics(q, qd, qdd, analysis.foot_wrenches(motion))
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
        columns.update({f"{k}_pct_bwht": analysis.percent_bw_ht(v, result.mass_kg, result.height_m)
                        for k, v in result.knee_moments.items()})
    columns.update({f"{k}_nm_per_kg": analysis.per_kg(v, result.mass_kg) for k, v in result.knee_moments.items()})
    return columns


def summary(result: Baseline) -> dict:
    """``summary.json``: ``{"stances": [{"side", "start", "end", "kam_peaks_nm", "kfm_peaks_nm"}, ...]}``."""
    return {"stances": [dict(st) for st in result.stances]}


def write_outputs(result: Baseline, mjcf: str, out_dir) -> dict:
    """Write ``id.sto``, ``knee_moments.sto``, ``summary.json`` and ``model.xml`` into ``out_dir``; their paths."""
    import json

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
            pct = analysis.percent_bw_ht(np.asarray(p), result.mass_kg, result.height_m)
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


__all__ = ["Baseline", "FilterSettings", "baseline_inverse_dynamics", "load_baseline_model", "write_outputs",
           "summary", "stance_lines", "opensim_lowpass", "parse_belt_velocity"]
