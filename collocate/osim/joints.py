"""OpenSim bodies and joints → MuJoCo bodies (offset pos/quat), joints and couplings (quartic, plus the exact
piecewise cubic where the quartic is not exact).

Semantics used (OpenSim 4 / Simbody):
* a joint places the child body B relative to the parent body P as ``X_PB = X_PF · X_FM(q) · X_BC⁻¹``, with
  F the parent offset frame (in P) and C the child offset frame (in B);
* a CustomJoint's ``X_FM`` is ``T(Σ tᵢ(q) aᵢ) · R(b₁, θ₁(q)) · R(b₂, θ₂(q)) · R(b₃, θ₃(q))``: translations
  along axes of F, then body-fixed rotations in order. Pin (Z), Universal (X, Y), Ball/Free (X, Y, Z Euler
  angles; Free adds translations along F) and Weld are the same with fixed axis lists.

MuJoCo side: one body per OpenSim body (frames coincide), slides first then hinges (each about ``jnt_pos``
in the frame left by the previous joints, displacement ``qpos - ref``). With θⱼ = θⱼ⁰ + eⱼ (θⱼ⁰ the value at
the joint's reference), ``X_PB = [X_PF T(p⁰) R⁰ X_BC⁻¹] · T(R_BC R⁰ᵀ d) · Πⱼ Rot(p_BC, R_BC cⱼ, eⱼ)`` with
``R⁰ = Πⱼ R(bⱼ, θⱼ⁰)`` and ``cⱼ = (Πₖ₍ₖ₎ⱼ₎ R(bₖ, θₖ⁰))ᵀ bⱼ``: every OpenSim joint fits one MuJoCo body, constant
rotations between moving axes included, so no intermediate bodies are needed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.couplings import PiecewiseCubic
from .functions import (
    Function,
    QuarticFit,
    affine,
    constant,
    fit_quartic,
    function_child,
    parse_function,
)
from .osimxml import OsimXml

SUPPORTED_JOINTS = ("CustomJoint", "PinJoint", "WeldJoint", "UniversalJoint", "BallJoint", "FreeJoint")
_X, _Y, _Z = np.eye(3)
EXACT = 1e-12  # a quartic fit error (rad or m) below this is exact: no spline stored


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix for ``angle`` (rad) about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def body_fixed_xyz(angles: np.ndarray) -> np.ndarray:
    """OpenSim frame ``orientation``: body-fixed X-Y-Z rotation sequence (rad)."""
    return rotation(_X, angles[0]) @ rotation(_Y, angles[1]) @ rotation(_Z, angles[2])


@dataclass
class Frame:
    """A frame fixed on OpenSim body ``body``: rotation ``R`` and origin ``p`` (m) in the body frame."""

    body: str
    R: np.ndarray
    p: np.ndarray


@dataclass
class Coordinate:
    """An OpenSim coordinate resolved to the MuJoCo independent coordinate it depends on.

    ``independent`` is ``None`` when the coordinate is locked (fixed at ``of_independent(…)`` = its default).
    ``of_independent`` maps the independent's value to this coordinate's value (identity for independents).
    """

    name: str
    motion: str  # "rotational" or "translational"
    default: float
    range: tuple[float, float]
    locked: bool
    independent: str | None = None
    of_independent: Function = field(default_factory=lambda: affine(1.0, 0.0))
    source: str = ""  # the coordinate whose default fixes this one when locked

    @property
    def fixed_value(self) -> float:
        """Value of a locked coordinate (or of a dependent of a locked one), rad or m."""
        return self.default if self.source == self.name else float(self.of_independent(np.array(self._source_default)))

    _source_default: float = 0.0


@dataclass
class MjJoint:
    """A MuJoCo joint: value in rad (hinge) or m (slide); ``pos``/``axis`` in the body frame."""

    name: str
    type: str  # "hinge" / "slide"
    axis: np.ndarray
    pos: np.ndarray
    ref: float = 0.0
    range: tuple[float, float] | None = None
    stiffness: float = 0.0  # passive spring toward 0 (N·m/rad or N/m), MuJoCo's joint stiffness (springref 0)
    damping: float = 0.0  # passive damping (N·m·s/rad or N·s/m), MuJoCo's joint damping


@dataclass
class Coupling:
    """``dependent - ref_dep = fit(independent)``: a quartic joint equality (polycoef), and where the quartic is
    not exact and the OpenSim function is a piecewise cubic (splines), that cubic (``spline``, what collocate uses).
    ``max_error``: the largest |error| of what collocate uses over the independent's range (rad or m)."""

    dependent: str
    independent: str
    fit: QuarticFit
    unit: str
    spline: PiecewiseCubic | None = None
    spline_error: float = 0.0

    @property
    def max_error(self) -> float:
        return self.spline_error if self.spline is not None else self.fit.max_error


@dataclass
class MjBody:
    """A MuJoCo body = the OpenSim body ``name`` placed in its MuJoCo parent by (pos, R) at the joints' refs."""

    name: str
    parent: str
    pos: np.ndarray
    R: np.ndarray
    joints: list[MjJoint]
    joint_name: str  # the OpenSim joint
    child_frame_origin: np.ndarray  # p_BC (m, body frame): the joint centre in the body


@dataclass
class _Axis:
    kind: str  # "rot" / "trans"
    axis: np.ndarray
    value: Function  # of the independent (or constant)
    independent: str | None
    label: str  # TransformAxis name


def _unit(doc: OsimXml, el, v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v)
    if norm < 1e-12:
        raise doc.error(el, "zero-length axis")
    return v / norm


def _joint_axes(doc: OsimXml, joint,
                coordinates: dict[str, Coordinate]) -> list[tuple[str, np.ndarray, str | None, Function, object]]:
    """(kind, axis in F/M, coordinate name or None, function of it, element) for each transform axis."""
    tag, own = joint.tag, [c.get("name") for c in joint.iter("Coordinate")]
    if tag == "CustomJoint":
        axes = []
        for ta in joint.iter("TransformAxis"):
            names = doc.text(ta, "coordinates", default="-").split()
            names = [] if names == ["-"] else names
            if len(names) > 1:
                raise doc.error(ta, f"a TransformAxis driven by several coordinates ({' '.join(names)}) "
                                    "is not supported")
            kind = "rot" if ta.get("name", "").startswith("rotation") else "trans"
            func_el = function_child(doc, ta)
            # OpenSim gives an axis without a function the identity (with a coordinate) or Constant 0
            func = parse_function(doc, func_el) if func_el is not None else affine(1.0, 0.0) if names else constant(0.0)
            if names and names[0] not in coordinates:
                raise doc.error(ta, f"unknown coordinate {names[0]!r}")
            axes.append((kind, _unit(doc, ta, doc.floats(ta, "axis", 3)), names[0] if names else None, func, ta))
        return axes
    identity = affine(1.0, 0.0)
    layouts = {
        "WeldJoint": [],
        "PinJoint": [("rot", _Z)],
        "UniversalJoint": [("rot", _X), ("rot", _Y)],
        "BallJoint": [("rot", _X), ("rot", _Y), ("rot", _Z)],
        "FreeJoint": [("rot", _X), ("rot", _Y), ("rot", _Z), ("trans", _X), ("trans", _Y), ("trans", _Z)],
    }
    if tag not in layouts:
        raise doc.error(joint, f"unsupported joint type {tag} (supported: {', '.join(SUPPORTED_JOINTS)})")
    layout = layouts[tag]
    if len(own) != len(layout):
        raise doc.error(joint, f"{tag} must have {len(layout)} coordinates, has {len(own)}")
    return [(kind, axis, name, identity, joint) for (kind, axis), name in zip(layout, own)]


def _classify(coordinates: dict[str, Coordinate], name: str | None, func: Function) -> tuple[str | None, Function]:
    """The independent the axis moves with, and its value as a function of that independent."""
    if name is None:
        return None, func
    coord = coordinates[name]
    if coord.independent is None:
        return None, constant(float(func(np.array(coord.fixed_value))))
    return coord.independent, coord.of_independent.then(func)


def build_body(doc: OsimXml, joint, parent: Frame, child: Frame, coordinates: dict[str, Coordinate],
               primaries: set[str], couplings: list[Coupling]) -> MjBody:
    """The MuJoCo body for the child of ``joint``; fills ``primaries`` (independents that got their joint)
    and ``couplings`` (dependent joints)."""
    axes = []
    for kind, axis, name, func, el in _joint_axes(doc, joint, coordinates):
        independent, value = _classify(coordinates, name, func)
        label = el.get("name") if el is not joint else f"{kind}{len(axes) + 1}"
        axes.append(_Axis(kind, axis, value, independent, label))
    joint_name = joint.get("name")
    slides = []
    zero = np.array(0.0)
    p0 = np.zeros(3)
    rotations = []  # (axis b_j, θ_j⁰, axis record or None)
    for ax in axes:
        at_ref = float(ax.value(zero))
        moving = ax.independent is not None and not _is_constant(ax.value)
        if ax.kind == "trans":
            p0 += at_ref * ax.axis
            if moving:
                slides.append(ax)
        else:
            rotations.append((ax, at_ref, moving))
    R_ref = np.eye(3)
    for ax, at_ref, _ in rotations:
        R_ref = R_ref @ rotation(ax.axis, at_ref)
    R_BC, p_BC = child.R, child.p
    mj_joints = [_mj_joint(ax, R_BC @ R_ref.T @ ax.axis, np.zeros(3), coordinates, primaries, couplings, joint_name)
                 for ax in slides]
    for j, (ax, at_ref, moving) in enumerate(rotations):
        if not moving:
            continue
        after = np.eye(3)
        for later, later_ref, _ in rotations[j + 1:]:
            after = after @ rotation(later.axis, later_ref)
        mj_joints.append(_mj_joint(ax, R_BC @ after.T @ ax.axis, p_BC, coordinates, primaries, couplings, joint_name))
    # B0 = X_PF T(p0) R_ref X_BC^-1
    R_PB = parent.R @ R_ref @ R_BC.T
    p_PB = parent.p + parent.R @ p0 - R_PB @ p_BC
    return MjBody(child.body, parent.body, p_PB, R_PB, mj_joints, joint_name, p_BC)


def _is_constant(value: Function) -> bool:
    return value.linear is not None and value.linear[0] == 0.0


def _mj_joint(ax: _Axis, axis_B: np.ndarray, pos_B: np.ndarray, coordinates, primaries, couplings,
              joint_name) -> MjJoint:
    """The coordinate's own joint (first axis that is ±coordinate + constant) or a coupled dependent joint."""
    kind = "hinge" if ax.kind == "rot" else "slide"
    coord = coordinates[ax.independent]
    slope = ax.value.linear[0] if ax.value.linear is not None else None
    wanted = "rotational" if kind == "hinge" else "translational"
    if ax.independent not in primaries and slope is not None and abs(abs(slope) - 1.0) < 1e-12 \
            and coord.motion == wanted:
        primaries.add(ax.independent)
        return MjJoint(ax.independent, kind, np.sign(slope) * axis_B, pos_B, 0.0, coord.range)
    name = f"{joint_name}_{ax.label}"
    y0 = float(ax.value(np.array(0.0)))
    lo, hi = coord.range
    fit = fit_quartic(ax.value, lo, hi, y0)
    coupling = Coupling(name, ax.independent, fit, "rad" if kind == "hinge" else "m")
    if fit.max_error > EXACT and ax.value.breaks is not None:
        coupling.spline = PiecewiseCubic.interpolate(ax.value, ax.value.breaks, lo, hi)
        grid = np.linspace(lo, hi, 4001)
        coupling.spline_error = float(np.max(np.abs(coupling.spline.derivative(grid) - ax.value(grid))))
    couplings.append(coupling)
    return MjJoint(name, kind, axis_B, pos_B, y0, None)


def parse_coordinates(doc: OsimXml, lock: set[str]) -> dict[str, Coordinate]:
    """Every coordinate of the JointSet, then CoordinateCouplerConstraint dependents and locks resolved."""
    coordinates: dict[str, Coordinate] = {}
    for joint in doc.objects("JointSet"):
        for el in joint.iter("Coordinate"):
            name = el.get("name")
            motion = doc.text(el, "motion_type", default="")
            if not motion:  # OpenSim 4 infers it from the joint: translation axes / FreeJoint slots
                motion = _infer_motion(doc, joint, name)
            lo, hi = doc.floats(el, "range", 2, default="-1.5707963 1.5707963")
            coordinates[name] = Coordinate(name, motion, float(doc.floats(el, "default_value", 1, default="0")[0]),
                                           (float(lo), float(hi)), name in lock, None if name in lock else name,
                                           source=name)
    for con in doc.objects("ConstraintSet"):
        if con.tag != "CoordinateCouplerConstraint":
            continue  # other constraints are reported as dropped by the caller
        if not doc.flag(con, "isEnforced", default=True):
            continue
        independents = doc.text(con, "independent_coordinate_names").split()
        dependent = doc.text(con, "dependent_coordinate_name")
        if len(independents) != 1:
            raise doc.error(con, "a CoordinateCouplerConstraint with several independent coordinates is not supported")
        for name in independents + [dependent]:
            if name not in coordinates:
                raise doc.error(con, f"unknown coordinate {name!r}")
        holder = con.find("coupled_coordinates_function")
        if holder is None or len(list(holder)) != 1:
            raise doc.error(con, "<coupled_coordinates_function> must hold one function")
        func = parse_function(doc, list(holder)[0])
        scale = doc.floats(con, "scale_factor", 1, default="1")[0]
        func = func.then(affine(scale, 0.0))
        source = coordinates[independents[0]]
        dep = coordinates[dependent]
        if dep.locked:
            continue
        dep.of_independent = source.of_independent.then(func)
        dep.independent, dep.source = source.independent, source.source
        dep._source_default = coordinates[source.source].default
    return coordinates


def _infer_motion(doc: OsimXml, joint, name: str) -> str:
    if joint.tag == "FreeJoint":
        names = [c.get("name") for c in joint.iter("Coordinate")]
        return "translational" if names.index(name) >= 3 else "rotational"
    for ta in joint.iter("TransformAxis"):
        if name in doc.text(ta, "coordinates", default="").split():
            return "rotational" if ta.get("name", "").startswith("rotation") else "translational"
    return "rotational"
