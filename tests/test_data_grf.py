"""GRF column conventions, representations, ExternalLoads XML, checked against README numbers and OpenSim."""

from __future__ import annotations

import numpy as np
import pytest

from collocate.data import (Channel, classify_label, combine, grf_table, mapping_from_external_loads,
                            read_external_loads, read_grf, read_storage, to_cop, write_external_loads,
                            write_storage)
from tests.data_helpers import appendix_a_peaks, raw_table
from tests.opensim_oracle import requires_opensim, run_opensim


def _appendix(shared_data):
    return appendix_a_peaks(shared_data / "README.md")


def _grf_files(shared_data):
    return sorted(rel for rel, peaks in _appendix(shared_data).items() if peaks)


def test_appendix_lists_grf_files(shared_data):
    assert len(_grf_files(shared_data)) == 36  # 12 DM, 9 OpenCap, 2 Rajagopal, 1 gait2392, 12 RCNL


@pytest.mark.slow
def test_peak_vertical_force_per_channel_matches_appendix_a(shared_data):
    """Every GRF file of Appendix A: max |Fy| per channel, as the README states it (0.1 N rounding)."""
    for rel in _grf_files(shared_data):
        path = shared_data / rel
        if not path.exists():  # the README folder headings are relative to shared/data
            path = next(shared_data.glob(f"*/{rel.split('/', 1)[1]}"))
        reactions = read_grf(path)
        for label, peak in _appendix(shared_data)[rel].items():
            channel = classify_label(label)[0]
            ours = np.max(np.abs(reactions.channel(channel).force[:, 1]))
            assert abs(ours - peak) <= 0.051, (rel, label, ours, peak)


@pytest.mark.parametrize("label, expected", [
    ("ground_force_1_vx", ("1", "force", 0)), ("ground_force_r_py", ("r", "point", 1)),
    ("R_ground_force_vz", ("R", "force", 2)), ("1_ground_force_px", ("1", "point", 0)),
    ("1_ground_torque_y", ("1", "moment", 1)), ("ground_torque_l_z", ("l", "moment", 2)),
    ("ground_moment_2_mx", ("2", "moment", 0)), ("ground_force_2_my", ("2", "moment", 1)),
    ("ground_force_vy", ("0", "force", 1)), ("ground_torque_x", ("0", "moment", 0)),
    ("f1_3", ("1", "force", 2)), ("p2_1", ("2", "point", 0)), ("m1_2", ("1", "moment", 1)),
    ("pelvis_tx", None), ("time", None),
])
def test_label_conventions(label, expected):
    assert classify_label(label) == expected


def test_fixed_point_moments_convert_to_published_cop(shared_data):
    """Treadmill moments about the electrical centre -> CoP + free moment, vs the lab's own _cop file."""
    exp = shared_data / "rcnl_knee_oa/experimental"
    fixed = read_grf(exp / "Trial12_Gait_forces_filtered.mot")
    labels, ref = raw_table(exp / "Trial12_Gait_forces_filtered_cop.mot")
    for ch in ("1", "2"):
        assert fixed.channel(ch).representation == "fixed_point"
        cop, free = to_cop(fixed.channel(ch))
        fy = ref[:, labels.index(f"ground_force_{ch}_vy")]
        loaded = fy > 20
        ref_cop = np.stack([ref[:, labels.index(f"ground_force_{ch}_p{a}")] for a in "xyz"], axis=1)
        ref_my = ref[:, labels.index(f"ground_moment_{ch}_my")]
        np.testing.assert_allclose(cop[loaded], ref_cop[loaded], atol=1e-9)
        np.testing.assert_allclose(free[loaded, 1], ref_my[loaded], atol=1e-9)
        assert np.all(np.isnan(cop[~loaded]))


def test_combined_plates_give_force_weighted_cop():
    """One foot on two plates: total force, CoP = force-weighted mean (moments balance), free moments add."""
    n = 5
    f1 = np.tile([10.0, 300.0, 5.0], (n, 1))
    f2 = np.tile([-20.0, 500.0, 0.0], (n, 1))
    p1, p2 = np.tile([0.2, 0.0, 0.1], (n, 1)), np.tile([0.6, 0.0, 0.3], (n, 1))
    t1, t2 = np.tile([0.0, 2.0, 0.0], (n, 1)), np.tile([0.0, -1.0, 0.0], (n, 1))
    force, cop, free = combine([Channel("1", f1, p1, t1, "cop"), Channel("2", f2, p2, t2, "cop")])
    np.testing.assert_allclose(force, f1 + f2)
    expected_cop = (300 * p1 + 500 * p2) / 800
    np.testing.assert_allclose(cop, expected_cop, atol=1e-12)
    # moment about the CoP of both reactions: the residual is the (vertical) free moment
    r1, r2 = p1 - expected_cop, p2 - expected_cop
    total = np.cross(r1, f1) + np.cross(r2, f2) + t1 + t2
    np.testing.assert_allclose(free, total, atol=1e-9)
    assert np.allclose(free[:, [0, 2]], 0, atol=1e-9)


def test_external_loads_mapping(shared_data):
    """DM og1 XML: FP1 -> right, FP2 and FP3 -> left (README §4); opencap XML puts both on talus_r."""
    specs, datafile = read_external_loads(shared_data / "grand_challenge_dm/motion_analysis/"
                                          "DM_ngait_og1_external_loads.xml")
    assert datafile == "DM_ngait_og1_grf.sto"
    assert mapping_from_external_loads(specs) == {"1": "right", "2": "left", "3": "left"}
    specs, _ = read_external_loads(shared_data / "opencap_subject4/ID/walking1_external_forces.xml")
    assert mapping_from_external_loads(specs) == {"1": "right", "2": "right"}  # the known mistake
    specs, _ = read_external_loads(shared_data / "gait2392_subject01/subject01_walk1_grf.xml")
    assert mapping_from_external_loads(specs) == {"0": "right", "1": "left"}


def test_c3d_export_table_is_read_in_ground_frame(shared_data):
    """OpenSim's C3D export (f1_1 ..., lab Z up, mm) becomes ground frame Y up, m, N·m."""
    g = read_grf(shared_data / "c3d_walking/std_walking2_grfs.sto")
    labels, raw = raw_table(shared_data / "c3d_walking/std_walking2_grfs.sto")
    f = g.channel("1").force
    np.testing.assert_allclose(f[:, 1], raw[:, labels.index("f1_3")])    # up = lab z
    np.testing.assert_allclose(f[:, 2], -raw[:, labels.index("f1_2")])   # right = -lab y
    np.testing.assert_allclose(g.channel("1").point[0], [0.9186, 0.0, -0.611095], atol=1e-6)
    assert g.channel("1").representation == "fixed_point"


def _write_outputs(tmp_path, shared_data):
    g = read_grf(shared_data / "rajagopal_walk/moco_example3DWalking/grf_walk.mot")
    feet = {foot: (g.channel(ch).force, *to_cop(g.channel(ch))) for foot, ch in (("right", "r"), ("left", "l"))}
    table = grf_table(g.time, feet)
    write_storage(tmp_path / "grf_out.mot", table)
    write_external_loads(tmp_path / "loads.xml", "grf_out.mot")
    return table


def test_written_grf_reads_back(shared_data, tmp_path):
    table = _write_outputs(tmp_path, shared_data)
    back = read_grf(tmp_path / "grf_out.mot")
    specs, datafile = read_external_loads(tmp_path / "loads.xml")
    assert datafile == "grf_out.mot" and mapping_from_external_loads(specs) == {"r": "right", "l": "left"}
    again = read_storage(tmp_path / "grf_out.mot")
    np.testing.assert_array_equal(again.data, table.data)
    assert back.channel("r").representation == "cop"


@requires_opensim
def test_opensim_reads_written_grf_and_external_loads(shared_data, tmp_path):
    table = _write_outputs(tmp_path, shared_data)
    got = run_opensim("""
t = opensim.TimeSeriesTable(inputs["mot"])
loads = opensim.ExternalLoads(inputs["xml"], True)
forces = [loads.get(i) for i in range(loads.getSize())]
emit({"labels": list(t.getColumnLabels()), "data": t.getMatrix().to_numpy().tolist(),
      "forces": [[f.get_applied_to_body(), f.get_force_identifier(), f.get_point_identifier(),
                  f.get_torque_identifier()] for f in forces], "datafile": loads.getDataFileName()})
""", {"mot": str(tmp_path / "grf_out.mot"), "xml": str(tmp_path / "loads.xml")})
    assert got["labels"] == table.labels
    np.testing.assert_array_equal(np.array(got["data"]), table.data)
    assert got["datafile"] == "grf_out.mot"
    assert got["forces"] == [["calcn_r", "ground_force_r_v", "ground_force_r_p", "ground_torque_r_"],
                             ["calcn_l", "ground_force_l_v", "ground_force_l_p", "ground_torque_l_"]]
