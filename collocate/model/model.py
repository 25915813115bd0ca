"""The model description: an MJCF compiled by MuJoCo, read into an immutable :class:`Model` (coordinates,
couplings, actuators, bodies, sites, contact spheres), plus CasADi functions of its dynamics and NumPy wrappers.

Conventions (``docs/mjcf-conventions.md``): inputs and outputs are in the OpenSim **ground** frame (Y up) —
the frame of the fixed body named ``ground`` when the model has one, else MuJoCo's world frame. Coordinates
are the independent hinge (rad) and slide (m) joints, in MuJoCo joint order; coupled (dependent) joints follow
from them by their couplings (``polycoef`` polynomials, or the exact splines of :mod:`collocate.model.couplings`).

Like ``mjModel`` / ``pinocchio.Model``, a Model is a description: CasADi functions are built from it on
first use and cached; the numeric evaluations keep no state between calls.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import mujoco
import numpy as np

from . import dynamics
from .contact import ContactSphere, sphere_contact
from ..conventions import SIDES
from .couplings import SPLINE_PREFIX, Coupling, PiecewiseCubic
from ..errors import ModelError, display_path
from .spatial import clean, quat_to_mat

CONTACT_PREFIX = "contact_"
CONTACT_PARAMETERS = ("stiffness", "dissipation", "static_friction", "dynamic_friction", "viscous_friction",
                      "transition_velocity")
_HINGE, _SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
_JOINT_TYPE_NAMES = {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_BALL): "ball"}


@dataclass(frozen=True)
class Coordinate:
    """A scalar joint: ``kind`` 'hinge' (value in rad) or 'slide' (m); ``range`` in the same unit or None."""

    name: str
    kind: str
    range: tuple[float, float] | None
    joint_id: int
    qpos_index: int
    dof_index: int


@dataclass(frozen=True)
class Actuator:
    """An ideal torque actuator on one coordinate: torque = excitation × optimal_force (N·m, or N on slides)."""

    name: str
    coordinate: str
    optimal_force: float


class Model:
    """Immutable description of a compiled MJCF model. Build with :func:`load_model`."""

    def __init__(self, mjmodel: mujoco.MjModel, source: str | os.PathLike | None = None, xml: str | None = None,
                 origin: str | os.PathLike | None = None):
        self._mj = mjmodel
        self.source = None if source is None else os.fspath(source)
        self.xml = xml  # the MJCF text when the model was loaded from a string
        #: the file the model came from: its MJCF file, or the .osim (or MJCF) its text was made from; None for text
        self.origin = os.fspath(origin) if origin is not None else self.source
        self.joints = _scalar_joints(mjmodel, self.source)
        self.couplings = _couplings(mjmodel, self.joints, self.source)
        dependent = {c.dependent for c in self.couplings}
        self.coordinates = tuple(c for c in self.joints if c.name not in dependent)
        self.actuators = _actuators(mjmodel, self.source)
        self.body_names = tuple(mujoco.mj_id2name(mjmodel, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
                                for b in range(mjmodel.nbody))
        self.site_names = tuple(mujoco.mj_id2name(mjmodel, mujoco.mjtObj.mjOBJ_SITE, s) or f"site{s}"
                                for s in range(mjmodel.nsite))
        self.contact_spheres = _contact_spheres(mjmodel, self.body_names, self.source)
        self.ground_rotation, self.ground_origin = _ground_frame(mjmodel)
        self.floor_point, self.floor_normal = _floor(mjmodel)
        self.total_mass = float(mujoco.mj_getTotalmass(mjmodel))

    # ---- description -------------------------------------------------------------------------------
    @property
    def mjmodel(self) -> mujoco.MjModel:
        """The compiled MuJoCo model (treat as read-only)."""
        return self._mj

    def compile_fresh(self) -> mujoco.MjModel:
        """A new, independent compile of the same MJCF (e.g. for an oracle whose options may be changed)."""
        if self.xml is not None:
            return mujoco.MjModel.from_xml_string(self.xml)
        return mujoco.MjModel.from_xml_path(self.source)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Independent coordinates, in MuJoCo joint order."""
        return tuple(c.name for c in self.coordinates)

    @property
    def n(self) -> int:
        """Number of independent coordinates."""
        return len(self.coordinates)

    def coordinate_index(self, name: str) -> int:
        """Position of an independent coordinate in :attr:`coordinate_names`."""
        try:
            return self.coordinate_names.index(name)
        except ValueError:
            raise ModelError(f"no independent coordinate named '{name}'", self.source) from None

    def body_id(self, name: str) -> int:
        """MuJoCo id of a body."""
        try:
            return self.body_names.index(name)
        except ValueError:
            raise ModelError(f"no body named '{name}'", self.source) from None

    def __repr__(self) -> str:
        name = display_path(self.origin) if self.origin else "<string>"
        if self.source is None and name.lower().endswith(".osim"):
            name += ", imported"
        return (f"Model({name}: {self.n} coordinates, {len(self.couplings)} couplings, {len(self.actuators)} "
                f"actuators, {len(self.contact_spheres)} contact spheres, {self.total_mass:.2f} kg)")

    # ---- symbolic building blocks ------------------------------------------------------------------
    def expand(self, q, qd=None, qdd=None):
        """MuJoCo (qpos, qvel, qacc) from independent (q, q̇, q̈), dependent joints by the chain rule."""
        by_name = {c.name: i for i, c in enumerate(self.coordinates)}
        coupling = {c.dependent: c for c in self.couplings}
        qpos, qvel, qacc = [None] * self._mj.nq, [None] * self._mj.nv, [None] * self._mj.nv
        for joint in self.joints:
            if joint.name in by_name:
                i = by_name[joint.name]
                qpos[joint.qpos_index] = q[i]
                if qd is not None:
                    qvel[joint.dof_index] = qd[i]
                if qdd is not None:
                    qacc[joint.dof_index] = qdd[i]
                continue
            c = coupling[joint.name]
            i = by_name[c.independent]
            qpos[joint.qpos_index] = c.value(q[i])
            if qd is not None:
                qvel[joint.dof_index] = c.slope(q[i]) * qd[i]
            if qdd is not None:
                qacc[joint.dof_index] = c.curvature(q[i]) * qd[i] ** 2 + c.slope(q[i]) * qdd[i]
        pack = ca.vertcat
        return pack(*qpos), (pack(*qvel) if qd is not None else None), (pack(*qacc) if qdd is not None else None)

    def project(self, q, tau_full):
        """Generalized forces on the independent coordinates from MuJoCo's per-dof forces (virtual work)."""
        by_name = {c.name: i for i, c in enumerate(self.coordinates)}
        joint = {j.name: j for j in self.joints}
        tau = [tau_full[c.dof_index] for c in self.coordinates]
        for c in self.couplings:
            i = by_name[c.independent]
            tau[i] = tau[i] + c.slope(q[i]) * tau_full[joint[c.dependent].dof_index]
        return ca.vertcat(*tau)

    def to_world(self, point_ground):
        """A ground-frame point (m) in MuJoCo's world frame."""
        return ca.DM(self.ground_origin) + ca.mtimes(ca.DM(self.ground_rotation), point_ground)

    def to_ground(self, point_world):
        """A world-frame point (m) in the ground frame."""
        return ca.mtimes(ca.DM(self.ground_rotation).T, point_world - ca.DM(self.ground_origin))

    def rotate_to_ground(self, vector_world):
        """A world-frame vector (force, velocity, moment) in ground-frame components."""
        return ca.mtimes(ca.DM(self.ground_rotation).T, vector_world)

    def rotate_to_world(self, vector_ground):
        """A ground-frame vector in world-frame components."""
        return ca.mtimes(ca.DM(self.ground_rotation), vector_ground)

    def tree(self, q, qd=None, qdd=None) -> dynamics.TreePass:
        """One symbolic forward pass (world frame) at independent (q, q̇, q̈)."""
        qpos, qvel, qacc = self.expand(q, qd, qdd)
        return dynamics.forward_pass(self._mj, qpos, qvel, qacc)

    def contact_loads(self, tp: dynamics.TreePass, floor_velocity=None, positions=None):
        """Per sphere: force on the foot (N) and point of application (m), world frame; from a velocity pass.

        ``floor_velocity``: velocity of the floor surface (m/s, ground frame), e.g. a treadmill belt; None = at rest.
        ``positions``: sphere centres in their body frames (3 x nsphere, m; may be symbolic) instead of the model's.
        """
        plane_point, plane_normal = ca.DM(self.floor_point), ca.DM(self.floor_normal)
        belt = None if floor_velocity is None else self.rotate_to_world(floor_velocity)
        loads = []
        for k, s in enumerate(self.contact_spheres):
            b = self.body_id(s.body)
            centre = dynamics.point_position(tp, b, np.asarray(s.position) if positions is None else positions[:, k])
            loads.append(sphere_contact(s, centre, lambda x, b=b: dynamics.point_velocity(tp, b, x),
                                        plane_point, plane_normal, belt))
        return loads

    def _external_from_ground_wrenches(self, wrench):
        """Body wrenches given as a 6 x nbody matrix (moment about the ground origin N·m, force N; ground frame)."""
        external = {}
        for b in range(1, self._mj.nbody):
            moment_g, force_g = wrench[0:3, b], wrench[3:6, b]
            force_w = self.rotate_to_world(force_g)
            moment_w = self.rotate_to_world(moment_g) + ca.cross(ca.DM(self.ground_origin), force_w)
            external[b] = (moment_w, force_w)
        return external

    # ---- CasADi functions (built once, cached) -----------------------------------------------------
    def _symbols(self):
        n = self.n
        return ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)

    @functools.cached_property
    def inverse_dynamics_function(self) -> ca.Function:
        """τ(q, q̇, q̈, W): generalized forces on the independent coordinates (N·m or N).

        ``W`` (6 x nbody) holds the external wrench on each body: moment about the ground origin (N·m) then
        force (N), ground frame (column 0, the world body, is ignored).
        """
        q, qd, qdd = self._symbols()
        wrench = ca.SX.sym("wrench", 6, self._mj.nbody)
        qpos, qvel, qacc = self.expand(q, qd, qdd)
        tau = dynamics.inverse_dynamics(self._mj, qpos, qvel, qacc, self._external_from_ground_wrenches(wrench))
        return ca.Function("inverse_dynamics", [q, qd, qdd, wrench], [self.project(q, tau)],
                           ["q", "qd", "qdd", "wrench"], ["tau"])

    @functools.cached_property
    def dynamics_residual_function(self) -> ca.Function:
        """τ(q, q̇, q̈, v_floor) with the foot–ground contact forces applied: what actuators must supply (N·m / N).

        ``v_floor`` (3,): velocity of the floor surface (m/s, ground frame; a treadmill belt, else zeros).
        """
        q, qd, qdd, v_floor = self._symbols_with_floor()
        tau = self.point_dynamics(q, qd, qdd, v_floor)[0]
        return ca.Function("dynamics_residual", [q, qd, qdd, v_floor], [tau], ["q", "qd", "qdd", "v_floor"],
                           ["tau"])

    @functools.cached_property
    def point_dynamics_function(self) -> ca.Function:
        """Everything a collocation point needs from one forward pass, at (q, q̇, q̈, v_floor, spheres):
        ``tau`` as :attr:`dynamics_residual_function`; per foot (columns in the order of :attr:`feet`, ground
        frame) the total contact force ``foot_force`` (3 x nfeet, N) and its moment about the ground origin
        ``foot_moment`` (3 x nfeet, N·m). ``spheres``: the sphere centres (3 x nsphere, m, body frames;
        :attr:`sphere_positions` for the model's own), so that one function serves every calibration."""
        q, qd, qdd, v_floor = self._symbols_with_floor()
        spheres = ca.SX.sym("spheres", 3, len(self.contact_spheres))
        outputs = ca.cse(list(self.point_dynamics(q, qd, qdd, v_floor, spheres)))  # shared subexpressions once
        return ca.Function("point_dynamics", [q, qd, qdd, v_floor, spheres], outputs,
                           ["q", "qd", "qdd", "v_floor", "spheres"],
                           ["tau", "foot_force", "foot_moment"])

    @property
    def sphere_positions(self) -> np.ndarray:
        """Contact sphere centres in their body frames (3 x nsphere, m)."""
        return np.array([s.position for s in self.contact_spheres], float).reshape(-1, 3).T

    def _symbols_with_floor(self):
        return (*self._symbols(), ca.SX.sym("v_floor", 3))

    @property
    def feet(self) -> tuple[str, ...]:
        """The feet with contact spheres, 'right' then 'left'."""
        return tuple(side for side in SIDES if side in self.sphere_feet)

    @property
    def sphere_feet(self) -> tuple[str | None, ...]:
        """The foot ('right' | 'left', by the body name's _r/_l suffix; else None) of each contact sphere."""
        return tuple("right" if s.body.endswith("_r") else "left" if s.body.endswith("_l") else None
                     for s in self.contact_spheres)

    def point_dynamics(self, q, qd, qdd, v_floor, spheres=None):
        """The expressions of :attr:`point_dynamics_function` (tau, foot_force, foot_moment) at SX arguments."""
        qpos, qvel, qacc = self.expand(q, qd, qdd)
        tp = dynamics.forward_pass(self._mj, qpos, qvel, qacc)
        loads = self.contact_loads(tp, v_floor, spheres)
        external = {}
        for s, (force, point) in zip(self.contact_spheres, loads):
            b = self.body_id(s.body)
            n, f = external.get(b, (0, 0))
            external[b] = (n + ca.cross(point, force), f + force)
        tau = self.project(q, dynamics.inverse_dynamics(self._mj, qpos, qvel, qacc, external))
        forces, moments = [], []
        for side in self.feet:
            mine = [(f, p) for foot, (f, p) in zip(self.sphere_feet, loads) if foot == side]
            forces.append(self.rotate_to_ground(sum((f for f, _ in mine), ca.SX.zeros(3))))
            moments.append(sum((ca.cross(self.to_ground(p), self.rotate_to_ground(f)) for f, p in mine),
                               ca.SX.zeros(3)))
        return (tau, *(ca.horzcat(*x) if x else ca.SX(3, 0) for x in (forces, moments)))

    @functools.cached_property
    def expansion_function(self) -> ca.Function:
        """MuJoCo's full (qpos, qvel, qacc) from independent (q, q̇, q̈): dependent joints by their couplings."""
        q, qd, qdd = self._symbols()
        qpos, qvel, qacc = self.expand(q, qd, qdd)
        return ca.Function("expand", [q, qd, qdd], [qpos, qvel, qacc], ["q", "qd", "qdd"], ["qpos", "qvel", "qacc"])

    @functools.cached_property
    def contact_function(self) -> ca.Function:
        """Per-sphere forces on the feet (3 x nsphere, N) and application points (3 x nsphere, m), ground frame,
        at (q, q̇, v_floor, spheres); ``spheres``: the sphere centres (3 x nsphere, m, body frames;
        :attr:`sphere_positions` for the model's own)."""
        q, qd, _, v_floor = self._symbols_with_floor()
        spheres = ca.SX.sym("spheres", 3, len(self.contact_spheres))
        loads = self.contact_loads(self.tree(q, qd), v_floor, spheres)
        forces = [self.rotate_to_ground(f) for f, _ in loads]
        points = [self.to_ground(p) for _, p in loads]
        return ca.Function("contact", [q, qd, v_floor, spheres], [ca.horzcat(*forces), ca.horzcat(*points)],
                           ["q", "qd", "v_floor", "spheres"], ["force", "point"])

    @functools.cached_property
    def kinematics_function(self) -> ca.Function:
        """Body origins (3 x nbody, m), body rotations (9 x nbody, row-major, ground←body) and sites (3 x nsite)."""
        q, _, _ = self._symbols()
        return ca.Function("kinematics", [q], list(self.kinematics(q)), ["q"],
                           ["body_origin", "body_rotation", "site_position"])

    def kinematics(self, q):
        """The expressions of :attr:`kinematics_function` at SX coordinates ``q`` (what a goal's integrand uses, so
        that a model family's symbolic twin keeps its constants symbolic)."""
        tp = self.tree(q)
        R_g = ca.DM(self.ground_rotation).T
        origins = [self.to_ground(tp.p[b]) for b in range(self._mj.nbody)]
        rotations = [ca.reshape(ca.mtimes(R_g, tp.R[b]).T, 9, 1) for b in range(self._mj.nbody)]
        sites = [self.to_ground(dynamics.point_position(tp, int(self._mj.site_bodyid[s]), self._mj.site_pos[s]))
                 for s in range(self._mj.nsite)]
        return ca.horzcat(*origins), ca.horzcat(*rotations), ca.horzcat(*sites) if sites else ca.SX(3, 0)

    def point_function(self, body: str, point_body) -> ca.Function:
        """Position (m), velocity (m/s) and Jacobian d(velocity)/d(q̇) of a body-fixed point, ground frame."""
        q, qd, _ = self._symbols()
        b = self.body_id(body)
        tp = self.tree(q, qd)
        x = dynamics.point_position(tp, b, np.asarray(point_body, dtype=float))
        v = self.rotate_to_ground(dynamics.point_velocity(tp, b, x))
        return ca.Function(f"point_{body}", [q, qd], [self.to_ground(x), v, ca.jacobian(v, qd)],
                           ["q", "qd"], ["position", "velocity", "jacobian"])

    # ---- NumPy wrappers ----------------------------------------------------------------------------
    def inverse_dynamics(self, q, qd, qdd, wrenches: dict | None = None) -> np.ndarray:
        """Generalized forces (N·m / N) on :attr:`coordinate_names` for one state (n,) or many (N, n).

        ``wrenches`` maps body name -> (6,) or (N, 6): moment about the ground origin (N·m) then force (N),
        ground frame, applied to the body (see :func:`point_load`). Without it: no external loads.
        """
        single = np.ndim(q) == 1
        q, qd, qdd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qdd))
        frames = q.shape[0]
        self._check_width(q, qd, qdd)
        wrench = np.zeros((frames, 6, self._mj.nbody))
        for name, w in (wrenches or {}).items():
            wrench[:, :, self.body_id(name)] = np.broadcast_to(np.asarray(w, dtype=float), (frames, 6))
        fn = self.inverse_dynamics_function.map(frames)
        tau = fn(q.T, qd.T, qdd.T, ca.horzcat(*[ca.DM(w) for w in wrench]))
        tau = np.array(tau).T
        return tau[0] if single else tau

    def sphere_loads(self, q, qd, floor_velocity=None) -> tuple[np.ndarray, np.ndarray]:
        """Contact force on each sphere's foot (N) and its point of application (m), ground frame, for states
        q, q̇ of shape (N, n): two arrays of shape (N, nsphere, 3). ``floor_velocity`` (3,) m/s, ground frame."""
        q, qd = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(qd, float))
        frames, ns = q.shape[0], len(self.contact_spheres)
        v_floor = np.zeros(3) if floor_velocity is None else np.asarray(floor_velocity, float)
        forces, points = self.contact_function.map(frames)(q.T, qd.T, np.tile(v_floor[:, None], frames),
                                                           np.tile(self.sphere_positions, frames))
        # mapped outputs stand side by side: column = frame·nsphere + sphere
        return tuple(np.array(x).reshape(3, frames, ns).transpose(1, 2, 0) for x in (forces, points))

    def body_origins(self, q) -> dict[str, np.ndarray]:
        """Ground-frame origin (m) of every body at one configuration."""
        origins = np.array(self.kinematics_function(np.asarray(q, dtype=float))[0])
        return {name: origins[:, b] for b, name in enumerate(self.body_names)}

    def site_positions(self, q) -> dict[str, np.ndarray]:
        """Ground-frame position (m) of every site (e.g. markers) at one configuration."""
        sites = np.array(self.kinematics_function(np.asarray(q, dtype=float))[2])
        return {name: sites[:, s] for s, name in enumerate(self.site_names)}

    def _check_width(self, *arrays):
        for a in arrays:
            if a.shape[-1] != self.n:
                raise ModelError(f"expected {self.n} values per state (one per coordinate: "
                                 f"{', '.join(self.coordinate_names[:3])}, ...), got {a.shape[-1]}", self.source)


def point_load(point, force, free_moment=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Wrench (moment about the ground origin, force) of ``force`` (N) at ``point`` (m) plus a free moment (N·m).

    All ground frame; arrays of shape (3,) or (N, 3). The result has shape (6,) or (N, 6).
    """
    point, force, free_moment = (np.asarray(a, dtype=float) for a in (point, force, free_moment))
    return np.concatenate([np.cross(point, force) + free_moment, force], axis=-1)


def load_model(source: str | os.PathLike, origin: str | os.PathLike | None = None) -> Model:
    """Compile an MJCF file (path) or MJCF text (a string starting with '<') into a :class:`Model`; ``origin``:
    the file the text was made from (an imported .osim), named by ``repr``. An OpenSim model (.osim) is an error
    that says how to import it."""
    text = os.fspath(source)
    if isinstance(source, str) and text.lstrip().startswith("<"):
        path = None
        loader = lambda: mujoco.MjModel.from_xml_string(text)  # noqa: E731
    else:
        path = Path(text)
        if not path.is_file():
            raise ModelError("model file not found", path)
        if path.suffix.lower() == ".osim":
            raise ModelError(_osim_hint(path), path)
        loader = lambda: mujoco.MjModel.from_xml_path(str(path))  # noqa: E731
    try:
        mj = loader()
    except ValueError as exc:  # MuJoCo reports compile errors as ValueError with element and line
        message = " ".join(str(exc).split())
        if "OpenSimDocument" in message:
            raise ModelError(_osim_hint(path), path) from None
        raise ModelError(f"MJCF does not compile: {message}", path) from None
    return Model(mj, path, text if path is None else None, origin)


def _osim_hint(path: Path | None) -> str:
    """How to use an OpenSim model where an MJCF is expected."""
    name = path.name if path is not None else "MODEL.osim"
    output = "MODEL.xml" if path is None else f"{path.stem}_mjcf.xml" if path.suffix.lower() == ".xml" \
        else f"{path.stem}.xml"
    return (f"an OpenSim model, not an MJCF: import it with `collocate import-osim {name} -o {output} "
            "[--add-knee-dofs]`, or give the .osim to `collocate solve` (the problem file's model) or "
            "`collocate baseline --model`, which import it on the fly")


# ---- readers of the compiled arrays --------------------------------------------------------------------
def _name(mj, obj, i, fallback):
    return mujoco.mj_id2name(mj, obj, i) or f"{fallback}{i}"


def _scalar_joints(mj, source) -> tuple[Coordinate, ...]:
    joints = []
    for j in range(mj.njnt):
        name = _name(mj, mujoco.mjtObj.mjOBJ_JOINT, j, "joint")
        jtype = int(mj.jnt_type[j])
        if jtype not in (_HINGE, _SLIDE):
            raise ModelError(f"joint is a {_JOINT_TYPE_NAMES[jtype]} joint; collocate's coordinates are hinge "
                             "(rad) and slide (m) joints — use three hinges (and three slides) instead",
                             source, f"<joint name='{name}'>")
        limited = bool(mj.jnt_limited[j])
        joints.append(Coordinate(name, "hinge" if jtype == _HINGE else "slide",
                                 tuple(float(v) for v in mj.jnt_range[j]) if limited else None,
                                 j, int(mj.jnt_qposadr[j]), int(mj.jnt_dofadr[j])))
    return tuple(joints)


def _couplings(mj, joints, source) -> tuple[Coupling, ...]:
    by_id = {j.joint_id: j for j in joints}
    couplings = []
    for e in range(mj.neq):
        if not mj.eq_active0[e]:
            continue
        where = f"<equality> element {e} ('{_name(mj, mujoco.mjtObj.mjOBJ_EQUALITY, e, 'equality')}')"
        if int(mj.eq_type[e]) != int(mujoco.mjtEq.mjEQ_JOINT):
            raise ModelError("only joint equalities (polycoef couplings) are supported", source, where)
        dep, ind = int(mj.eq_obj1id[e]), int(mj.eq_obj2id[e])
        if ind < 0:
            raise ModelError("a joint equality needs joint2 (the independent coordinate)", source, where)
        d, i = by_id[dep], by_id[ind]
        couplings.append(Coupling(d.name, i.name, tuple(float(c) for c in mj.eq_data[e][:5]),
                                  float(mj.qpos0[d.qpos_index]), float(mj.qpos0[i.qpos_index]),
                                  _coupling_spline(mj, d.name, source)))
    dependents = [c.dependent for c in couplings]
    for c in couplings:
        if c.independent in dependents:
            raise ModelError(f"'{c.independent}' is coupled to another joint and drives '{c.dependent}': chains "
                             "of couplings are not supported; couple both to the independent coordinate", source)
        if dependents.count(c.dependent) > 1:
            raise ModelError(f"joint '{c.dependent}' is the dependent of more than one equality", source)
    return tuple(couplings)


def _coupling_spline(mj, dependent: str, source) -> PiecewiseCubic | None:
    """The exact piecewise cubic of a coupling from ``<numeric name="collocate_coupling_DEPENDENT">``, if any."""
    name = SPLINE_PREFIX + dependent
    k = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if k < 0:
        return None
    start, size = int(mj.numeric_adr[k]), int(mj.numeric_size[k])
    try:
        return PiecewiseCubic.from_data(mj.numeric_data[start:start + size])
    except ValueError as exc:
        raise ModelError(f"bad coupling spline: {exc}", source, f"<numeric name='{name}'>") from None


def _actuators(mj, source) -> tuple[Actuator, ...]:
    actuators = []
    for a in range(mj.nu):
        name = _name(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, a, "actuator")
        if int(mj.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            raise ModelError("only joint actuators (<motor joint=...>) are supported", source,
                             f"<actuator name='{name}'>")
        joint = _name(mj, mujoco.mjtObj.mjOBJ_JOINT, int(mj.actuator_trnid[a][0]), "joint")
        actuators.append(Actuator(name, joint, float(mj.actuator_gear[a][0])))
    return tuple(actuators)


def _contact_spheres(mj, body_names, source) -> tuple[ContactSphere, ...]:
    spheres = []
    for g in range(mj.ngeom):
        name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if not name.startswith(CONTACT_PREFIX):
            continue
        where = f"<geom name='{name}'>"
        if int(mj.geom_type[g]) != int(mujoco.mjtGeom.mjGEOM_SPHERE):
            raise ModelError("contact geoms (named 'contact_*') must be spheres", source, where)
        user = np.asarray(mj.geom_user[g]) if mj.nuser_geom else np.zeros(0)
        if user.size < len(CONTACT_PARAMETERS) or user[0] <= 0 or user[1] <= 0 or user[5] <= 0:
            raise ModelError("contact sphere has no contact parameters: give user=\"stiffness (N/m) dissipation "
                             "(s/m) static_friction dynamic_friction viscous_friction transition_velocity (m/s)\" "
                             "and <size nuser_geom=\"6\"/>", source, where)
        body = body_names[int(mj.geom_bodyid[g])]
        position = _geom_position_in_body(mj, g)
        spheres.append(ContactSphere(name, body, position, float(mj.geom_size[g][0]),
                                     *(float(v) for v in user[:6])))
    return tuple(spheres)


def _geom_position_in_body(mj, g) -> tuple[float, float, float]:
    return tuple(float(v) for v in clean(mj.geom_pos[g]))


def _ground_frame(mj) -> tuple[np.ndarray, np.ndarray]:
    """World rotation and origin of the fixed 'ground' body (identity if absent)."""
    b = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, "ground")
    if b <= 0:
        return np.eye(3), np.zeros(3)
    R, p = np.eye(3), np.zeros(3)
    chain = []
    while b > 0:
        if mj.body_jntnum[b]:
            raise ModelError("the 'ground' body (and its ancestors) must not have joints")
        chain.append(b)
        b = int(mj.body_parentid[b])
    for b in reversed(chain):
        p = p + R @ clean(mj.body_pos[b])
        R = R @ quat_to_mat(mj.body_quat[b])
    return clean(R), clean(p)


def _floor(mj) -> tuple[np.ndarray, np.ndarray]:
    """A point on the floor plane and its unit upward normal, world frame (world XY plane if no 'floor')."""
    g = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    if g < 0:
        return np.zeros(3), np.array([0.0, 0.0, 1.0])
    data = mujoco.MjData(mj)
    mujoco.mj_kinematics(mj, data)
    return clean(data.geom_xpos[g]), clean(data.geom_xmat[g].reshape(3, 3)[:, 2])
