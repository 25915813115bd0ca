"""Independent check of a solution with MuJoCo's own inverse dynamics.

At every mesh point, and at the midpoint between consecutive collocation points (states interpolated with the
scheme's polynomials: cubic Hermite for q and q̇, linear for q̈ and excitations), ``mujoco.mj_inverse`` (contacts
and constraints disabled) gives the generalized forces the motion needs; subtracting the solution's contact
forces (Jᵀf with ``mj_jac`` at each sphere's point of application) and actuator torques leaves the residual.
At the six pelvis coordinates that is the residual force (N) and moment (N·m) the model would need: near zero
at collocation points (constraint tolerance), the discretization error between them.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..conventions import PELVIS_ROTATIONS, PELVIS_TRANSLATIONS
from .schemes import midpoint_states


def residuals(model, q, u, a, e, floor_velocity=None) -> np.ndarray:
    """Residual generalized forces (points × nv, MuJoCo dof order; N·m or N) of states q, u, a, e."""
    mj = _oracle_model(model)
    data = mujoco.MjData(mj)
    expand = model.expansion_function.map(q.shape[0])
    qpos, qvel, qacc = (np.array(x).T for x in expand(q.T, u.T, a.T))
    forces, points = model.sphere_loads(q, u, floor_velocity)  # points × sphere × 3, ground frame
    ns = len(model.contact_spheres)
    R, p0 = model.ground_rotation, model.ground_origin
    bodies = [model.body_id(s.body) for s in model.contact_spheres]
    gear = np.zeros((mj.nv, len(model.actuators)))
    for j, act in enumerate(model.actuators):
        gear[mj.jnt_dofadr[mj.joint(act.coordinate).id], j] = act.optimal_force
    out = np.zeros((q.shape[0], mj.nv))
    jacp = np.zeros((3, mj.nv))
    for k in range(q.shape[0]):
        data.qpos[:], data.qvel[:], data.qacc[:] = qpos[k], qvel[k], qacc[k]
        mujoco.mj_inverse(mj, data)
        applied = gear @ e[k]
        for s in range(ns):
            mujoco.mj_jac(mj, data, jacp, None, p0 + R @ points[k, s], bodies[s])
            applied = applied + jacp.T @ (R @ forces[k, s])
        out[k] = data.qfrc_inverse - applied
    return out


def _oracle_model(model):
    mj = model.compile_fresh()
    mj.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT) | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return mj


def project_to_coordinates(model, q, r) -> np.ndarray:
    """Residuals on the independent coordinates (points × n): dependent rows added through the couplings' slopes."""
    dof = {c.name: c.dof_index for c in model.joints}
    out = np.array([r[:, c.dof_index] for c in model.coordinates]).T
    for c in model.couplings:
        i = model.coordinate_index(c.independent)
        out[:, i] += c.slope(q[:, i]) * r[:, dof[c.dependent]]
    return out


def _pelvis_norms(trans, rot) -> dict:
    """RMS over time and largest value of the pelvis residual force (N) and moment (N·m) vectors."""
    return {"pelvis_force_rms_n": float(np.sqrt(np.mean(np.sum(trans**2, axis=1)))),
            "pelvis_moment_rms_nm": float(np.sqrt(np.mean(np.sum(rot**2, axis=1)))),
            "pelvis_force_max_n": float(np.max(np.linalg.norm(trans, axis=1))),
            "pelvis_moment_max_nm": float(np.max(np.linalg.norm(rot, axis=1)))}


def _summarize(model, q, r) -> dict:
    mj_dof = {c.name: c.dof_index for c in model.joints}
    trans = r[:, [mj_dof[c] for c in PELVIS_TRANSLATIONS if c in mj_dof]]
    rot = r[:, [mj_dof[c] for c in PELVIS_ROTATIONS if c in mj_dof]]
    return {**_pelvis_norms(trans, rot),
            "largest_residual_per_coordinate": dict(zip(model.coordinate_names, np.max(
                np.abs(project_to_coordinates(model, q, r)), axis=0).tolist()))}


def trial_residuals(model, times, generalized_forces, body_weight_n: float, height_m: float) -> dict:
    """How dynamically consistent the trial itself is: the pelvis rows of its inverse dynamics with the measured
    ground reactions (``generalized_forces``: len(times) × n, coordinate order; N, N·m), which a simulation
    without residual actuators has to take out of its contact forces. RMS and largest force (N, and RMS in
    % body weight) and moment (N·m, and RMS in % BW·Ht), and per pelvis coordinate the RMS, the largest
    absolute value and its time (s)."""
    times, tau = np.asarray(times, float), np.asarray(generalized_forces, float)
    index = {name: i for i, name in enumerate(model.coordinate_names)}
    trans = tau[:, [index[c] for c in PELVIS_TRANSLATIONS if c in index]]
    rot = tau[:, [index[c] for c in PELVIS_ROTATIONS if c in index]]
    out = _pelvis_norms(trans, rot)
    out["pelvis_force_rms_pct_bw"] = 100 * out["pelvis_force_rms_n"] / body_weight_n
    out["pelvis_moment_rms_pct_bwht"] = 100 * out["pelvis_moment_rms_nm"] / (body_weight_n * height_m)
    out["per_coordinate"] = {
        name: {"rms": float(np.sqrt(np.mean(tau[:, index[name]] ** 2))),
               "max_abs": float(np.max(np.abs(tau[:, index[name]]))),
               "at_s": float(times[np.argmax(np.abs(tau[:, index[name]]))])}
        for name in PELVIS_TRANSLATIONS + PELVIS_ROTATIONS if name in index}
    out["method"] = "inverse dynamics of the trial (filtered IK, measured GRF) over the window; pelvis rows"
    return out


def consistency_check(solution) -> dict:
    """``{"mesh": {...}, "midpoint": {...}}`` pelvis residual RMS (N, N·m) and largest residual per coordinate,
    beyond the solution's prescribed loads (``dynamics.pelvis_loads``) where it has them."""
    model = solution.model
    mesh = solution.mesh
    belt = solution.floor_velocity
    r_mesh = residuals(model, solution.q[mesh], solution.u[mesh], solution.a[mesh], solution.e[mesh], belt)
    tm, qm, um, am, em = midpoint_states(solution.times, solution.q, solution.u, solution.a, solution.e)
    r_mid = residuals(model, qm, um, am, em, belt)
    method = "mujoco.mj_inverse minus contact Jᵀf (mj_jac) and actuator torques; pelvis rows"
    loads_mesh, loads_mid = solution.prescribed_loads(solution.times[mesh]), solution.prescribed_loads(tm)
    if loads_mesh is not None:
        dofs = [c.dof_index for c in model.coordinates]
        r_mesh[:, dofs] -= loads_mesh
        r_mid[:, dofs] -= loads_mid
        method += ", minus the prescribed pelvis loads (dynamics.pelvis_loads)"
    return {"mesh": _summarize(model, solution.q[mesh], r_mesh), "midpoint": _summarize(model, qm, r_mid),
            "method": method}


def describe_trial_residuals(residuals: dict, prescribed: bool = False) -> str:
    """One line: the trial's pelvis residual RMS (:func:`trial_residuals`) and what it means for the solve, whose
    dynamics have them as ``prescribed`` loads or not (``dynamics.pelvis_loads``)."""
    meaning = ("prescribed as known pelvis loads (dynamics.pelvis_loads: trial_residuals)" if prescribed else
               "with no residual actuators the simulated ground reactions must supply them")
    return (f"trial inverse dynamics: pelvis residuals {residuals['pelvis_force_rms_n']:.0f} N "
            f"({residuals['pelvis_force_rms_pct_bw']:.1f} % BW), {residuals['pelvis_moment_rms_nm']:.0f} N·m "
            f"({residuals['pelvis_moment_rms_pct_bwht']:.1f} % BW·Ht) RMS over the window; {meaning}")
