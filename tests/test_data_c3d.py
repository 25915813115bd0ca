"""C3D force plates and markers vs OpenSim's own conversion of the same files (std_walking*_grfs.sto).

The reference tables are in the C3D lab frame (Z up), mm and N·mm, with the moment about each plate's
surface centre (p*_ = centre), sampled at every 100th analog sample (20 Hz of 2000 Hz) plus the last sample;
``std_cop_walking2_grfs.sto`` has the CoP and the free moment instead. The test rotates them into OpenSim's
ground frame itself and compares with collocate's reader at the same analog samples.
"""

from __future__ import annotations

import numpy as np
import pytest

from collocate.data import read_c3d, read_trc, to_cop
from tests.data_helpers import raw_table

LAB_TO_GROUND = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float)  # x, z, -y


def _ref(labels, raw, prefix, plate):
    return np.stack([raw[:, labels.index(f"{prefix}{plate}_{k}")] for k in (1, 2, 3)], axis=1) @ LAB_TO_GROUND.T


def _rms(a, b):
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


@pytest.mark.parametrize("trial", ["walking2", "walking5"])
def test_plates_match_opensim_conversion(shared_data, trial):
    folder = shared_data / "c3d_walking"
    markers, grf = read_c3d(folder / f"{trial}.c3d")
    labels, raw = raw_table(folder / f"std_{trial}_grfs.sto")
    idx = np.rint(raw[:, 0] * 2000.0).astype(int)  # the reference rows are analog samples
    np.testing.assert_allclose(grf.time[idx], raw[:, 0], atol=1e-9)
    for plate in (1, 2):
        force = _ref(labels, raw, "f", plate)
        ours = grf.channel(str(plate))
        assert _rms(ours.force[idx], force) <= 1.0
        # CoP from the reference's moment about the plate centre, computed here (lab frame, mm):
        centre = raw[:, [labels.index(f"p{plate}_{k}") for k in (1, 2, 3)]]
        moment = raw[:, [labels.index(f"m{plate}_{k}") for k in (1, 2, 3)]]
        fz = raw[:, labels.index(f"f{plate}_3")]
        loaded = fz > 20
        cop_lab = centre + np.stack([-moment[:, 1] / fz, moment[:, 0] / fz, 0 * fz], axis=1)
        cop_ref = cop_lab @ LAB_TO_GROUND.T / 1000.0
        cop, _ = to_cop(ours)
        assert loaded.sum() > 5
        assert _rms(cop[idx][loaded], cop_ref[loaded]) <= 0.002


def test_cop_and_free_moment_match_opensim_cop_table(shared_data):
    folder = shared_data / "c3d_walking"
    _, grf = read_c3d(folder / "walking2.c3d")
    labels, raw = raw_table(folder / "std_cop_walking2_grfs.sto")
    idx = np.rint(raw[:, 0] * 2000.0).astype(int)
    for plate in (1, 2):
        loaded = raw[:, labels.index(f"f{plate}_3")] > 20
        cop, free = to_cop(grf.channel(str(plate)))
        assert _rms(cop[idx][loaded], _ref(labels, raw, "p", plate)[loaded] / 1000) <= 0.002
        np.testing.assert_allclose(free[idx][loaded], _ref(labels, raw, "m", plate)[loaded] / 1000, atol=1e-6)


def test_markers_match_opensim_trc(shared_data):
    """OpenSim's TRC export (lab frame, mm, every 10th frame) vs collocate's markers (ground frame, m)."""
    folder = shared_data / "c3d_walking"
    markers, _ = read_c3d(folder / "walking2.c3d")
    ref = read_trc(folder / "std_walking2_markers.trc")  # in m, lab frame
    frames = np.rint(ref.time * 250.0).astype(int)
    for name in ("RASI", "LCAL", "C7"):
        expected = ref.marker(name) @ LAB_TO_GROUND.T
        ours = markers.marker(name)[frames]
        ok = ~np.isnan(expected[:, 0])
        assert ok.sum() > 50
        np.testing.assert_allclose(ours[ok], expected[ok], atol=6e-5)  # TRC written to 0.1 mm
