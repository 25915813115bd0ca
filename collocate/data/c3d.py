"""C3D files through ``ezc3d``: markers and force plates, in OpenSim's ground frame (Y up), m, N, N·m.

Force plates: ``ezc3d`` (``extract_forceplat_data=True``) reads each plate's analog channels
(FORCE_PLATFORM:CHANNEL, scaled by ANALOG:SCALE/GEN_SCALE and the calibration matrix for type 4) and
turns them into the lab frame using FORCE_PLATFORM:CORNERS (the four surface corners in the lab frame give
the plate's axes and its surface centre) and FORCE_PLATFORM:ORIGIN (the vector from the surface centre to
the sensor origin, in plate axes). It returns the force on the subject (N), the moment about the surface
centre (N·mm), the centre of pressure on the plate surface (mm) and the free moment about the vertical
(N·mm). These match OpenSim's own C3D conversion sample for sample (``std_walking*_grfs.sto``, lab frame,
mm, N·mm, every 100th analog sample). Here they become channels ``"1"``, ``"2"``, … in the CoP
representation, rotated from the lab frame by ``rotation`` (default :data:`~collocate.data.grf.Z_UP_TO_Y_UP`
for a Z-up lab) and scaled to m and N·m. Times start at 0 s at the first stored frame / analog sample.
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import DataError
from .grf import Channel, GroundReactions, Z_UP_TO_Y_UP
from .trc import LENGTH_TO_M, Markers


def _open(path):
    try:
        import ezc3d
    except ImportError:  # pragma: no cover - ezc3d is a dependency
        raise DataError("reading C3D needs the 'ezc3d' package", source=path) from None
    if not os.path.isfile(path):
        raise DataError("no such file", source=path)
    try:
        return ezc3d.c3d(os.fspath(path), extract_forceplat_data=True)
    except Exception as exc:  # ezc3d raises plain RuntimeError/ValueError on bad files
        raise DataError(f"cannot read C3D: {exc}", source=path) from None


def _scale(unit: str, path) -> float:
    unit = unit.strip().lower()
    if unit not in LENGTH_TO_M:
        raise DataError(f"length unit {unit!r}: expected mm, cm or m", source=path, where="POINT:UNITS")
    return LENGTH_TO_M[unit]


def read_c3d(path: str | os.PathLike, rotation: np.ndarray | None = None) -> tuple[Markers, GroundReactions]:
    """Markers (m) and force plates (N, m, N·m) of a C3D file, rotated by ``rotation`` (lab -> ground)."""
    source = os.fspath(path)
    c3d = _open(source)
    rot = Z_UP_TO_Y_UP if rotation is None else np.asarray(rotation, float)
    markers = _markers(c3d, rot, source)
    return markers, _plates(c3d, rot, source)


def _markers(c3d, rot, source) -> Markers:
    params = c3d["parameters"]["POINT"]
    rate = float(params["RATE"]["value"][0])
    scale = _scale(params["UNITS"]["value"][0], source)
    xyz = np.asarray(c3d["data"]["points"][:3], float).transpose(2, 1, 0) * scale  # (N, K, 3)
    time = np.arange(xyz.shape[0]) / rate
    return Markers(time=time, names=list(params["LABELS"]["value"]), positions=xyz @ rot.T,
                   units="m", rate_hz=rate, source=source)


def _plates(c3d, rot, source) -> GroundReactions:
    rate = float(c3d["parameters"]["ANALOG"]["RATE"]["value"][0])
    channels = {}
    for k, plate in enumerate(c3d["data"]["platform"]):
        length = _scale(plate["unit_position"], source)
        force = plate["force"].T @ rot.T
        cop = plate["center_of_pressure"].T * length @ rot.T
        free = plate["Tz"].T * length @ rot.T  # N·mm -> N·m with the same length scale
        channels[str(k + 1)] = Channel(str(k + 1), force, cop, free, "cop")
    n = next(iter(channels.values())).force.shape[0] if channels else 0
    notes = ["C3D plates: lab frame rotated to OpenSim ground, mm -> m, N·mm -> N·m"]
    return GroundReactions(time=np.arange(n) / rate, channels=channels, source=source, conversions=notes)
