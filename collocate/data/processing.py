"""Signal processing of trial data: low-pass filter, resampling, spline derivatives, gait events, windows.

Defaults (docs/method.md §1–2): Butterworth low-pass order 4, cutoff 6 Hz, applied forward and backward
(``scipy.signal.filtfilt``: zero lag, the magnitude response squared); gait events from the vertical
ground reaction with a 20 N threshold; analysis window heel strike − 50 ms to toe-off + 40 ms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import interpolate, signal

from ..conventions import DEFAULT_EVENT_THRESHOLD_N
from ..errors import DataError

DEFAULT_CUTOFF_HZ = 6.0
DEFAULT_ORDER = 4
DEFAULT_THRESHOLD_N = DEFAULT_EVENT_THRESHOLD_N
OPENSIM_FILTER_ORDER = 3  # OpenSim's Signal::LowpassIIR: 3rd-order Butterworth, run forward and backward
FILTER_KINDS = ("solver", "opensim")
WINDOW_BEFORE_S = 0.050
WINDOW_AFTER_S = 0.040


def uniform_step(time: np.ndarray, source=None, rtol: float = 1e-3) -> float:
    """The constant time step (s) of ``time``; :class:`DataError` when the sampling is not uniform."""
    dt = np.diff(np.asarray(time, float))
    step = float(np.median(dt))
    if dt.size == 0 or np.max(np.abs(dt - step)) > rtol * step:
        raise DataError("time steps are not uniform; resample before filtering", source=source, where="time")
    return step


def lowpass(time: np.ndarray, values: np.ndarray, cutoff_hz: float = DEFAULT_CUTOFF_HZ,
            order: int = DEFAULT_ORDER, source=None) -> np.ndarray:
    """Zero-lag Butterworth low-pass of ``values`` (N, ...) along time (s); ``order`` as given to ``butter``.

    The record is padded by an odd reflection of half its length at each end (as OpenSim's tools do), so the
    filter's start-up transient stays outside the data even at 1000 Hz.
    """
    fs = 1.0 / uniform_step(time, source)
    if not 0 < cutoff_hz < fs / 2:
        raise DataError(f"cutoff {cutoff_hz} Hz must lie in (0, {fs / 2:g}) Hz (half the sampling rate)", source=source)
    b, a = signal.butter(order, cutoff_hz, btype="low", fs=fs)
    values = np.asarray(values, float)
    padlen = min(max(3 * max(len(a), len(b)), len(values) // 2), len(values) - 1)
    return signal.filtfilt(b, a, values, axis=0, padtype="odd", padlen=padlen)


def opensim_lowpass(time, values, cutoff_hz: float, source=None) -> np.ndarray:
    """OpenSim's inverse-dynamics tool filter: pad N//2 samples at each end (odd reflection, ``Storage::pad``),
    3rd-order Butterworth forward and backward. ``values`` (N, M) on uniform ``time`` (s)."""
    fs = 1.0 / uniform_step(time, source)
    if not 0 < cutoff_hz < fs / 2:
        raise DataError(f"cutoff {cutoff_hz} Hz must lie in (0, {fs / 2:g}) Hz (half the sampling rate)", source=source)
    b, a = signal.butter(OPENSIM_FILTER_ORDER, cutoff_hz, btype="low", fs=fs)
    values = np.asarray(values, float)
    return signal.filtfilt(b, a, values, axis=0, padtype="odd", padlen=min(len(values) // 2, len(values) - 1))


@dataclass(frozen=True)
class FilterSpec:
    """How IK coordinates are low-passed before they are splined and differentiated.

    ``cutoff_hz``: Butterworth cut-off in Hz (None = no filter); ``order``: its order (each pass); ``kind``:
    ``"solver"`` (:func:`lowpass`) or ``"opensim"`` (:func:`opensim_lowpass`, OpenSim's inverse dynamics tool;
    ``order`` unused), for comparisons with ID files OpenSim wrote."""

    cutoff_hz: float | None = DEFAULT_CUTOFF_HZ
    order: int = DEFAULT_ORDER
    kind: str = "solver"

    def __post_init__(self):
        if self.kind not in FILTER_KINDS:
            raise DataError(f"filter {self.kind!r}: expected one of {', '.join(FILTER_KINDS)}")


def _check_inside(time, new_time, source):
    new_time = np.asarray(new_time, float)
    eps = 1e-9 * max(1.0, abs(time[-1]))
    if new_time.min() < time[0] - eps or new_time.max() > time[-1] + eps:
        raise DataError(f"requested times {new_time.min():g}–{new_time.max():g} s lie outside the data "
                        f"({time[0]:g}–{time[-1]:g} s)", source=source, where="time")
    return np.clip(new_time, time[0], time[-1])


def resample(time: np.ndarray, values: np.ndarray, new_time: np.ndarray, source=None) -> np.ndarray:
    """Cubic-spline interpolation of ``values`` (N, ...) onto ``new_time`` (s, inside the data span)."""
    new_time = _check_inside(np.asarray(time, float), new_time, source)
    return interpolate.CubicSpline(time, values, axis=0)(new_time)


def resample_linear(time: np.ndarray, values: np.ndarray, new_time: np.ndarray, source=None) -> np.ndarray:
    """Linear interpolation (for ground reactions, whose loading edges a cubic would overshoot); nan stays nan."""
    new_time = _check_inside(np.asarray(time, float), new_time, source)
    flat = np.asarray(values, float).reshape(len(time), -1)
    out = np.stack([np.interp(new_time, time, flat[:, j]) for j in range(flat.shape[1])], axis=1)
    return out.reshape((len(new_time),) + np.shape(values)[1:])


def spline_derivatives(time: np.ndarray, values: np.ndarray, new_time: np.ndarray, source=None):
    """Values, first and second time derivatives on ``new_time`` from a quintic interpolating spline.

    Filter first (:func:`lowpass`) for smooth derivatives of measured data. Units: value, value/s, value/s².
    """
    time = np.asarray(time, float)
    new_time = _check_inside(time, new_time, source)
    spline = interpolate.make_interp_spline(time, values, k=5, axis=0)
    return spline(new_time), spline.derivative(1)(new_time), spline.derivative(2)(new_time)


@dataclass
class GaitEvents:
    """Heel strikes and toe-offs (s, file time base) of one foot; HS = first sample above the threshold,
    TO = first sample at or below it after a loaded period (docs/method.md §1)."""

    heel_strike: np.ndarray
    toe_off: np.ndarray
    threshold_n: float = DEFAULT_THRESHOLD_N

    def stances(self) -> list[tuple[float, float]]:
        """Complete stances (HS, TO): each heel strike with the first toe-off after it."""
        out = []
        for hs in self.heel_strike:
            after = self.toe_off[self.toe_off > hs]
            if after.size:
                out.append((float(hs), float(after[0])))
        return out


def detect_events(time: np.ndarray, vertical_force_n: np.ndarray,
                  threshold_n: float = DEFAULT_THRESHOLD_N) -> GaitEvents:
    """Gait events from the vertical ground reaction (N) of one foot on its own time base (s).

    A trial starting loaded has no heel strike there; one ending loaded has no final toe-off.
    """
    loaded = np.asarray(vertical_force_n, float) > threshold_n
    step = np.diff(loaded.astype(int))
    time = np.asarray(time, float)
    return GaitEvents(heel_strike=time[np.flatnonzero(step == 1) + 1],
                      toe_off=time[np.flatnonzero(step == -1) + 1], threshold_n=threshold_n)


def stance_windows(events: GaitEvents, span: tuple[float, float], before_s: float = WINDOW_BEFORE_S,
                   after_s: float = WINDOW_AFTER_S) -> list[tuple[float, float]]:
    """Windows (HS − before, TO + after) in s of every complete stance whose window lies inside ``span``."""
    eps = 1e-9
    return [(hs - before_s, to + after_s) for hs, to in events.stances()
            if hs - before_s >= span[0] - eps and to + after_s <= span[1] + eps]
