"""goals.torque_tracking (collocate.problem.goals.TorqueTracking): its reference against OpenSim's own inverse
dynamics of a trial, its problem-file errors, and what it does to a real tracking solve (the stance foot's share of
the body's weight, the knee moments) against the force plates."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from collocate.api import build, solve
from collocate.data import DataWarning, Table, load_trial, read_storage
from collocate.data.processing import FilterSpec
from collocate.errors import ProblemError
from collocate.model import load_model
from collocate.problem import load_problem
from collocate.problem.file import load_problem_model, resolve
from collocate.problem.goals import GoalContext, TorqueTracking

from .conftest import ROOT
from .test_baseline import CASES, GRAVITY, _like_opensim_model, rms_by_coordinate
from .test_solve_real import _vertical_grf_rms_pct_bw

KAM_REDUCTION = ROOT / "problems" / "kam_reduction.yaml"


def test_reference_is_opensims_inverse_dynamics(shared_data, tmp_path):
    """The goal's per-point reference × each actuator's optimal force is the trial's joint torque: against the
    inverse dynamics OpenSim wrote for Moco's example3DWalking trial (id_walk.sto; the same model, IK, GRF and 6 Hz
    OpenSim filter as tests/test_baseline.py, which measured ≤ 0.34 N·m there)."""
    case = CASES["rajagopal"]
    model = load_model(_like_opensim_model(case, shared_data, tmp_path))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        trial = load_trial(shared_data / case.ik, shared_data / case.grf, threshold_n=1.0, mass_kg=72.8)
    context = GoalContext(model, None, 72.8 * GRAVITY, trial, filter=FilterSpec(6.0, kind="opensim"))
    goal = TorqueTracking(weight=1.0, actuators=tuple(a.name for a in model.actuators))
    reference = read_storage(shared_data / case.reference)
    times = reference.time[(reference.time > 0.6) & (reference.time < 1.7)]
    torques = goal.reference(context, times) * np.array([a.optimal_force for a in model.actuators])
    ours = Table(times, [f"{a.coordinate}_moment" for a in model.actuators], torques)
    rms = rms_by_coordinate(ours, reference)
    assert len(rms) == len(model.actuators) >= 15, sorted(rms)
    assert max(rms.values()) < case.joint_rms_nm, {k: v for k, v in rms.items() if v >= case.joint_rms_nm}
    assert np.all(goal.parameters(context) == 1.0)


def test_problem_file_errors_name_the_field():
    problem = load_problem(KAM_REDUCTION, ["goals.torque_tracking.weight=10",
                                           "goals.torque_tracking.actuators=[hip_*, no_such_joint_*]"])
    field = r"goals\.torque_tracking\.actuators\[1\][\s\S]*no_such_joint_\*' matches no actuator"
    with pytest.raises(ProblemError, match=field):
        resolve(problem, load_problem_model(problem))
    problem = load_problem(KAM_REDUCTION, ["goals.torque_tracking.exclude=[hip_*, knee_*, ankle_*, subtalar_*, "
                                           "lumbar_*]"])
    with pytest.raises(ProblemError, match=r"goals\.torque_tracking\.exclude[\s\S]*leaves no actuator to track"):
        resolve(problem, load_problem_model(problem))
    with pytest.raises(ProblemError, match=r"goals\.torque_tracking\.weight"):
        load_problem(KAM_REDUCTION, ["goals.torque_tracking.weight=-1"])
    assert not any(isinstance(g, TorqueTracking) for g in load_problem(KAM_REDUCTION,
                                                                       ["goals.torque_tracking.weight=0"]).goals)


#: the recommended problem as its own simulated baseline: tracking only, no KFM ceiling (as test_pelvis_loads.py)
RECOMMENDED_TRACKING = ["goals.effort.factors={}", "bounds.knee_flexion_moment_max_pct=null",
                        "bounds.knee_flexion_moment_reference=trial", "initial_guess.states=data"]


def _within(trial_nm: float, simulated_nm: float) -> bool:
    """Issue 18's test of a simulated knee-moment peak: within 15 % (or 3 N·m, whichever is larger) of the trial's."""
    return abs(simulated_nm - trial_nm) <= max(0.15 * abs(trial_nm), 3.0)


#: OpenCap subject 4 walking1, its left stance (as studies/shared_trials.yaml has it); paths relative to the repository
OPENCAP_LEFT = ["model.path=../shared/data/opencap_subject4/Models/optimized_scale_and_markers.osim",
                "trial.ik=../shared/data/opencap_subject4/IK/walking1_ik.mot",
                "trial.grf=../shared/data/opencap_subject4/ID/walking1_grf.mot", "trial.mapping=1=right,2=left",
                "trial.belt_velocity_m_s=null", "participant.mass_kg=62.6", "participant.height_m=1.68",
                "participant.affected_side=left"]
#: the two goals the recommended problem gained with the trial's joint torques, turned off
WITHOUT_TORQUES = ["goals.torque_tracking.weight=0", "goals.grf_tracking.weight=0"]


@pytest.fixture(scope="module")
def opencap_tracking(tmp_path_factory, shared_data):
    """problems/kam_reduction.yaml tracking only (its simulated baseline) on OpenCap subject 4 walking1's left
    stance: as shipped, and without its torque tracking and double-support force tracking."""
    out = {}
    for name, extra in (("shipped", []), ("without", WITHOUT_TORQUES)):
        folder = tmp_path_factory.mktemp(f"torque_tracking_{name}")
        solution = solve(load_problem(KAM_REDUCTION, RECOMMENDED_TRACKING + OPENCAP_LEFT + extra), folder,
                         verbose=False)
        out[name] = (solution, json.loads((folder / "summary.json").read_text()), folder)
    return out


@pytest.mark.solve
@pytest.mark.slow
def test_recommended_simulated_baseline_reproduces_the_trials_knee_moment_peaks(opencap_tracking):
    """Issue 18's test of the simulated baseline, on one trial: each of the four knee-moment peaks (KAM 1/2, KFM
    1/2) within 15 % or 3 N·m of the trial's own (its inverse dynamics with the force plates; tests/test_baseline.py
    checks that path against OpenSim's). Measured 2026-12-24, trial → shipped / without the torque goals (N·m): KAM
    31.2 / 17.7 → 31.6 / 16.3 and 35.6 / 15.4, KFM 44.7 / 14.9 → 43.0 / 15.9 and 44.1 / 40.5: without them the
    push-off KFM is nearly three times the trial's."""
    shipped, without = (opencap_tracking[k][1] for k in ("shipped", "without"))
    for summary in (shipped, without):
        assert summary["status"] == "success"
    assert "torque_tracking" in shipped["objective_terms"] and "torque_tracking" not in without["objective_terms"]
    for moment in ("kam_peaks_nm", "kfm_peaks_nm"):
        assert all(_within(t, s) for t, s in zip(shipped[moment]["pre"], shipped[moment]["post"])), shipped[moment]
    kfm = without["kfm_peaks_nm"]
    assert not _within(kfm["pre"][1], kfm["post"][1]), kfm


@pytest.mark.solve
@pytest.mark.slow
def test_recommended_simulated_baseline_shares_the_weight_between_the_feet_as_the_plates(opencap_tracking):
    """The stance foot's vertical GRF against the plates (read back from grf.mot and the raw GRF file, as
    tests/test_solve_real.py does): measured 6.0 % BW RMS as shipped against 11.5 without the torque goals."""
    rms = {name: _vertical_grf_rms_pct_bw(solution, folder)["left"]
           for name, (solution, _, folder) in opencap_tracking.items()}
    assert rms["shipped"] < 7.5 and rms["without"] > 10.0, rms


def test_refused_by_the_inverse_formulation():
    """The inverse formulation has its own control-torque term; the collocation goal is an error there, not ignored."""
    with pytest.raises(ProblemError, match=r"goals\.torque_tracking[\s\S]*inverse\.weights\.control_torques"):
        build(load_problem(ROOT / "problems" / "fregly2007_set1.yaml", ["goals.torque_tracking.weight=10"]),
              verbose=False)
