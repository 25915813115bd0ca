"""The stance foot's wrench the trial's kinematics imply (``mechanics.balancing_wrenches``) against the whole
body's Newton–Euler equations computed independently with MuJoCo (centre of mass and angular momentum,
differentiated in time), and the warning it feeds (``trust.kinematic_moment_warnings``)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from collocate import build
from collocate.gait.mechanics import balancing_wrenches
from collocate.gait.trust import kinematic_moment_warnings
from collocate.problem.file import load_problem, load_problem_model, load_problem_trial
from collocate.gait.reference import measured_wrenches, trial_kinematics

from .conftest import ROOT


def _opencap_walking1_left(data):
    return [f"model.path={data / 'Models' / 'optimized_scale_and_markers.osim'}", "participant.mass_kg=62.6",
            "participant.height_m=1.68", "participant.affected_side=left",
            f"trial.ik={data / 'IK' / 'walking1_ik.mot'}", f"trial.grf={data / 'ID' / 'walking1_grf.mot'}",
            "trial.mapping=1=right,2=left", "trial.belt_velocity_m_s=null"]


def test_kinematic_wrench_obeys_newton_euler(shared_data):
    """OpenCap subject 4 walking1, left single support (the right foot in swing, 0.78–0.92 s): the balancing
    wrench on the left calcaneus is the rate of change of the body's linear momentum minus gravity (force) and of
    its angular momentum about the origin minus gravity's moment (moment), from MuJoCo's subtree COM, COM
    velocity and angular momentum, centrally differenced on a 2 ms grid (measured: within 0.06 N and 0.05 N·m).
    The plates' own wrench is not (the trial's residuals: 45 N), so a function that returned it would fail, and
    so does the correction's sign flipped (91 N)."""
    data = shared_data / "opencap_subject4"
    problem = load_problem(ROOT / "problems" / "kam_reduction.yaml", _opencap_walking1_left(data))
    model, trial = load_problem_model(problem), load_problem_trial(problem)
    times = np.arange(0.78, 0.92, 0.002)
    assert np.all(trial.ground_reaction("right", times).force[:, 1] == 0)  # single support
    q, qd, qdd = trial_kinematics(trial, model, times, problem.filter)
    plates = measured_wrenches(trial, times)
    implied = balancing_wrenches(model, q, qd, qdd, plates, "calcn_l", np.ones(len(times), bool))["calcn_l"]

    mj = model.compile_fresh()
    mj.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    d = mujoco.MjData(mj)
    qpos, qvel, _ = (np.array(x).T for x in model.expansion_function.map(len(times))(q.T, qd.T, qdd.T))
    mass, gravity = mj.body_subtreemass[0], mj.opt.gravity
    com, momentum = np.zeros((len(times), 3)), np.zeros((len(times), 3))
    for k in range(len(times)):
        d.qpos[:], d.qvel[:] = qpos[k], qvel[k]
        mujoco.mj_forward(mj, d)
        mujoco.mj_subtreeVel(mj, d)
        com[k] = d.subtree_com[0]
        # about the world origin: about the COM, plus the COM's own
        momentum[k] = d.subtree_angmom[0] + mass * np.cross(d.subtree_com[0], d.subtree_linvel[0])
    dt = times[1] - times[0]
    accel = np.gradient(np.gradient(com, dt, axis=0), dt, axis=0)
    torque = np.gradient(momentum, dt, axis=0)
    force_world = mass * (accel - gravity)
    moment_world = torque - np.cross(com, mass * gravity)  # about the world origin
    R, p0 = model.ground_rotation, model.ground_origin
    inner = slice(3, -3)  # np.gradient is one-sided at the ends
    for wrench, tolerance_n, tolerance_nm in ((implied, 1.0, 0.5), (plates["calcn_l"], None, None)):
        force = wrench[:, 3:] @ R.T  # ground → world
        moment = wrench[:, :3] @ R.T + np.cross(p0, force)  # about the ground origin → about the world origin
        force_error = np.abs(force - force_world)[inner].max()
        moment_error = np.abs(moment - moment_world)[inner].max()
        if tolerance_n is None:  # the plates: the trial's residuals, tens of N
            assert force_error > 10.0
        else:
            assert force_error < tolerance_n and moment_error < tolerance_nm, (force_error, moment_error)


@pytest.mark.parametrize("rms, moments, warned", [
    ({"kam": 4.5, "kfm": 9.6}, ("kam",), []),  # the default: the KAM alone
    ({"kam": 4.5, "kfm": 6.5}, ("kam", "kfm"), []),
    ({"kam": 4.5, "kfm": 9.6}, ("kam", "kfm"), ["KFM the trial's kinematics imply", "by 9.6 N·m RMS"]),
    ({"kam": 12.0, "kfm": 2.0}, ("kam",), ["KAM the trial's kinematics imply", "by 12.0 N·m RMS"]),
])
def test_a_trial_whose_kinematics_imply_other_knee_moments_is_warned(rms, moments, warned):
    """RMS within 15 % of the plates' peak (or 3 N·m): no warning; beyond: one per moment, naming the RMS."""
    agreement = {"interval_s": [0.74, 1.02], "kam_peak_nm": 31.2, "kfm_peak_nm": 44.7,
                 **{f"{m}_rms_nm": v for m, v in rms.items()}, **{f"{m}_max_nm": 2 * v for m, v in rms.items()}}
    found = kinematic_moment_warnings(agreement, moments)
    assert len(found) == (1 if warned else 0)
    for expected in warned:
        assert expected in found[0]
    assert kinematic_moment_warnings({"interval_s": None}) == []  # no single support in the window


@pytest.mark.solve
@pytest.mark.slow
def test_the_built_problem_compares_the_plates_with_the_kinematics(shared_data):
    """``trial_residuals["knee_moments_from_kinematics"]`` of a built problem: in mid single support OpenCap subject
    4's plates and kinematics agree on the KAM (measured 3.4 N·m RMS, no KAM warning) where RCNL's do not (11.9 N·m,
    warned; paper 004's file as shipped). A computation that returned the plates' own moments (0) or ignored the
    kinematics would fail."""
    opencap = build(ROOT / "problems" / "kam_reduction.yaml", _opencap_walking1_left(shared_data / "opencap_subject4"),
                    compile_kernels="vm")
    rcnl = build(ROOT / "problems" / "gupta2022_kam_reduction.yaml", compile_kernels="vm")
    found = {name: p.trial_residuals["knee_moments_from_kinematics"] for name, p in (("opencap", opencap),
                                                                                      ("rcnl", rcnl))}
    assert 2.0 < found["opencap"]["kam_rms_nm"] < 4.7 < 8.0 < found["rcnl"]["kam_rms_nm"]
    assert opencap.start < found["opencap"]["interval_s"][0] < found["opencap"]["interval_s"][1] < opencap.end
    kam = "the KAM the trial's kinematics imply"
    assert [w for w in rcnl.warnings if kam in w] and not [w for w in opencap.warnings if kam in w]
