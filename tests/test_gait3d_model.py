"""models/gait3d.xml: assertions on the compiled MuJoCo model only (no collocate code).

Independent references: method.md section 2 (optimal forces), the Falisse 2019 sphere CSV (set A) and the
scaled gait2392 model in ../shared/data (segment geometry and mass distribution after the Scale tool's
factors), plus rotation matrices written here from OpenSim's body-fixed Z-X-Y definition.
Positions are compared in OpenSim's ground frame (Y up, X forward, Z right) unless a name says world.
"""

from __future__ import annotations

import csv
import math
import os
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from tests.conftest import MODELS

MODEL_PATH = MODELS / "gait3d.xml"

PELVIS = ["pelvis_tx", "pelvis_ty", "pelvis_tz", "pelvis_tilt", "pelvis_list", "pelvis_rotation"]
LEG = ["hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "knee_adduction", "knee_rotation",
       "ankle_angle", "subtalar_angle"]
LUMBAR = ["lumbar_extension", "lumbar_bending", "lumbar_rotation"]
COORDS = PELVIS + [f"{c}_{s}" for s in "rl" for c in LEG] + LUMBAR

# method.md section 2, N m
OPTIMAL_FORCE = {"hip_flexion": 300.0, "hip_adduction": 200.0, "hip_rotation": 100.0, "knee_angle": 300.0,
                 "knee_adduction": 300.0, "knee_rotation": 300.0, "ankle_angle": 300.0,
                 "subtalar_angle": 100.0, "lumbar_extension": 200.0, "lumbar_bending": 200.0,
                 "lumbar_rotation": 200.0}

# gait2392 generic (gait2392_simbody.osim) body masses, kg; documented total 75.1646 kg
GENERIC_MASS_KG = {"pelvis": 11.777, "femur": 9.3014, "tibia": 3.7075, "talus": 0.1, "calcn": 1.25,
                   "toes": 0.2166, "torso": 34.2366}
TOTAL_MASS_KG = 75.1646

# documented ranges, rad / m: gait2392's, except knee_adduction +-20 deg, knee_rotation +-30 deg (choice) and
# ankle_angle_l = ankle_angle_r (gait2392 has +-60 deg on the left, +-90 deg on the right)
HALF_PI = math.pi / 2
RANGES = {"pelvis_tx": (-5, 5), "pelvis_ty": (-1, 2), "pelvis_tz": (-3, 3),
          "pelvis_tilt": (-HALF_PI, HALF_PI), "pelvis_list": (-HALF_PI, HALF_PI),
          "pelvis_rotation": (-HALF_PI, HALF_PI),
          **{c: (-HALF_PI, HALF_PI) for c in LUMBAR}}
for _s in "rl":
    RANGES.update({f"hip_flexion_{_s}": (-2.0943951, 2.0943951), f"hip_adduction_{_s}": (-2.0943951, 2.0943951),
                   f"hip_rotation_{_s}": (-2.0943951, 2.0943951), f"knee_angle_{_s}": (-2.0943951, 0.17453293),
                   f"knee_adduction_{_s}": (-math.radians(20), math.radians(20)),
                   f"knee_rotation_{_s}": (-math.radians(30), math.radians(30)),
                   f"ankle_angle_{_s}": (-HALF_PI, HALF_PI), f"subtalar_angle_{_s}": (-HALF_PI, HALF_PI)})

SPHERE_USER = [1e6, 2.0, 0.8, 0.8, 0.5, 0.2]  # N/m, s/m, -, -, -, m/s
SPHERE_RADIUS_M = 0.032


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(MODEL_PATH))


def qpos_of(m: mujoco.MjModel, values: dict[str, float], base: str | None = "standing") -> np.ndarray:
    q = m.key(base).qpos.copy() if base else np.zeros(m.nq)
    for name, v in values.items():
        q[m.joint(name).qposadr[0]] = v
    return q


def kinematics(m: mujoco.MjModel, q: np.ndarray) -> mujoco.MjData:
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    return d


def to_ground(m: mujoco.MjModel, d: mujoco.MjData, p_world: np.ndarray) -> np.ndarray:
    g = m.body("ground").id
    return d.xmat[g].reshape(3, 3).T @ (np.asarray(p_world) - d.xpos[g])


def body_ground(m, d, name):
    return to_ground(m, d, d.xpos[m.body(name).id])


def rot(axis: str, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


# ----------------------------------------------------------------------------------------------- structure

def test_coordinates_are_the_25_opensim_names(model):
    m = model
    assert m.nq == 25 and m.nv == 25 and m.njnt == 25
    names = [m.joint(i).name for i in range(m.njnt)]
    assert sorted(names) == sorted(COORDS)
    assert names[:6] == PELVIS  # conventions: slides tx, ty, tz then tilt, list, rotation
    for i, name in enumerate(names):
        expected = mujoco.mjtJoint.mjJNT_SLIDE if name in PELVIS[:3] else mujoco.mjtJoint.mjJNT_HINGE
        assert m.jnt_type[i] == expected, name
    assert m.body("pelvis").parentid[0] == m.body("ground").id


def test_ranges_limits_and_no_passive_elements(model):
    m = model
    for name in COORDS:
        j = m.joint(name)
        assert j.limited[0] == 1, name
        np.testing.assert_allclose(j.range, RANGES[name], atol=1e-7, err_msg=name)
    assert np.all(m.dof_damping == 0) and np.all(m.dof_armature == 0) and np.all(m.jnt_stiffness == 0)
    assert np.all(m.dof_frictionloss == 0)


def test_options(model):
    np.testing.assert_allclose(model.opt.gravity, [0, 0, -9.80665])
    assert model.opt.timestep == pytest.approx(0.002)


def test_ground_and_floor(model):
    m = model
    np.testing.assert_allclose(m.body("ground").quat, [0.7071067811865476, 0.7071067811865476, 0, 0])
    floor = m.geom("floor")
    assert floor.type[0] == mujoco.mjtGeom.mjGEOM_PLANE and floor.bodyid[0] == 0
    d = kinematics(m, m.key("standing").qpos)
    # ground Y is world Z, ground Z is world -Y
    R = d.xmat[m.body("ground").id].reshape(3, 3)
    np.testing.assert_allclose(R @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(R @ [0, 0, 1], [0, -1, 0], atol=1e-12)


def test_actuators(model):
    m = model
    assert m.nu == 19
    expected = [c for c in COORDS if c not in PELVIS]
    assert sorted(m.actuator(i).name for i in range(m.nu)) == sorted(expected)
    for name in expected:
        a = m.actuator(name)
        assert a.trntype[0] == mujoco.mjtTrn.mjTRN_JOINT
        assert m.joint(a.trnid[0]).name == name
        base = name[:-2] if name.endswith(("_r", "_l")) else name
        np.testing.assert_allclose(a.gear, [OPTIMAL_FORCE[base], 0, 0, 0, 0, 0], err_msg=name)
        assert a.ctrllimited[0] == 1
        np.testing.assert_allclose(a.ctrlrange, [-1, 1])
        assert a.gaintype[0] == mujoco.mjtGain.mjGAIN_FIXED and a.gainprm[0] == 1.0
        assert a.biastype[0] == mujoco.mjtBias.mjBIAS_NONE


def contact_geoms(m):
    return [m.geom(i) for i in range(m.ngeom) if m.geom(i).name.startswith("contact_")]


def test_contact_spheres(model):
    m = model
    geoms = contact_geoms(m)
    assert sorted(g.name for g in geoms) == sorted(f"contact_{s}_s{k}" for s in "rl" for k in range(1, 7))
    assert m.nuser_geom == 6
    for g in geoms:
        assert g.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert g.size[0] == pytest.approx(SPHERE_RADIUS_M)
        assert g.contype[0] == 0 and g.conaffinity[0] == 0
        np.testing.assert_allclose(m.geom_user[g.id], SPHERE_USER)


def test_no_geom_takes_part_in_mujoco_contact(model):
    m = model
    for i in range(m.ngeom):
        if m.geom(i).name != "floor":
            assert m.geom_contype[i] == 0 and m.geom_conaffinity[i] == 0, m.geom(i).name


def test_masses_and_total(model):
    m = model
    assert mujoco.mj_getTotalmass(m) == pytest.approx(TOTAL_MASS_KG, abs=1e-9)
    assert sum(GENERIC_MASS_KG[b] * (1 if b in ("pelvis", "torso") else 2) for b in GENERIC_MASS_KG) == \
        pytest.approx(TOTAL_MASS_KG, abs=1e-9)
    for b, mass in GENERIC_MASS_KG.items():
        for name in ([b] if b in ("pelvis", "torso") else [f"{b}_r", f"{b}_l"]):
            assert m.body(name).mass[0] == pytest.approx(mass), name
    for i in range(1, m.nbody):
        if m.body(i).name != "ground":
            assert m.body_mass[i] > 0 and np.all(m.body_inertia[i] > 0), m.body(i).name


def test_standing_pose_generic_adult(model):
    """Generic adult proportions: hip ~0.92 m, knee ~0.53 m, ankle ~0.1 m, shoulders-head up to ~1.8 m."""
    m = model
    d = kinematics(m, m.key("standing").qpos)
    assert body_ground(m, d, "femur_r")[1] == pytest.approx(0.92, abs=0.03)
    assert body_ground(m, d, "tibia_r")[1] == pytest.approx(0.53, abs=0.03)
    assert body_ground(m, d, "talus_r")[1] == pytest.approx(0.09, abs=0.03)
    top = max(to_ground(m, d, d.geom_xpos[i])[1] + m.geom_rbound[i] for i in range(m.ngeom)
              if m.geom(i).name != "floor")
    assert 1.65 < top < 1.9


# ----------------------------------------------------------------------------------------------- keyframe

def test_standing_keyframe_on_floor_and_upright(model):
    m = model
    d = kinematics(m, m.key("standing").qpos)
    for g in contact_geoms(m):
        lowest_world_z = d.geom_xpos[g.id][2] - g.size[0]
        assert abs(lowest_world_z) < 0.005, (g.name, lowest_world_z)
        assert to_ground(m, d, d.geom_xpos[g.id])[1] - g.size[0] == pytest.approx(lowest_world_z, abs=1e-12)
    pelvis, torso = m.body("pelvis").id, m.body("torso").id
    head = m.geom("head_vis").id
    assert d.xipos[torso][2] > d.xpos[pelvis][2] + 0.2
    assert d.geom_xpos[head][2] > d.xipos[torso][2] + 0.2
    assert d.geom_xpos[head][2] > 1.4
    # torso long axis (its Y) along world Z; feet flat: calcn Y along world Z
    for b in ("pelvis", "torso", "calcn_r", "calcn_l"):
        y_world = d.xmat[m.body(b).id].reshape(3, 3)[:, 1]
        assert y_world[2] > 0.999, b
    # horizontally the centre of mass lies over the feet (between heels and toes)
    com = d.subtree_com[m.body("pelvis").id]
    xs = [d.geom_xpos[g.id][0] for g in contact_geoms(m)]
    assert min(xs) < com[0] < max(xs)


# ----------------------------------------------------------------------------------------------- CSV set A

def read_set_a(shared_data):
    rows = []
    with open(shared_data / "contact_spheres" / "falisse_contact_spheres.csv", newline="") as f:
        for row in csv.reader(line for line in f if not line.startswith("#")):
            if row and row[0].startswith("A_"):
                rows.append(row)
    assert len(rows) == 6
    return rows


@pytest.mark.shared_data
def test_sphere_positions_equal_csv_set_a(model, shared_data):
    m = model
    for _set, sphere, body_r, x, y, z, radius, *_ in read_set_a(shared_data):
        p = np.array([float(x), float(y), float(z)])
        for side, mirror in (("r", 1.0), ("l", -1.0)):
            g = m.geom(f"contact_{side}_{sphere}")
            assert m.body(g.bodyid[0]).name == body_r[:-2] + "_" + side
            np.testing.assert_allclose(g.pos, p * [1, 1, mirror], atol=1e-12, err_msg=g.name)
            np.testing.assert_allclose(g.quat, [1, 0, 0, 0])
            assert g.size[0] == pytest.approx(float(radius))


# ----------------------------------------------------------------------------------------------- gait2392

def osim_root(shared_data):
    return ET.parse(shared_data / "gait2392_subject01" / "models" / "subject01_simbody.osim").getroot()


def osim_joint_offsets(root):
    """{child body: (parent body, translation in parent, scale factor of the joint's translations)}."""
    out = {}
    for j in root.find(".//JointSet/objects"):
        frames = {f.get("name"): f for f in j.iter("PhysicalOffsetFrame")}
        parent = frames[j.find("socket_parent_frame").text]
        child = frames[j.find("socket_child_frame").text]
        scale = j.find(".//SpatialTransform/TransformAxis[@name='translation1']//scale")
        out[child.find("socket_parent").text.split("/")[-1]] = (
            parent.find("socket_parent").text.split("/")[-1],
            np.array([float(v) for v in parent.find("translation").text.split()]),
            float(scale.text), j)
    return out


@pytest.mark.shared_data
def test_generic_frames_match_gait2392_after_its_scale_factors(model, shared_data):
    """gait3d's generic offsets x subject01's scale factors == subject01's (scaled) offsets."""
    m = model
    offsets = osim_joint_offsets(osim_root(shared_data))
    checked = 0
    for child, (parent, t_scaled, scale, _j) in offsets.items():
        if child in ("pelvis",) or child.startswith("tibia"):
            continue
        b = m.body(child)
        assert m.body(b.parentid[0]).name == parent, child
        np.testing.assert_allclose(b.pos * scale, t_scaled, atol=2e-6, err_msg=child)
        np.testing.assert_allclose(b.quat, [1, 0, 0, 0], err_msg=child)
        checked += 1
    assert checked == 9  # femur, talus, calcn, toes x 2 sides, torso


def eval_knee_spline(joint, axis_name, q):
    from scipy.interpolate import CubicSpline
    sp = joint.find(f".//TransformAxis[@name='{axis_name}']//SimmSpline")
    x = [float(v) for v in sp.find("x").text.split()]
    y = [float(v) for v in sp.find("y").text.split()]
    return float(CubicSpline(x, y, bc_type="natural")(q))


@pytest.mark.shared_data
def test_knee_centre_is_gait2392_knee_translation_at_zero(model, shared_data):
    offsets = osim_joint_offsets(osim_root(shared_data))
    for side, mirror in (("r", 1), ("l", -1)):
        joint = offsets[f"tibia_{side}"][3]
        expected = [eval_knee_spline(joint, "translation1", 0.0), eval_knee_spline(joint, "translation2", 0.0), 0]
        np.testing.assert_allclose(model.body(f"tibia_{side}").pos, expected, atol=2e-5)


@pytest.mark.shared_data
def test_axes_and_signs_match_gait2392(model, shared_data):
    m = model
    offsets = osim_joint_offsets(osim_root(shared_data))
    for child, (_p, _t, _s, j) in offsets.items():
        for coord in [c.get("name") for c in j.iter("Coordinate")]:
            if coord.startswith("mtp"):
                assert coord not in [m.joint(i).name for i in range(m.njnt)]  # locked
                continue
            ta = [t for t in j.iter("TransformAxis") if (t.find("coordinates").text or "").strip() == coord]
            if coord.startswith("knee_angle"):
                ta = [t for t in ta if t.get("name").startswith("rotation")]
            assert len(ta) == 1, coord
            axis = np.array([float(v) for v in ta[0].find("axis").text.split()])
            np.testing.assert_allclose(m.joint(coord).axis, axis / np.linalg.norm(axis), atol=1e-7, err_msg=coord)
            if not coord.startswith(("pelvis_t", "pelvis_l", "pelvis_r", "ankle_angle_l")):
                rng = [float(v) for v in j.find(f".//Coordinate[@name='{coord}']/range").text.split()]
                np.testing.assert_allclose(m.joint(coord).range, rng, atol=1e-7, err_msg=coord)


@pytest.mark.shared_data
def test_mass_distribution_and_inertias_match_gait2392(model, shared_data):
    """The Scale tool keeps mass fractions and scales inertia by mass ratio x factor^2 (uniform factors)."""
    m = model
    root = osim_root(shared_data)
    offsets = osim_joint_offsets(root)
    bodies = {b.get("name"): b for b in root.iter("Body")}
    total_scaled = sum(float(b.find("mass").text) for b in bodies.values())
    assert total_scaled == pytest.approx(72.6, abs=1e-6)
    ratio = total_scaled / TOTAL_MASS_KG
    # a body's size factor is the factor of the joint translations expressed in it (the hip's for the pelvis,
    # the knee's for the femur, ...; toes share the foot's). No joint is expressed in the torso: its factor is
    # taken from the y of its mass centre, and its x and inertia must then agree with that one factor.
    torso = bodies["torso"]
    size = {"pelvis": offsets["femur_r"][2],
            "torso": float(torso.find("mass_center").text.split()[1]) / m.body("torso").ipos[1]}
    assert 1.0 < size["torso"] < 1.2
    for s in "rl":
        size.update({f"femur_{s}": offsets[f"tibia_{s}"][2], f"tibia_{s}": offsets[f"talus_{s}"][2],
                     f"talus_{s}": offsets[f"calcn_{s}"][2], f"calcn_{s}": offsets[f"toes_{s}"][2],
                     f"toes_{s}": offsets[f"toes_{s}"][2]})
    for name, b in bodies.items():
        mb = m.body(name)
        assert float(b.find("mass").text) == pytest.approx(mb.mass[0] * ratio, rel=1e-6), name
        com = np.array([float(v) for v in b.find("mass_center").text.split()])
        np.testing.assert_allclose(mb.ipos * size[name], com, atol=2e-6, err_msg=name)
        inertia = np.array([float(v) for v in b.find("inertia").text.split()])
        assert np.all(inertia[3:] == 0)
        np.testing.assert_allclose(mb.inertia * ratio * size[name] ** 2, inertia[:3], rtol=2e-4, err_msg=name)
        np.testing.assert_allclose(mb.iquat, [1, 0, 0, 0], atol=1e-12)


# ----------------------------------------------------------------------------------------------- signs

def test_body_fixed_zxy_order_hip_and_knee_and_lumbar(model):
    """R(parent->child) = Rz(a1) Rx(a2) Ry(a3) (OpenSim body-fixed), left side with mirrored X, Y axes."""
    m = model
    a = (0.4, -0.25, 0.3)
    cases = [("pelvis", "femur_r", "hip_{}_r", (1, 1)), ("pelvis", "femur_l", "hip_{}_l", (-1, -1)),
             ("femur_r", "tibia_r", "knee_{}_r", (1, 1)), ("femur_l", "tibia_l", "knee_{}_l", (-1, -1)),
             ("pelvis", "torso", "lumbar_{}", (1, 1))]
    names = {"hip": ("flexion", "adduction", "rotation"), "knee": ("angle", "adduction", "rotation"),
             "lumbar": ("extension", "bending", "rotation")}
    for parent, child, pattern, (sx, sy) in cases:
        n = names[pattern.split("_")[0]]
        q = qpos_of(m, {pattern.format(n[0]): -a[0] if pattern.startswith("knee") else a[0],
                        pattern.format(n[1]): a[1], pattern.format(n[2]): a[2]})
        d = kinematics(m, q)
        Rp = d.xmat[m.body(parent).id].reshape(3, 3)
        Rc = d.xmat[m.body(child).id].reshape(3, 3)
        a0 = -a[0] if pattern.startswith("knee") else a[0]
        expected = rot("z", a0) @ rot("x", sx * a[1]) @ rot("y", sy * a[2])
        np.testing.assert_allclose(Rp.T @ Rc, expected, atol=1e-12, err_msg=child)


def test_pelvis_translations_along_ground_axes_and_rotation_order(model):
    m = model
    q = qpos_of(m, {"pelvis_tx": 0.3, "pelvis_ty": 1.1, "pelvis_tz": -0.2, "pelvis_tilt": 0.2,
                    "pelvis_list": -0.1, "pelvis_rotation": 0.5})
    d = kinematics(m, q)
    np.testing.assert_allclose(body_ground(m, d, "pelvis"), [0.3, 1.1, -0.2], atol=1e-12)
    Rg = d.xmat[m.body("ground").id].reshape(3, 3)
    Rp = d.xmat[m.body("pelvis").id].reshape(3, 3)
    np.testing.assert_allclose(Rg.T @ Rp, rot("z", 0.2) @ rot("x", -0.1) @ rot("y", 0.5), atol=1e-12)


@pytest.mark.parametrize("side", ["r", "l"])
def test_positive_hip_flexion_moves_knee_forward(model, side):
    m = model
    d0 = kinematics(m, m.key("standing").qpos)
    d1 = kinematics(m, qpos_of(m, {f"hip_flexion_{side}": 0.5}))
    dx = body_ground(m, d1, f"tibia_{side}") - body_ground(m, d0, f"tibia_{side}")
    assert dx[0] > 0.15 and dx[1] > 0.03 and abs(dx[2]) < 1e-9


@pytest.mark.parametrize("side,medial", [("r", -1.0), ("l", 1.0)])
def test_positive_knee_adduction_moves_ankle_medially(model, side, medial):
    """Right leg: medial is ground -Z (= world +Y); left leg: ground +Z (= world -Y). + = adduction (varus)."""
    m = model
    d0 = kinematics(m, m.key("standing").qpos)
    d1 = kinematics(m, qpos_of(m, {f"knee_adduction_{side}": 0.1}))
    a0, a1 = (d.xpos[m.body(f"talus_{side}").id] for d in (d0, d1))
    dg = body_ground(m, d1, f"talus_{side}") - body_ground(m, d0, f"talus_{side}")
    assert medial * dg[2] > 0.04  # 0.43 m x sin(0.1 rad)
    assert -medial * (a1[1] - a0[1]) > 0.04  # world Y = -ground Z
    # the knee centre itself does not move: adduction is about a fixed centre in the tibia
    np.testing.assert_allclose(body_ground(m, d1, f"tibia_{side}"), body_ground(m, d0, f"tibia_{side}"), atol=1e-12)
    # hip adduction moves the knee medially in the same direction (same convention as gait2392's hip)
    d2 = kinematics(m, qpos_of(m, {f"hip_adduction_{side}": 0.1}))
    assert medial * (body_ground(m, d2, f"tibia_{side}") - body_ground(m, d0, f"tibia_{side}"))[2] > 0.03


@pytest.mark.parametrize("side", ["r", "l"])
def test_negative_knee_angle_flexes_knee(model, side):
    m = model
    d0 = kinematics(m, m.key("standing").qpos)
    d1 = kinematics(m, qpos_of(m, {f"knee_angle_{side}": -0.6}))
    dx = body_ground(m, d1, f"talus_{side}") - body_ground(m, d0, f"talus_{side}")
    assert dx[0] < -0.2 and dx[1] > 0.05  # ankle backward and up


@pytest.mark.parametrize("side,lateral", [("r", 1.0), ("l", -1.0)])
def test_knee_rotation_ankle_dorsiflexion_subtalar_inversion(model, side, lateral):
    m = model
    d0 = kinematics(m, m.key("standing").qpos)
    # + knee_rotation = internal: the toes turn medially
    d1 = kinematics(m, qpos_of(m, {f"knee_rotation_{side}": 0.3}))
    dz = (body_ground(m, d1, f"toes_{side}") - body_ground(m, d0, f"toes_{side}"))[2]
    assert -lateral * dz > 0.02
    # + ankle_angle = dorsiflexion: the toes go up
    d2 = kinematics(m, qpos_of(m, {f"ankle_angle_{side}": 0.3}))
    assert (body_ground(m, d2, f"toes_{side}") - body_ground(m, d0, f"toes_{side}"))[1] > 0.03
    # + subtalar_angle = inversion: lateral forefoot sphere s3 goes down relative to medial s2
    d3 = kinematics(m, qpos_of(m, {f"subtalar_angle_{side}": 0.3}))

    def drop(d):
        return (to_ground(m, d, d.geom_xpos[m.geom(f"contact_{side}_s3").id])[1]
                - to_ground(m, d, d.geom_xpos[m.geom(f"contact_{side}_s2").id])[1])
    assert drop(d3) < drop(d0) - 0.01


def test_left_right_mirror_symmetry(model):
    m = model
    rng = np.random.default_rng(0)
    for _ in range(5):
        values = {"pelvis_tilt": rng.uniform(-0.3, 0.3), "lumbar_extension": rng.uniform(-0.3, 0.3)}
        for c in LEG:
            v = rng.uniform(-0.3, 0.3)
            values[f"{c}_r"] = v
            values[f"{c}_l"] = v
        d = kinematics(m, qpos_of(m, values))
        mirror = np.array([1, 1, -1])
        for b in ("femur", "tibia", "talus", "calcn", "toes"):
            for attr in ("xpos", "xipos"):
                pr = to_ground(m, d, getattr(d, attr)[m.body(f"{b}_r").id])
                pl = to_ground(m, d, getattr(d, attr)[m.body(f"{b}_l").id])
                np.testing.assert_allclose(pl, pr * mirror, atol=1e-12, err_msg=(b, attr))
        for k in range(1, 7):
            pr = to_ground(m, d, d.geom_xpos[m.geom(f"contact_r_s{k}").id])
            pl = to_ground(m, d, d.geom_xpos[m.geom(f"contact_l_s{k}").id])
            np.testing.assert_allclose(pl, pr * mirror, atol=1e-12)
        # the whole-body centre of mass stays in the sagittal plane
        assert abs(to_ground(m, d, d.subtree_com[m.body("pelvis").id])[2]) < 1e-12


def test_dynamics_finite_and_free_fall(model):
    m = model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("standing").id)
    mujoco.mj_forward(m, d)
    assert np.all(np.isfinite(d.qacc))
    # no contact acts in MuJoCo itself: the pelvis falls at g
    assert d.ncon == 0
    assert d.qacc[m.joint("pelvis_ty").dofadr[0]] == pytest.approx(-9.80665, abs=1e-9)


# ----------------------------------------------------------------------------------------------- picture

@pytest.mark.skipif(not os.environ.get("MUJOCO_GL"), reason="set MUJOCO_GL=egl or osmesa to render")
def test_render_standing_frame(model, tmp_path):
    try:
        renderer = mujoco.Renderer(model, 480, 640)
    except Exception as exc:  # no OpenGL context on this machine
        pytest.skip(f"no OpenGL context: {exc}")
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key("standing").id)
    mujoco.mj_forward(model, d)
    renderer.update_scene(d, camera="front")
    img = renderer.render()
    renderer.close()
    skin = (img[..., 0] > 150) & (img[..., 1] > 120) & (img[..., 2] > 90) & (img[..., 0] > img[..., 2] + 30)
    rows = np.nonzero(skin.any(axis=1))[0]
    assert skin.sum() > 5000 and rows.max() - rows.min() > 0.5 * img.shape[0]  # a tall figure in the frame
    out = os.environ.get("GAIT3D_PNG")
    if out:
        import PIL.Image
        PIL.Image.fromarray(img).save(out)
