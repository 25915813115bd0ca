"""Smooth Hunt–Crossley contact: closed-form forces, friction limits, and generalized forces = Jᵀf (mj_jac)."""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np
import pytest

import collocate
from collocate.model.contact import ContactSphere, sphere_contact

from .conftest import MODELS

SPHERE = ContactSphere("s", "b", (0.0, 0.0, 0.0), radius=0.032, stiffness=1e6, dissipation=2.0,
                       static_friction=0.8, dynamic_friction=0.8, viscous_friction=0.5, transition_velocity=0.2)
UP = np.array([0.0, 0.0, 1.0])


def _force(sphere, height, velocity):
    """Force (N) on a sphere whose centre is ``height`` (m) above the plane z = 0, moving at ``velocity``."""
    centre = ca.DM([0.3, -0.2, height])
    force, point = sphere_contact(sphere, centre, lambda _x: ca.DM(velocity), ca.DM.zeros(3), ca.DM(UP))
    return np.array(force).ravel(), np.array(point).ravel()


@pytest.mark.parametrize("depth", [0.004, 0.01, 0.02])
def test_static_normal_force_is_hertz(depth):
    """At rest the normal force is the Hertz law F = 4/3·E·√R·δ^1.5 with E = k (k = ½·stiffness^(2/3))."""
    force, point = _force(SPHERE, SPHERE.radius - depth, [0, 0, 0])
    k = 0.5 * SPHERE.stiffness ** (2 / 3)
    hertz = 4 / 3 * k * np.sqrt(SPHERE.radius * k) * depth**1.5
    # OpenSim's smoothing: (δ² + 1e-5)^(3/4) and ½ + ½ tanh(300 δ); at rest the Hunt–Crossley switch is ~1
    smoothed = 4 / 3 * k * np.sqrt(SPHERE.radius * k) * (depth**2 + 1e-5) ** 0.75 * (0.5 + 0.5 * np.tanh(300 * depth))
    assert force[2] == pytest.approx(smoothed, rel=1e-9)
    # the (δ² + 1e-5) regularisation matters below ~1 cm: 7 % at 1 cm, 2 % at 2 cm
    assert force[2] == pytest.approx(hertz, rel={0.004: 0.5, 0.01: 0.08, 0.02: 0.025}[depth])
    np.testing.assert_allclose(force[:2], 0, atol=1e-9)
    # applied midway between the surfaces: the lowest sphere point raised by δ/2
    assert point[2] == pytest.approx(-depth / 2, abs=1e-12)


def test_dissipation_scales_normal_force_with_indentation_rate():
    at_rest, _ = _force(SPHERE, SPHERE.radius - 0.01, [0, 0, 0])
    pressing, _ = _force(SPHERE, SPHERE.radius - 0.01, [0, 0, -0.1])  # moving down: δ̇ = +0.1 m/s
    assert pressing[2] / at_rest[2] == pytest.approx(1 + 1.5 * SPHERE.dissipation * 0.1, rel=1e-6)


def test_no_force_above_ground():
    force, _ = _force(SPHERE, 0.05, [0.5, 0.1, -0.3])  # 18 mm above the plane, moving down
    assert np.linalg.norm(force) < 0.05  # N, vs ~700 N body weight
    for height in (0.1, 0.5):
        force, _ = _force(SPHERE, height, [0.5, 0.1, -0.3])
        assert np.linalg.norm(force) < 1e-9


def test_friction_saturates_at_mu_times_normal_force_and_is_smooth_through_zero():
    coulomb = ContactSphere(**{**SPHERE.__dict__, "viscous_friction": 0.0, "static_friction": 1.0})
    height = coulomb.radius - 0.01
    fast, _ = _force(coulomb, height, [2.0, 0.0, 0.0])
    assert -fast[0] / fast[2] == pytest.approx(coulomb.dynamic_friction, rel=0.02)  # opposes slip, → μd·N
    assert fast[1] == pytest.approx(0, abs=1e-9)
    peak, _ = _force(coulomb, height, [coulomb.transition_velocity, 0.0, 0.0])
    # static peak at v = v_t; collocate smooths the min(v/vt, 1) kink: ½√ε = 0.5 % below OpenSim there
    assert -peak[0] / peak[2] == pytest.approx(coulomb.static_friction * (1 - 0.5 * 1e-2), rel=1e-3)
    slips = np.linspace(-1e-3, 1e-3, 41)
    tangential = np.array([_force(coulomb, height, [v, 0, 0])[0][0] for v in slips])
    assert np.all(np.diff(tangential) < 0)  # monotone, no jump through zero slip
    assert abs(_force(coulomb, height, [0.0, 0.0, 0.0])[0][0]) < 1e-9
    slope = np.diff(tangential)
    assert np.max(np.abs(np.diff(slope))) < 1e-3 * np.max(np.abs(slope))  # linear (viscous-like) near zero slip


def test_contact_generalized_forces_equal_jacobian_transpose_of_sphere_forces():
    path = MODELS / "gait3d.xml"
    model = collocate.load_model(path)
    mj = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(mj)
    key = mj.key("standing").id
    rng = np.random.default_rng(2)
    q = mj.key_qpos[key].copy()
    q += rng.normal(scale=0.01, size=q.size)
    q[model.coordinate_index("pelvis_ty")] = mj.key_qpos[key][model.coordinate_index("pelvis_ty")] - 0.015
    qd = rng.normal(scale=0.05, size=q.size)  # slow enough that the feet stay loaded
    zeros = np.zeros(model.n)
    forces, points = (np.array(x) for x in model.contact_function(q, qd, np.zeros(3), model.sphere_positions))
    assert forces[1].sum() > 100  # vertical (ground Y) load on the feet, N
    without = np.array(model.inverse_dynamics_function(q, qd, zeros, np.zeros((6, mj.nbody)))).ravel()
    with_contact = np.array(model.dynamics_residual_function(q, qd, zeros, np.zeros(3))).ravel()
    data.qpos[:] = q
    mujoco.mj_kinematics(mj, data)
    mujoco.mj_comPos(mj, data)
    R, p0 = model.ground_rotation, model.ground_origin
    expected = np.zeros(mj.nv)
    for k, sphere in enumerate(model.contact_spheres):
        jacp = np.zeros((3, mj.nv))
        mujoco.mj_jac(mj, data, jacp, None, p0 + R @ points[:, k], model.body_id(sphere.body))
        expected += jacp.T @ (R @ forces[:, k])
    np.testing.assert_allclose(without - with_contact, expected, rtol=1e-10, atol=1e-8)
