"""Independent helpers for the data tests: a plain numpy reader and threshold events written from scratch."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np


def raw_table(path: Path) -> tuple[list[str], np.ndarray]:
    """Labels and values of a Storage file, read with numpy only (not with collocate's reader)."""
    lines = Path(path).read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    labels = lines[end + 1].split()
    values = np.genfromtxt(lines[end + 2:], dtype=float)
    return labels, np.atleast_2d(values)


def threshold_events(time, fy, threshold=20.0):
    """Heel strike = first sample above the threshold, toe-off = first sample not above after a loaded run."""
    hs, to = [], []
    for i in range(1, len(fy)):
        if fy[i] > threshold and not fy[i - 1] > threshold:
            hs.append(time[i])
        if not fy[i] > threshold and fy[i - 1] > threshold:
            to.append(time[i])
    return np.array(hs), np.array(to)


def appendix_a_peaks(readme: Path) -> dict[str, dict[str, float]]:
    """{relative file path: {vertical-force label: max |Fy| N}} from Appendix A of shared/data/README.md."""
    text = readme.read_text()
    appendix = text[text.index("## Appendix A"):text.index("## Appendix B")]
    folder, out = "", {}
    for line in appendix.splitlines():
        if line.startswith("### "):
            folder = line[4:].strip()
        m = re.match(r"- `([^`]+)`: .*GRF: (.*)$", line)
        if m:
            peaks = dict((lab, float(v)) for lab, v in re.findall(r"(\S+_vy) max ([0-9.]+) N", m.group(2)))
            out[f"{folder}/{m.group(1)}"] = peaks
    return out
