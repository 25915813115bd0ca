"""`collocate baseline`: inverse dynamics of experimental trials against the ID files shipped with the data.

Oracles (never produced by collocate): OpenSim's own inverse-dynamics outputs in ``shared/data`` and the RCNL
README's peak knee adduction moments. Each comparison reproduces what OpenSim was given (docs/baseline.md):
the same model without added knee DOFs (gait2392, Rajagopal) or with RCNL's own knee_adduction coordinates,
the same kinematics file, OpenSim's ID-tool filter (``--filter opensim``, 6 Hz as in the setups), the same GRF
channels and feet, and the measured load applied down to 1 N (OpenSim applies every sample).
"""

from __future__ import annotations

import json
import re
import warnings
from dataclasses import dataclass

import numpy as np
import pytest

from collocate.cli import main
from collocate.data import DataWarning, Table, read_storage, write_storage
from collocate.data.trial import read_coordinates
from collocate.osim.importer import import_osim

GRAVITY = 9.80665  # m/s²
RCNL_CYCLE_START_S = 2.235  # the one-cycle files' t = 0 in Trial12_Gait_IK_results_filtered.mot (matched exactly)


@dataclass(frozen=True)
class Case:
    """One shipped ID file and what produced it; RMS limits in N·m (moments) and N (forces)."""

    osim: str
    ik: str
    grf: str
    reference: str
    mapping: str | None
    add_knee_dofs: bool
    joint_rms_nm: float
    pelvis_rms: float
    grf_shift_s: float = 0.0  # added to the GRF file's time (RCNL's cropped cycle onto the full IK file)


CASES = {
    # subject01_Setup_InverseDynamics.xml: subject01_simbody.osim, subject01_walk1_ik.mot, 6 Hz,
    # subject01_walk1_grf.xml (ground_force_* -> calcn_r, 1_ground_force_* -> calcn_l).
    # Limits: the shipped output starts at 0.4 s, i.e. came from an IK file longer than the shipped one (0.5 s),
    # so OpenSim's filter saw other end data. (With the quartic knee coupling instead of the exact SimmSpline it
    # was joints <= 0.98, pelvis <= 1.52.) Measured: joints <= 0.56, pelvis <= 0.83.
    "gait2392": Case("gait2392_subject01/models/subject01_simbody.osim", "gait2392_subject01/subject01_walk1_ik.mot",
                     "gait2392_subject01/subject01_walk1_grf.mot",
                     "gait2392_subject01/reference_outputs/InverseDynamicsOutput.sto", None, False, 1.0, 1.5),
    # Moco example3DWalking: coordinates.sto + grf_walk.mot/grf_walk.xml (r -> calcn_r, l -> calcn_l). The upper
    # body matches to 1e-3 N·m only with a 6 Hz OpenSim filter, so that is what id_walk.sto used. Remaining:
    # OpenSim's GCV smoothing of the GRF. Measured: joints <= 0.34, pelvis <= 0.58.
    "rajagopal": Case("rajagopal_walk/moco_example3DWalking/subject_walk_scaled.osim",
                      "rajagopal_walk/moco_example3DWalking/coordinates.sto",
                      "rajagopal_walk/moco_example3DWalking/grf_walk.mot",
                      "rajagopal_walk/moco_example3DWalking/id_walk.sto", None, False, 1.0, 1.5),
    # RCNL tutorial: OpenSim ID on Post_JMP with Trial12_Gait_IK_results_filtered.mot (6 Hz again) and the
    # GCP-updated GRF over the whole trial, then cropped to the cycle; the cycle's GRF is what is shipped, so it
    # is shifted back onto the full IK file. Measured: everything <= 0.053.
    "rcnl": Case("rcnl_knee_oa/models/Full_Body_Walking_Model-Post_JMP.osim",
                 "rcnl_knee_oa/experimental/Trial12_Gait_IK_results_filtered.mot",
                 "rcnl_knee_oa/TO_inputData_one_cycle/GRFData/Trial12_Gait.sto",
                 "rcnl_knee_oa/TO_inputData_one_cycle/IDData/Trial12_Gait.sto", "2=right,1=left", True, 0.25, 0.25,
                 RCNL_CYCLE_START_S),
}


def _quiet_coordinates(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        return read_coordinates(path)[0]


def _like_opensim_model(case: Case, data, tmp_path) -> str:
    """The .osim as MJCF, every coordinate of the IK file free, the others fixed at their default value (what
    OpenSim's ID tool does with coordinates missing from the file)."""
    ik_names = set(_quiet_coordinates(data / case.ik).labels)
    absent = [c for c in import_osim(data / case.osim, lock=()).coordinates if c not in ik_names]
    path = tmp_path / "model_like_opensim.xml"
    path.write_text(import_osim(data / case.osim, add_knee_dofs=case.add_knee_dofs, lock=absent).mjcf)
    return str(path)


def _grf_file(case: Case, data, tmp_path) -> str:
    if not case.grf_shift_s:
        return str(data / case.grf)
    table = read_storage(data / case.grf)
    shifted = tmp_path / "grf_shifted.sto"
    write_storage(shifted, Table(table.time + case.grf_shift_s, table.labels, table.data, False))
    return str(shifted)


def _run(args, capsys) -> tuple[int, str, str]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        code = main(["baseline", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def rms_by_coordinate(ours: Table, reference: Table, shift_s: float = 0.0) -> dict:
    """RMS difference per shared column over the common sample times (reference time + ``shift_s``)."""
    ref_time = reference.time + shift_s
    index = np.abs(ref_time[None, :] - ours.time[:, None]).argmin(axis=1)
    common = np.abs(ref_time[index] - ours.time) < 0.01 * np.median(np.diff(ours.time))  # gait2392's are 7e-7 s early
    assert common.sum() >= 60, "too few common samples to compare"
    return {label: float(np.sqrt(np.mean((ours.column(label)[common] - reference.column(label)[index[common]]) ** 2)))
            for label in ours.labels if label in reference.labels}


@pytest.mark.parametrize("name", list(CASES))
def test_generalized_forces_match_shipped_opensim_id(name, shared_data, tmp_path, capsys):
    case = CASES[name]
    args = ["--model", _like_opensim_model(case, shared_data, tmp_path), "--ik", shared_data / case.ik,
            "--grf", _grf_file(case, shared_data, tmp_path), "-o", tmp_path / "out", "--filter", "opensim",
            "--cutoff-hz", 6, "--load-threshold-n", 1] + (["--mapping", case.mapping] if case.mapping else [])
    code, out, err = _run(args, capsys)
    assert code == 0, err
    rms = rms_by_coordinate(read_storage(tmp_path / "out" / "id.sto"), read_storage(shared_data / case.reference),
                            case.grf_shift_s)
    print(f"{name}: " + ", ".join(f"{k} {v:.3f}" for k, v in rms.items()))
    assert len(rms) >= 20, sorted(rms)
    pelvis = {k: v for k, v in rms.items() if k.startswith("pelvis_")}
    joints = {k: v for k, v in rms.items() if not k.startswith("pelvis_")}
    assert len(pelvis) == 6
    assert max(pelvis.values()) < case.pelvis_rms, pelvis
    assert max(joints.values()) < case.joint_rms_nm, {k: v for k, v in joints.items() if v >= case.joint_rms_nm}


def test_knee_adduction_moment_matches_rcnl_shipped_id(shared_data, tmp_path, capsys):
    """The KAM curves themselves (knee_adduction_*_moment = internal = −external) against RCNL's ID file."""
    case = CASES["rcnl"]
    args = ["--model", _like_opensim_model(case, shared_data, tmp_path), "--ik", shared_data / case.ik,
            "--grf", _grf_file(case, shared_data, tmp_path), "-o", tmp_path / "out", "--filter", "opensim",
            "--load-threshold-n", 1, "--mapping", case.mapping, "--mass-kg", 72.8]
    assert _run(args, capsys)[0] == 0
    ours, ref = read_storage(tmp_path / "out" / "knee_moments.sto"), read_storage(shared_data / case.reference)
    internal = Table(ours.time, ["knee_adduction_r_moment", "knee_adduction_l_moment"],
                     -np.column_stack([ours.column("kam_r"), ours.column("kam_l")]))
    rms = rms_by_coordinate(internal, ref, case.grf_shift_s)
    assert max(rms.values()) < 0.1, rms


RCNL_README_PEAK_KAM_NM = {"right": 44.6, "left": 42.3}  # shared/data/README.md §2, from the shipped ID file


def test_rcnl_peak_kam_matches_readme(shared_data, tmp_path, capsys):
    """The plain command on the RCNL one-cycle files, the .osim imported on the fly (its own knee_adduction axes).

    README meaning: the peak KAM of each leg is the largest external (varus) moment, i.e. the most negative
    ``knee_adduction_*_moment`` of OpenSim's ID (internal, positive = adducting the tibia), over the cycle. The
    right leg's stance is complete in the cycle (its first peak); the left one is cut by the cycle's ends, so its
    peak is the maximum over the cycle's samples."""
    d = shared_data / "rcnl_knee_oa"
    code, out, err = _run(["--model", d / "models/Full_Body_Walking_Model-Post_JMP.osim",
                           "--ik", d / "TO_inputData_one_cycle/IKData/Trial12_Gait.sto",
                           "--grf", d / "TO_inputData_one_cycle/GRFData/Trial12_Gait.sto",
                           "--mapping", "2=right,1=left",
                           "--mass-kg", 72.8, "--height-m", 1.70, "-o", tmp_path], capsys)
    assert code == 0, err
    stances = json.loads((tmp_path / "summary.json").read_text())["stances"]
    right = [s for s in stances if s["side"] == "right"]
    assert len(right) == 1
    moments = read_storage(tmp_path / "knee_moments.sto")
    ours = {"right": max(right[0]["kam_peaks_nm"]), "left": float(moments.column("kam_l").max())}
    shipped = read_storage(d / "TO_inputData_one_cycle/IDData/Trial12_Gait.sto")
    for side, s in (("right", "r"), ("left", "l")):
        oracle = -float(shipped.column(f"knee_adduction_{s}_moment").min())
        assert oracle == pytest.approx(RCNL_README_PEAK_KAM_NM[side], abs=0.05)  # README's number is this file's
        assert ours[side] == pytest.approx(RCNL_README_PEAK_KAM_NM[side], rel=0.05), (side, ours[side])
    assert right[0]["kam_peaks_nm"][0] > right[0]["kam_peaks_nm"][1]  # the first peak is the larger one here


# ---- the command line ------------------------------------------------------------------------------------------
GAIT2392 = "gait2392_subject01"


def _gait2392_args(data, out):
    g = data / GAIT2392
    return ["--model", g / "models/subject01_simbody.osim", "--ik", g / "subject01_walk1_ik.mot",
            "--grf", g / "subject01_walk1_grf.mot", "--mapping", "0=right,1=left",
            "--mass-kg", 72.6, "--height-m", 1.8034, "-o", out]


@pytest.fixture(scope="module")
def gait2392_run(shared_data, tmp_path_factory):
    """The command on gait2392 subject01 (the .osim imported with added knee DOFs): (stdout, output folder)."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("baseline_gait2392")
    g = shared_data / GAIT2392
    args = ["baseline", "--model", g / "models/subject01_simbody.osim", "--ik", g / "subject01_walk1_ik.mot",
            "--grf", g / "subject01_walk1_grf.mot", "--external-loads", g / "subject01_walk1_grf.xml",
            "--mass-kg", 72.6, "--height-m", 1.8034, "--belt-velocity", "0,0,0", "-o", out]
    buffer = io.StringIO()
    with warnings.catch_warnings(), contextlib.redirect_stdout(buffer):
        warnings.simplefilter("ignore", DataWarning)
        assert main([str(a) for a in args]) == 0
    return buffer.getvalue(), out


def test_cli_outputs_and_summary_keys(gait2392_run):
    stdout, out = gait2392_run
    assert sorted(p.name for p in out.iterdir()) == ["id.sto", "knee_moments.sto", "model.xml", "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary) == ["stances"]
    assert summary["stances"], "gait2392 walk1 has complete stances of both feet"
    assert {s["side"] for s in summary["stances"]} == {"right", "left"}
    for stance in summary["stances"]:
        assert list(stance) == ["side", "start", "end", "kam_peaks_nm", "kfm_peaks_nm"]
        assert stance["start"] < stance["end"]
        assert len(stance["kam_peaks_nm"]) == len(stance["kfm_peaks_nm"]) == 2
    starts = [s["start"] for s in summary["stances"]]
    assert starts == sorted(starts)


def test_cli_human_output_lists_stances_and_peaks(gait2392_run):
    stdout, out = gait2392_run
    summary = json.loads((out / "summary.json").read_text())
    lines = [ln for ln in stdout.splitlines() if " stance " in ln]
    assert len(lines) == len(summary["stances"])
    for line, stance in zip(lines, summary["stances"]):
        assert line.startswith(f"{stance['side']} stance {stance['start']:.3f}–{stance['end']:.3f} s")
        shown = [float(v) for v in re.findall(r"peaks (-?[\d.]+), (-?[\d.]+) N·m", line)[0] +
                 re.findall(r"peaks (-?[\d.]+), (-?[\d.]+) N·m", line)[1]]
        assert shown == pytest.approx(stance["kam_peaks_nm"] + stance["kfm_peaks_nm"], abs=0.051)
    assert "belt velocity 0,0,0 m/s: not used" in stdout
    assert str(out) not in stdout and "/work/" not in stdout  # no machine-absolute paths


def test_cli_knee_moment_columns_and_units(gait2392_run):
    _, out = gait2392_run
    table = read_storage(out / "knee_moments.sto")
    base = ["kam_r", "kam_l", "kfm_r", "kfm_l"]
    assert table.labels == base + [f"{b}_pct_bwht" for b in base] + [f"{b}_nm_per_kg" for b in base]
    for b in base:
        np.testing.assert_allclose(table.column(f"{b}_pct_bwht"), 100 * table.column(b) / (72.6 * GRAVITY * 1.8034))
        np.testing.assert_allclose(table.column(f"{b}_nm_per_kg"), table.column(b) / 72.6)
    summary = json.loads((out / "summary.json").read_text())
    for stance in summary["stances"]:  # the peaks are maxima of the written curves over each stance half
        s = stance["side"][0]
        inside = (table.time >= stance["start"] - 1e-9) & (table.time <= stance["end"] + 1e-9)
        assert max(stance["kam_peaks_nm"]) == pytest.approx(table.column(f"kam_{s}")[inside].max())


def test_cli_id_columns_are_opensim_names_and_model_is_written(gait2392_run):
    from collocate import load_model

    _, out = gait2392_run
    model = load_model(out / "model.xml")
    assert "knee_adduction_r" in model.coordinate_names  # the .osim was imported with --add-knee-dofs
    labels = read_storage(out / "id.sto").labels
    assert "pelvis_tx_force" in labels and "knee_adduction_l_moment" in labels
    assert len(labels) == model.n


def test_cli_missing_file_exits_2(shared_data, tmp_path, capsys):
    args = _gait2392_args(shared_data, tmp_path)
    args[args.index("--ik") + 1] = tmp_path / "no_such_ik.mot"
    code, out, err = _run(args, capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "no_such_ik.mot" in err and str(tmp_path) not in err


def test_cli_missing_model_exits_2(shared_data, tmp_path, capsys):
    args = _gait2392_args(shared_data, tmp_path)
    args[args.index("--model") + 1] = tmp_path / "missing.osim"
    code, _, err = _run(args, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "missing.osim" in err


def test_cli_unknown_mapping_channel_exits_2(shared_data, tmp_path, capsys):
    args = _gait2392_args(shared_data, tmp_path)
    args[args.index("--mapping") + 1] = "7=right,1=left"
    code, _, err = _run(args, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "unknown channel '7'" in err


def test_cli_bad_belt_velocity_exits_2(shared_data, tmp_path, capsys):
    code, _, err = _run(_gait2392_args(shared_data, tmp_path) + ["--belt-velocity", "1,2"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "belt velocity" in err
