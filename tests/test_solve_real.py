"""The KAM-reduction problem solved on real data with imported OpenSim models (issue 5's must-show list).

Each solve runs once per session (fixtures); the numbers asserted are the issue's acceptance criteria, checked
against the trial's own data and MuJoCo's independent mj_inverse check, not against collocate's outputs alone.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from collocate.gait import mechanics
from collocate.api import solve
from collocate.formulations.collocation import build
from collocate.data import read_storage
from collocate.model import load_model
from collocate.problem.file import load_problem
from collocate.gait.reference import trial_kinematics

from .conftest import ROOT
from .newton_oracle import lacking_force
from .opensim_oracle import requires_opensim, run_opensim

GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
RECOMMENDED = ROOT / "problems" / "kam_reduction.yaml"
NO_KNEE_PENALTIES = ["goals.effort.factors={}"]
OPENCAP = ["model.path=../shared/data/opencap_subject4/Models/optimized_scale_and_markers.osim",
           "trial.ik=../shared/data/opencap_subject4/IK/walking1_ik.mot",
           "trial.grf=../shared/data/opencap_subject4/ID/walking1_grf.mot", "trial.mapping=1=right,2=left",
           "trial.belt_velocity_m_s=null", "participant.mass_kg=62.6", "participant.height_m=1.68",
           # the right stance starts before the recording: window from the first sample to toe-off + 40 ms
           "window={start_s: 0.0, end_s: 0.72}"]


def _solve(tmp_path_factory, name, overrides, problem_file=None):
    out = tmp_path_factory.mktemp(name)
    problem = load_problem(problem_file or GUPTA, overrides)
    solution = solve(problem, out, verbose=False)
    return solution, json.loads((out / "summary.json").read_text()), out


@pytest.fixture(scope="session")
def rcnl_kam(tmp_path_factory, shared_data):
    return _solve(tmp_path_factory, "rcnl_kam", [])


@pytest.fixture(scope="session")
def rcnl_kam_hs(tmp_path_factory, shared_data):
    return _solve(tmp_path_factory, "rcnl_kam_hs", ["transcription=hermite-simpson"])


@pytest.fixture(scope="session")
def rcnl_tracking(tmp_path_factory, shared_data):
    return _solve(tmp_path_factory, "rcnl_tracking", NO_KNEE_PENALTIES)


@pytest.fixture(scope="session")
def rcnl_tracking_generic_contact(tmp_path_factory, shared_data):
    """Paper 004's own contact model: Falisse 2019 spheres scaled to the foot, not fitted to the participant."""
    return _solve(tmp_path_factory, "rcnl_tracking_generic", NO_KNEE_PENALTIES + ["contact_calibration.enabled=false"])


@pytest.fixture(scope="session")
def opencap_tracking(tmp_path_factory, shared_data):
    return _solve(tmp_path_factory, "opencap_tracking", OPENCAP + NO_KNEE_PENALTIES)


@pytest.fixture(scope="session")
def opencap_kam(tmp_path_factory, shared_data):
    return _solve(tmp_path_factory, "opencap_kam", OPENCAP)


def _rms_deg(solution):
    q_ref = solution.setup.ocp.reference(solution.times)[0]
    hinge = [i for i, c in enumerate(solution.model.coordinates) if c.kind == "hinge"]
    return float(np.degrees(np.sqrt(np.mean((solution.q - q_ref)[:, hinge] ** 2))))


def _written_and_measured_grf(solution, out):
    """Per foot: (force (N, 3) N, CoP (N, 3) m) as written in grf.mot, and the trial's measured FootReaction on
    grf.mot's times — read independently of summary.json."""
    grf = read_storage(out / "grf.mot")
    feet = {}
    for side, s in (("right", "r"), ("left", "l")):
        written = [np.column_stack([grf.column(f"ground_force_{s}_{k}{a}") for a in "xyz"]) for k in "vp"]
        feet[side] = (*written, solution.setup.trial.ground_reaction(side, grf.time))
    return feet


def _vertical_grf_rms_pct_bw(solution, out):
    """RMS difference (% BW) of each foot's vertical GRF in grf.mot vs the measured trial, read independently."""
    bw = solution.setup.problem.mass_kg * 9.80665
    return {side: 100 * np.sqrt(np.mean((force[:, 1] - measured.force[:, 1]) ** 2)) / bw
            for side, (force, _, measured) in _written_and_measured_grf(solution, out).items()}


@pytest.mark.solve
@pytest.mark.slow
def test_kam_problem_lowers_both_kam_peaks_and_the_first_kfm_peak(rcnl_kam):
    solution, summary, _ = rcnl_kam
    assert summary["status"] == "success"
    kam, kfm = summary["kam_peaks_nm"], summary["kfm_peaks_nm"]
    assert all(post < pre for pre, post in zip(kam["pre"], kam["post"]))
    assert kfm["post"][0] <= 1.05 * kfm["pre"][0]


@pytest.mark.solve
@pytest.mark.slow
def test_kam_problem_does_not_raise_the_second_kfm_peak(rcnl_kam):
    kfm = rcnl_kam[1]["kfm_peaks_nm"]
    assert kfm["post"][1] <= 1.05 * kfm["pre"][1]


@pytest.mark.solve
@pytest.mark.slow
def test_opencap_kam_problem_lowers_both_kam_peaks_and_the_first_kfm_peak(opencap_kam):
    solution, summary, _ = opencap_kam
    assert summary["status"] == "success"
    kam, kfm = summary["kam_peaks_nm"], summary["kfm_peaks_nm"]
    assert all(post < pre for pre, post in zip(kam["pre"], kam["post"]))
    assert kfm["post"][0] <= 1.05 * kfm["pre"][0]


@pytest.mark.solve
@pytest.mark.slow
def test_kfm_bound_holds_both_kfm_peaks_on_opencap(tmp_path_factory, shared_data):
    """`bounds.knee_flexion_moment_max_pct: 105` (not paper 004) on the trial where paper 004's penalties raise
    the second KFM peak: the solve still succeeds and lowers both KAM peaks, and the knee flexion moment that
    MuJoCo's inverse dynamics gives for the solution's motion with its own contact forces (not the bounded
    excitation) stays within 5 % of both trial peaks."""
    solution, summary, _ = _solve(tmp_path_factory, "opencap_kam_kfm_bound",
                                  OPENCAP + ["bounds.knee_flexion_moment_max_pct=105"])
    assert summary["status"] == "success"
    kam, kfm = summary["kam_peaks_nm"], summary["kfm_peaks_nm"]
    assert all(post < pre for pre, post in zip(kam["pre"], kam["post"]))
    hs, to = solution.setup.knee_moments_pre["stance"]
    motion = solution.motion()
    recomputed = mechanics.external_knee_moments(solution.model, motion, "right")["kfm"]
    peaks = mechanics.peaks(solution.times, recomputed, hs, to)
    assert all(post <= 1.05 * pre + 0.05 for pre, post in zip(kfm["pre"], peaks)), (kfm["pre"], peaks)
    assert peaks[1] > 0.9 * kfm["pre"][1]  # the bound is what holds it: without it the peak is 23.6 N·m


@pytest.mark.solve
@pytest.mark.slow
def test_recommended_problem_on_opencap(tmp_path_factory, shared_data):
    """problems/kam_reduction.yaml on OpenCap walking1's right stance, where paper 004's file raises the second KFM
    peak (18.1 → 23.6 N·m, docs/validation.md): both KAM peaks lower than the simulated baseline's and the
    measured trial's, and the design's KFM, as MuJoCo's inverse dynamics gives it for the solution's motion with
    its own contact forces, within 5 % of the simulated baseline's peaks (the KFM ceiling's reference, solved
    first) in each half of the stance."""
    solution, summary, _ = _solve(tmp_path_factory, "opencap_recommended", OPENCAP, RECOMMENDED)
    assert summary["status"] == "success" and summary["simulated_baseline"]["status"] == "success"
    base = summary["simulated_baseline"]["kfm_peaks_nm"]
    ceiling = summary["kfm_ceiling"]
    assert ceiling["reference"] == "simulated_baseline"
    assert ceiling["reference_peaks_nm"] == pytest.approx(base, rel=1e-9)
    assert ceiling["reference_peaks_nm"] != pytest.approx(summary["kfm_peaks_nm"]["pre"], rel=0.02)
    for pre in (summary["simulated_baseline"]["kam_peaks_nm"], summary["kam_peaks_nm"]["pre"]):
        assert all(post < p for p, post in zip(pre, summary["kam_peaks_nm"]["post"]))
    hs, to = solution.setup.knee_moments_pre["stance"]
    recomputed = mechanics.external_knee_moments(solution.model, solution.motion(), "right")["kfm"]
    peaks = mechanics.peaks(solution.times, recomputed, hs, to)
    assert all(post <= 1.05 * pre + 0.05 for pre, post in zip(base, peaks)), (base, peaks)
    assert summary["paper_outcome"]["kfm_peaks_within_5_pct"] == [True, True]


@pytest.mark.solve
@pytest.mark.slow
def test_tracking_without_knee_penalties_follows_the_data(rcnl_tracking, rcnl_tracking_generic_contact):
    """Paper 004's formulation (no GRF term) with the participant-fitted spheres: joint angles within 2° RMS of IK,
    the stance foot's vertical GRF within 11 % BW RMS over the window, and both feet at least 3 % BW closer to
    the force plates than with the generic scaled spheres (measured: 9.4 / 13.4 against 14.6 / 27.0 % BW)."""
    solution, summary, out = rcnl_tracking
    assert summary["status"] == "success"
    assert _rms_deg(solution) < 2.0
    rms = _vertical_grf_rms_pct_bw(solution, out)
    assert rms[solution.setup.problem.affected_side] < 11.0
    generic_solution, generic_summary, generic_out = rcnl_tracking_generic_contact
    assert generic_summary["status"] == "success" and generic_summary["contact_calibration"] is None
    generic = _vertical_grf_rms_pct_bw(generic_solution, generic_out)
    assert all(rms[foot] < generic[foot] - 3.0 for foot in rms)


@pytest.mark.solve
@pytest.mark.slow
def test_opencap_tracking_without_knee_penalties_follows_the_data(opencap_tracking):
    """OpenCap walking1 (overground), right stance, fitted spheres: angles within 2° RMS of IK and the stance
    foot's vertical GRF within 10 % BW RMS (measured: 0.64°, 8.5 % BW)."""
    solution, summary, out = opencap_tracking
    assert summary["status"] == "success"
    assert _rms_deg(solution) < 2.0
    assert _vertical_grf_rms_pct_bw(solution, out)["right"] < 10.0


@pytest.mark.solve
@pytest.mark.slow
def test_tracking_stance_foot_vertical_grf_within_ten_percent_bw(rcnl_tracking):
    solution, _, out = rcnl_tracking
    assert _vertical_grf_rms_pct_bw(solution, out)[solution.setup.problem.affected_side] < 10.0


@pytest.mark.solve
@pytest.mark.slow
def test_tracking_quality_reports_the_written_ground_reactions(rcnl_tracking):
    """summary.json["tracking_quality"]: vertical and horizontal GRF (% BW) and CoP (mm) RMS differences per foot
    equal those recomputed from grf.mot against the trial's force plates (read again from the trial files)."""
    solution, summary, out = rcnl_tracking
    quality = summary["tracking_quality"]
    bw = solution.setup.problem.mass_kg * 9.80665
    for side, (force, cop, measured) in _written_and_measured_grf(solution, out).items():
        horizontal = 100 * np.sqrt(np.mean(np.sum((force - measured.force)[:, [0, 2]] ** 2, axis=1))) / bw
        loaded = (force[:, 1] > 100.0) & (measured.force[:, 1] > 100.0)
        cop_mm = 1000 * np.sqrt(np.mean(np.sum((cop - measured.cop)[loaded][:, [0, 2]] ** 2, axis=1)))
        assert quality["vertical_grf_rms_pct_bw"][side] == pytest.approx(_vertical_grf_rms_pct_bw(solution, out)[side],
                                                                         rel=1e-3)
        assert quality["horizontal_grf_rms_pct_bw"][side] == pytest.approx(horizontal, rel=1e-3)
        assert quality["cop_rms_mm"][side] == pytest.approx(cop_mm, rel=1e-3)


@pytest.mark.solve
@pytest.mark.slow
def test_contact_calibration_is_reported_and_fits_the_trial(rcnl_tracking):
    """summary.json["contact_calibration"]: the fit under the trial's IK improves the vertical GRF by an order of
    magnitude (the scaled spheres sit 2–3 cm inside the floor in mid-stance), and model.xml carries the moved
    spheres: its contact forces under IK reproduce the reported fit."""
    solution, summary, out = rcnl_tracking
    calibration = summary["contact_calibration"]
    before, after = calibration["vertical_grf_rms_pct_bw"]["before"], calibration["vertical_grf_rms_pct_bw"]["after"]
    assert all(after[foot] < 20.0 and after[foot] < before[foot] / 5 for foot in before)
    assert max(abs(v) for d in calibration["offsets_mm"].values() for v in d) <= 40.0 + 1e-6
    written = load_model(out / "model.xml")
    setup = solution.setup
    times = np.linspace(setup.start, setup.end, calibration["frames"])
    q, qd, _ = trial_kinematics(setup.trial, written, times, setup.problem.filter)
    forces, _ = written.sphere_loads(q, qd, setup.ocp.floor_velocity)
    feet = np.array(written.sphere_feet)
    bw = setup.problem.mass_kg * 9.80665
    for foot in written.feet:
        measured = setup.trial.ground_reaction(foot, times).force[:, 1]
        rms = 100 * np.sqrt(np.mean((forces[:, feet == foot, 1].sum(axis=1) - measured) ** 2)) / bw
        assert rms == pytest.approx(after[foot], rel=1e-6)
    # the reported CoP misfit: the written spheres' CoP under IK (Σ F_y·p / Σ F_y) against the plates', weighted
    # by the model's load over the measured one, RMS over the frames the plates load above 100 N
    forces, points = written.sphere_loads(q, qd, setup.ocp.floor_velocity)
    for foot in written.feet:
        plate = setup.trial.ground_reaction(foot, times)
        loaded = plate.force[:, 1] > 100.0
        fy = forces[loaded][:, feet == foot, 1]
        moment = (fy[:, :, None] * (points[loaded][:, feet == foot] - plate.cop[loaded][:, None, :])).sum(axis=1)
        residual = moment[:, [0, 2]] / plate.force[loaded, 1][:, None]
        rms_mm = 1000 * np.sqrt(np.mean(np.sum(residual ** 2, axis=1)))
        assert rms_mm == pytest.approx(calibration["cop_rms_mm"]["after"][foot], rel=1e-6)


def _within(trial: float, simulated: float) -> bool:
    """issue 18's criterion: a simulated knee-moment peak within 15 % (or 3 N·m) of the trial's."""
    return abs(simulated - trial) <= max(0.15 * abs(trial), 3.0)


@pytest.mark.solve
@pytest.mark.slow
def test_cop_in_the_contact_fit_brings_the_tracking_kam_to_the_trials(tmp_path_factory, rcnl_tracking):
    """issue 18: with the plates' CoP in the contact fit (``cop_weight`` 0.01, as problems/kam_reduction.yaml),
    tracking only, both KAM peaks and the first KFM peak are within 15 % / 3 N·m of the trial's own (its inverse
    dynamics with the measured GRF), where the vertical-force fit leaves both KAM peaks 23–28 % low (measured:
    trial 39.7 / 27.0 N·m, vertical fit 30.5 / 19.5, with the CoP 43.7 / 28.9); the fit's CoP misfit under IK
    falls, and the simulated stance CoP comes closer to the plates'."""
    solution, summary, _ = _solve(tmp_path_factory, "rcnl_tracking_cop", NO_KNEE_PENALTIES +
                                  ["contact_calibration.cop_weight=0.01"])
    _, vertical_only, _ = rcnl_tracking
    assert summary["status"] == "success"
    trial_kam, trial_kfm = summary["kam_peaks_nm"]["pre"], summary["kfm_peaks_nm"]["pre"]
    assert trial_kam == pytest.approx(vertical_only["kam_peaks_nm"]["pre"], rel=1e-9)  # the same trial
    assert all(_within(t, s) for t, s in zip(trial_kam, summary["kam_peaks_nm"]["post"]))
    assert _within(trial_kfm[0], summary["kfm_peaks_nm"]["post"][0])
    assert not any(_within(t, s) for t, s in zip(trial_kam, vertical_only["kam_peaks_nm"]["post"]))
    fit = summary["contact_calibration"]["cop_rms_mm"]
    assert all(fit["after"][foot] < fit["before"][foot] for foot in fit["after"])
    side = solution.setup.problem.affected_side
    cop, cop_vertical_only = (s["tracking_quality"]["cop_rms_mm"][side] for s in (summary, vertical_only))
    assert cop < cop_vertical_only - 5.0  # mm (measured 27 against 38)


@pytest.mark.solve
@pytest.mark.slow
def test_grf_tracking_brings_vertical_grf_within_ten_percent_bw(tmp_path_factory, shared_data):
    solution, summary, out = _solve(tmp_path_factory, "rcnl_grf", NO_KNEE_PENALTIES + ["goals.grf_tracking.weight=100"])
    assert summary["status"] == "success"
    assert _rms_deg(solution) < 2.0
    rms = _vertical_grf_rms_pct_bw(solution, out)
    assert max(rms.values()) < 10.0  # each foot (measured 6.8 / 7.9 % BW)


@pytest.mark.solve
@pytest.mark.slow
@pytest.mark.parametrize("fixture", ["rcnl_kam", "opencap_kam"])
def test_independent_mujoco_check_at_mesh_points(fixture, request):
    _, summary, _ = request.getfixturevalue(fixture)
    mesh = summary["consistency"]["mesh"]
    assert mesh["pelvis_force_rms_n"] <= 1.0 and mesh["pelvis_moment_rms_nm"] <= 1.0


@pytest.mark.solve
@pytest.mark.slow
def test_condensed_hermite_simpson_optimum_is_the_separated_forms(rcnl_kam_hs):
    """The default (condensed) Hermite–Simpson NLP and the separated form, which keeps the midpoint q, u, e as
    variables with their interpolation rows as constraints, pose the same problem: started at the condensed
    optimum, Ipopt on the separated NLP stops within a few iterations at the same objective."""
    from dataclasses import replace

    from collocate.formulations.collocation import _guess_vector
    from collocate.formulations.ipopt import run_ipopt
    from collocate.formulations.schemes import HermiteSimpson
    from collocate.formulations.transcription import transcribe

    solution = rcnl_kam_hs[0]
    separated = transcribe(replace(solution.setup.ocp, scheme=HermiteSimpson(condensed=False)), compile_kernels="vm")
    assert separated.x0.size > solution.transcription.x0.size
    separated.x0 = _guess_vector(separated, {"q": solution.q, "u": solution.u, "a": solution.a, "e": solution.e})
    result = run_ipopt(separated, {"print_level": 0, "sb": "yes", "mu_init": 1e-6, "warm_start_init_point": "yes"})
    assert result.success and result.iterations <= 10
    assert result.objective == pytest.approx(solution.objective, rel=1e-5)


@pytest.mark.solve
@pytest.mark.slow
def test_hermite_simpson_warm_start_multipliers_are_the_optimums(rcnl_kam_hs):
    """The multipliers the trapezoidal warm start hands Hermite–Simpson (dynamics rows: a quadrature weight times
    a multiplier density, Simpson's weights at the mesh points and midpoints) against the Hermite–Simpson optimum's
    own, which Ipopt gives when started at the optimum without them: the dynamics rows' least-squares factor is 1
    at mesh points and midpoints (unweighted, the trapezoidal multipliers would be 3× and 1.5× too large), the q
    defects' multipliers agree to 25 %."""
    from collocate.formulations.collocation import _guess_vector
    from collocate.formulations.ipopt import run_ipopt

    solution = rcnl_kam_hs[0]
    tr = solution.transcription
    mapped = tr.lam_g0.copy()
    tr.lam_g0 = tr.lam_x0 = None
    tr.x0 = _guess_vector(tr, {"q": solution.q, "u": solution.u, "a": solution.a, "e": solution.e})
    result = run_ipopt(tr, {"print_level": 0, "sb": "yes", "mu_init": 1e-6, "warm_start_init_point": "yes"})
    assert result.success and result.objective == pytest.approx(solution.objective, rel=1e-4)
    n, M = tr.n, tr.times.size
    optimum, guess = result.lam_g[:n * M].reshape(M, n), mapped[:n * M].reshape(M, n)
    for points in (slice(0, None, 2), slice(1, None, 2)):  # mesh points, midpoints
        a, b = optimum[points], guess[points]
        assert float((a * b).sum() / (b * b).sum()) == pytest.approx(1.0, abs=0.2)
    defects, mapped_defects = result.lam_g[n * M:], mapped[n * M:]
    assert np.linalg.norm(mapped_defects - defects) < 0.25 * np.linalg.norm(defects)


@pytest.mark.solve
@pytest.mark.slow
def test_hermite_simpson_midpoint_residuals_are_smaller(rcnl_kam, rcnl_kam_hs):
    trap = rcnl_kam[1]["consistency"]["midpoint"]
    hs = rcnl_kam_hs[1]["consistency"]["midpoint"]
    assert rcnl_kam_hs[1]["status"] == "success"
    assert hs["pelvis_force_rms_n"] < trap["pelvis_force_rms_n"]
    assert hs["pelvis_moment_rms_nm"] < trap["pelvis_moment_rms_nm"]


@pytest.mark.solve
@pytest.mark.slow
def test_trial_residuals_obey_newtons_second_law(rcnl_kam):
    """summary.json["trial_residuals"]: the pelvis residual force of the trial's own inverse dynamics, checked
    per ground axis against Newton's second law for the whole body, computed independently: model mass × the
    centre of mass's acceleration (MuJoCo's subtree COM from mj_kinematics/mj_comPos, differentiated twice)
    minus gravity minus the measured ground reactions of both feet."""
    solution, summary, _ = rcnl_kam
    setup, model = solution.setup, solution.model
    reported = summary["trial_residuals"]["per_coordinate"]
    times = setup.knee_moments_pre["time"]
    q, qd, qdd = trial_kinematics(setup.trial, model, times, setup.problem.filter)
    grf = sum(setup.trial.ground_reaction(side, times).force for side in ("right", "left"))
    newton = lacking_force(model, times, q, qd, qdd, grf)  # N, ground frame
    inner = slice(5, -5)  # np.gradient is one-sided at the ends
    for axis, name in enumerate(("pelvis_tx", "pelvis_ty", "pelvis_tz")):
        expected = float(np.sqrt(np.mean(newton[inner, axis] ** 2)))
        assert expected > 5.0  # the trial is not consistent: a report of zeros must fail
        # measured: within 0.8 N of 24–37 N (the RMS here leaves out the ends); a 10 % error fails
        assert abs(reported[name]["rms"] - expected) < 0.05 * expected + 1.0, (name, reported[name], expected)
    assert summary["trial_residuals"]["pelvis_force_rms_n"] == pytest.approx(
        np.sqrt(sum(reported[c]["rms"] ** 2 for c in ("pelvis_tx", "pelvis_ty", "pelvis_tz"))))


@pytest.mark.solve
@pytest.mark.slow
@pytest.mark.parametrize("fixture", ["rcnl_kam", "opencap_kam"])
def test_summary_and_headline_state_paper_outcome(fixture, request):
    """summary.json["paper_outcome"] and the printed headline agree with the peaks: both KAM peaks lower and
    neither KFM peak above 105 % of the reference's — the simulated baseline's, with the measured trial's beside
    it (``vs_measured``); a missed KFM criterion names the option that bounds it; the headline leads with the
    simulated baseline."""
    solution, summary, _ = request.getfixturevalue(fixture)
    base = summary["simulated_baseline"]
    outcome = summary["paper_outcome"]
    assert outcome["reference"] == "simulated_baseline"
    for pre_kam, pre_kfm, stated in ((base["kam_peaks_nm"], base["kfm_peaks_nm"], outcome),
                                     (summary["kam_peaks_nm"]["pre"], summary["kfm_peaks_nm"]["pre"],
                                      outcome["vs_measured"])):
        within = [post <= 1.05 * pre for pre, post in zip(pre_kfm, summary["kfm_peaks_nm"]["post"])]
        met = all(post < pre for pre, post in zip(pre_kam, summary["kam_peaks_nm"]["post"])) and all(within)
        assert stated["met"] == met and stated["kfm_peaks_within_5_pct"] == within
    line = solution.headline()
    assert line.index("simulated baseline") < line.index("measured trial")
    assert ("bounds.knee_flexion_moment_max_pct" in line) == (not all(outcome["kfm_peaks_within_5_pct"]))


@pytest.mark.solve
@pytest.mark.slow
def test_summary_has_the_documented_keys(rcnl_kam):
    _, summary, out = rcnl_kam
    for key in ("status", "iterations", "objective_terms", "kam_peaks_nm", "kfm_peaks_nm", "build_seconds",
                "solve_seconds", "peak_memory_mb", "versions", "problem_hash", "consistency", "trial_residuals",
                "paper_outcome"):
        assert key in summary
    assert set(summary["versions"]) >= {"collocate", "casadi", "ipopt", "mujoco"}
    for name in ("states.sto", "controls.sto", "grf.mot", "grf_external_loads.xml", "knee_moments.sto", "ipopt.log"):
        assert (out / name).is_file()
    moments = read_storage(out / "knee_moments.sto")
    assert {"kam_pre", "kam_post", "kfm_pre", "kfm_post", "kam_pre_pct_bwht",
            "kfm_post_pct_bwht"} <= set(moments.labels)
    assert "/work/" not in (out / "summary.json").read_text()  # no machine-specific absolute paths


@pytest.mark.solve
@pytest.mark.slow
def test_profile_accounts_for_the_solve(rcnl_kam):
    """summary.json["profile"]: evaluations of the five NLP functions (CasADi's counts), MUMPS from Ipopt's own
    timing table; the parts add up to the solve time and the stages to the build time."""
    _, summary, _ = rcnl_kam
    profile = summary["profile"]
    solve = profile["solve"]
    assert solve["iterations"] == summary["iterations"]
    calls = {k: v["calls"] for k, v in solve["function_evaluations"]["by_function"].items()}
    assert set(calls) == {"nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l"}
    assert calls["nlp_hess_l"] == summary["iterations"]  # one Hessian per iteration (no restoration phase here)
    linear = solve["linear_algebra"]
    assert linear["seconds"] > 0 and linear["seconds"] >= linear["by_step"]["LinearSystemBackSolve"]
    parts = solve["function_evaluations"]["seconds"] + linear["seconds"]
    assert 0 < parts <= solve["seconds"] * 1.02 and solve["other_ipopt"] >= -0.02 * solve["seconds"]
    assert profile["build"]["seconds"] == pytest.approx(summary["build_seconds"], rel=1e-9)
    assert set(profile["build"]["stages"]) == {"problem and data", "transcription", "solver setup"}


@pytest.mark.solve
@pytest.mark.slow
@requires_opensim
def test_outputs_read_back_with_opensim(rcnl_kam):
    solution, _, out = rcnl_kam
    tables = run_opensim("""
    result = {}
    for name in inputs["files"]:
        t = opensim.TimeSeriesTable(inputs["dir"] + "/" + name)
        result[name] = {"labels": list(t.getColumnLabels()), "rows": t.getNumRows(),
                        "first": [t.getDependentColumnAtIndex(i)[0] for i in range(t.getNumColumns())]}
    emit(result)
    """, {"dir": str(out), "files": ["states.sto", "controls.sto", "grf.mot", "knee_moments.sto"]})
    for name, table in tables.items():
        ours = read_storage(out / name)
        assert table["labels"] == list(ours.labels) and table["rows"] == len(ours.time)
        np.testing.assert_allclose(table["first"], ours.data[0], rtol=1e-6, atol=1e-9)
    assert tables["states.sto"]["labels"][: solution.model.n] == list(solution.model.coordinate_names)


@pytest.mark.solve
@pytest.mark.slow
def test_failed_solve_writes_outputs_and_names_violated_constraints(tmp_path, shared_data):
    out = tmp_path / "failed"
    problem = load_problem(GUPTA, ["solver.max_iterations=2"])
    solution = solve(problem, out, verbose=False)
    summary = json.loads((out / "summary.json").read_text())
    assert not solution.success and summary["status"] != "success"
    assert summary["violated_constraints"] and "@" in summary["violated_constraints"][0]["constraint"]
    assert (out / "states.sto").is_file() and (out / "knee_moments.sto").is_file()


@pytest.mark.solve
@pytest.mark.slow
def test_model_without_knee_adduction_reports_the_grf_kam(tmp_path, shared_data):
    """An .osim imported without --add-knee-dofs (no knee_adduction coordinate): the solve still writes every
    output, with the KAM as the ground reactions' moment about the knee. Its trial peaks agree with the
    knee_adduction generalized force of the model that has the DOF (inverse dynamics, independent route) to
    within the shank and foot inertia it neglects."""
    out = tmp_path / "no_knee_dofs"
    problem = load_problem(GUPTA, ["model.add_knee_dofs=false", "goals.effort.factors={}", "bounds={}",
                                   "initial_guess.zero_excitations=[]", "solver.max_iterations=2"])
    solve(problem, out, verbose=False)
    moments = read_storage(out / "knee_moments.sto")
    assert np.all(np.isfinite(moments.column("kam_pre"))) and np.all(np.isfinite(moments.column("kam_post")))
    summary = json.loads((out / "summary.json").read_text())
    pre = build(load_problem(GUPTA, [])).knee_moments_pre
    id_peaks = mechanics.peaks(pre["time"], pre["kam"], *pre["stance"])
    for grf_peak, id_peak in zip(summary["kam_peaks_nm"]["pre"], id_peaks):
        assert grf_peak == pytest.approx(id_peak, rel=0.08)


@pytest.mark.solve
@pytest.mark.slow
def test_simulated_baseline_is_the_tracking_only_solve(rcnl_kam, rcnl_tracking):
    """issue 18 item 1: the KAM solve's simulated baseline (the same OCP with the knee penalties taken off inside
    the formulation) equals an independent tracking-only solve posed from the problem file
    (goals.effort.factors={}); knee_moments.sto's sim_pre columns are that solve's post curves, and the outcome
    against it uses its peaks."""
    _, kam, kam_out = rcnl_kam
    _, tracking, tracking_out = rcnl_tracking
    base = kam["simulated_baseline"]
    assert base["status"] == "success" and tracking["status"] == "success"
    assert base["objective"] == pytest.approx(tracking["objective"], rel=1e-8)
    assert base["kam_peaks_nm"] == pytest.approx(tracking["kam_peaks_nm"]["post"], rel=1e-6)
    assert base["kfm_peaks_nm"] == pytest.approx(tracking["kfm_peaks_nm"]["post"], rel=1e-6)
    ours, theirs = read_storage(kam_out / "knee_moments.sto"), read_storage(tracking_out / "knee_moments.sto")
    for m in ("kam", "kfm"):
        np.testing.assert_allclose(ours.column(f"{m}_sim_pre"), theirs.column(f"{m}_post"), rtol=1e-6, atol=1e-6)
    hs, to = kam["stance_s"]
    sim = mechanics.peaks(ours.time, ours.column("kam_sim_pre"), hs, to)
    post = mechanics.peaks(ours.time, ours.column("kam_post"), hs, to)
    expected = [100 * (a - b) / a for a, b in zip(sim, post)]
    assert kam["outcome"]["vs_simulated"]["kam_reduction_pct"] == pytest.approx(expected, rel=1e-9)
    assert "simulated_baseline" not in tracking  # tracking only: it is its own baseline
