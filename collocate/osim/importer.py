"""Import an OpenSim ``.osim`` model as an MJCF for collocate's torque-driven problem (issue 4).

``import_osim(path)`` returns an :class:`ImportReport` (MJCF text, coupling-function errors of the coupled joints,
notices); ``write_mjcf(report, path)`` or ``collocate import-osim MODEL.osim -o MODEL.xml`` writes it.
The XML is read with :mod:`xml.etree.ElementTree` only (the ``opensim`` package is never needed).
Conventions: ``docs/mjcf-conventions.md``; what is imported and the defaults: ``docs/osim-import.md``.
"""

from __future__ import annotations

import os
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import mujoco
import numpy as np

from ..errors import ModelError
from . import contact as contact_mod
from .joints import Coordinate, Coupling, Frame, MjBody, MjJoint, body_fixed_xyz, build_body, parse_coordinates
from .mjcf_writer import Actuator, write_mjcf_text
from .osimxml import OsimXml

#: coordinates locked by default (regular expressions): arms, wrists, hands and the mtp joints (method.md §1)
DEFAULT_LOCK_PATTERNS = (r"arm_(flex|add|rot)_[rl]", r"elbow_flex_[rl]", r"pro_sup_[rl]", r"wrist_\w+_[rl]",
                         r"mtp_angle_[rl]")
#: the toe joints ``free_toes`` leaves free, and their passive spring and damper (Moco's example3DWalking model:
#: ExpressionBasedCoordinateForce −25·q − 2·q̇ on each mtp_angle)
TOE_COORDINATES = r"mtp_angle_[rl]"
TOE_STIFFNESS_NM_PER_RAD = 25.0
TOE_DAMPING_NMS_PER_RAD = 2.0
#: optimal forces (N·m) of method.md §2, by coordinate name without the side suffix
OPTIMAL_FORCES = {"hip_flexion": 300.0, "hip_adduction": 200.0, "hip_rotation": 100.0, "knee_angle": 300.0,
                  "knee_adduction": 300.0, "knee_rotation": 300.0, "ankle_angle": 300.0, "subtalar_angle": 100.0,
                  "lumbar_extension": 200.0, "lumbar_bending": 200.0, "lumbar_rotation": 200.0}
DEFAULT_OPTIMAL_FORCE = 300.0  # N·m (N for slides): any other actuated coordinate
CONTACT_CHOICES = ("falisse2019", "model")


@dataclass
class ImportReport:
    """Result of :func:`import_osim`.

    * ``mjcf``: the MJCF text; ``coordinates``: the independent coordinates (MuJoCo joint order);
    * ``fit_errors``: dependent joint → (independent, max |error| of collocate's coupling function over the
      independent's range, unit "m"/"rad"): the quartic's error, or for splines the exact piecewise cubic's;
    * ``quartic_errors``: for the spline couplings, the error of the quartic ``polycoef`` (what MuJoCo's own
      simulation of the MJCF uses);
    * ``locked``: coordinate → fixed value (rad or m); ``notices``: human-readable lines (dropped forces, …).
    """

    mjcf: str
    coordinates: list[str]
    fit_errors: dict[str, tuple[str, float, str]]
    locked: dict[str, float]
    notices: list[str] = field(default_factory=list)
    quartic_errors: dict[str, float] = field(default_factory=dict)

    def max_fit_error(self, unit: str) -> float:
        return max((e for _, e, u in self.fit_errors.values() if u == unit), default=0.0)


def write_mjcf(report: ImportReport, path: str | os.PathLike) -> None:
    Path(path).write_text(report.mjcf, encoding="utf-8")


def import_osim(path: str | os.PathLike, *, add_knee_dofs: bool = False, contact: str = "falisse2019",
                lock: Iterable[str] | None = None, free_toes: bool = False) -> ImportReport:
    """Convert the OpenSim model at ``path`` (or an XML string starting with ``<``) to MJCF.

    ``lock``: the coordinates to fix at their ``default_value``; ``None`` (default) = those the model
    locks plus arms, wrists and mtp (:data:`DEFAULT_LOCK_PATTERNS`); ``()`` = nothing locked.
    ``add_knee_dofs``: add ``knee_adduction_{r,l}`` / ``knee_rotation_{r,l}`` hinges at the knee centre
    (the model's own knee_adduction coordinates are unlocked and used where they exist).
    ``contact``: ``"falisse2019"`` (set A scaled to the foot) or ``"model"`` (the ContactGeometrySet).
    ``free_toes``: leave the mtp joints free (even where ``lock`` or the model would fix them), each with the
    passive spring and damper of Moco's example3DWalking model (:data:`TOE_STIFFNESS_NM_PER_RAD`,
    :data:`TOE_DAMPING_NMS_PER_RAD`) and an actuator.
    """
    if contact not in CONTACT_CHOICES:
        raise ValueError(f"contact must be one of {CONTACT_CHOICES}, not {contact!r}")
    doc = _read(path)
    return _Importer(doc, add_knee_dofs, contact, lock, free_toes).run()


def _read(path) -> OsimXml:
    if isinstance(path, str) and path.lstrip().startswith("<"):
        return OsimXml(path, source=None)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ModelError(f"cannot read: {exc.strerror}", source=path) from None
    return OsimXml(text, source=path)


class _Importer:
    def __init__(self, doc: OsimXml, add_knee_dofs: bool, contact: str, lock, free_toes: bool = False):
        self.doc, self.add_knee_dofs, self.contact, self.free_toes = doc, add_knee_dofs, contact, free_toes
        self.notices: list[str] = []
        ground = doc.root.find("Ground")
        self.ground = ground.get("name", "ground") if ground is not None else "ground"
        self.body_elements = {b.get("name"): b for b in doc.objects("BodySet")}
        self.lock = self._lock_set(lock)

    # --- coordinates and locks ------------------------------------------------------------------------
    def _lock_set(self, lock) -> set[str]:
        doc, names, model_locked = self.doc, [], set()
        for joint in doc.objects("JointSet"):
            for el in joint.iter("Coordinate"):
                names.append(el.get("name"))
                if doc.flag(el, "locked"):
                    model_locked.add(el.get("name"))
        if lock is None:
            chosen = model_locked | {n for n in names if any(re.fullmatch(p, n) for p in DEFAULT_LOCK_PATTERNS)}
        else:
            chosen = set(lock)
            unknown = sorted(chosen - set(names))
            if unknown:
                raise ModelError(f"--lock names unknown coordinates: {', '.join(unknown)}", source=doc.source)
        if self.add_knee_dofs:
            chosen -= {f"knee_adduction_{s}" for s in "rl"} | {f"knee_rotation_{s}" for s in "rl"}
        if self.free_toes:
            toes = {n for n in names if re.fullmatch(TOE_COORDINATES, n)}
            if not toes:
                raise ModelError("free_toes: the model has no mtp_angle_r / mtp_angle_l coordinate", source=doc.source)
            chosen -= toes
        return chosen

    # --- frames ---------------------------------------------------------------------------------------
    def _frame(self, path: str, local: dict, el) -> Frame:
        name = path.rstrip("/").split("/")[-1]
        if name in local:
            frame_el = local[name]
            parent = self._frame(self.doc.text(frame_el, "socket_parent"),
                                 {k: v for k, v in local.items() if k != name}, frame_el)
            R = body_fixed_xyz(self.doc.floats(frame_el, "orientation", 3, default="0 0 0"))
            p = self.doc.floats(frame_el, "translation", 3, default="0 0 0")
            return Frame(parent.body, parent.R @ R, parent.p + parent.R @ p)
        if name == self.ground or name in self.body_elements:
            return Frame(name, np.eye(3), np.zeros(3))
        raise self.doc.error(el, f"cannot resolve frame {path!r} (a body, the ground or a PhysicalOffsetFrame of "
                                 "this joint)")

    # --- main ------------------------------------------------------------------------------------------
    def run(self) -> ImportReport:
        doc = self.doc
        coordinates = parse_coordinates(doc, self.lock)
        primaries: set[str] = set()
        couplings: list[Coupling] = []
        bodies: dict[str, MjBody] = {}
        links: list[tuple[str, np.ndarray]] = []  # (parent body, child joint location in it) for visuals
        for joint in doc.objects("JointSet"):
            local = {f.get("name"): f for f in joint.iter("PhysicalOffsetFrame")}
            parent = self._frame(doc.text(joint, "socket_parent_frame"), local, joint)
            child = self._frame(doc.text(joint, "socket_child_frame"), local, joint)
            if child.body == self.ground or child.body in bodies:
                raise doc.error(joint, f"body {child.body!r} is the child of more than one joint (closed loop) "
                                       "or the ground: not supported")
            bodies[child.body] = build_body(doc, joint, parent, child, coordinates, primaries, couplings)
            links.append((parent.body, parent.p))
        self._check_tree(bodies)
        self._check_independents(coordinates, primaries)
        if self.add_knee_dofs:
            self._add_knee_dofs(bodies, coordinates)
        self._notice_dropped()
        order = self._tree_order(bodies)
        mj_joints = [j for b in order for j in bodies[b].joints]
        if self.free_toes:
            for j in (j for j in mj_joints if re.fullmatch(TOE_COORDINATES, j.name)):
                j.stiffness, j.damping = TOE_STIFFNESS_NM_PER_RAD, TOE_DAMPING_NMS_PER_RAD
        dependents = {c.dependent for c in couplings}
        independents = [j.name for j in mj_joints if j.name not in dependents]
        actuators = [Actuator(n, OPTIMAL_FORCES.get(re.sub(r"_[rl]$", "", n), DEFAULT_OPTIMAL_FORCE))
                     for n in independents if not n.startswith("pelvis_")]
        spheres = self._spheres(bodies)
        mjcf = write_mjcf_text(
            model_name=doc.root.get("name", "model"),
            gravity=doc.floats(doc.root, "gravity", 3, default="0 -9.80665 0"),
            ground=self.ground,
            bodies=[bodies[b] for b in order],
            inertials={b: self._inertial(b) for b in order},
            links=links,
            markers=self._markers(),
            spheres=spheres,
            couplings=couplings,
            actuators=actuators,
        )
        _compile_check(mjcf, doc)
        locked = {c.name: c.fixed_value for c in coordinates.values() if c.independent is None}
        fit_errors = {c.dependent: (c.independent, c.max_error, c.unit) for c in couplings}
        quartic_errors = {c.dependent: c.fit.max_error for c in couplings if c.spline is not None}
        return ImportReport(mjcf, independents, fit_errors, locked, self.notices, quartic_errors)

    def _check_tree(self, bodies: dict[str, MjBody]) -> None:
        for name in self.body_elements:
            if name not in bodies:
                raise self.doc.error(self.body_elements[name], f"body {name!r} is not the child of any joint")

    def _check_independents(self, coordinates: dict[str, Coordinate], primaries: set[str]) -> None:
        for coord in coordinates.values():
            if coord.independent == coord.name and coord.name not in primaries:
                if any(coord.name in (ta.findtext("coordinates") or "").split()
                       for ta in self.doc.root.iter("TransformAxis")):
                    raise ModelError(f"coordinate {coord.name!r} moves no axis with slope ±1 (only through "
                                     "non-linear functions): cannot be a MuJoCo joint", source=self.doc.source)
                self.notices.append(f"coordinate {coord.name} moves nothing; it has no joint")

    def _tree_order(self, bodies: dict[str, MjBody]) -> list[str]:
        children: dict[str, list[str]] = {}
        for name, body in bodies.items():
            children.setdefault(body.parent, []).append(name)
        order, stack = [], list(reversed(children.get(self.ground, [])))
        while stack:
            name = stack.pop()
            order.append(name)
            stack.extend(reversed(children.get(name, [])))
        if len(order) != len(bodies):
            missing = sorted(set(bodies) - set(order))
            raise ModelError(f"bodies not connected to the ground: {', '.join(missing)}", source=self.doc.source)
        return order

    # --- knee DOFs -------------------------------------------------------------------------------------
    def _add_knee_dofs(self, bodies: dict[str, MjBody], coordinates: dict[str, Coordinate]) -> None:
        """knee_adduction (tibia +X right / −X left) and knee_rotation (tibia +Y right / −Y left) hinges about
        the knee centre, appended to the body moved by the knee (the model's own coordinates win)."""
        for side, sign in (("r", 1.0), ("l", -1.0)):
            names = {j.name: (b, j) for b in bodies.values() for j in b.joints}
            host = names.get(f"knee_adduction_{side}") or names.get(f"knee_angle_{side}")
            if host is None:
                raise ModelError(f"--add-knee-dofs: the model has no unlocked knee_angle_{side}",
                                 source=self.doc.source)
            body = host[0]
            for dof, axis in ((f"knee_adduction_{side}", np.array([sign, 0, 0])),
                              (f"knee_rotation_{side}", np.array([0, sign, 0]))):
                if dof in names:
                    continue
                if dof in coordinates:
                    raise ModelError(f"--add-knee-dofs: {dof} exists in the model but is not a simple hinge",
                                     source=self.doc.source)
                body.joints.append(MjJoint(dof, "hinge", axis, body.child_frame_origin.copy(), 0.0,
                                           (-np.pi / 4, np.pi / 4)))
                self.notices.append(f"added {dof}: hinge about {body.name} "
                                    f"{'+-'[int(sign < 0)]}{'XY'[int(axis[1] != 0)]} at the {body.joint_name} centre")

    # --- bodies, markers, contact ------------------------------------------------------------------------
    def _inertial(self, name: str):
        """(mass kg, centre of mass m, inertia Ixx Iyy Izz Ixy Ixz Iyz kg·m² about the COM in the body frame)."""
        el = self.body_elements[name]
        mass = float(self.doc.floats(el, "mass", 1, default="0")[0])
        com = self.doc.floats(el, "mass_center", 3, default="0 0 0")
        inertia = self.doc.floats(el, "inertia", 6, default="0 0 0 0 0 0")
        xx, yy, zz, xy, xz, yz = inertia
        principal = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
        if mass > 0 and principal[0] + principal[1] < principal[2] * (1 - 1e-9):
            self.notices.append(f"body {name}: principal inertias {_fmt(principal)} kg·m² violate A + B >= C; "
                                "MuJoCo (balanceinertia) replaces them by their mean")
        return mass, com, inertia

    def _markers(self) -> list[tuple[str, str, np.ndarray]]:
        markers = []
        for m in self.doc.objects("MarkerSet"):
            frame = self._frame(self.doc.text(m, "socket_parent_frame"), {}, m)
            location = self.doc.floats(m, "location", 3, default="0 0 0")
            markers.append((m.get("name"), frame.body, frame.p + frame.R @ location))
        return markers

    def _spheres(self, bodies) -> list[contact_mod.Sphere]:
        if self.contact == "model":
            return self._model_spheres()
        for side in "rl":
            for body in (f"calcn_{side}", f"toes_{side}"):
                if body not in bodies:
                    raise ModelError(f"--contact falisse2019 needs bodies calcn_r/l and toes_r/l ({body} missing); "
                                     "use --contact model", source=self.doc.source)
        return contact_mod.falisse2019(self._foot_scale)

    def _foot_scale(self, body: str) -> np.ndarray:
        """Scale factors of a foot body: its first Mesh's ``scale_factors`` (written by the Scale tool), else
        |calcn→toes joint offset| / 0.1788 m (generic gait2392), uniform."""
        for mesh in self.body_elements[body].iter("Mesh"):
            if mesh.find("scale_factors") is not None:
                return self.doc.floats(mesh, "scale_factors", 3)
        side = body[-1]
        for joint in self.doc.objects("JointSet"):
            local = {f.get("name"): f for f in joint.iter("PhysicalOffsetFrame")}
            parent = self._frame(self.doc.text(joint, "socket_parent_frame"), local, joint)
            child = self._frame(self.doc.text(joint, "socket_child_frame"), local, joint)
            if parent.body == f"calcn_{side}" and child.body == f"toes_{side}":
                return np.full(3, np.linalg.norm(parent.p) / np.linalg.norm(contact_mod.GAIT2392_GENERIC_MTP))
        return np.ones(3)

    def _model_spheres(self) -> list[contact_mod.Sphere]:
        doc = self.doc
        forces = {}
        for f in doc.objects("ForceSet"):
            if f.tag == "SmoothSphereHalfSpaceForce":
                sphere = doc.text(f, "socket_sphere").split("/")[-1]
                forces[sphere] = tuple(float(doc.floats(f, k, 1)[0]) for k in (
                    "stiffness", "dissipation", "static_friction", "dynamic_friction", "viscous_friction",
                    "transition_velocity"))
        spheres = []
        for g in doc.objects("ContactGeometrySet"):
            if g.tag == "ContactHalfSpace":
                continue
            if g.tag != "ContactSphere":
                raise doc.error(g, f"unsupported contact geometry {g.tag} (ContactSphere only)")
            frame = self._frame(doc.text(g, "socket_frame"), {}, g)
            pos = frame.p + frame.R @ doc.floats(g, "location", 3, default="0 0 0")
            name = g.get("name")
            if name not in forces:
                self.notices.append(f"contact sphere {name} has no SmoothSphereHalfSpaceForce: Falisse 2019 parameters")
            spheres.append(contact_mod.Sphere(f"contact_{name}", frame.body, pos, float(doc.floats(g, "radius", 1)[0]),
                                              forces.get(name, contact_mod.FALISSE2019_PARAMETERS)))
        if not spheres:
            raise ModelError("--contact model: the model has no ContactSphere; use --contact falisse2019",
                             source=doc.source)
        return spheres

    def _notice_dropped(self) -> None:
        kinds = Counter(f.tag for f in self.doc.objects("ForceSet") if f.tag != "SmoothSphereHalfSpaceForce")
        if kinds:
            listing = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items()))
            self.notices.append(f"dropped {sum(kinds.values())} forces (muscles, ligaments, actuators): {listing}")
        others = Counter(c.tag for c in self.doc.objects("ConstraintSet") if c.tag != "CoordinateCouplerConstraint")
        if others:
            raise ModelError("unsupported constraints: " + ", ".join(f"{n} {k}" for k, n in others.items()),
                             source=self.doc.source)


def _fmt(values) -> str:
    return " ".join(f"{v:.4g}" for v in values)


def _compile_check(mjcf: str, doc: OsimXml) -> None:
    try:
        mujoco.MjModel.from_xml_string(mjcf)
    except ValueError as exc:
        raise ModelError(f"the generated MJCF does not compile in MuJoCo: {exc}", source=doc.source) from None
