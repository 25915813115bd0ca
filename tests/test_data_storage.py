"""Storage (.sto/.mot) and TRC reading and writing, checked against numpy, OpenSim and twin files."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from collocate.data import Markers, Table, read_coordinates, read_storage, read_trc, write_storage, write_trc
from tests.data_helpers import raw_table
from tests.opensim_oracle import requires_opensim, run_opensim

IK_FILES = [
    "opencap_subject4/IK/walking1_ik.mot",
    "rcnl_knee_oa/experimental/Trial12_Gait_IK_results.mot",
    "rcnl_knee_oa/experimental/Trial12_Gait_forces_filtered.mot",
    "gait2392_subject01/subject01_walk1_grf.mot",
    "c3d_walking/std_walking2_grfs.sto",
]


@pytest.mark.parametrize("rel", IK_FILES)
def test_reader_matches_numpy(shared_data, rel):
    labels, values = raw_table(shared_data / rel)
    table = read_storage(shared_data / rel)
    assert ["time", *table.labels] == labels
    np.testing.assert_array_equal(table.time, values[:, 0])
    np.testing.assert_array_equal(table.data, values[:, 1:])


def test_degrees_and_radians_twins_agree(shared_data):
    exp = shared_data / "rcnl_knee_oa/experimental"
    deg, _ = read_coordinates(exp / "Trial12_Gait_IK_results.mot")
    rad, _ = read_coordinates(exp / "Trial12_Gait_IK_results_filtered.mot")
    assert deg.labels == rad.labels
    # The radians twin is low-pass filtered: compare the mean over the trial, in rad and m, per coordinate.
    raw_deg = read_storage(exp / "Trial12_Gait_IK_results.mot")
    for k, name in enumerate(deg.labels):
        # translations (m) and OpenSim's coupled *_beta coordinates (written in rad even in degree files) stay
        expected = raw_deg.column(name) * (1.0 if name.endswith(("_tx", "_ty", "_tz", "_beta")) else np.pi / 180)
        np.testing.assert_allclose(deg.data[:, k], expected, rtol=1e-12, atol=1e-15)
        assert abs(np.mean(deg.data[:, k]) - np.mean(rad.data[:, k])) < 0.01, name
    hip = deg.labels.index("hip_flexion_r")
    assert 0.3 < np.ptp(rad.data[:, hip]) < 1.5  # ~40–60 deg of hip flexion range, in radians


def test_full_path_labels_become_coordinate_names(shared_data):
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        table, _ = read_coordinates(shared_data / "rajagopal_walk/moco_example3DWalking/coordinates.sto")
    labels, values = raw_table(shared_data / "rajagopal_walk/moco_example3DWalking/coordinates.sto")
    k = labels.index("/jointset/hip_r/hip_flexion_r/value")
    np.testing.assert_array_equal(table.column("hip_flexion_r"), values[:, k])
    assert "pelvis_tx" in table.labels and not any(name.startswith("/") for name in table.labels)


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
label = st.from_regex(r"[A-Za-z_][A-Za-z0-9_/]{0,20}", fullmatch=True).filter(lambda s: s.lower() != "time")


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 12), labels=st.lists(label, min_size=1, max_size=6, unique=True),
       data=st.data(), degrees=st.booleans())
def test_storage_round_trip(tmp_path_factory, n, labels, data, degrees):
    steps = data.draw(st.lists(st.floats(1e-6, 10.0), min_size=n, max_size=n))
    time = np.cumsum(steps) - 1.0
    values = np.array(data.draw(st.lists(st.lists(finite, min_size=len(labels), max_size=len(labels)),
                                         min_size=n, max_size=n)))
    path = tmp_path_factory.mktemp("rt") / "t.sto"
    write_storage(path, Table(time=time, labels=labels, data=values, in_degrees=degrees))
    back = read_storage(path)
    assert back.labels == labels and back.in_degrees == degrees
    np.testing.assert_array_equal(back.time, time)
    np.testing.assert_array_equal(back.data, values)


@requires_opensim
def test_opensim_reads_what_we_write(tmp_path, shared_data):
    src = read_storage(shared_data / "opencap_subject4/IK/walking1_ik.mot")
    path = tmp_path / "out.sto"
    write_storage(path, src)
    got = run_opensim("""
t = opensim.TimeSeriesTable(inputs["path"])
emit({"labels": list(t.getColumnLabels()), "time": list(t.getIndependentColumn()),
      "data": t.getMatrix().to_numpy().tolist(), "deg": t.getTableMetaDataAsString("inDegrees")})
""", {"path": str(path)})
    assert got["labels"] == src.labels and got["deg"] == "no"
    np.testing.assert_array_equal(got["time"], src.time)
    np.testing.assert_array_equal(np.array(got["data"]), src.data)


@requires_opensim
def test_opensim_reads_shared_file_like_us(shared_data):
    path = shared_data / "rcnl_knee_oa/experimental/Trial12_Gait_IK_results.mot"
    ours = read_storage(path)
    got = run_opensim("""
t = opensim.TimeSeriesTable(inputs["path"])
emit({"labels": list(t.getColumnLabels()), "data": t.getMatrix().to_numpy().tolist()})
""", {"path": str(path)})
    assert got["labels"] == ours.labels
    np.testing.assert_allclose(np.array(got["data"]), ours.data, rtol=1e-14)


def test_trc_units_and_round_trip(shared_data, tmp_path):
    mm = read_trc(shared_data / "gait2392_subject01/subject01_walk1.trc")
    labels_line = (shared_data / "gait2392_subject01/subject01_walk1.trc").read_text().splitlines()[6].split("\t")
    assert mm.units == "mm" and mm.names[0] == "R.ASIS"
    np.testing.assert_allclose(mm.positions[0, 0], np.array(labels_line[2:5], float) / 1000.0)
    m = read_trc(shared_data / "opencap_subject4/MarkerData/walking1.trc")
    assert m.units == "m" and m.positions.shape == (131, 51, 3)
    assert 0.5 < np.nanmedian(m.positions[:, :, 1]) < 1.5  # marker heights in metres
    out = tmp_path / "m.trc"
    write_trc(out, Markers(mm.time, mm.names, mm.positions), units="mm")
    back = read_trc(out)
    assert back.names == mm.names
    np.testing.assert_allclose(back.positions, mm.positions, rtol=1e-12, equal_nan=True)


@requires_opensim
def test_opensim_reads_our_trc(shared_data, tmp_path):
    mk = read_trc(shared_data / "opencap_subject4/MarkerData/walking1.trc")
    out = tmp_path / "m.trc"
    write_trc(out, Markers(mk.time, mk.names, np.nan_to_num(mk.positions)), units="m")
    got = run_opensim("""
t = opensim.TimeSeriesTableVec3(inputs["path"])
m = t.getMatrix()
emit({"labels": list(t.getColumnLabels()), \
"first": [[m.getElt(0, j)[k] for k in range(3)] for j in range(t.getNumColumns())]})
""", {"path": str(out)})
    assert got["labels"] == mk.names
    np.testing.assert_allclose(np.array(got["first"]), np.nan_to_num(mk.positions[0]), rtol=1e-12)
