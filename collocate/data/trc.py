"""TRC marker files (OpenSim / Motion Analysis): read and write.

Positions are returned in metres (``Units`` mm, cm or m in the header); missing markers (empty cells or
``NaN``) become ``nan``. Axes are kept as in the file (OpenSim's ground frame for OpenSim TRC files).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..errors import DataError
from .storage import check_labels, check_time, read_lines

LENGTH_TO_M = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


@dataclass
class Markers:
    """Marker trajectories: ``time`` (N,) s, ``names`` (K), ``positions`` (N, K, 3) m; ``units`` as in the file."""

    time: np.ndarray
    names: list[str]
    positions: np.ndarray
    units: str = "m"
    rate_hz: float = math.nan
    source: str | None = None

    def marker(self, name: str) -> np.ndarray:
        """(N, 3) positions of one marker in m."""
        if name not in self.names:
            raise DataError(f"no marker {name!r}", source=self.source)
        return self.positions[:, self.names.index(name)]


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.rstrip("\r\n").split("\t")]


def _float(text: str, source, where: str) -> float:
    if text == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise DataError(f"{text!r} is not a number", source=source, where=where) from None


def _header(lines: list[str], source) -> tuple[dict[str, str], list[str]]:
    """The DataRate… key/value header (line 2–3) and the marker names (line 4)."""
    if len(lines) < 6 or not lines[0].startswith("PathFileType"):
        raise DataError("not a TRC file (expected 'PathFileType' on line 1 and 5 header lines)", source=source)
    keys, values = lines[1].split(), lines[2].split()
    if len(values) < len(keys):
        raise DataError(f"{len(values)} header values for {len(keys)} keys", source=source, where="line 3")
    names = lines[3].split()[2:]
    check_labels(names, source, 4)
    return dict(zip(keys, values)), names


def read_trc(path: str | os.PathLike) -> Markers:
    """Read a TRC file; positions in m."""
    source, lines = read_lines(path)
    header, names = _header(lines, source)
    units = header.get("Units", "m")
    if units not in LENGTH_TO_M:
        raise DataError(f"Units={units!r}: expected mm, cm or m", source=source, where="line 3")
    rows = []
    start = next((i for i in range(4, len(lines)) if lines[i].strip() and lines[i].split()[0][0].isdigit()), None)
    if start is None:
        raise DataError("no data rows", source=source)
    for i, line in enumerate(lines[start:]):
        if not line.strip():
            continue
        cells = _cells(line)
        lineno = start + i + 1
        if len(cells) < 2 or cells[1] == "":
            raise DataError("row without a time", source=source, where=f"line {lineno}")
        cells += [""] * (2 + 3 * len(names) - len(cells))  # trailing missing markers may be omitted
        rows.append([_float(c, source, f"line {lineno}, column {k + 1}")
                     for k, c in enumerate(cells[1:2 + 3 * len(names)])])
    data = np.array(rows, dtype=float)
    check_time(data[:, 0], start + 1, source, "Time")
    positions = data[:, 1:].reshape(len(data), len(names), 3) * LENGTH_TO_M[units]
    rate = float(header.get("DataRate", "nan"))
    return Markers(time=data[:, 0], names=names, positions=positions, units=units, rate_hz=rate, source=source)


def write_trc(path: str | os.PathLike, markers: Markers, units: str = "m") -> None:
    """Write a TRC file (tab separated); ``units`` 'm' or 'mm', missing markers as empty cells."""
    scale = 1.0 / LENGTH_TO_M[units]
    n, k = len(markers.time), len(markers.names)
    rate = 1.0 / float(np.median(np.diff(markers.time))) if n > 1 else markers.rate_hz
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{os.path.basename(os.fspath(path))}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{rate:g}\t{rate:g}\t{n}\t{k}\t{units}\t{rate:g}\t1\t{n}",
             "Frame#\tTime\t" + "\t".join(f"{name}\t\t" for name in markers.names).rstrip("\t"),
             "\t\t" + "\t".join(f"X{j + 1}\tY{j + 1}\tZ{j + 1}" for j in range(k)), ""]
    for i in range(n):
        xyz = markers.positions[i].reshape(-1) * scale
        cells = ["" if not math.isfinite(v) else repr(float(v)) for v in xyz]
        lines.append("\t".join([str(i + 1), repr(float(markers.time[i])), *cells]))
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
