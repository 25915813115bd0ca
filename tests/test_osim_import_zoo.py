"""Handcrafted .osim models: every supported joint and function type against the OpenSim oracle, and the
ModelErrors for unsupported ones (element and line named)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from collocate.errors import ModelError
from collocate.osim.importer import import_osim
from tests.opensim_oracle import requires_opensim, run_opensim
from tests.osim_import_helpers import ORACLE_SCRIPT, MjEvaluator

_INERTIA = ("<mass>{m}</mass><mass_center>0.01 -0.08 0.02</mass_center>"
            "<inertia>0.02 0.012 0.016 0.001 0.002 -0.001</inertia>")


def _coord(name, lo=-1.2, hi=1.2, default=0.0):
    return (f"<Coordinate name='{name}'><default_value>{default}</default_value><range>{lo} {hi}</range>"
            f"</Coordinate>")


def _frames(parent, parent_path, child, pt="0 0 0", po="0 0 0", ct="0 0 0", co="0 0 0"):
    return (f"<frames><PhysicalOffsetFrame name='{parent}_offset'><socket_parent>/{parent_path}</socket_parent>"
            f"<translation>{pt}</translation><orientation>{po}</orientation></PhysicalOffsetFrame>"
            f"<PhysicalOffsetFrame name='{child}_offset'><socket_parent>/bodyset/{child}</socket_parent>"
            f"<translation>{ct}</translation><orientation>{co}</orientation></PhysicalOffsetFrame></frames>")


def _joint(tag, name, parent, child, coords="", body="", **frames):
    parent_path = parent if parent == "ground" else f"bodyset/{parent}"
    return (f"<{tag} name='{name}'><socket_parent_frame>{parent}_offset</socket_parent_frame>"
            f"<socket_child_frame>{child}_offset</socket_child_frame><coordinates>{coords}</coordinates>"
            f"{_frames(parent, parent_path, child, **frames)}{body}</{tag}>")


def _axis(name, coord, axis, function):
    return (f"<TransformAxis name='{name}'><coordinates>{coord}</coordinates><axis>{axis}</axis>{function}"
            "</TransformAxis>")


_XS = " ".join(f"{x:.4f}" for x in np.linspace(-1.5, 1.5, 9))
_YS = " ".join(f"{0.03 * np.sin(x) + 0.01 * x * x:.6f}" for x in np.linspace(-1.5, 1.5, 9))
CUSTOM_AXES = "".join([
    _axis("rotation1", "c2a", "0 0 1", "<LinearFunction name='function'><coefficients>-1 0.1"
                                       "</coefficients></LinearFunction>"),
    _axis("rotation2", "", "1 0 0", "<Constant name='function'><value>0.3</value></Constant>"),
    _axis("rotation3", "c2b", "0 2 0", "<LinearFunction name='function'><coefficients>1 0"
                                       "</coefficients></LinearFunction>"),
    _axis("translation1", "c2a", "1 0 0", f"<NaturalCubicSpline name='function'><x>{_XS}</x>"
                                         f"<y>{_YS}</y></NaturalCubicSpline>"),
    _axis("translation2", "c2a", "0 1 0", f"<MultiplierFunction name='function'><function><SimmSpline><x>{_XS}</x>"
                                         f"<y>{_YS}</y></SimmSpline></function><scale>-1.5</scale></MultiplierFunction>"),
    _axis("translation3", "c2b", "0 0 1", "<PolynomialFunction name='function'><coefficients>0.01 0.02 -0.3"
                                         "</coefficients></PolynomialFunction>"),
])
PLINEAR_AXES = _axis("rotation1", "c6", "0 0 1", "<LinearFunction name='function'><coefficients>1 0"
                                                 "</coefficients></LinearFunction>") + \
    _axis("translation1", "c6", "1 0 0", "<PiecewiseLinearFunction name='function'><x>-1.5 0 1.5</x>"
                                         "<y>0.01 0 0.02</y></PiecewiseLinearFunction>") + \
    "".join(_axis(n, "", a, "<Constant name='function'><value>0</value></Constant>")
            for n, a in (("rotation2", "1 0 0"), ("rotation3", "0 1 0"), ("translation2", "0 1 0"),
                         ("translation3", "0 0 1")))


def zoo_model(extra_joint: str = "", extra_body: str = "") -> str:
    bodies = "".join(f"<Body name='b{i}'>{_INERTIA.format(m=1.0 + i)}</Body>" for i in range(1, 8)) + extra_body
    free = "".join(_coord(f"c1_{a}", -3, 3) for a in ("rx", "ry", "rz")) + \
        "".join(_coord(f"c1_{a}", -2, 2) for a in ("tx", "ty", "tz"))
    joints = "".join([
        _joint("FreeJoint", "j1", "ground", "b1", free, pt="0.1 0.9 0", po="0.1 0.2 0.3", ct="0 0.05 0", co="0 0 0.2"),
        _joint("CustomJoint", "j2", "b1", "b2", _coord("c2a") + _coord("c2b"),
               f"<SpatialTransform>{CUSTOM_AXES}</SpatialTransform>",
               pt="0.02 -0.3 0.05", po="0.2 -0.1 0.4", ct="0.01 0.2 -0.02", co="-0.3 0.5 0.1"),
        _joint("UniversalJoint", "j3", "b2", "b3", _coord("c3a") + _coord("c3b"),
               pt="0 -0.25 0", po="0 0.3 0", ct="0.03 0.1 0"),
        _joint("BallJoint", "j4", "b3", "b4", _coord("c4a") + _coord("c4b") + _coord("c4c"),
               pt="0 -0.2 0.05", co="0.2 0 0"),
        _joint("PinJoint", "j5", "b4", "b5", _coord("c5"),
               pt="0.05 -0.2 0", po="1.2 -0.4 0.3", ct="0 0.04 0", co="0.1 0.2 0.3"),
        _joint("WeldJoint", "j6w", "b5", "b6", "", pt="0.1 -0.1 0", po="0.5 0.5 0.5"),
        _joint("CustomJoint", "j7", "b2", "b7", _coord("c6"), f"<SpatialTransform>{PLINEAR_AXES}</SpatialTransform>",
               pt="0.1 0 0"),
    ]) + extra_joint
    coupler = ("<CoordinateCouplerConstraint name='couple_c5'><coupled_coordinates_function><LinearFunction>"
               "<coefficients>0.5 0.1</coefficients></LinearFunction></coupled_coordinates_function>"
               "<independent_coordinate_names>c3a</independent_coordinate_names>"
               "<dependent_coordinate_name>c5</dependent_coordinate_name></CoordinateCouplerConstraint>")
    markers = "".join(f"<Marker name='m{b}'><socket_parent_frame>/bodyset/b{b}</socket_parent_frame>"
                      f"<location>0.03 -0.02 0.05</location></Marker>" for b in range(1, 8))
    return (f"<?xml version='1.0' encoding='UTF-8'?>\n<OpenSimDocument Version='40000'><Model name='zoo'>\n"
            f"<Ground name='ground'/><gravity>0 -9.80665 0</gravity>\n"
            f"<BodySet name='bodyset'><objects>{bodies}</objects></BodySet>\n"
            f"<ConstraintSet name='constraintset'><objects>{coupler}</objects></ConstraintSet>\n"
            f"<JointSet name='jointset'><objects>\n{joints}\n</objects></JointSet>\n"
            f"<MarkerSet name='markerset'><objects>{markers}</objects></MarkerSet>\n"
            f"</Model></OpenSimDocument>\n")


@requires_opensim
def test_every_joint_and_function_type_matches_opensim(tmp_path):
    path = tmp_path / "zoo.osim"
    path.write_text(zoo_model())
    report = _import_with_one_sphere(path)
    rng = np.random.default_rng(7)
    frames = 12
    q = {n: rng.uniform(-1.0, 1.0, frames) for n in report.coordinates}
    zeros = {n: np.zeros(frames) for n in report.coordinates}
    oracle = run_opensim(ORACLE_SCRIPT, {"model": str(path), "degrees": False,
                                         "q": {n: v.tolist() for n, v in q.items()},
                                         "qd": {n: v.tolist() for n, v in zeros.items()},
                                         "qdd": {n: v.tolist() for n, v in zeros.items()}})
    ev = MjEvaluator(report.mjcf)
    # bodies behind a fitted coupling: b2 and below get the spline fit errors of j2 (m)
    fit = sum(e for _, e, unit in report.fit_errors.values() if unit == "m")
    assert report.fit_errors["j5_rot1"][1] < 1e-12  # a linear coupling is exact
    for k in range(frames):
        bodies, sites = ev.positions({n: oracle["q"][n][k] for n in report.coordinates})
        for name, p in oracle["bodies"][k].items():
            tol = 1e-9 if name == "b1" else fit + 1e-9
            assert np.linalg.norm(bodies[name] - p) <= tol, (k, name, bodies[name], p)
        for name, p in oracle["markers"][k].items():
            tol = 1e-9 if name == "m1" else fit + 1e-9
            assert np.linalg.norm(sites[name] - p) <= tol, (k, name)


def _import_with_one_sphere(path):
    """The zoo has no feet: give it one ContactSphere and import with ``contact="model"``."""
    text = path.read_text().replace(
        "</Model>", "<ContactGeometrySet name='contactgeometryset'><objects><ContactSphere name='ball'>"
                    "<socket_frame>/bodyset/b6</socket_frame><location>0 -0.02 0</location><radius>0.03</radius>"
                    "</ContactSphere></objects></ContactGeometrySet></Model>")
    path.write_text(text)
    return import_osim(path, lock=(), contact="model")


def _error(text: str) -> str:
    with pytest.raises(ModelError) as info:
        import_osim(text, lock=(), contact="model")
    return str(info.value)


def _line_of(text: str, needle: str) -> int:
    return text[:text.index(needle)].count("\n") + 1


def test_unsupported_joint_names_element_and_line():
    extra = _joint("EllipsoidJoint", "bad_joint", "b2", "b8", _coord("e1") + _coord("e2") + _coord("e3"))
    text = zoo_model(extra_joint="\n" + extra, extra_body="<Body name='b8'><mass>1</mass></Body>")
    message = _error(text)
    assert "EllipsoidJoint" in message and "bad_joint" in message
    assert f"line {_line_of(text, 'EllipsoidJoint')}" in message


def test_unsupported_function_names_element_and_line():
    text = zoo_model().replace("<NaturalCubicSpline name='function'>", "\n<GCVSpline name='function'>") \
        .replace("</NaturalCubicSpline>", "</GCVSpline>")
    message = _error(text)
    assert "GCVSpline" in message and f"line {_line_of(text, '<GCVSpline')}" in message


def test_transform_axis_with_two_coordinates_is_an_error():
    text = zoo_model().replace("<TransformAxis name='translation3'><coordinates>c2b</coordinates>",
                               "\n<TransformAxis name='translation3'><coordinates>c2a c2b</coordinates>")
    message = _error(text)
    assert "several coordinates" in message and "translation3" in message
    assert f"line {_line_of(text, '<coordinates>c2a c2b')}" in message


def test_unknown_lock_and_missing_contact_are_errors(tmp_path):
    with pytest.raises(ModelError, match="unknown coordinates: nope"):
        import_osim(zoo_model(), lock=["nope"], contact="model")
    with pytest.raises(ModelError, match="no ContactSphere"):
        import_osim(zoo_model(), lock=(), contact="model")
    with pytest.raises(ModelError, match="calcn_r"):
        import_osim(zoo_model(), lock=())


def test_old_format_is_rejected():
    with pytest.raises(ModelError, match="OpenSim 3 format"):
        import_osim("<OpenSimDocument Version='30000'><Model name='x'/></OpenSimDocument>")
    with pytest.raises(ModelError, match="not well-formed"):
        import_osim("<OpenSimDocument Version='40000'><Model name='x'>")


def test_model_contact_spheres_carry_force_parameters():
    force = ("<ForceSet name='forceset'><objects><SmoothSphereHalfSpaceForce name='f'>"
             "<socket_sphere>/contactgeometryset/ball"
             "</socket_sphere><stiffness>2000000</stiffness><dissipation>1.5</dissipation><static_friction>0.9"
             "</static_friction><dynamic_friction>0.7</dynamic_friction><viscous_friction>0.4</viscous_friction>"
             "<transition_velocity>0.1</transition_velocity></SmoothSphereHalfSpaceForce></objects></ForceSet>")
    text = zoo_model().replace("</Model>", force + "<ContactGeometrySet name='contactgeometryset'><objects>"
                               "<ContactSphere name='ball'><socket_frame>/bodyset/b6</socket_frame>"
                               "<location>0.01 -0.02 0.03"
                               "</location><radius>0.03</radius></ContactSphere></objects></ContactGeometrySet></Model>")
    import mujoco

    m = mujoco.MjModel.from_xml_string(import_osim(text, lock=(), contact="model").mjcf)
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "contact_ball")
    assert g >= 0 and m.geom_size[g, 0] == pytest.approx(0.03)
    np.testing.assert_allclose(m.geom_user[g], [2e6, 1.5, 0.9, 0.7, 0.4, 0.1])
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) == "b6"
    assert (m.geom_contype[g], m.geom_conaffinity[g]) == (0, 0)
    np.testing.assert_allclose(m.geom_pos[g], [0.01, -0.02, 0.03])
    assert re.search(r"gear=", import_osim(text, lock=(), contact="model").mjcf)
