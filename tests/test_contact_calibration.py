"""Contact calibration (collocate.model.contact_calibration): sphere offsets fitted to vertical GRF under
fixed kinematics.

References: forces "measured" on a model whose spheres were moved by known offsets (computed by the model's own
contact function, not by the fitting code), MuJoCo's mj_kinematics for the moved geoms, and the real RCNL trial.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from collocate.gait.trust import calibration_limit_warnings
from collocate.model.contact_calibration import (MAX_HORIZONTAL_OFFSET_M, MAX_VERTICAL_OFFSET_M, fit_sphere_offsets,
                                                 leg_coordinates, with_sphere_offsets)
from collocate.errors import ModelError
from collocate.model import load_model

from .conftest import ROOT

GAIT3D = ROOT / "models" / "gait3d.xml"
BODY_WEIGHT = 75.16 * 9.80665


@pytest.fixture(scope="module")
def gait3d():
    return load_model(GAIT3D)


def _rocking_motion(model, frames=90):
    """Both feet pressed 5–25 mm into the floor while the ankles and subtalar joints rock (rad, m; rad/s, m/s),
    so that every sphere's offset changes the vertical force differently."""
    t = np.linspace(0.0, 1.0, frames)
    q = np.zeros((frames, model.n))
    lowest = min(model.point_function(s.body, s.position)(q[0], q[0])[0][1] - s.radius
                 for s in model.contact_spheres)
    q[:, model.coordinate_index("pelvis_ty")] = -float(lowest) - 0.015 - 0.010 * np.sin(2 * np.pi * 2 * t)
    for side, phase in (("r", 0.0), ("l", 1.3)):
        q[:, model.coordinate_index(f"ankle_angle_{side}")] = 0.12 * np.sin(2 * np.pi * 3 * t + phase)
        q[:, model.coordinate_index(f"subtalar_angle_{side}")] = 0.10 * np.sin(2 * np.pi * 5 * t + phase)
    q[:, model.coordinate_index("pelvis_tilt")] = 0.03 * np.sin(2 * np.pi * 1.5 * t)
    qd = np.gradient(q, t, axis=0)
    return q, qd


def _foot_vertical_forces(model, q, qd):
    forces, _ = model.sphere_loads(q, qd)
    feet = np.array(model.sphere_feet)
    measured = np.zeros((q.shape[0], 3, len(model.feet)))
    for j, foot in enumerate(model.feet):
        measured[:, :, j] = forces[:, feet == foot, :].sum(axis=1)
    return measured


@pytest.mark.solve
@pytest.mark.slow
def test_fit_recovers_known_sphere_offsets(gait3d):
    rng = np.random.default_rng(7)
    truth = {s.name: rng.uniform([-0.01, -0.012, -0.006], [0.01, 0.012, 0.006]) for s in gait3d.contact_spheres}
    q, qd = _rocking_motion(gait3d)
    measured = _foot_vertical_forces(with_sphere_offsets(gait3d, truth), q, qd)
    fit = fit_sphere_offsets(gait3d, q, qd, measured, BODY_WEIGHT, regularization=0.0)
    assert fit.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert max(fit.rms_before_pct_bw.values()) > 20 and max(fit.rms_after_pct_bw.values()) < 0.1
    error = np.array([np.asarray(fit.offsets[k]) - d for k, d in truth.items()])  # m
    assert np.max(np.abs(error[:, 1])) < 2e-4  # every sphere's height within 0.2 mm
    assert np.max(np.abs(error)) < 3e-3  # along and across the foot (seen only through foot rotation): 3 mm


@pytest.mark.solve
def test_offsets_are_bounded(gait3d):
    q, qd = _rocking_motion(gait3d)
    raised = with_sphere_offsets(gait3d, {s.name: (0.0, 0.05, 0.0) for s in gait3d.contact_spheres})
    fit = fit_sphere_offsets(gait3d, q, qd, _foot_vertical_forces(raised, q, qd), BODY_WEIGHT,
                             max_horizontal_m=0.01, max_vertical_m=0.02)
    offsets = np.array(list(fit.offsets.values()))
    assert np.all(np.abs(offsets[:, [0, 2]]) <= 0.01 + 1e-8) and np.all(np.abs(offsets[:, 1]) <= 0.02 + 1e-8)
    assert np.max(offsets[:, 1]) == pytest.approx(0.02, abs=1e-6)  # wants 5 cm, gets the bound


def test_moved_spheres_agree_with_mujoco_kinematics(gait3d):
    """The rewritten MJCF moves exactly the named geoms: MuJoCo's own world positions of the moved spheres are
    the originals plus the body-rotated offsets, and nothing else in the compiled model changes."""
    offset = np.array([0.004, -0.007, 0.002])
    moved = with_sphere_offsets(gait3d, {"contact_r_s4": offset})
    a, b = gait3d.compile_fresh(), moved.compile_fresh()
    da, db = mujoco.MjData(a), mujoco.MjData(b)
    qpos = np.random.default_rng(3).uniform(-0.3, 0.3, a.nq)
    da.qpos[:], db.qpos[:] = qpos, qpos
    mujoco.mj_kinematics(a, da)
    mujoco.mj_kinematics(b, db)
    g = mujoco.mj_name2id(a, mujoco.mjtObj.mjOBJ_GEOM, "contact_r_s4")
    body = a.geom_bodyid[g]
    np.testing.assert_allclose(db.geom_xpos[g], da.geom_xpos[g] + da.xmat[body].reshape(3, 3) @ offset, atol=1e-12)
    others = [i for i in range(a.ngeom) if i != g]
    np.testing.assert_array_equal(db.geom_xpos[others], da.geom_xpos[others])
    for field in ("body_pos", "body_mass", "body_inertia", "jnt_axis", "geom_size", "geom_user", "actuator_gear"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_unknown_sphere_is_a_clear_error(gait3d):
    with pytest.raises(ModelError, match="no geom named 'contact_r_s9'"):
        with_sphere_offsets(gait3d, {"contact_r_s9": (0, 0, 0)})


def test_model_without_spheres_is_a_clear_error():
    model = load_model("<mujoco><worldbody><body name='b'><joint name='x' type='slide'/>"
                       "<geom size='0.1' mass='1'/></body></worldbody></mujoco>")
    with pytest.raises(ModelError, match="needs contact spheres"):
        fit_sphere_offsets(model, np.zeros((3, 1)), np.zeros((3, 1)), np.zeros((3, 3, 0)), 10.0)


@pytest.mark.slow
def test_calibrated_model_shares_the_compiled_kernels(gait3d):
    """Sphere centres are a kernel input, not constants: a calibrated model's per-point kernels serialize exactly
    as the generic model's (one compile serves every calibration), and the generic model's residual fed the moved
    centres equals the moved model's own residual (its MJCF geoms)."""
    from collocate.problem.goals import CoordinateTracking, Effort
    from collocate.model.kernels import kernel_key
    from collocate.formulations.transcription import derivative_kernels, point_kernel

    goals = (CoordinateTracking, Effort)
    moved = with_sphere_offsets(gait3d, {"contact_r_s1": (0.01, 0.02, -0.004), "contact_l_s6": (-0.02, 0.01, 0.0)})
    ours, theirs = derivative_kernels(point_kernel(gait3d, goals)), derivative_kernels(point_kernel(moved, goals))
    assert all(kernel_key(ours[name]) == kernel_key(theirs[name]) for name in ours)
    q, qd = _rocking_motion(gait3d, frames=3)
    qdd = np.random.default_rng(5).normal(0, 5, q.shape)
    for k in range(3):
        fed = gait3d.point_dynamics_function(q[k], qd[k], qdd[k], np.zeros(3), moved.sphere_positions)[0]
        own = moved.dynamics_residual_function(q[k], qd[k], qdd[k], np.zeros(3))
        generic = gait3d.dynamics_residual_function(q[k], qd[k], qdd[k], np.zeros(3))
        np.testing.assert_allclose(np.array(fed), np.array(own), rtol=1e-12, atol=1e-9)
        assert np.max(np.abs(np.array(own) - np.array(generic))) > 1.0  # N or N·m: the move matters


@pytest.mark.solve
@pytest.mark.slow
def test_spheres_pushed_to_the_limits_are_warned_about(gait3d):
    """issue 18: the fit of spheres that are really up to 1 cm off, allowed only 3 mm, ends at its limits and says
    so; allowed the default 3 / 4 cm, it does not."""
    truth = {s.name: np.array([0.01, -0.008, 0.006]) for s in gait3d.contact_spheres}
    q, qd = _rocking_motion(gait3d)
    measured = _foot_vertical_forces(with_sphere_offsets(gait3d, truth), q, qd)
    tight = fit_sphere_offsets(gait3d, q, qd, measured, BODY_WEIGHT, max_horizontal_m=0.003, max_vertical_m=0.003,
                               regularization=0.0)
    found = calibration_limit_warnings(tight.offsets, 0.003, 0.003)
    assert len(found) == 1 and "to its limits" in found[0]
    free = fit_sphere_offsets(gait3d, q, qd, measured, BODY_WEIGHT, regularization=0.0)
    assert calibration_limit_warnings(free.offsets, MAX_HORIZONTAL_OFFSET_M, MAX_VERTICAL_OFFSET_M) == []


def _foot_cops(model, q, qd):
    """Each foot's centre of pressure (m, ground frame; NaN unloaded) from the spheres' vertical forces and
    application points (Σ F_y·p / Σ F_y), written here with NumPy."""
    forces, points = model.sphere_loads(q, qd)
    feet = np.array(model.sphere_feet)
    cop = np.full((q.shape[0], 3, len(model.feet)), np.nan)
    for j, foot in enumerate(model.feet):
        fy = forces[:, feet == foot, 1]
        loaded = fy.sum(axis=1) > 1.0
        cop[loaded, :, j] = (fy[loaded, :, None] * points[loaded][:, feet == foot]).sum(axis=1) / \
            fy[loaded].sum(axis=1)[:, None]
    return cop


@pytest.mark.solve
@pytest.mark.slow
def test_cop_term_recovers_the_offsets_along_and_across_the_foot(gait3d):
    """issue 18: the vertical force sees a sphere's move along or across the foot only through the foot's rotation
    (3 mm, the test above); the measured centre of pressure sees it directly: with ``cop_weight`` the fit finds
    every horizontal offset to a fraction of a millimetre and the CoP misfit goes from centimetres to ~0."""
    rng = np.random.default_rng(11)
    truth = {s.name: rng.uniform([-0.015, -0.01, -0.01], [0.015, 0.01, 0.01]) for s in gait3d.contact_spheres}
    q, qd = _rocking_motion(gait3d)
    moved = with_sphere_offsets(gait3d, truth)
    measured, cop = _foot_vertical_forces(moved, q, qd), _foot_cops(moved, q, qd)
    plain = fit_sphere_offsets(gait3d, q, qd, measured, BODY_WEIGHT, regularization=0.0)
    fit = fit_sphere_offsets(gait3d, q, qd, measured, BODY_WEIGHT, regularization=0.0, measured_cop=cop,
                             cop_weight=0.01)
    error = lambda f: np.array([np.asarray(f.offsets[k]) - d for k, d in truth.items()])  # noqa: E731 (m)
    assert np.max(np.abs(error(fit)[:, [0, 2]])) < 5e-4 < np.max(np.abs(error(plain)[:, [0, 2]]))
    assert np.max(np.abs(error(fit)[:, 1])) < 2e-4
    assert max(fit.cop_rms_before_mm.values()) > 5 and max(fit.cop_rms_after_mm.values()) < 0.5
    assert plain.cop_rms_before_mm is None  # no measured CoP given: nothing to report


@pytest.mark.solve
@pytest.mark.slow
def test_fitting_the_legs_kinematics_explains_forces_the_ik_gets_wrong(gait3d):
    """issue 18 (the Ground Contact Personalization idea): the plates' forces come from a motion 1–2° away from
    the "IK" in the ankles and knees. With the IK fixed, the spheres cannot reproduce them; with the legs' kinematics
    fitted too, the forces and the CoP are matched, the spheres stay near their true (generic) places, and the
    fitted deviation is no larger than the true one (which explains the forces at no misfit)."""
    q_true, qd_true = _rocking_motion(gait3d)
    frames = q_true.shape[0]
    t = np.linspace(0.0, 1.0, frames)
    truth = np.zeros_like(q_true)  # rad
    for side, phase in (("r", 0.4), ("l", 2.0)):
        truth[:, gait3d.coordinate_index(f"ankle_angle_{side}")] = np.radians(1.5) * np.sin(2 * np.pi * t + phase)
        truth[:, gait3d.coordinate_index(f"knee_angle_{side}")] = np.radians(1.0) * np.cos(2 * np.pi * t + phase)
    q_ik, qd_ik = q_true + truth, qd_true + np.gradient(truth, t, axis=0)
    measured, cop = _foot_vertical_forces(gait3d, q_true, qd_true), _foot_cops(gait3d, q_true, qd_true)
    options = dict(regularization=3e-4, measured_cop=cop, cop_weight=0.01)
    fixed = fit_sphere_offsets(gait3d, q_ik, qd_ik, measured, BODY_WEIGHT, **options)
    fitted = fit_sphere_offsets(gait3d, q_ik, qd_ik, measured, BODY_WEIGHT, kinematics_weight=1e-3,
                                frame_interval_s=float(t[1] - t[0]), **options)
    assert fixed.kinematics_rms_deg is None
    assert min(fixed.rms_after_pct_bw.values()) > 3 * max(fitted.rms_after_pct_bw.values())
    assert max(fitted.rms_after_pct_bw.values()) < 1.0 and max(fitted.cop_rms_after_mm.values()) < 1.0
    largest = lambda f: 1000 * max(max(abs(v) for v in d) for d in f.offsets.values())  # noqa: E731 (mm)
    assert largest(fitted) < 2.0 < largest(fixed)
    legs = sum(len(rows) for rows in leg_coordinates(gait3d).values())  # 16 coordinates, 2 of each leg moved
    true_rms = np.degrees(np.sqrt(np.sum(truth ** 2) / (frames * legs)))  # °, over both legs' coordinates
    fitted_rms = np.sqrt(np.mean(np.square(list(fitted.kinematics_rms_deg.values()))))
    assert 0.3 * true_rms < fitted_rms <= 1.02 * true_rms
    assert fitted.summary()["kinematics_deviation_rms_deg"] == fitted.kinematics_rms_deg


def test_leg_coordinates_are_the_joints_below_the_pelvis(gait3d):
    legs = {foot: [gait3d.coordinate_names[i] for i in rows] for foot, rows in leg_coordinates(gait3d).items()}
    assert legs["right"] == ["hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r",
                             "knee_adduction_r", "knee_rotation_r", "ankle_angle_r", "subtalar_angle_r"]
    assert legs["left"] == [name[:-2] + "_l" for name in legs["right"]]
