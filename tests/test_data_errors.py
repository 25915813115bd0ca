"""Bad input: each case gives a DataError (or a DataWarning) naming the file and the line, column or field."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from collocate.data import DataWarning, Table, load_trial, read_coordinates, read_grf, read_storage, write_storage
from collocate.data.trial import parse_mapping
from collocate.errors import DataError

HEADER = "test\nversion=1\nnRows={rows}\nnColumns=3\ninDegrees=no\nendheader\n"


def _write(tmp_path, text, name="bad.sto"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _good_rows(n=4):
    return "time\thip_flexion_r\tpelvis_tz\n" + "".join(f"{0.01 * i}\t{0.1 * i}\t0.0\n" for i in range(n))


def _raises(path, *fragments, reader=read_storage):
    with pytest.raises(DataError) as info:
        reader(path)
    message = str(info.value)
    assert path.name in message and "Traceback" not in message
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_truncated_file(tmp_path):
    text = HEADER.format(rows=4) + _good_rows()
    path = _write(tmp_path, text[: text.rindex("\t")])  # last row cut mid-way
    _raises(path, "line 11", "truncated row")


def test_header_row_count_lies(tmp_path):
    path = _write(tmp_path, HEADER.format(rows=9) + _good_rows())
    _raises(path, "nRows", "9 rows", "4 data rows")


@pytest.mark.parametrize("cell, fragment", [("nan", "finite"), ("", "empty cell"), ("abc", "not a number")])
def test_bad_cells(tmp_path, cell, fragment):
    path = _write(tmp_path, HEADER.format(rows=4) + _good_rows().replace("\t0.2\t", f"\t{cell}\t"))
    _raises(path, "line 10", "'hip_flexion_r'", fragment)


def test_duplicate_column(tmp_path):
    path = _write(tmp_path, HEADER.format(rows=4) + _good_rows().replace("pelvis_tz", "hip_flexion_r", 1))
    _raises(path, "line 7", "duplicate column 'hip_flexion_r'")


def test_non_monotonic_time(tmp_path):
    path = _write(tmp_path, HEADER.format(rows=4) + _good_rows().replace("0.02\t", "0.005\t"))
    _raises(path, "line 10", "column 'time'", "not increasing")


def test_no_endheader(tmp_path):
    _raises(_write(tmp_path, "time\ta\n0\t1\n"), "endheader")


def test_grf_nan_force_rejected(tmp_path):
    text = ("g\nendheader\ntime\tground_force_1_vx\tground_force_1_vy\tground_force_1_vz\tground_force_1_px\t"
            "ground_force_1_py\tground_force_1_pz\n0\t0\tnan\t0\tnan\t0\tnan\n0.01\t0\t1\t0\t0\t0\t0\n")
    _raises(_write(tmp_path, text, "g.mot"), "line 4", "'ground_force_1_vy'", reader=read_grf)


def test_grf_missing_axis(tmp_path):
    text = "g\nendheader\ntime\tground_force_1_vx\tground_force_1_vy\tground_force_1_px\tground_force_1_py\t" \
           "ground_force_1_pz\n0\t0\t1\t0\t0\t0\n"
    _raises(_write(tmp_path, text, "g.mot"), "channel 1", "force axis z missing", reader=read_grf)


def _pair(tmp_path, ik_start=0.0, grf_start=0.0):
    t = np.arange(0, 1.0, 0.01)
    write_storage(tmp_path / "ik.mot", Table(time=t + ik_start, labels=["hip_flexion_r", "pelvis_tz"],
                                             data=np.stack([0.2 * np.sin(t), 0 * t], 1)))
    fy = np.where((t > 0.3) & (t < 0.8), 600.0, 0.0)
    z = np.zeros_like(t)
    data = np.stack([z, fy, z, z, z, z + 0.1, z, z, z] + [z, z, z, z, z, z - 0.1, z, z, z], axis=1)
    labels = [f"ground_force_{c}_{q}{a}" for c in "12" for q in "vpm" for a in "xyz"]
    write_storage(tmp_path / "grf.mot", Table(time=t + grf_start, labels=labels, data=data))
    return tmp_path / "ik.mot", tmp_path / "grf.mot"


def test_ik_and_grf_without_overlap(tmp_path):
    ik, grf = _pair(tmp_path, ik_start=0.0, grf_start=5.0)
    with pytest.raises(DataError, match=r"ik\.mot: time: IK time 0–0\.99 s and GRF time 5–5\.99 s \(grf\.mot\)"):
        load_trial(ik, grf)


@pytest.mark.parametrize("mapping, fragment", [("3=right", "unknown channel '3' (channels: 1, 2)"),
                                               ("1=middle", "unknown foot 'middle'"),
                                               ("1:right", "expected CHANNEL=FOOT")])
def test_bad_mapping(tmp_path, mapping, fragment):
    ik, grf = _pair(tmp_path)
    with pytest.raises(DataError) as info:
        load_trial(ik, grf, mapping)
    assert "grf.mot: mapping:" in str(info.value) and fragment in str(info.value)


def test_mapping_dict_form():
    assert parse_mapping({1: "R", "2": "left"}) == {"1": "right", "2": "left"}


def test_radians_file_with_degree_values_warns(tmp_path):
    t = np.arange(0, 1, 0.01)
    path = tmp_path / "ik_deg.mot"
    write_storage(path, Table(time=t, labels=["hip_flexion_r", "pelvis_tx"], data=np.stack([30 + 20 * t, t], 1),
                              in_degrees=False))
    with pytest.warns(DataWarning, match=r"ik_deg\.mot: header inDegrees: .*hip_flexion_r exceed 2π"):
        read_coordinates(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        write_storage(path, Table(time=t, labels=["hip_flexion_r"], data=np.c_[0.5 * t], in_degrees=False))
        read_coordinates(path)  # plausible radians: no warning


def test_window_request_without_complete_stance(tmp_path):
    ik, grf = _pair(tmp_path)
    trial = load_trial(ik, grf, "1=right,2=left")
    assert trial.window("right") == pytest.approx((0.26, 0.84))
    with pytest.raises(DataError, match=r"grf\.mot: windows: left leg: 0 complete stance window\(s\), window 0"):
        trial.window("left")
    with pytest.raises(DataError, match="right leg: 1 complete stance"):
        trial.window("right", 1)


def test_messages_never_show_absolute_paths(tmp_path):
    path = _write(tmp_path, HEADER.format(rows=9) + _good_rows())
    with pytest.raises(DataError) as info:
        read_storage(path)
    assert str(tmp_path) not in str(info.value)
