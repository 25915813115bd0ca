"""Rigid-body kinematics and recursive Newton–Euler inverse dynamics as CasADi SX expressions, generated from a
compiled ``mujoco.MjModel`` and honouring MuJoCo's conventions (checked against ``mj_kinematics`` and
``mj_inverse`` in the tests).

Everything here works on MuJoCo's full state: ``qpos`` (nq), ``qvel`` and ``qacc`` (nv), in SI units (rad, m,
rad/s, m/s, ...). Spatial vectors are expressed in the **world** frame about the **world origin**: a motion
vector is (angular velocity, velocity of the body-fixed point at the origin), a force vector is (moment about
the origin in N·m, force in N). :mod:`collocate.model` maps independent coordinates to this full state.

MuJoCo conventions reproduced: bodies in tree order with ``body_pos``/``body_quat`` relative to the parent;
several joints in one body applied in order, each about ``jnt_pos`` (body frame) in the frame left by the
previous joints; hinge and slide values measured from ``qpos0``; ball and free joints take quaternions
(w first) directly; ball and free angular velocities in the body frame, free linear velocity in the world
frame; inertia in the ``body_ipos``/``body_iquat`` frame; gravity as a base acceleration of −g.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np

from .spatial import axis_angle_sx, clean, quat_to_mat, quat_to_mat_sx

_FREE, _BALL, _SLIDE, _HINGE = (int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_BALL),
                                int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE))

_ZERO3 = ca.DM.zeros(3, 1)


def _column(values):
    """A constant of the model as a CasADi column: numbers (cleaned of round-off) or, in a model family's
    symbolic twin (:mod:`collocate.model.family`), SX kernel parameters."""
    return values if isinstance(values, ca.SX) else ca.DM(clean(values))


def _scalar(value):
    """A scalar constant of the model: a float, or an SX kernel parameter in a symbolic twin."""
    return value if isinstance(value, ca.SX) else float(value)


def _is_zero(values) -> bool:
    """True for a structurally zero constant (numbers all 0, or an SX with only structural zeros)."""
    return bool(values.is_zero()) if isinstance(values, (ca.SX, ca.DM)) else not np.any(values)


@dataclass
class TreePass:
    """Per-body world quantities of one forward pass (lists indexed by body id; body 0 is the world).

    ``R``: body orientation (3x3), ``p``: body origin (m); ``omega``/``v0``: spatial velocity (rad/s, m/s of the
    body point at the world origin); ``alpha``/``a0``: its time derivative; ``dof_w``/``dof_v``: each dof's
    motion axis (indexed by dof id). Velocity and acceleration entries are None when not requested.
    """

    R: list
    p: list
    omega: list | None = None
    v0: list | None = None
    alpha: list | None = None
    a0: list | None = None
    dof_w: list | None = None
    dof_v: list | None = None


def _cross_motion(w, v, sw, sv):
    """Spatial motion cross product (w, v) x (sw, sv)."""
    return ca.cross(w, sw), ca.cross(w, sv) + ca.cross(v, sw)


def forward_pass(mj: mujoco.MjModel, qpos, qvel=None, qacc=None, gravity: bool = True) -> TreePass:
    """Positions (and, if given, velocities and accelerations) of every body, as SX, in tree order."""
    nbody = mj.nbody
    R, p = [None] * nbody, [None] * nbody
    R[0], p[0] = ca.DM.eye(3), _ZERO3
    with_vel = qvel is not None
    with_acc = with_vel and qacc is not None
    omega, v0, alpha, a0 = ([None] * nbody for _ in range(4))
    dof_w, dof_v = [None] * mj.nv, [None] * mj.nv
    if with_vel:
        omega[0], v0[0] = _ZERO3, _ZERO3
        g = clean(mj.opt.gravity) if gravity else np.zeros(3)
        alpha[0], a0[0] = _ZERO3, ca.DM(-g)
    for b in range(1, nbody):
        parent = int(mj.body_parentid[b])
        Rb = ca.mtimes(R[parent], ca.DM(quat_to_mat(mj.body_quat[b])))
        pb = p[parent] + ca.mtimes(R[parent], _column(mj.body_pos[b]))
        # per joint: [(dof id, angular axis or column of the final rotation, linear axis, world-fixed, anchor)]
        groups = []
        for j in range(int(mj.body_jntadr[b]), int(mj.body_jntadr[b]) + int(mj.body_jntnum[b])):
            Rb, pb, new = _apply_joint(mj, j, Rb, pb, qpos)
            groups.extend(_split_free(new))
        groups = [[_resolve_dof(Rb, *dof) for dof in group] for group in groups]
        R[b], p[b] = Rb, pb
        if not with_vel:
            continue
        w, v = omega[parent], v0[parent]
        al, ac = (alpha[parent], a0[parent]) if with_acc else (None, None)
        for group in groups:
            # all dofs of a ball joint (and the rotations of a free joint) take their axis derivative from the
            # velocity before the joint, as MuJoCo's mj_comVel does; world-fixed free translations have none
            w_before, v_before = w, v
            for d, sw, sv, fixed in group:
                dof_w[d], dof_v[d] = sw, sv
                if with_acc:
                    dw, dv = (_ZERO3, _ZERO3) if fixed else _cross_motion(w_before, v_before, sw, sv)
                    al = al + sw * qacc[d] + dw * qvel[d]
                    ac = ac + sv * qacc[d] + dv * qvel[d]
                w, v = w + sw * qvel[d], v + sv * qvel[d]
        omega[b], v0[b] = w, v
        if with_acc:
            alpha[b], a0[b] = al, ac
    if not with_vel:
        return TreePass(R, p)
    return TreePass(R, p, omega, v0, alpha if with_acc else None, a0 if with_acc else None, dof_w, dof_v)


def _apply_joint(mj, j, Rb, pb, qpos):
    """Apply joint ``j`` to the body frame (Rb, pb); return the new frame and its dofs.

    Each dof is (dof id, angular axis or column index of the final body rotation, linear axis, world-fixed,
    anchor in world).
    """
    jtype = int(mj.jnt_type[j])
    qa, da = int(mj.jnt_qposadr[j]), int(mj.jnt_dofadr[j])
    axis = clean(mj.jnt_axis[j])
    jnt_pos = _column(mj.jnt_pos[j])
    anchor = pb + ca.mtimes(Rb, jnt_pos)
    if jtype == _HINGE:
        axis_w = ca.mtimes(Rb, ca.DM(axis))
        Rb = ca.mtimes(Rb, axis_angle_sx(axis, qpos[qa] - _scalar(mj.qpos0[qa])))
        pb = anchor - ca.mtimes(Rb, jnt_pos)
        return Rb, pb, [(da, axis_w, ca.cross(anchor, axis_w), False, anchor)]
    if jtype == _SLIDE:
        axis_w = ca.mtimes(Rb, ca.DM(axis))
        pb = pb + axis_w * (qpos[qa] - _scalar(mj.qpos0[qa]))
        return Rb, pb, [(da, _ZERO3, axis_w, False, anchor)]
    if jtype == _BALL:
        Rb = ca.mtimes(Rb, quat_to_mat_sx(qpos[qa:qa + 4]))
        pb = anchor - ca.mtimes(Rb, jnt_pos)
        return Rb, pb, [(da + i, i, None, False, anchor) for i in range(3)]
    # free joint: position and orientation in the world frame
    pb = qpos[qa:qa + 3]
    Rb = quat_to_mat_sx(qpos[qa + 3:qa + 7])
    unit = np.eye(3)
    trans = [(da + i, _ZERO3, ca.DM(unit[:, i]), True, pb) for i in range(3)]
    return Rb, pb, trans + [(da + 3 + i, i, None, False, pb) for i in range(3)]


def _split_free(dofs):
    """A free joint's dofs as two groups (translations, rotations); other joints as one group."""
    if len(dofs) == 6:
        return [dofs[:3], dofs[3:]]
    return [dofs]


def _resolve_dof(Rb, d, axis_w, axis_v, fixed, anchor):
    """Ball and free rotational dofs turn about the axes of the final body orientation (MuJoCo's cdof)."""
    if isinstance(axis_w, int):
        axis_w = Rb[:, axis_w]
        axis_v = ca.cross(anchor, axis_w)
    return d, axis_w, axis_v, fixed


def body_inertia(mj: mujoco.MjModel, b: int):
    """Mass (kg), centre of mass in the body frame (m), inertia rotation and principal moments (kg·m²); the
    mass, centre and moments as SX in a symbolic twin."""
    return (_scalar(mj.body_mass[b]), _column(mj.body_ipos[b]), quat_to_mat(mj.body_iquat[b]),
            _column(mj.body_inertia[b]))


def inverse_dynamics(mj: mujoco.MjModel, qpos, qvel, qacc, external=None):
    """Generalized forces (nv SX; N·m for hinges, N for slides) that produce ``qacc`` at (qpos, qvel).

    ``external`` optionally maps body id -> spatial force (moment about the world origin, force; world frame)
    applied *to* that body by the environment (e.g. ground contact); it is subtracted, so the result is
    τ = M(q) q̈ + c(q, q̇) − Jᵀ f_ext, as ``mj_inverse`` computes with ``xfrc_applied``-style loads.
    """
    tp = forward_pass(mj, qpos, qvel, qacc)
    external = external or {}
    n_o, f_o = [_ZERO3] * mj.nbody, [_ZERO3] * mj.nbody
    for b in range(1, mj.nbody):
        n_b, f_b = _body_wrench(mj, b, tp)
        if b in external:
            n_ext, f_ext = external[b]
            n_b, f_b = n_b - n_ext, f_b - f_ext
        n_o[b], f_o[b] = n_b, f_b
    tau = [None] * mj.nv
    for b in range(mj.nbody - 1, 0, -1):
        for d in range(int(mj.body_dofadr[b]), int(mj.body_dofadr[b]) + int(mj.body_dofnum[b])):
            tau[d] = ca.dot(tp.dof_w[d], n_o[b]) + ca.dot(tp.dof_v[d], f_o[b])
        parent = int(mj.body_parentid[b])
        if parent > 0:
            n_o[parent] = n_o[parent] + n_o[b]
            f_o[parent] = f_o[parent] + f_o[b]
    for d, passive in passive_forces(mj, qpos, qvel).items():  # what the joints' springs and dampers supply
        tau[d] = tau[d] - passive
    return ca.vertcat(*tau) if tau else ca.SX(0, 1)


def passive_forces(mj: mujoco.MjModel, qpos, qvel) -> dict:
    """dof index -> MuJoCo's passive force of the hinge and slide joints with a stiffness or damping (N·m or N):
    −stiffness·(q − springref) − damping·q̇, as ``qfrc_passive`` (only those dofs: the SX of a model without
    springs is unchanged)."""
    forces = {}
    for j in range(mj.njnt):
        if int(mj.jnt_type[j]) not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            continue
        d, a = int(mj.jnt_dofadr[j]), int(mj.jnt_qposadr[j])
        stiffness, damping = float(mj.jnt_stiffness[j]), float(mj.dof_damping[d])
        if stiffness:
            forces[d] = forces.get(d, 0) - stiffness * (qpos[a] - float(mj.qpos_spring[a]))
        if damping:
            forces[d] = forces.get(d, 0) - damping * qvel[d]
    return forces


def _body_wrench(mj, b, tp: TreePass):
    """Spatial force (about the world origin, world frame) needed to give body ``b`` its acceleration."""
    mass, ipos, irot, inertia = body_inertia(mj, b)
    if _is_zero(mass) and _is_zero(inertia):
        return _ZERO3, _ZERO3
    R, w, al = tp.R[b], tp.omega[b], tp.alpha[b]
    c = tp.p[b] + ca.mtimes(R, ipos)
    v_c = tp.v0[b] + ca.cross(w, c)
    a_c = tp.a0[b] + ca.cross(al, c) + ca.cross(w, v_c)
    force = mass * a_c
    Ri = ca.mtimes(R, ca.DM(irot))
    w_i, al_i = ca.mtimes(Ri.T, w), ca.mtimes(Ri.T, al)
    inertia_i = inertia
    moment_c = ca.mtimes(Ri, inertia_i * al_i + ca.cross(w_i, inertia_i * w_i))
    return moment_c + ca.cross(c, force), force


def point_velocity(tp: TreePass, b: int, point_world):
    """Velocity (m/s, world) of the point of body ``b`` currently at ``point_world``."""
    return tp.v0[b] + ca.cross(tp.omega[b], point_world)


def point_position(tp: TreePass, b: int, point_body):
    """World position (m) of a point given in body ``b``'s frame."""
    return tp.p[b] + ca.mtimes(tp.R[b], ca.DM(clean(point_body)) if isinstance(point_body, (list, tuple, np.ndarray))
                               else point_body)
