"""The trunk-lean goal (a gait-retraining cue, issue 41): its integrand's lean against MuJoCo's own kinematics, and
on a real trial, tracking only, the design leans as asked and the KAM's first peak falls (papers 001–004)."""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np
import pytest

import collocate
from collocate import load_model
from collocate.gait.cues import trunk_lean_deg
from collocate.gait.mechanics import progression_direction
from collocate.problem.goals import Point, TrunkLean

from .conftest import MODELS, ROOT

GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
TRACKING_ONLY = ["mesh.interval_s=0.03", "contact_calibration.enabled=false", "goals.effort.factors={}"]


def test_the_integrand_is_the_torso_axis_frontal_angle_mujoco_gives():
    """The pelvis listed and yawed and the lumbar bent: the lean of the integrand, from the CasADi kinematics, is
    the frontal angle of the torso's y axis that MuJoCo's mj_kinematics puts in the world (xmat), in the ground
    frame, across a direction of progression +X (lateral of the right leg: +Z)."""
    model = load_model(MODELS / "gait3d.xml")
    values = {"pelvis_list": 0.07, "pelvis_rotation": 0.2, "lumbar_bending": -0.15, "lumbar_extension": 0.1}
    mj, data = model.mjmodel, mujoco.MjData(model.mjmodel)
    q = np.zeros(model.n)
    for name, value in values.items():
        q[model.coordinate_names.index(name)] = value
        data.qpos[mj.jnt_qposadr[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, name)]] = value
    mujoco.mj_kinematics(mj, data)
    axis = np.asarray(model.ground_rotation).T @ data.xmat[model.body_id("torso")].reshape(3, 3)[:, 1]
    lateral = np.array([0.0, 0.0, 1.0])
    expected = np.arctan2(axis @ lateral, axis[1])
    qs = ca.SX.sym("q", model.n)
    ref, par = ca.SX.sym("ref", TrunkLean.reference_count(model)), ca.SX.sym("par", 1)
    point = Point(qs, None, None, None, None, None, None)
    f = ca.Function("f", [qs, ref, par], [TrunkLean.integrand(model, point, ref, par)])
    target = 0.3
    value = float(f(q, [target, *lateral, 1.0], [2.0]))
    assert value == pytest.approx(2.0 * (expected - target) ** 2, rel=1e-9)
    assert abs(expected) > 0.05  # the pose leans: the check is not one of zeros
    assert float(f(q, [target, *lateral, 0.0], [2.0])) == 0.0  # off where the stance leg is unloaded


@pytest.mark.slow
@pytest.mark.solve
def test_a_trunk_lean_of_4_degrees_is_walked_and_lowers_the_first_kam_peak(shared_data):
    """RCNL right stance 0, tracking only, 30 ms mesh: with the goal (weight 1e4 per rad², +4°) the design's mean
    lean over the affected stance is the trial's + 4° within 0.6°, against +0.5° without it; the first KAM peak is
    lower than the tracking-only solve's. (Measured 2026-12-25: +3.9° and 34.9 → 30.9 N·m.)"""
    leans, kam = {}, {}
    for label, extra in (("none", []), ("lean", ["goals.trunk_lean.weight=10000", "goals.trunk_lean.change_deg=4"])):
        built = collocate.build(GUPTA, TRACKING_ONLY + extra)
        solution = built.solve(simulated_baseline=False)
        assert solution.success
        side, (hs, to) = built.problem.affected_side, built.knee_moments_pre["stance"]
        stance = (solution.times >= hs) & (solution.times <= to)
        direction = progression_direction(built.model, solution.motion())
        lean = trunk_lean_deg(built.model, solution.q, side, direction)[stance]
        trial = trunk_lean_deg(built.model, built.ocp.reference(solution.times)[0], side, direction)[stance]
        leans[label] = float(np.mean(lean - trial))
        kam[label] = solution.peak_summary()["kam_peaks_nm"]["post"]
    assert abs(leans["none"]) < 1.0
    assert leans["lean"] == pytest.approx(4.0, abs=0.6)
    assert kam["lean"][0] < kam["none"][0]
