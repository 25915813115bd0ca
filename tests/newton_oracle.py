"""Newton's second law for the whole body, computed independently of collocate's dynamics: MuJoCo's subtree centre of
mass (``mj_kinematics`` / ``mj_comPos``) of a motion, differentiated twice numerically, against gravity and the
plates' forces."""

from __future__ import annotations

import mujoco
import numpy as np


def lacking_force(model, times, q, qd, qdd, plates) -> np.ndarray:
    """(len(times), 3) N, ground frame: the force the motion (q, q̇, q̈ on ``times``, s) needs beyond ``plates``
    ((len(times), 3) N, the sum of the measured ground reaction forces): model mass × (COM acceleration − gravity)
    − plates. The COM acceleration is a second central difference (one-sided at the ends: leave those out)."""
    qpos = np.array(model.expansion_function.map(len(times))(q.T, qd.T, qdd.T)[0]).T
    mj = model.compile_fresh()
    data = mujoco.MjData(mj)
    com = np.zeros((len(times), 3))
    for k, qp in enumerate(qpos):
        data.qpos[:] = qp
        mujoco.mj_kinematics(mj, data)
        mujoco.mj_comPos(mj, data)
        com[k] = model.ground_rotation.T @ (data.subtree_com[0] - model.ground_origin)  # ground frame, m
    dt = float(np.diff(times).mean())
    accel = np.gradient(np.gradient(com, dt, axis=0), dt, axis=0)
    gravity = model.ground_rotation.T @ mj.opt.gravity
    return mj.body_subtreemass[0] * (accel - gravity) - plates
