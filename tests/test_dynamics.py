"""Inverse dynamics and kinematics against MuJoCo's own mj_inverse / mj_kinematics / mj_objectVelocity / mj_jac."""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np
import pytest

import collocate
from collocate.model import dynamics
from collocate.model import point_load

from .conftest import MODELS
from .random_models import random_tree_xml

N_STATES = 200


def _oracle(compile_model):
    """A fresh MjModel + MjData with contacts and constraints disabled: mj_inverse is then M q̈ + c(q, q̇)."""
    mj = compile_model()
    mj.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT) | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return mj, mujoco.MjData(mj)


def _random_state(mj, rng):
    qpos = mj.qpos0 + rng.normal(scale=0.6, size=mj.nq)
    return qpos, rng.normal(size=mj.nv), rng.normal(scale=3.0, size=mj.nv)


def _rel_err(value, reference):
    return np.max(np.abs(value - reference)) / max(np.max(np.abs(reference)), 1.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rnea_matches_mj_inverse_with_ball_and_free_joints(seed):
    mj, data = _oracle(lambda: mujoco.MjModel.from_xml_string(random_tree_xml(seed, ball_and_free=True)))
    q, v, a = ca.SX.sym("q", mj.nq), ca.SX.sym("v", mj.nv), ca.SX.sym("a", mj.nv)
    rnea = ca.Function("rnea", [q, v, a], [dynamics.inverse_dynamics(mj, q, v, a)])
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(N_STATES):
        data.qpos[:], data.qvel[:], data.qacc[:] = _random_state(mj, rng)
        mujoco.mj_normalizeQuat(mj, data.qpos)
        mujoco.mj_inverse(mj, data)
        worst = max(worst, _rel_err(np.array(rnea(data.qpos, data.qvel, data.qacc)).ravel(), data.qfrc_inverse))
    assert worst <= 1e-9


def _model_vs_mj_inverse(model, compile_model, rng, states=N_STATES):
    mj, data = _oracle(compile_model)
    qs, vs, accs = (np.array(x) for x in zip(*(_random_state(mj, rng) for _ in range(states))))
    tau = model.inverse_dynamics(qs, vs, accs)
    worst = 0.0
    for k in range(states):
        data.qpos[:], data.qvel[:], data.qacc[:] = qs[k], vs[k], accs[k]
        mujoco.mj_inverse(mj, data)
        worst = max(worst, _rel_err(tau[k], data.qfrc_inverse))
    return worst


@pytest.mark.parametrize("seed", [3, 4])
def test_model_inverse_dynamics_random_tree(seed):
    xml = random_tree_xml(seed)
    model = collocate.load_model(xml)
    assert model.n == model.mjmodel.nv
    assert _model_vs_mj_inverse(model, lambda: mujoco.MjModel.from_xml_string(xml), np.random.default_rng(seed)) <= 1e-9


def test_model_inverse_dynamics_gait3d():
    path = MODELS / "gait3d.xml"
    model = collocate.load_model(path)
    assert _model_vs_mj_inverse(model, lambda: mujoco.MjModel.from_xml_path(str(path)),
                                np.random.default_rng(7)) <= 1e-9


def test_joint_springs_and_dampers_match_mj_inverse():
    """Hinge and slide joints with MuJoCo's stiffness, springref and damping (the toe joints of ``free_toes``):
    mj_inverse subtracts qfrc_passive, and so must collocate; the same model without them differs by
    stiffness·(q − springref) + damping·q̇ on exactly those dofs."""
    body = ("<body name='b{i}' pos='0.1 0 0.3'><joint name='j{i}' type='{kind}' axis='{axis}' {extra}/>"
            "<geom type='capsule' fromto='0 0 0 0.2 0 0' size='0.03' mass='{mass}'/>")
    joints = [("hinge", "0 1 0", "stiffness='25' damping='2' springref='0.3'", 2.0),
              ("hinge", "1 0 0", "", 1.5), ("slide", "0 0 1", "stiffness='300' damping='7'", 1.0),
              ("hinge", "0 0 1", "damping='0.5'", 0.7)]
    chain = "".join(body.format(i=i, kind=k, axis=a, extra=e, mass=m) for i, (k, a, e, m) in enumerate(joints))
    xml = f"<mujoco><compiler angle='radian'/><worldbody>{chain}{'</body>' * len(joints)}</worldbody></mujoco>"
    model = collocate.load_model(xml)
    assert _model_vs_mj_inverse(model, lambda: mujoco.MjModel.from_xml_string(xml), np.random.default_rng(9)) <= 1e-9
    bare = collocate.load_model(xml.replace("stiffness='25' damping='2' springref='0.3'", "")
                                .replace("stiffness='300' damping='7'", "").replace("damping='0.5'", ""))
    rng = np.random.default_rng(10)
    q, qd, qdd = rng.normal(size=4), rng.normal(size=4), rng.normal(size=4)
    difference = model.inverse_dynamics(q, qd, qdd) - bare.inverse_dynamics(q, qd, qdd)
    expected = [25 * (q[0] - 0.3) + 2 * qd[0], 0.0, 300 * q[2] + 7 * qd[2], 0.5 * qd[3]]
    np.testing.assert_allclose(difference, expected, rtol=1e-12, atol=1e-12)


def test_external_wrench_equals_jacobian_transpose_force():
    """A force at a body point, given in the ground frame, enters τ as −Jᵀf (MuJoCo mj_jac, world frame)."""
    model = collocate.load_model(MODELS / "gait3d.xml")
    mj, data = model.mjmodel, mujoco.MjData(model.mjmodel)
    rng = np.random.default_rng(11)
    q = mj.qpos0 + rng.normal(scale=0.3, size=mj.nq)
    zeros = np.zeros(model.n)
    body = "calcn_r"
    point_g, force_g, moment_g = rng.normal(size=3), rng.normal(scale=300, size=3), rng.normal(scale=5, size=3)
    tau_free = model.inverse_dynamics(q, zeros, zeros)
    tau_loaded = model.inverse_dynamics(q, zeros, zeros, {body: point_load(point_g, force_g, moment_g)})
    data.qpos[:] = q
    mujoco.mj_kinematics(mj, data)
    mujoco.mj_comPos(mj, data)
    R, p0 = model.ground_rotation, model.ground_origin
    jacp, jacr = np.zeros((3, mj.nv)), np.zeros((3, mj.nv))
    mujoco.mj_jac(mj, data, jacp, jacr, p0 + R @ point_g, model.body_id(body))
    expected = jacp.T @ (R @ force_g) + jacr.T @ (R @ moment_g)
    np.testing.assert_allclose(tau_free - tau_loaded, expected, rtol=1e-10, atol=1e-9)


def _dependent_derivatives(mj, data, model, q_ind, qd_ind, qdd_ind):
    """Full qpos/qvel/qacc and G = d(qvel)/d(qd_ind) from MuJoCo's equality-constraint Jacobian."""
    poly = {}
    for e in range(mj.neq):
        coef = np.asarray(mj.eq_data[e][:5])
        poly[int(mj.eq_obj1id[e])] = (int(mj.eq_obj2id[e]), np.polynomial.Polynomial(coef))
    ind_ids = [c.joint_id for c in model.coordinates]
    qpos, qvel, qacc = mj.qpos0.copy(), np.zeros(mj.nv), np.zeros(mj.nv)
    for k, j in enumerate(ind_ids):
        qpos[mj.jnt_qposadr[j]], qvel[mj.jnt_dofadr[j]], qacc[mj.jnt_dofadr[j]] = q_ind[k], qd_ind[k], qdd_ind[k]
    for dep, (ind, p) in poly.items():
        x = qpos[mj.jnt_qposadr[ind]] - mj.qpos0[mj.jnt_qposadr[ind]]
        xd, xdd = qvel[mj.jnt_dofadr[ind]], qacc[mj.jnt_dofadr[ind]]
        qpos[mj.jnt_qposadr[dep]] = mj.qpos0[mj.jnt_qposadr[dep]] + p(x)
        qvel[mj.jnt_dofadr[dep]] = p.deriv(1)(x) * xd
        qacc[mj.jnt_dofadr[dep]] = p.deriv(2)(x) * xd**2 + p.deriv(1)(x) * xdd
    # constraint Jacobian from MuJoCo (constraints enabled): rows J qvel = 0; G spans its null space
    data.qpos[:] = qpos
    mujoco.mj_fwdPosition(mj, data)
    eq_rows = [r for r in range(data.nefc) if data.efc_type[r] == mujoco.mjtConstraint.mjCNSTR_EQUALITY]
    J = data.efc_J.reshape(data.nefc, mj.nv)[eq_rows]
    dep_dofs = [mj.jnt_dofadr[d] for d in poly]
    ind_dofs = [mj.jnt_dofadr[j] for j in ind_ids]
    G = np.zeros((mj.nv, len(ind_dofs)))
    G[ind_dofs, range(len(ind_dofs))] = 1.0
    G[dep_dofs] = -np.linalg.solve(J[:, dep_dofs], J[:, ind_dofs])
    return qpos, qvel, qacc, G


@pytest.mark.parametrize("seed", [5, 6])
def test_coupled_coordinates_match_mujoco_with_active_equality(seed):
    xml = random_tree_xml(seed, couplings=True)
    model = collocate.load_model(xml)
    mj = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(mj)  # constraints enabled, for the equality Jacobian
    oracle_mj, oracle = _oracle(lambda: mujoco.MjModel.from_xml_string(xml))
    assert model.n == mj.nv - 2
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(50):
        q, qd, qdd = rng.normal(scale=0.5, size=model.n), rng.normal(size=model.n), rng.normal(size=model.n)
        qpos, qvel, qacc, G = _dependent_derivatives(mj, data, model, q, qd, qdd)
        oracle.qpos[:], oracle.qvel[:], oracle.qacc[:] = qpos, qvel, qacc
        mujoco.mj_inverse(oracle_mj, oracle)
        worst = max(worst, _rel_err(model.inverse_dynamics(q, qd, qdd), G.T @ oracle.qfrc_inverse))
    assert worst <= 1e-8
