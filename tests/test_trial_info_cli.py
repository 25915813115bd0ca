"""`collocate trial-info`: the JSON report against the README and an independent event detection."""

from __future__ import annotations

import json

import numpy as np
import pytest

from collocate.cli import main
from tests.data_helpers import raw_table, threshold_events

RCNL = "rcnl_knee_oa/experimental/"


def _run(capsys, *args):
    code = main(["trial-info", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_report_rcnl(shared_data, capsys):
    grf = shared_data / (RCNL + "Trial12_Gait_forces_filtered.mot")
    code, out, _ = _run(capsys, "--ik", shared_data / (RCNL + "Trial12_Gait_IK_results.mot"), "--grf", grf,
                        "--mapping", "2=right,1=left", "--mass-kg", "72.8", "--json")
    assert code == 0
    info = json.loads(out)
    labels, raw = raw_table(grf)
    for foot, ch in (("right", "2"), ("left", "1")):
        fy = raw[:, labels.index(f"ground_force_{ch}_vy")]
        hs, to = threshold_events(raw[:, 0], fy)
        np.testing.assert_allclose(info["events"][foot]["heel_strike"], hs, atol=0.0051)
        np.testing.assert_allclose(info["events"][foot]["toe_off"], to, atol=0.0051)
        assert info["peak_vertical_grf_bw"][foot] == pytest.approx(fy.max() / (72.8 * 9.80665), rel=1e-9)
    assert len(info["windows"]["right"]) == 4 and len(info["windows"]["left"]) == 3
    assert info["windows"]["left"][0] == pytest.approx([0.68 - 0.05, 1.345 + 0.04])
    assert "/work" not in out


def test_text_report_without_mass(shared_data, capsys):
    code, out, _ = _run(capsys, "--ik", shared_data / "opencap_subject4/IK/walking1_ik.mot",
                        "--grf", shared_data / "opencap_subject4/ID/walking1_grf.mot")
    assert code == 0
    assert "100.00 Hz" in out and "peak vertical GRF 681.9 N" in out and "peaks in N only" in out
    assert "left: windows (s) 0.490–1.250" in out


def test_mass_from_model(shared_data, capsys):
    code, out, _ = _run(capsys, "--ik", shared_data / "opencap_subject4/IK/walking1_ik.mot",
                        "--grf", shared_data / "opencap_subject4/ID/walking1_grf.mot", "--json",
                        "--model", shared_data / "opencap_subject4/Models/optimized_scale_and_markers.osim")
    info = json.loads(out)
    assert info["mass_kg"] == pytest.approx(62.6, abs=0.01)
    assert info["peak_vertical_grf_bw"]["right"] == pytest.approx(736.3 / (62.6 * 9.80665), rel=1e-3)


def test_bad_mapping_is_a_clean_error(shared_data, capsys):
    code, out, err = _run(capsys, "--ik", shared_data / "opencap_subject4/IK/walking1_ik.mot",
                          "--grf", shared_data / "opencap_subject4/ID/walking1_grf.mot", "--mapping", "5=left")
    assert code == 2 and "walking1_grf.mot: mapping:" in err and "unknown channel '5'" in err
    assert "Traceback" not in err
