"""OpenSim Storage files (``.sto`` / ``.mot``): read and write.

Reads the version-1 header (``nRows``, ``nColumns``, ``inDegrees``, all optional), the version-3 header
(``DataType``, ``version``, ``OpenSimVersion``) and the legacy one (``name``, ``datacolumns``, ``datarows``,
``range``); columns separated by tabs or, where a line has no tab, by spaces. Values are returned as stored:
unit conversion (degrees to radians) is done by :mod:`collocate.data.trial`, which records it.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import DataError, display_path

_ROW_KEYS = ("nRows", "datarows")


class DataWarning(UserWarning):
    """Suspicious but readable trial data (a wrong nColumns, radians-labelled values that look like degrees)."""


_COLUMN_KEYS = ("nColumns", "datacolumns")


@dataclass
class Table:
    """A time table: ``time`` (N,) in s, ``labels`` (M column names, without ``time``), ``data`` (N, M).

    ``in_degrees`` is the header's ``inDegrees`` (``None`` when absent); ``header`` holds the other
    ``key=value`` header lines as strings; ``name`` is the first header line; ``source`` the file read.
    """

    time: np.ndarray
    labels: list[str]
    data: np.ndarray
    in_degrees: bool | None = None
    header: dict[str, str] = field(default_factory=dict)
    name: str = ""
    source: str | None = None

    def __post_init__(self):
        self.time = np.asarray(self.time, dtype=float).reshape(-1)
        self.data = np.asarray(self.data, dtype=float).reshape(len(self.time), len(self.labels))
        self.labels = list(self.labels)

    def index(self, label: str) -> int:
        """Column index of ``label``; raises :class:`DataError` naming the file when absent."""
        try:
            return self.labels.index(label)
        except ValueError:
            raise DataError(f"no column {label!r}", source=self.source) from None

    def column(self, label: str) -> np.ndarray:
        """The values of one column (N,), in the file's units."""
        return self.data[:, self.index(label)]

    @property
    def rate_hz(self) -> float:
        """Sampling rate from the median time step (Hz); ``nan`` for fewer than two rows."""
        return 1.0 / float(np.median(np.diff(self.time))) if len(self.time) > 1 else math.nan


def _split(line: str) -> list[str]:
    """Fields of one line: tab separated when the line has a tab (fields stripped), else whitespace separated."""
    line = line.rstrip("\r\n")
    if "\t" in line:
        return [f.strip() for f in line.rstrip().split("\t")]
    return line.split()


def _read_header(lines: list[str], source) -> tuple[int, str, dict[str, str]]:
    """Index of the ``endheader`` line, the first header line (name), and the ``key=value`` pairs."""
    header: dict[str, str] = {}
    for i, raw in enumerate(lines):
        text = raw.strip()
        if text.lower() == "endheader":
            return i, (lines[0].strip() if i > 0 else ""), header
        if "=" in text:
            key, _, value = text.partition("=")
            header[key.strip()] = value.strip()
        elif i == 0 or not text:
            continue
        else:  # legacy "datarows 101", "range 0 1"
            parts = text.split(None, 1)
            if parts[0] in ("name", "datarows", "datacolumns", "range") and len(parts) == 2:
                header[parts[0]] = parts[1]
    raise DataError("no 'endheader' line: not an OpenSim Storage file", source=source)


def _header_int(header: dict[str, str], keys, source) -> int | None:
    for key in keys:
        if key in header:
            try:
                return int(header[key])
            except ValueError:
                raise DataError(f"{key}={header[key]!r} is not an integer", source=source, where="header") from None
    return None


def _parse_bool(text: str | None, source) -> bool | None:
    if text is None:
        return None
    value = text.strip().lower()
    if value in ("yes", "true", "1"):
        return True
    if value in ("no", "false", "0"):
        return False
    raise DataError(f"inDegrees={text!r}: expected yes or no", source=source, where="header")


def parse_cells(fields: list[str], labels: list[str], lineno: int, source, nan_ok=None) -> list[float]:
    """Floats of one data row; :class:`DataError` names the line and column of a missing, empty, NaN or bad cell.

    ``nan_ok(label)`` may allow NaN in some columns (a GRF file's undefined centre of pressure).
    """
    if len(fields) != len(labels):
        what = "truncated row" if len(fields) < len(labels) else "extra cells in row"
        raise DataError(f"{what}: {len(fields)} cells, expected {len(labels)} (one per column label)",
                        source=source, where=f"line {lineno}")
    values = []
    for text, label in zip(fields, labels):
        where = f"line {lineno}, column {label!r}"
        if text == "":
            raise DataError("empty cell, expected a number", source=source, where=where)
        try:
            value = float(text)
        except ValueError:
            raise DataError(f"{text!r} is not a number", source=source, where=where) from None
        if not math.isfinite(value) and not (math.isnan(value) and nan_ok is not None and nan_ok(label)):
            raise DataError(f"{text!r}: expected a finite number", source=source, where=where)
        values.append(value)
    return values


def check_labels(labels: list[str], source, lineno: int) -> None:
    """No empty or duplicate column labels."""
    seen: dict[str, int] = {}
    for k, label in enumerate(labels):
        if not label:
            raise DataError(f"column {k + 1} has an empty label", source=source, where=f"line {lineno}")
        if label in seen:
            raise DataError(f"duplicate column {label!r} (columns {seen[label] + 1} and {k + 1})",
                            source=source, where=f"line {lineno}")
        seen[label] = k


def check_time(time: np.ndarray, first_line: int, source, label: str = "time") -> None:
    """Time strictly increasing; the error names the first offending line."""
    bad = np.flatnonzero(np.diff(time) <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise DataError(f"time is not increasing ({time[k - 1]:g} s then {time[k]:g} s)",
                        source=source, where=f"line {first_line + k}, column {label!r}")


def read_lines(path: str | os.PathLike) -> tuple[str, list[str]]:
    """The path as text and the file's lines; :class:`DataError` naming the file when it can't be read."""
    source = os.fspath(path)
    try:
        with open(source, encoding="utf-8", errors="replace") as f:
            return source, f.read().splitlines()
    except OSError as exc:
        raise DataError(f"cannot read: {exc.strerror}", source=source) from None


def read_storage(path: str | os.PathLike, nan_ok=None) -> Table:
    """Read an OpenSim ``.sto`` / ``.mot`` file (values as stored; see :attr:`Table.in_degrees`).

    NaN cells are errors unless ``nan_ok(label)`` is true for their column.
    """
    source, lines = read_lines(path)
    end, name, header = _read_header(lines, source)
    if end + 1 >= len(lines) or not lines[end + 1].strip():
        raise DataError("no column labels after 'endheader'", source=source, where=f"line {end + 2}")
    labels = _split(lines[end + 1])
    check_labels(labels, source, end + 2)
    if labels[0].lower() != "time":
        raise DataError(f"first column is {labels[0]!r}, expected 'time'", source=source, where=f"line {end + 2}")
    rows = [parse_cells(_split(line), labels, end + 3 + i, source, nan_ok)
            for i, line in enumerate(lines[end + 2:]) if line.strip()]
    if not rows:
        raise DataError("no data rows", source=source, where=f"line {end + 3}")
    _check_counts(header, len(rows), len(labels), source)
    data = np.array(rows, dtype=float)
    check_time(data[:, 0], end + 3, source, labels[0])
    return Table(time=data[:, 0], labels=labels[1:], data=data[:, 1:], name=name, source=source,
                 in_degrees=_parse_bool(header.get("inDegrees"), source), header=header)


def _check_counts(header: dict[str, str], n_rows: int, n_columns: int, source) -> None:
    """Compare the header's row and column counts (when present) with the data."""
    declared_rows = _header_int(header, _ROW_KEYS, source)
    if declared_rows is not None and declared_rows != n_rows:
        raise DataError(f"header says {declared_rows} rows but the file has {n_rows} data rows "
                        "(truncated file or wrong header)", source=source, where="header nRows")
    declared_cols = _header_int(header, _COLUMN_KEYS, source)
    if declared_cols is not None and declared_cols != n_columns:  # OpenSim itself writes such files (Moco)
        warnings.warn(f"{display_path(source)}: header nColumns: says {declared_cols} columns but the label line "
                      f"has {n_columns} (time included); using the label line", DataWarning, stacklevel=4)


def format_number(value: float) -> str:
    """Shortest text that reads back to the same float (``repr``)."""
    return repr(float(value))


def write_storage(path: str | os.PathLike, table: Table, name: str | None = None) -> None:
    """Write ``table`` as a version-1 OpenSim Storage file (tab separated, full float precision).

    ``inDegrees`` is written as ``yes``/``no`` (``no`` when ``table.in_degrees`` is ``None``).
    """
    if not np.all(np.isfinite(table.data)) or not np.all(np.isfinite(table.time)):
        raise DataError("refusing to write NaN or infinite values", source=path)
    lines = [name or table.name or os.path.basename(os.fspath(path)), "version=1",
             f"nRows={len(table.time)}", f"nColumns={len(table.labels) + 1}",
             f"inDegrees={'yes' if table.in_degrees else 'no'}", "endheader",
             "\t".join(["time", *table.labels])]
    for t, row in zip(table.time, table.data):
        lines.append("\t".join(format_number(v) for v in (t, *row)))
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
