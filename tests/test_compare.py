"""`collocate compare`: the problem files must share one participant, trial and model; the reference reader
reproduces the shared data README's knee-moment peaks; a coarse end-to-end compare of the two formulations on RCNL
writes compare.json / compare.html that agree with each solve's own summary.json."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest

from collocate.reports.compare_page import read_reference, reference_stance
from collocate.cli import main
from collocate.compare import load_compared
from collocate.data import load_trial
from collocate.errors import ProblemError
from collocate.problem.file import load_problem, load_problem_model

ROOT = Path(__file__).resolve().parents[1]
COLLOCATION = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
INVERSE = ROOT / "problems" / "fregly2007_set1.yaml"
DESIGNED = "rcnl_knee_oa/simulation_results/DO_designed_medial_thrust_gait"
ONE_CYCLE = "rcnl_knee_oa/TO_inputData_one_cycle"
#: the trial's time (s) at the lab's one-cycle files' zero (data README: 0–1.045 s = the trial's 2.235–3.280 s)
ONE_CYCLE_START_S = 2.235


def _copy_with(tmp_path: Path, source: Path, shared: Path, old: str, new: str) -> Path:
    """``source`` written into ``tmp_path`` with its shared-data paths made absolute and ``old`` → ``new``."""
    text = source.read_text().replace("../../shared/data", str(shared))
    assert old in text
    path = tmp_path / source.name
    path.write_text(text.replace(old, new))
    return path


# ---- problem files that do not match ---------------------------------------------------------------------------
def test_problem_files_on_different_trials_are_refused_before_any_solve(tmp_path, shared_data, capsys):
    other = _copy_with(tmp_path, INVERSE, shared_data, "Trial12_Gait_IK_results_filtered.mot",
                       "Trial12_Gait_IK_results.mot")  # the unfiltered IK of the same trial: another file
    out = tmp_path / "out"
    code = main(["compare", str(COLLOCATION), str(other), "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert "field 'trial.ik'" in err and "fregly2007_set1.yaml" in err and "gupta2022_kam_reduction.yaml" in err
    assert "Trial12_Gait_IK_results.mot" in err and "Traceback" not in err
    assert not out.exists()  # refused before any build or solve


def test_two_problem_files_of_one_formulation_are_refused(tmp_path, shared_data):
    twin = _copy_with(tmp_path, COLLOCATION, shared_data, "name: gupta2022_kam_reduction", "name: twin")
    with pytest.raises(ProblemError, match=r"field 'formulation'.*one problem file per formulation"):
        load_compared([COLLOCATION, twin])


def test_the_shipped_pair_matches_and_another_mass_does_not(tmp_path, shared_data):
    problems = load_compared([COLLOCATION, INVERSE], ["window.stance=2"])
    assert set(problems) == {"collocation", "inverse"}
    heavier = _copy_with(tmp_path, INVERSE, shared_data, "mass_kg: 72.8", "mass_kg: 80")
    with pytest.raises(ProblemError, match=r"field 'participant\.mass_kg'.*80\.0 here but 72\.8 in "
                                           r"\S*gupta2022_kam_reduction\.yaml \(line \d+"):
        load_compared([COLLOCATION, heavier])


# ---- the reference reader against the data README ------------------------------------------------------------
def _readme_peaks(shared: Path) -> dict:
    """The README's right/left peak KAM (N·m) of the measured one-cycle data and of the designed medial-thrust gait."""
    text = (shared / "README.md").read_text()
    measured = re.search(r"Experimental peak KAM ≈ ([\d.]+) N·m \(R\) / ([\d.]+) N·m \(L\)", text)
    designed = re.search(r"DO_designed_medial_thrust_gait`\*\* \(designed gait modification; peak KAM → ([\d.]+) / "
                         r"([\d.]+) N·m", text)
    assert measured and designed, "the data README's KAM peaks moved"
    return {"measured": tuple(map(float, measured.groups())), "designed": tuple(map(float, designed.groups()))}


@pytest.fixture(scope="module")
def rcnl_model(shared_data):
    return load_problem_model(load_problem(INVERSE))


@pytest.mark.parametrize("folder, key", [(ONE_CYCLE, "measured"), (DESIGNED, "designed")])
@pytest.mark.parametrize("side", ["right", "left"])
def test_reference_reader_reproduces_the_readme_kam_peaks(shared_data, rcnl_model, folder, key, side):
    """KAM = −(internal knee_adduction_<s>_moment) of the lab's ID file, peak over its own stance: the README's
    44.6 / 42.3 N·m (measured one cycle, right / left) and 27.8 / 31.2 N·m (designed medial-thrust gait)."""
    expected = _readme_peaks(shared_data)[key][0 if side == "right" else 1]
    mapping = load_problem(INVERSE).mapping
    reference = read_reference(shared_data / folder, rcnl_model, side, mapping, 20.0, ONE_CYCLE_START_S)
    assert max(reference.peaks()["kam"]) == pytest.approx(expected, abs=0.05)
    assert reference.offset_s == ONE_CYCLE_START_S
    assert reference.complete_stance == (side == "right")  # a right cycle: the left stance runs past its end


def test_reference_time_and_stance_line_up_with_the_trial(shared_data, rcnl_model):
    """The one-cycle files shifted by 2.235 s have the trial's right stance 2 (heel strike 2.24 s, toe-off 2.905 s),
    and their KFM is a flexing external moment (first peak positive, near the collocate ID's 45 N·m)."""
    p = load_problem(INVERSE)
    reference = read_reference(shared_data / ONE_CYCLE, rcnl_model, "right", p.mapping, 20.0, None,
                               default_offset_s=ONE_CYCLE_START_S)
    trial = load_trial(p.ik, p.grf, p.mapping, threshold_n=20.0)
    assert reference.stance == pytest.approx(trial.events("right", 20.0).stances()[2], abs=1e-9)
    assert 40.0 < reference.peaks()["kfm"][0] < 55.0


def test_reference_stance_is_the_longest_loaded_run():
    time = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
    assert reference_stance(time, [30, 500, 400, 10, 0, 0], 20.0) == ((0.0, 0.3), True)  # a cycle from its HS
    assert reference_stance(time, [0, 500, 400, 10, 0, 0], 20.0) == ((0.1, 0.3), True)
    assert reference_stance(time, [30, 0, 0, 400, 500, 600], 20.0) == ((0.3, 0.5), False)  # cut by the file's end


# ---- end to end, coarse -----------------------------------------------------------------------------------------
COARSE = ["--set", "window.stance=2", "--set", "inverse.max_iterations=20", "--set", "inverse.frames=51",
          "--set", "mesh.interval_s=0.02", "--set", "contact_calibration.enabled=false"]


@pytest.fixture(scope="module")
def coarse_compare(tmp_path_factory, shared_data):
    out = tmp_path_factory.mktemp("compare") / "rcnl"
    code = main(["compare", str(COLLOCATION), str(INVERSE), *COARSE, "--reference", str(shared_data / DESIGNED),
                 "-o", str(out)])
    return code, out


@pytest.mark.solve
@pytest.mark.slow
def test_compare_writes_every_formulation_reference_and_realized_block(coarse_compare):
    code, out = coarse_compare
    data = json.loads((out / "compare.json").read_text())
    assert set(data["formulations"]) == {"collocation", "inverse"}
    statuses = [e["status"] for e in data["formulations"].values()] + [data["inverse_realized"]["status"]]
    assert code == (0 if all(s == "success" for s in statuses) else 1)
    keys = {"status", "solve_seconds", "kam_peaks_nm", "kfm_peaks_nm", "baseline", "joint_angle_change_rms_deg",
            "critical_coordinates", "step_width_m", "foot_progression_angle_deg", "frontal_lever_arm",
            "cop_shift_mm"}
    for name, entry in data["formulations"].items():
        assert keys <= set(entry), name
        own = json.loads((out / name / "summary.json").read_text())
        assert entry["kam_peaks_nm"]["pre"] == own["kam_peaks_nm"]["pre"]
        assert entry["kfm_peaks_nm"]["pre"] == own["kfm_peaks_nm"]["pre"]
        assert entry["stance_s"] == own["stance_s"]
    assert "consistency" in data["formulations"]["collocation"]
    assert "residual_loads" in data["formulations"]["inverse"]
    assert data["formulations"]["inverse"]["baseline"]["kam_peaks_nm"] == json.loads(
        (out / "inverse" / "summary.json").read_text())["nominal"]["kam_peaks_nm"]
    assert data["reference"]["peak_kam_nm"] == pytest.approx(27.8, abs=0.05)
    realized = data["inverse_realized"]
    for key in ("predicted_kam_reduction_pct", "realized_kam_reduction_pct", "surviving_fraction", "tracking"):
        assert key in realized
    # the handoff: collocate's own inverse dynamics of the inverse design (its IK and GRF as a trial) gives the
    # inverse formulation's design KAM peaks back
    assert realized["kam_peaks_nm"]["design_inverse_dynamics"] == pytest.approx(
        realized["kam_peaks_nm"]["inverse_design"], rel=0.03)
    assert realized["mesh_interval_s"] >= 1.045 / 50 - 1e-9  # not finer than the inverse frames


@pytest.mark.solve
@pytest.mark.slow
def test_compare_html_is_self_contained_without_machine_paths(coarse_compare, shared_data):
    _, out = coarse_compare
    page = (out / "compare.html").read_text()
    assert page.count("data:image/png;base64,") == 3
    for text in (page, (out / "compare.json").read_text()):
        for path in (str(out.parent), str(shared_data.resolve()), str(ROOT), os.getcwd()):
            assert path not in text


@pytest.mark.solve
@pytest.mark.slow
def test_a_second_compare_into_the_same_folder_is_refused(coarse_compare, capsys):
    _, out = coarse_compare
    before = (out / "compare.json").stat().st_mtime_ns
    code = main(["compare", str(COLLOCATION), str(INVERSE), *COARSE, "-o", str(out)])
    assert code == 2 and "--overwrite" in capsys.readouterr().err
    assert (out / "compare.json").stat().st_mtime_ns == before


@pytest.mark.solve
@pytest.mark.slow
def test_the_recommended_problem_compares_and_labels_each_column_by_its_problem(tmp_path, shared_data):
    """Issue 43 item 11: with problems/kam_reduction.yaml (which starts its design from the simulated baseline)
    the realized-design check ran its tracking solves with that start and failed ("simulated_baseline needs the
    simulated baseline solved"); and the page called the recommended problem "collocation (paper 004)"."""
    out = tmp_path / "recommended"
    code = main(["compare", str(ROOT / "problems" / "kam_reduction.yaml"), str(INVERSE), *COARSE, "-o", str(out)])
    data = json.loads((out / "compare.json").read_text())
    assert data["inverse_realized"]["status"] == "success", data["inverse_realized"]["status"]
    statuses = [e["status"] for e in data["formulations"].values()]  # the coarse inverse may stop at its limit
    assert code == (0 if all(s == "success" for s in statuses) else 1)
    assert data["formulations"]["collocation"]["problem"] == "kam_reduction"
    assert data["formulations"]["inverse"]["problem"] == "fregly2007_set1"
    page = (out / "compare.html").read_text()
    assert "collocation: kam_reduction" in page and "paper 004" not in page
