"""A gait trial: coordinates (rad, m), per-foot ground reactions (N, m, N·m, ground frame), events, windows.

Channel→foot mapping, first that applies: the ``mapping`` argument (``"1=right,2=left"`` or a dict, as a
problem file states it) > an ExternalLoads XML (``external_loads``; body ``*_r`` → right, ``*_l`` → left) >
channel names ``r``/``l`` (``ground_force_r_vx``, ``R_ground_force_vx``) > inferred from the centre of
pressure: a channel whose loaded CoP lies at +Z (right) of ``pelvis_tz`` is the right foot. The choice is
recorded in :attr:`Trial.conversions`.
"""

from __future__ import annotations

import math
import os
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from ..conventions import GRAVITY, SIDES
from ..errors import DataError, display_path
from . import processing as proc
from .c3d import read_c3d
from .grf import GroundReactions, combine, mapping_from_external_loads, read_external_loads, read_grf, to_cop
from .storage import DataWarning, Table, read_storage
from .trc import Markers, read_trc

_FOOT_ALIASES = {"right": "right", "r": "right", "left": "left", "l": "left"}
_TRANSLATION = re.compile(r"(^|_)t[xyz](_|$)|translation", re.IGNORECASE)
# Coupled coordinates (Rajagopal/Lai patella "knee_angle_r_beta"): OpenSim's degree conversion skips them,
# so a file with inDegrees=yes holds them in radians already.
_COUPLED = re.compile(r"_beta$")


def coordinate_name(label: str) -> str:
    """OpenSim coordinate name of a column: ``/jointset/hip_r/hip_flexion_r/value`` → ``hip_flexion_r``."""
    if label.startswith("/") and label.endswith("/value"):
        return label.split("/")[-2]
    return label


def is_translational(name: str) -> bool:
    """Whether a coordinate is a translation (m): ``*_tx/ty/tz`` or a name containing 'translation'."""
    return bool(_TRANSLATION.search(name))


def read_coordinates(path: str | os.PathLike | Table) -> tuple[Table, list[str]]:
    """IK coordinates with plain OpenSim names, rotations in rad, translations in m; and the conversions made.

    Translations: names ``*_tx/_ty/_tz`` or containing 'translation'; everything else is a rotation.

    Warns (:class:`DataWarning`) when a file that says radians holds rotations beyond 2π (plainly degrees).
    """
    table = path if isinstance(path, Table) else read_storage(path)
    keep = [k for k, label in enumerate(table.labels) if not label.startswith("/") or label.endswith("/value")]
    names = [coordinate_name(table.labels[k]) for k in keep]
    data = table.data[:, keep].copy()
    rotational = np.array([not is_translational(n) for n in names], dtype=bool)
    notes = []
    if table.in_degrees:
        convert = rotational & np.array([not _COUPLED.search(n) for n in names], dtype=bool)
        data[:, convert] = np.deg2rad(data[:, convert])
        notes.append(f"{display_path(table.source)}: rotational coordinates degrees -> rad "
                     "(coupled *_beta coordinates left as stored: OpenSim writes them in rad)")
    else:
        _warn_if_degrees(table, names, data, rotational)
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise DataError(f"coordinate {dup!r} appears twice", source=table.source, where="column labels")
    out = Table(time=table.time, labels=names, data=data, in_degrees=False, header=table.header,
                name=table.name, source=table.source)
    return out, notes


def _warn_if_degrees(table: Table, names, data, rotational) -> None:
    big = [n for n, col, rot in zip(names, data.T, rotational) if rot and np.max(np.abs(col)) > 2 * math.pi]
    if big:
        where = "header inDegrees" if table.in_degrees is False else "header (no inDegrees)"
        warnings.warn(f"{display_path(table.source)}: {where}: values are read as radians but column(s) "
                      f"{', '.join(big[:5])} exceed 2π; the file is probably in degrees", DataWarning, stacklevel=3)


def parse_mapping(spec: str | dict | None, channels=None, source=None) -> dict[str, str]:
    """Channel→foot mapping from ``"1=right,2=left"`` or ``{"1": "right"}``; feet right/left/r/l.

    ``channels`` (names available) makes an unknown channel an error.
    """
    if spec is None:
        return {}
    if isinstance(spec, str):
        pairs = []
        for item in filter(None, (s.strip() for s in spec.split(","))):
            if "=" not in item:
                raise DataError(f"mapping item {item!r}: expected CHANNEL=FOOT, e.g. 1=right", source=source,
                                where="mapping")
            pairs.append(tuple(s.strip() for s in item.split("=", 1)))
    else:
        pairs = [(str(k), str(v)) for k, v in dict(spec).items()]
    mapping = {}
    for channel, foot in pairs:
        if foot.lower() not in _FOOT_ALIASES:
            raise DataError(f"mapping {channel}={foot}: unknown foot {foot!r}, expected right or left",
                            source=source, where="mapping")
        if channels is not None and channel not in channels:
            raise DataError(f"mapping {channel}={foot}: unknown channel {channel!r} (channels: "
                            f"{', '.join(channels)})", source=source, where="mapping")
        mapping[channel] = _FOOT_ALIASES[foot.lower()]
    return mapping


@dataclass
class FootReaction:
    """Ground reaction on one foot, OpenSim ground frame: ``force`` (N,3) N, ``cop`` (N,3) m (nan while
    unloaded), ``free_moment`` (N,3) N·m, on ``time`` (N,) s; ``channels`` it sums."""

    foot: str
    time: np.ndarray
    force: np.ndarray
    cop: np.ndarray
    free_moment: np.ndarray
    channels: list[str] = field(default_factory=list)

    @property
    def vertical_n(self) -> np.ndarray:
        """Vertical force (N), +Y up."""
        return self.force[:, 1]


@dataclass
class Kinematics:
    """Coordinates on a time grid: ``q`` (rad or m), ``qdot`` (per s), ``qddot`` (per s²), each (N, M)."""

    time: np.ndarray
    names: list[str]
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray

    def __getitem__(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) of one coordinate."""
        if name not in self.names:
            raise DataError(f"no coordinate {name!r}")
        k = self.names.index(name)
        return self.q[:, k], self.qdot[:, k], self.qddot[:, k]


@dataclass
class Trial:
    """One walking trial. ``coordinates``: IK table in rad and m with plain coordinate names;
    ``feet``: ``"right"``/``"left"`` → :class:`FootReaction`; ``mapping``: channel → foot."""

    coordinates: Table
    feet: dict[str, FootReaction]
    mapping: dict[str, str]
    mass_kg: float | None = None
    height_m: float | None = None
    markers: Markers | None = None
    conversions: list[str] = field(default_factory=list)
    sources: dict[str, str] = field(default_factory=dict)
    #: channel → the side of the pelvis its loaded CoP lies on ("right"/"left"; channels without clear evidence
    #: left out; :func:`channel_sides`), for :meth:`mapping_mismatch`
    cop_sides: dict[str, str] = field(default_factory=dict)

    @property
    def implied_mapping(self) -> str:
        """The channel→foot mapping the plates' CoP implies (``c=foot,...``; the given foot where it is unclear)."""
        return ",".join(f"{c}={self.cop_sides.get(c, f)}" for c, f in self.mapping.items())

    def mapping_mismatch(self) -> str | None:
        """Why the channel→foot mapping contradicts where the plates' CoP lies relative to the pelvis (a channel
        mapped to one foot whose loaded CoP is on the pelvis's other side, while plates lie on both sides); None
        when it does not. The mapping
        the CoP implies: :attr:`implied_mapping`."""
        wrong = [c for c, side in self.cop_sides.items() if c in self.mapping and self.mapping[c] != side]
        if not wrong or len(set(self.cop_sides.values())) < 2:  # every plate on one side: an offset, not a swap
            return None
        given = ",".join(f"{c}={f}" for c, f in self.mapping.items())
        what = "; ".join(f"channel {c} is mapped to the {self.mapping[c]} foot but its loaded CoP lies on the "
                         f"pelvis's {self.cop_sides[c]} side" for c in wrong)
        return (f"the channel→foot mapping {given} looks swapped: {what} (median over its loaded samples, in the "
                "pelvis's heading frame)")

    @property
    def coordinate_names(self) -> list[str]:
        return list(self.coordinates.labels)

    def measured_coordinate_names(self, tolerance: float = 1e-9) -> list[str]:
        """The IK's coordinates that vary over the trial (range above ``tolerance``, rad or m): a column that is
        constant (a coordinate the IK held locked, e.g. RCNL's knee adduction at 0) measured nothing."""
        data = np.asarray(self.coordinates.data, float)
        return [n for k, n in enumerate(self.coordinates.labels) if np.ptp(data[:, k]) > tolerance]

    @property
    def span(self) -> tuple[float, float]:
        """Time span (s) covered by both coordinates and ground reactions."""
        grf = next(iter(self.feet.values())).time
        return max(self.coordinates.time[0], grf[0]), min(self.coordinates.time[-1], grf[-1])

    @property
    def body_weight_n(self) -> float | None:
        return None if self.mass_kg is None else self.mass_kg * GRAVITY

    def foot(self, foot: str) -> FootReaction:
        key = _FOOT_ALIASES.get(str(foot).lower())
        if key not in self.feet:
            raise DataError(f"no ground reaction for foot {foot!r} (mapped: {', '.join(self.feet) or 'none'})",
                            source=self.sources.get("grf"))
        return self.feet[key]

    def kinematics(self, times, names=None, cutoff_hz: float | None = proc.DEFAULT_CUTOFF_HZ,
                   order: int = proc.DEFAULT_ORDER) -> Kinematics:
        """q (rad/m), q̇, q̈ by coordinate name on ``times`` (s): low-pass (``cutoff_hz=None``: none), quintic spline."""
        names = list(names) if names is not None else self.coordinate_names
        cols = [self.coordinates.index(n) for n in names]
        time, data = self.coordinates.time, self.coordinates.data[:, cols]
        if cutoff_hz is not None:
            time, data = _uniform(time, data, self.coordinates.source)
            data = proc.lowpass(time, data, cutoff_hz, order, self.coordinates.source)
        q, qd, qdd = proc.spline_derivatives(time, data, np.asarray(times, float), self.coordinates.source)
        return Kinematics(np.asarray(times, float), names, q, qd, qdd)

    def ground_reaction(self, foot: str, times=None) -> FootReaction:
        """Force (N), CoP (m, nan unloaded), free moment (N·m) of ``foot``, ground frame; on ``times`` (s) if given."""
        r = self.foot(foot)
        if times is None:
            return r
        times = np.asarray(times, float)
        src = self.sources.get("grf")
        f, c, m = (proc.resample_linear(r.time, v, times, src) for v in (r.force, r.cop, r.free_moment))
        return FootReaction(r.foot, times, f, c, m, r.channels)

    def events(self, foot: str, threshold_n: float = proc.DEFAULT_THRESHOLD_N) -> proc.GaitEvents:
        """Heel strikes and toe-offs (s) of ``foot`` from its vertical force."""
        r = self.foot(foot)
        return proc.detect_events(r.time, r.vertical_n, threshold_n)

    def windows(self, leg: str, threshold_n: float = proc.DEFAULT_THRESHOLD_N,
                before_s: float = proc.WINDOW_BEFORE_S,
                after_s: float = proc.WINDOW_AFTER_S) -> list[tuple[float, float]]:
        """Analysis windows (t0, t1) in s, one per complete stance of ``leg`` inside :attr:`span`."""
        return proc.stance_windows(self.events(leg, threshold_n), self.span, before_s, after_s)

    def window(self, leg: str, index: int = 0, **kwargs) -> tuple[float, float]:
        """One analysis window; :class:`DataError` when ``leg`` has no complete stance (or too few)."""
        found = self.windows(leg, **kwargs)
        if index >= len(found) or index < -len(found):
            ev = self.events(leg, kwargs.get("threshold_n", proc.DEFAULT_THRESHOLD_N))
            raise DataError(f"{leg} leg: {len(found)} complete stance window(s), window {index} requested "
                            f"(data {self.span[0]:g}–{self.span[1]:g} s; heel strikes {_fmt(ev.heel_strike)} s, "
                            f"toe-offs {_fmt(ev.toe_off)} s)", source=self.sources.get("grf"), where="windows")
        return found[index]

    def peak_vertical_n(self, foot: str) -> float:
        """Largest vertical ground reaction (N) of ``foot`` over its file."""
        return float(np.max(self.foot(foot).vertical_n))


def _fmt(times) -> str:
    return "[" + ", ".join(f"{t:.3f}" for t in times) + "]"


def _uniform(time, data, source):
    """Data on a uniform grid (median step) for filtering; unchanged when already uniform."""
    try:
        proc.uniform_step(time)
        return time, data
    except DataError:
        n = int(round((time[-1] - time[0]) / np.median(np.diff(time)))) + 1
        grid = np.linspace(time[0], time[-1], n)
        return grid, proc.resample(time, data, grid, source)


def model_mass_kg(path: str | os.PathLike) -> float:
    """Sum of the ``<Body><mass>`` values (kg) of an OpenSim .osim model (read as XML, no OpenSim needed)."""
    try:
        root = ET.parse(os.fspath(path)).getroot()
    except (ET.ParseError, OSError) as exc:
        raise DataError(f"cannot read model XML: {exc}", source=path) from None
    masses = [float(b.findtext("mass", "0")) for b in root.iter("Body")]
    if not masses:
        raise DataError("no <Body> elements with <mass>", source=path)
    return float(sum(masses))


#: a channel's loaded CoP at least this far (m) to one side of the pelvis is evidence of the foot it carries; on
#: the twelve shared trials the feet's medians lie 0.045–0.096 m to either side
SIDE_EVIDENCE_M = 0.01


def lateral_cop_offsets(grf: GroundReactions, coords: Table, threshold_n: float) -> dict[str, float]:
    """Channel → median lateral offset (m, + = the pelvis's right) of its loaded CoP from the pelvis origin, in the
    pelvis's heading frame (pelvis_tz, and pelvis_tx and pelvis_rotation's yaw about +Y when the IK has them);
    channels loaded on fewer than two samples inside the IK's time are left out. Empty without pelvis_tz."""
    if "pelvis_tz" not in coords.labels:
        return {}
    zeros = np.zeros(coords.time.size)
    yaw = coords.column("pelvis_rotation") if "pelvis_rotation" in coords.labels else zeros
    tx = coords.column("pelvis_tx") if "pelvis_tx" in coords.labels else zeros
    out = {}
    for name, ch in grf.channels.items():
        loaded = (ch.force[:, 1] > threshold_n) & (grf.time >= coords.time[0]) & (grf.time <= coords.time[-1])
        cop = to_cop(ch, threshold_n)[0]
        loaded &= np.isfinite(cop).all(axis=1)
        if loaded.sum() < 2:
            continue
        t = grf.time[loaded]
        dx = cop[loaded, 0] - np.interp(t, coords.time, tx)
        dz = cop[loaded, 2] - np.interp(t, coords.time, coords.column("pelvis_tz"))
        heading = np.interp(t, coords.time, yaw)  # the pelvis's right axis: R_y(yaw)·(0, 0, 1)
        out[name] = float(np.median(dx * np.sin(heading) + dz * np.cos(heading)))
    return out


def channel_sides(offsets: dict[str, float], evidence_m: float = SIDE_EVIDENCE_M) -> dict[str, str]:
    """Channel → "right"/"left" for the channels of :func:`lateral_cop_offsets` at least ``evidence_m`` to a side."""
    return {c: "right" if d > 0 else "left" for c, d in offsets.items() if abs(d) >= evidence_m}


def _infer_mapping(grf: GroundReactions, coords: Table, threshold_n: float) -> dict[str, str]:
    """Channel → foot from the side of the pelvis its loaded CoP lies on (:func:`lateral_cop_offsets`)."""
    if "pelvis_tz" not in coords.labels:
        raise DataError("no channel→foot mapping given and none can be inferred (no pelvis_tz column); "
                        "give a mapping such as 1=right,2=left", source=grf.source)
    return {c: "right" if d > 0 else "left" for c, d in lateral_cop_offsets(grf, coords, threshold_n).items()}


def _choose_mapping(grf, coords, mapping, external_loads, threshold_n) -> tuple[dict[str, str], str]:
    if mapping is not None:
        return parse_mapping(mapping, list(grf.channels), source=grf.source), "given"
    if external_loads is not None:
        specs, _ = read_external_loads(external_loads)
        found = mapping_from_external_loads(specs, source=external_loads)
        return parse_mapping(found, list(grf.channels), source=external_loads), f"from {display_path(external_loads)}"
    named = {c: _FOOT_ALIASES[c.lower()] for c in grf.channels if c.lower() in _FOOT_ALIASES}
    if named:
        return named, "from channel names"
    return _infer_mapping(grf, coords, threshold_n), "inferred from CoP z relative to pelvis_tz"


def _warn_if_one_foot_gets_every_channel(mapping: dict[str, str], how: str, source) -> None:
    """A :class:`DataWarning` when two or more channels go to one foot and none to the other (an ExternalLoads file
    that applies both plates to the same calcaneus, say): the other foot would have no ground reaction."""
    feet = set(mapping.values())
    if len(mapping) >= 2 and len(feet) == 1:
        foot = next(iter(feet))
        other = "left" if foot == "right" else "right"
        warnings.warn(f"{display_path(source)}: channel→foot mapping {how} applies every force channel "
                      f"({', '.join(sorted(mapping))}) to the {foot} foot; the {other} foot gets no ground reaction "
                      "(check the mapping)", DataWarning, stacklevel=3)


def _feet(grf: GroundReactions, mapping: dict[str, str], threshold_n: float) -> dict[str, FootReaction]:
    feet = {}
    for foot in SIDES:
        names = [c for c, f in mapping.items() if f == foot]
        if names:
            force, cop, free = combine([grf.channels[c] for c in names], threshold_n)
            feet[foot] = FootReaction(foot, grf.time, force, cop, free, names)
    return feet


def load_trial(ik, grf, mapping=None, *, external_loads=None, mass_kg: float | None = None,
               height_m: float | None = None, model=None, markers=None,
               threshold_n: float = proc.DEFAULT_THRESHOLD_N) -> Trial:
    """Load a trial from an IK file (.mot/.sto) and a GRF file (.mot/.sto or .c3d).

    ``mass_kg`` (else the summed body masses of ``model`` .osim, else None), ``height_m`` (m), ``markers``
    (.trc). See the module docstring for the channel→foot mapping order.
    """
    coords, notes = read_coordinates(ik)
    reactions = grf if isinstance(grf, GroundReactions) else _read_reactions(grf)
    _check_overlap(coords, reactions)
    chosen, how = _choose_mapping(reactions, coords, mapping, external_loads, threshold_n)
    _warn_if_one_foot_gets_every_channel(chosen, how, reactions.source)
    feet = _feet(reactions, chosen, threshold_n)
    if not feet:
        raise DataError("no force channel is mapped to a foot", source=reactions.source, where="mapping")
    notes = notes + reactions.conversions + [
        "channel→foot mapping " + how + ": " + ", ".join(f"{c}={f}" for c, f in chosen.items())]
    if mass_kg is None and model is not None:
        mass_kg = model_mass_kg(model)
        notes.append(f"mass {mass_kg:g} kg = sum of body masses of {display_path(model)}")
    sources = {"ik": display_path(coords.source), "grf": reactions.source}
    return Trial(coordinates=coords, feet=feet, mapping=chosen, mass_kg=mass_kg, height_m=height_m,
                 markers=read_trc(markers) if isinstance(markers, (str, os.PathLike)) else markers,
                 conversions=notes, sources=sources,
                 cop_sides=channel_sides(lateral_cop_offsets(reactions, coords, threshold_n)))


def _read_reactions(path) -> GroundReactions:
    if os.fspath(path).lower().endswith(".c3d"):
        return read_c3d(path)[1]
    return read_grf(path)


def _check_overlap(coords: Table, grf: GroundReactions) -> None:
    t0, t1 = max(coords.time[0], grf.time[0]), min(coords.time[-1], grf.time[-1])
    if t1 <= t0:
        raise DataError(f"IK time {coords.time[0]:g}–{coords.time[-1]:g} s and GRF time {grf.time[0]:g}–"
                        f"{grf.time[-1]:g} s ({display_path(grf.source)}) do not overlap",
                        source=coords.source, where="time")
