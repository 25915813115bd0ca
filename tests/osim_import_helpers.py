"""Test helpers for the .osim importer: an IK-file reader (numpy only), MuJoCo evaluation of an imported model
(directly on the compiled arrays, independent of collocate's model layer; only the exact coupling splines stored in the
MJCF are evaluated by collocate.model.couplings.PiecewiseCubic) and the OpenSim oracle script."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from collocate.model.couplings import SPLINE_PREFIX, PiecewiseCubic

# (model, IK file) per dataset, relative to shared/data
DATASETS = {
    "gait2392": ("gait2392_subject01/models/subject01_simbody.osim", "gait2392_subject01/subject01_walk1_ik.mot"),
    "rajagopal": ("rajagopal_walk/moco_example3DWalking/subject_walk_scaled.osim",
                  "rajagopal_walk/moco_example3DWalking/coordinates.sto"),
    "opencap": ("opencap_subject4/Models/optimized_scale_and_markers.osim", "opencap_subject4/IK/walking1_ik.mot"),
    "rcnl": ("rcnl_knee_oa/models/Full_Body_Walking_Model-Post_JMP.osim",
             "rcnl_knee_oa/experimental/Trial12_Gait_IK_results_filtered.mot"),
}


def read_ik(path: Path, frames: int) -> tuple[bool, dict[str, np.ndarray]]:
    """(in degrees?, {coordinate: values at ``frames`` evenly spaced rows}); full-path labels shortened."""
    lines = Path(path).read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    degrees = any(line.strip().lower().replace(" ", "") == "indegrees=yes" for line in lines[:end])
    labels = lines[end + 1].split("\t")
    values = np.atleast_2d(np.genfromtxt(lines[end + 2:], dtype=float, delimiter="\t"))
    rows = np.linspace(0, values.shape[0] - 1, frames).round().astype(int)
    out = {}
    for j, label in enumerate(labels):
        label = label.strip()
        if label.startswith("/"):
            parts = label.split("/")
            if parts[-1] != "value":
                continue
            label = parts[-2]
        if label != "time":
            out[label] = values[rows, j]
    return degrees, out


class MjEvaluator:
    """Kinematics and inverse dynamics of an MJCF on MuJoCo's compiled arrays, dependent joints from the
    compiled ``polycoef`` equalities (or the exact coupling splines stored beside them) by the chain rule, results
    in the ground frame."""

    def __init__(self, xml: str):
        self.m = mujoco.MjModel.from_xml_string(xml)
        self.d = mujoco.MjData(self.m)
        m = self.m
        self.joint = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j): j for j in range(m.njnt)}
        self.couplings = []  # (dependent joint id, independent joint id, a0..a4, exact spline or None)
        for e in range(m.neq):
            if m.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT:
                dep = m.eq_obj1id[e]
                k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC,
                                      SPLINE_PREFIX + mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, dep))
                spline = None if k < 0 else PiecewiseCubic.from_data(
                    m.numeric_data[m.numeric_adr[k]:m.numeric_adr[k] + m.numeric_size[k]])
                self.couplings.append((dep, m.eq_obj2id[e], m.eq_data[e, :5].copy(), spline))
        self.dependent = {c[0] for c in self.couplings}
        self.independent = [n for n, j in self.joint.items() if j not in self.dependent]
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "ground")
        mujoco.mj_kinematics(m, self.d)
        self.R_ground, self.p_ground = self.d.xmat[g].reshape(3, 3).copy(), self.d.xpos[g].copy()

    def _set(self, q: dict, qd: dict | None = None, qdd: dict | None = None):
        m, d = self.m, self.d
        d.qpos[:] = m.qpos0
        d.qvel[:] = 0
        d.qacc[:] = 0
        for name in self.independent:
            j = self.joint[name]
            d.qpos[m.jnt_qposadr[j]] = q[name]
            if qd is not None:
                d.qvel[m.jnt_dofadr[j]] = qd[name]
                d.qacc[m.jnt_dofadr[j]] = qdd[name]
        for coupling in self.couplings:
            dep, ind = coupling[:2]
            f0, f1, f2 = self._coupling(coupling)
            xd, xdd = d.qvel[m.jnt_dofadr[ind]], d.qacc[m.jnt_dofadr[ind]]
            d.qpos[m.jnt_qposadr[dep]] = f0
            d.qvel[m.jnt_dofadr[dep]] = f1 * xd
            d.qacc[m.jnt_dofadr[dep]] = f2 * xd**2 + f1 * xdd

    def _coupling(self, coupling) -> tuple[float, float, float]:
        """The dependent joint's value and its first two derivatives by the independent at the current qpos."""
        m, d = self.m, self.d
        dep, ind, a, spline = coupling
        x = d.qpos[m.jnt_qposadr[ind]]
        if spline is not None:
            return tuple(float(spline.derivative(np.array(x), k)) for k in range(3))
        p = np.polynomial.Polynomial(a)
        dx = x - m.qpos0[m.jnt_qposadr[ind]]
        return m.qpos0[m.jnt_qposadr[dep]] + p(dx), p.deriv(1)(dx), p.deriv(2)(dx)

    def to_ground(self, p_world: np.ndarray) -> np.ndarray:
        return (p_world - self.p_ground) @ self.R_ground

    def positions(self, q: dict) -> tuple[dict, dict]:
        """({body: origin}, {site: position}) in the ground frame (m)."""
        self._set(q)
        mujoco.mj_kinematics(self.m, self.d)
        m = self.m
        bodies = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b): self.to_ground(self.d.xpos[b])
                  for b in range(1, m.nbody)}
        sites = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, s): self.to_ground(self.d.site_xpos[s])
                 for s in range(m.nsite)}
        return bodies, sites

    def inverse_dynamics(self, q: dict, qd: dict, qdd: dict) -> dict:
        """Generalized forces (N·m / N) on the independent joints, dependent ones projected (no contact,
        no constraint forces)."""
        m, d = self.m, self.d
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT | mujoco.mjtDisableBit.mjDSBL_CONTACT
        self._set(q, qd, qdd)
        mujoco.mj_inverse(m, d)
        tau = {name: d.qfrc_inverse[m.jnt_dofadr[j]] for name, j in self.joint.items()}
        for coupling in self.couplings:
            dep, ind = coupling[:2]
            slope = self._coupling(coupling)[1]
            tau[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, ind)] += slope * d.qfrc_inverse[m.jnt_dofadr[dep]]
        return {n: tau[n] for n in self.independent}


# Runs in the OpenSim subprocess: inputs model (path), degrees (bool), q {coord: [frames]}, qd/qdd {coord: [frames]}
ORACLE_SCRIPT = r"""
model = opensim.Model(inputs["model"])
model.updForceSet().clearAndDestroy()
cs = model.getCoordinateSet()
for i in range(cs.getSize()):
    cs.get(i).set_locked(False)
state = model.initSystem()
names = [cs.get(i).getName() for i in range(cs.getSize())]
couplers = []
for i in range(model.getConstraintSet().getSize()):
    c = opensim.CoordinateCouplerConstraint.safeDownCast(model.getConstraintSet().get(i))
    if c is not None:
        couplers.append((c.getIndependentCoordinateNames().get(0), c.getDependentCoordinateName(), c.getFunction(),
                         opensim.PropertyHelper.getValueDouble(c.getPropertyByName("scale_factor"))))
frames = len(next(iter(inputs["q"].values())))
q_used = {n: [] for n in names}
out = {"bodies": [], "markers": [], "tau": [], "q": q_used}
bodies = [model.getBodySet().get(i) for i in range(model.getBodySet().getSize())]
markers = [model.getMarkerSet().get(i) for i in range(model.getMarkerSet().getSize())]
uindex = {}  # mobility (u) index of each coordinate: probe with a unit speed
for n in names:
    state.updU().setToZero()
    cs.get(n).setSpeedValue(state, 1.0)
    u_now = [state.getU().get(i) for i in range(state.getNU())]
    uindex[n] = int(np.argmax(u_now))
    assert abs(u_now[uindex[n]] - 1.0) < 1e-12 and sum(abs(x) for x in u_now) == 1.0
for k in range(frames):
    q, u, udot = {}, {}, {}
    for n in names:
        c = cs.get(n)
        v = inputs["q"][n][k] if n in inputs["q"] else c.getDefaultValue()
        if n in inputs["q"] and inputs["degrees"] and c.getMotionType() == 1:  # Rotational
            v = np.deg2rad(v)
        q[n], u[n], udot[n] = v, inputs["qd"].get(n, [0.0] * frames)[k], inputs["qdd"].get(n, [0.0] * frames)[k]
    for ind, dep, f, s in couplers:
        x = opensim.Vector(1, q[ind])
        d1 = s * f.calcDerivative(opensim.StdVectorInt([0]), x)
        d2 = s * f.calcDerivative(opensim.StdVectorInt([0, 0]), x)
        q[dep] = s * f.calcValue(x)
        u[dep] = d1 * u[ind]
        udot[dep] = d2 * u[ind] ** 2 + d1 * udot[ind]
    for n in names:
        cs.get(n).setValue(state, q[n], False)
        cs.get(n).setSpeedValue(state, u[n])
        q_used[n].append(q[n])
    model.realizeVelocity(state)
    out["bodies"].append({b.getName(): [b.getPositionInGround(state).get(i) for i in range(3)] for b in bodies})
    out["markers"].append({m.getName(): [m.getLocationInGround(state).get(i) for i in range(3)] for m in markers})
    ud = opensim.Vector(state.getNU(), 0.0)
    for n in names:
        ud.set(uindex[n], udot[n])
    tau = opensim.InverseDynamicsSolver(model).solve(state, ud)
    out["tau"].append({n: tau.get(uindex[n]) for n in names})
out["couplers"] = [(ind, dep) for ind, dep, _, _ in couplers]
emit(out)
sys.stdout.flush()
import os
os._exit(0)  # skip interpreter teardown: swig prints leak warnings on stdout
"""


def without_knee_frontal(osim_text: str) -> str:
    """The RCNL model with its (locked, zero) ``knee_frontal_{r,l}`` coordinates removed from the knee
    CustomJoints (rotation2 → Constant 0), leaving one coordinate per knee.

    Why: OpenSim's inverse dynamics of the two-coordinate knee CustomJoint disagrees with the
    finite-difference second derivative of its own kinematics under knee velocity (up to ≈1.3 N on
    pelvis_tx at 1.5 rad/s knee speeds), while positions and velocities agree to 1e-12; MuJoCo's ID matches
    its finite differences. With one coordinate per knee, OpenSim and MuJoCo agree to ≈0.1 N·m.
    """
    s = osim_text
    for side in "rl":
        start = s.index(f'<Coordinate name="knee_frontal_{side}">')
        s = s[:start] + s[s.index("</Coordinate>", start) + len("</Coordinate>"):]
        joint = s.index(f'<CustomJoint name="knee_{side}">')
        axis = s.index('<TransformAxis name="rotation2">', joint)
        end = s.index("</TransformAxis>", axis)
        block = s[axis:end].replace(f"<coordinates>knee_frontal_{side}</coordinates>", "<coordinates></coordinates>")
        a, b = block.index("<LinearFunction"), block.index("</LinearFunction>") + len("</LinearFunction>")
        s = s[:axis] + block[:a] + '<Constant name="function"><value>0</value></Constant>' + block[b:] + s[end:]
    return s
