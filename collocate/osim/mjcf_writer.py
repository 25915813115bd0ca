"""Write the MJCF text of an imported model, following ``docs/mjcf-conventions.md``."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..model.couplings import SPLINE_PREFIX

GROUND_QUAT = "0.7071067811865476 0.7071067811865476 0 0"  # +90° about world X: ground Y → world Z
_GROUND_TO_WORLD = Rotation.from_quat([0.7071067811865476, 0, 0, 0.7071067811865476]).as_matrix()
MAX_BODY_DOFS = 6  # MuJoCo allows at most 6 DOFs per body
NEGLIGIBLE_MASS, NEGLIGIBLE_INERTIA = 1e-9, 1e-12  # kg, kg·m²: intermediate bodies (MuJoCo needs mass on moving bodies)
VISUAL_RADIUS = 0.02  # m, capsules between joint centres (rendering only)


@dataclass
class Actuator:
    coordinate: str
    optimal_force: float  # N·m (N for slides)


def _num(values) -> str:
    return " ".join(format(float(v), ".15g") for v in np.atleast_1d(values))


def _quat(R: np.ndarray) -> str:
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return _num([w, x, y, z])


def write_mjcf_text(*, model_name, gravity, ground, bodies, inertials, links, markers, spheres, couplings,
                    actuators) -> str:
    """``bodies`` in tree order (parents first); ``links`` = (body, child joint location in it) for visuals."""
    root = ET.Element("mujoco", model=model_name)
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="false",
                  balanceinertia="true")
    ET.SubElement(root, "option", gravity=_num(_GROUND_TO_WORLD @ gravity), timestep="0.001")
    ET.SubElement(root, "size", nuser_geom="6")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0")
    ET.SubElement(default, "joint", armature="0", damping="0", limited="false")
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "geom", name="floor", type="plane", size="20 20 0.1", rgba="0.8 0.8 0.8 1")
    elements = {ground: ET.SubElement(world, "body", name=ground, quat=GROUND_QUAT)}
    link_ends: dict[str, list[np.ndarray]] = {}
    for body, p in links:
        link_ends.setdefault(body, []).append(p)
    by_body_markers: dict[str, list] = {}
    for name, body, pos in markers:
        by_body_markers.setdefault(body, []).append((name, pos))
    by_body_spheres: dict[str, list] = {}
    for sphere in spheres:
        by_body_spheres.setdefault(sphere.body, []).append(sphere)
    for body in bodies:
        el = ET.SubElement(elements[body.parent], "body", name=body.name, pos=_num(body.pos), quat=_quat(body.R))
        joints = body.joints
        if len(joints) > MAX_BODY_DOFS:  # MuJoCo's limit: the first joints go to a massless outer body
            outer = el
            outer.set("name", f"{body.name}_{body.joint_name}_dofs")
            ET.SubElement(outer, "inertial", pos="0 0 0", mass=_num(NEGLIGIBLE_MASS),
                          diaginertia=_num([NEGLIGIBLE_INERTIA] * 3))
            _joints(outer, joints[:MAX_BODY_DOFS])
            el, joints = ET.SubElement(outer, "body", name=body.name), joints[MAX_BODY_DOFS:]
        elements[body.name] = el
        mass, com, inertia = inertials[body.name]
        if mass > 0:
            ET.SubElement(el, "inertial", pos=_num(com), mass=_num(mass), fullinertia=_num(inertia))
        _joints(el, joints)
        _visuals(el, body.name, link_ends.get(body.name, []), com)
        for name, pos in by_body_markers.get(body.name, []):
            ET.SubElement(el, "site", name=name, pos=_num(pos), size="0.008", group="3", rgba="1 0.3 0.3 1")
        for s in by_body_spheres.get(body.name, []):
            ET.SubElement(el, "geom", name=s.name, type="sphere", size=_num(s.radius), pos=_num(s.pos),
                          user=_num(s.parameters), group="2", rgba="0.2 0.6 1 0.5")
    if couplings:
        equality = ET.SubElement(root, "equality")
        for c in couplings:
            ET.SubElement(equality, "joint", name=f"couple_{c.dependent}", joint1=c.dependent, joint2=c.independent,
                          polycoef=_num(c.fit.coefficients))
        splines = [c for c in couplings if c.spline is not None]
        if splines:
            custom = ET.SubElement(root, "custom")
            for c in splines:
                ET.SubElement(custom, "numeric", name=SPLINE_PREFIX + c.dependent,
                              data=" ".join(repr(float(v)) for v in c.spline.data))
    if actuators:
        actuator = ET.SubElement(root, "actuator")
        for a in actuators:
            ET.SubElement(actuator, "motor", name=a.coordinate, joint=a.coordinate, gear=_num(a.optimal_force),
                          ctrlrange="-1 1", ctrllimited="true")
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _joints(el, joints) -> None:
    for j in joints:
        attrs = dict(name=j.name, type=j.type, pos=_num(j.pos), axis=_num(j.axis))
        if j.ref != 0.0:
            attrs["ref"] = _num(j.ref)
        if j.range is not None:
            attrs.update(range=_num(j.range), limited="true")
        if j.stiffness:
            attrs["stiffness"] = _num(j.stiffness)
        if j.damping:
            attrs["damping"] = _num(j.damping)
        ET.SubElement(el, "joint", attrs)


def _visuals(el, name: str, ends: list[np.ndarray], com: np.ndarray) -> None:
    """Capsules from the body origin to each child joint centre; a sphere at the centre of mass otherwise."""
    long_ends = [p for p in ends if np.linalg.norm(p) > 1e-3]
    for i, p in enumerate(long_ends):
        ET.SubElement(el, "geom", name=f"{name}_bone{i}", type="capsule", fromto=_num(np.concatenate([np.zeros(3), p])),
                      size=_num(VISUAL_RADIUS), group="1", rgba="0.9 0.85 0.75 1")
    if not long_ends:
        ET.SubElement(el, "geom", name=f"{name}_bone", type="sphere", pos=_num(com), size=_num(VISUAL_RADIUS),
                      group="1", rgba="0.9 0.85 0.75 1")
