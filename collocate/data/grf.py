"""Ground reaction files: column conventions, the two representations, ExternalLoads XML.

Column conventions recognised (``C`` = channel name; axes x, y, z or 1, 2, 3):

* ``ground_force_C_v*``, ``ground_force_C_p*``, moment ``ground_force_C_m*`` / ``ground_torque_C_*`` /
  ``ground_moment_C_m*`` (``C`` = 1, 2, r, l, ...);
* ``C_ground_force_v*``, ``C_ground_force_p*``, ``C_ground_torque_*`` (``R_ground_force_vx``,
  ``1_ground_force_vx``);
* ``ground_force_v*``, ``ground_force_p*``, ``ground_torque_*`` without a channel: channel ``"0"``;
* ``fC_1..3`` force, ``pC_1..3`` point, ``mC_1..3`` moment (OpenSim's C3D export).

Each channel holds a force (N), a point (m) and a moment (N·m) in one of two representations:

* ``"cop"``: the point is the centre of pressure, the moment the free moment;
* ``"fixed_point"``: the point is fixed (a plate centre, a treadmill's electrical centre) and the moment is
  the whole moment of the reaction about it.

Both are turned into force + CoP + free moment by :func:`to_cop`; the CoP is ``nan`` while the vertical
force is at or below the threshold (the foot is unloaded) and the free moment is 0 there.
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from ..conventions import DEFAULT_EVENT_THRESHOLD_N
from ..errors import DataError
from .storage import Table, read_storage

_AXIS = {"x": 0, "y": 1, "z": 2, "1": 0, "2": 1, "3": 2}
_CH = r"(?P<ch>[A-Za-z0-9]+)"
_PATTERNS = [(re.compile(p), q) for p, q in [
    (rf"ground_force_{_CH}_v(?P<ax>[xyz])", "force"),
    (rf"ground_force_{_CH}_p(?P<ax>[xyz])", "point"),
    (rf"ground_force_{_CH}_m(?P<ax>[xyz])", "moment"),
    (rf"ground_(?:torque|moment)_{_CH}_m?(?P<ax>[xyz])", "moment"),
    (rf"{_CH}_ground_force_v(?P<ax>[xyz])", "force"),
    (rf"{_CH}_ground_force_p(?P<ax>[xyz])", "point"),
    (rf"{_CH}_ground_(?:torque|moment)_m?(?P<ax>[xyz])", "moment"),
    (r"ground_force_v(?P<ax>[xyz])", "force"),
    (r"ground_force_p(?P<ax>[xyz])", "point"),
    (r"ground_(?:torque|moment)_m?(?P<ax>[xyz])", "moment"),
    (r"f(?P<ch>\d+)_(?P<ax>[123])", "force"),
    (r"p(?P<ch>\d+)_(?P<ax>[123])", "point"),
    (r"m(?P<ch>\d+)_(?P<ax>[123])", "moment"),
]]
# lab frame with Z up -> OpenSim ground (Y up): x stays, y_os = z_lab, z_os = -y_lab (rotation -90 deg about X)
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
DEFAULT_THRESHOLD_N = DEFAULT_EVENT_THRESHOLD_N  # N: a channel is loaded (its CoP defined) above this


def classify_label(label: str) -> tuple[str, str, int] | None:
    """``(channel, quantity, axis)`` of a GRF column label, quantity in force/point/moment; ``None`` if not GRF."""
    for pattern, quantity in _PATTERNS:
        m = pattern.fullmatch(label)
        if m:
            return m.groupdict().get("ch") or "0", quantity, _AXIS[m.group("ax")]
    return None


def _is_point_label(label: str) -> bool:
    """NaN is allowed in point and moment columns (not force): some files leave them undefined while unloaded."""
    found = classify_label(label)
    return found is not None and found[1] != "force"


def channel_columns(labels: list[str], source=None) -> dict[str, dict[str, list[int | None]]]:
    """Column indices per channel: ``{channel: {"force": [ix, iy, iz], "point": [...], "moment": [...]}}``."""
    channels: dict[str, dict[str, list]] = {}
    for k, label in enumerate(labels):
        found = classify_label(label)
        if found is None:
            continue
        ch, quantity, axis = found
        slots = channels.setdefault(ch, {q: [None, None, None] for q in ("force", "point", "moment")})[quantity]
        if slots[axis] is not None:
            raise DataError(f"columns {labels[slots[axis]]!r} and {label!r} both give {quantity} axis {'xyz'[axis]} "
                            f"of channel {ch}", source=source, where=f"column {label!r}")
        slots[axis] = k
    if not channels:
        raise DataError("no ground-reaction columns recognised (expected e.g. ground_force_1_vx, "
                        "ground_force_r_vx, 1_ground_force_vx, f1_1)", source=source)
    for ch, cols in channels.items():
        for quantity in ("force", "point"):
            if None in cols[quantity]:
                missing = ", ".join("xyz"[a] for a in range(3) if cols[quantity][a] is None)
                raise DataError(f"channel {ch}: {quantity} axis {missing} missing", source=source,
                                where="column labels")
    return channels


@dataclass
class Channel:
    """One force channel in the OpenSim ground frame: force (N,3) N, point (N,3) m, moment (N,3) N·m."""

    name: str
    force: np.ndarray
    point: np.ndarray
    moment: np.ndarray
    representation: str  # "cop" or "fixed_point"


@dataclass
class GroundReactions:
    """All channels of a GRF file on its time base (s); ``conversions`` records unit and frame changes."""

    time: np.ndarray
    channels: dict[str, Channel]
    source: str | None = None
    conversions: list[str] = field(default_factory=list)

    def channel(self, name: str) -> Channel:
        if name not in self.channels:
            raise DataError(f"no force channel {name!r} (channels: {', '.join(self.channels)})", source=self.source)
        return self.channels[name]


def _vectors(table: Table, cols: list[int | None]) -> np.ndarray:
    return np.stack([table.data[:, k] if k is not None else np.zeros(len(table.time)) for k in cols], axis=1)


def _up_axis(forces: list[np.ndarray]) -> int:
    """Axis carrying most of the force over the trial (the vertical one in walking)."""
    return int(np.argmax(sum(np.abs(f).sum(axis=0) for f in forces)))


def _loaded(force: np.ndarray, up: int, threshold: float) -> np.ndarray:
    return np.abs(force[:, up]) > threshold


def _length_scale(points, forces, up) -> tuple[float, str]:
    """1.0 for metres, 1e-3 for millimetres: judged from the loaded points (no walking lab spans 20 m)."""
    loaded = [p[_loaded(f, up, DEFAULT_THRESHOLD_N)] for p, f in zip(points, forces)]
    values = np.concatenate([np.abs(p).ravel() for p in loaded]) if loaded else np.zeros(0)
    if values.size and np.median(values) > 20.0:
        return 1e-3, "lengths mm -> m, moments N·mm -> N·m (judged from the point magnitudes)"
    return 1.0, ""


def _representation(point: np.ndarray, moment: np.ndarray, force: np.ndarray, up: int = 1) -> str:
    """``fixed_point`` when the point stays put while loaded and the horizontal moments are not zero."""
    loaded = _loaded(force, up, DEFAULT_THRESHOLD_N)
    if loaded.sum() < 2:
        return "cop"
    horizontal = [a for a in range(3) if a != up]
    still = np.ptp(point[loaded], axis=0).max() < 1e-9 * max(1.0, np.abs(point[loaded]).max())
    moving_moment = np.sqrt(np.mean(moment[loaded][:, horizontal] ** 2)) > 1e-6 * np.abs(force[loaded]).max()
    return "fixed_point" if still and moving_moment else "cop"


def read_grf(path: str | os.PathLike, *, length_unit: str | None = None, up_axis: str | None = None,
             representation: str | None = None) -> GroundReactions:
    """Read a GRF ``.mot``/``.sto`` into channels in OpenSim's ground frame (Y up), N, m, N·m.

    ``length_unit`` ('m' or 'mm') and ``up_axis`` ('y' or 'z') are judged from the data when ``None``
    (points above 20 in median while loaded are mm; the axis carrying most force is up; a Z-up lab frame
    is rotated by :data:`Z_UP_TO_Y_UP`). ``representation`` ('cop' or 'fixed_point') is judged per channel.
    """
    table = read_storage(path, nan_ok=_is_point_label)
    return grf_from_table(table, length_unit=length_unit, up_axis=up_axis, representation=representation)


def grf_from_table(table: Table, *, length_unit=None, up_axis=None, representation=None) -> GroundReactions:
    """:func:`read_grf` on an already read :class:`Table`."""
    source = table.source
    columns = channel_columns(table.labels, source)
    raw = {ch: [_vectors(table, cols[q]) for q in ("force", "point", "moment")] for ch, cols in columns.items()}
    forces = [v[0] for v in raw.values()]
    up = {"y": 1, "z": 2}.get(up_axis, None) if up_axis else _up_axis(forces)
    if up not in (1, 2):
        raise DataError(f"vertical axis {'xyz'[up] if isinstance(up, int) else up_axis!r}: expected y or z",
                        source=source)
    conversions = []
    if length_unit is None:
        scale, note = _length_scale([v[1] for v in raw.values()], forces, up)
    elif length_unit in ("m", "mm"):
        scale, note = (1.0, "") if length_unit == "m" else (1e-3, "lengths mm -> m, moments N·mm -> N·m")
    else:
        raise DataError(f"length unit {length_unit!r}: expected 'm' or 'mm'", source=source)
    if note:
        conversions.append(note)
    rotation = np.eye(3) if up == 1 else Z_UP_TO_Y_UP
    if up == 2:
        conversions.append("lab frame Z up rotated into OpenSim ground (x, y, z) = (x_lab, z_lab, -y_lab)")
    channels = {}
    for ch, (force, point, moment) in raw.items():
        rep = representation or _representation(point, moment, force, up)
        if rep not in ("cop", "fixed_point"):
            raise DataError(f"representation {rep!r}: expected 'cop' or 'fixed_point'", source=source)
        channels[ch] = Channel(ch, force @ rotation.T, point @ rotation.T * scale, moment @ rotation.T * scale, rep)
    return GroundReactions(time=table.time, channels=channels, source=source, conversions=conversions)


def cop_from_moment(force: np.ndarray, moment: np.ndarray, point: np.ndarray,
                    threshold_n: float = DEFAULT_THRESHOLD_N) -> tuple[np.ndarray, np.ndarray]:
    """CoP (m) and free moment (N·m) from force (N) and moment (N·m) about ``point`` (m), ground frame, Y up.

    The CoP lies in the horizontal plane through ``point``: r = CoP − point has r_y = 0, so
    M = r × F + (0, T_y, 0) gives r_x = M_z/F_y, r_z = −M_x/F_y. Unloaded samples (F_y ≤ threshold): CoP nan,
    free moment 0.
    """
    force, moment = np.asarray(force, float), np.asarray(moment, float)
    point = np.broadcast_to(np.asarray(point, float), force.shape)
    loaded = force[:, 1] > threshold_n
    fy = np.where(loaded, force[:, 1], 1.0)
    r = np.stack([moment[:, 2] / fy, np.zeros(len(fy)), -moment[:, 0] / fy], axis=1)
    free = moment - np.cross(r, force)
    cop = np.where(loaded[:, None], point + r, np.nan)
    return cop, np.where(loaded[:, None], free, 0.0)


def to_cop(channel: Channel, threshold_n: float = DEFAULT_THRESHOLD_N) -> tuple[np.ndarray, np.ndarray]:
    """CoP (m, nan while unloaded) and free moment (N·m) of one channel, whatever its representation."""
    if channel.representation == "fixed_point":
        return cop_from_moment(channel.force, channel.moment, channel.point, threshold_n)
    loaded = channel.force[:, 1] > threshold_n
    return (np.where(loaded[:, None], channel.point, np.nan), np.where(loaded[:, None], channel.moment, 0.0))


def combine(channels: list[Channel], threshold_n: float = DEFAULT_THRESHOLD_N):
    """Force (N), CoP (m) and free moment (N·m) of the sum of several channels (one foot on two plates).

    Each loaded channel's reaction is moved to a common point O = (0, mean plate height, 0); the sum is then
    turned back into CoP + free moment by :func:`cop_from_moment`. A single channel is converted directly.
    """
    if len(channels) == 1:
        return (channels[0].force, *to_cop(channels[0], threshold_n))
    total_f = np.zeros_like(channels[0].force)
    total_m = np.zeros_like(channels[0].force)
    heights = [np.nanmedian(c.point[:, 1]) for c in channels]
    origin = np.array([0.0, float(np.mean(heights)), 0.0])
    for c in channels:
        cop, free = to_cop(c, threshold_n)
        on = ~np.isnan(cop[:, 0])
        f = np.where(on[:, None], c.force, 0.0)
        total_f += f
        total_m += np.where(on[:, None], np.cross(np.nan_to_num(cop) - origin, f) + free, 0.0)
    return (total_f, *cop_from_moment(total_f, total_m, origin, threshold_n))


# ---- ExternalLoads XML ---------------------------------------------------------------------------------

@dataclass
class ExternalForceSpec:
    """One ``<ExternalForce>``: which body it acts on and which columns hold force, point and torque."""

    name: str
    applied_to_body: str
    force_identifier: str
    point_identifier: str
    torque_identifier: str
    force_expressed_in_body: str = "ground"
    point_expressed_in_body: str = "ground"


def _text(element, tag: str, default: str = "") -> str:
    child = element.find(tag)
    return (child.text or "").strip() if child is not None else default


def read_external_loads(path: str | os.PathLike) -> tuple[list[ExternalForceSpec], str]:
    """The external forces of an OpenSim ExternalLoads XML file, and its ``<datafile>`` (may be '')."""
    source = os.fspath(path)
    try:
        root = ET.parse(source).getroot()
    except (ET.ParseError, OSError) as exc:
        raise DataError(f"cannot parse XML: {exc}", source=source) from None
    loads = root if root.tag == "ExternalLoads" else root.find("ExternalLoads")
    if loads is None:
        raise DataError("no <ExternalLoads> element", source=source)
    specs = [ExternalForceSpec(ef.get("name", ""), _text(ef, "applied_to_body"), _text(ef, "force_identifier"),
                               _text(ef, "point_identifier"), _text(ef, "torque_identifier"),
                               _text(ef, "force_expressed_in_body", "ground"),
                               _text(ef, "point_expressed_in_body", "ground"))
             for ef in loads.iter("ExternalForce") if _text(ef, "isDisabled", "false").lower() != "true"]
    return specs, _text(loads, "datafile")


def foot_of_body(body: str) -> str | None:
    """'right' for bodies ending in _r (calcn_r, talus_r, toes_r), 'left' for _l; else None."""
    return {"_r": "right", "_l": "left"}.get(body[-2:].lower())


def mapping_from_external_loads(specs: list[ExternalForceSpec], source=None) -> dict[str, str]:
    """Channel -> foot as an ExternalLoads file states it (channel from the force identifier)."""
    mapping = {}
    for spec in specs:
        found = classify_label(spec.force_identifier + "x")
        foot = foot_of_body(spec.applied_to_body)
        if found is None or found[1] != "force" or foot is None:
            raise DataError(f"cannot tell channel and foot of force identifier {spec.force_identifier!r} on body "
                            f"{spec.applied_to_body!r}", source=source, where=f"ExternalForce {spec.name!r}")
        mapping[found[0]] = foot
    return mapping


def write_external_loads(path: str | os.PathLike, datafile: str,
                         bodies: dict[str, str] | None = None) -> None:
    """ExternalLoads XML for a file written by :func:`write_grf` (channels ``r``/``l``, ground frame)."""
    bodies = bodies or {"right": "calcn_r", "left": "calcn_l"}
    doc = ET.Element("OpenSimDocument", Version="40000")
    loads = ET.SubElement(doc, "ExternalLoads", name="external_loads")
    objects = ET.SubElement(loads, "objects")
    for foot, body in bodies.items():
        s = foot[0]
        ef = ET.SubElement(objects, "ExternalForce", name=f"{foot}_foot")
        for tag, value in [("applied_to_body", body), ("force_expressed_in_body", "ground"),
                           ("point_expressed_in_body", "ground"), ("force_identifier", f"ground_force_{s}_v"),
                           ("point_identifier", f"ground_force_{s}_p"), ("torque_identifier", f"ground_torque_{s}_")]:
            ET.SubElement(ef, tag).text = value
    ET.SubElement(loads, "groups")
    ET.SubElement(loads, "datafile").text = datafile
    ET.indent(doc)
    ET.ElementTree(doc).write(path, encoding="UTF-8", xml_declaration=True)


def grf_table(time: np.ndarray, feet: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]) -> Table:
    """A GRF table in the ``ground_force_{r,l}_*`` convention from per-foot (force N, CoP m, free moment N·m).

    Undefined CoP (nan, unloaded foot) is written as 0.
    """
    labels, columns = [], []
    for foot, (force, cop, moment) in feet.items():
        s = foot[0]
        for quantity, values in ((f"ground_force_{s}_v", force), (f"ground_force_{s}_p", np.nan_to_num(cop)),
                                 (f"ground_torque_{s}_", moment)):
            labels += [quantity + a for a in "xyz"]
            columns.append(np.asarray(values, float))
    return Table(time=time, labels=labels, data=np.concatenate(columns, axis=1), in_degrees=False)
