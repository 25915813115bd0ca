"""Importer structure on the real models (no OpenSim needed): coordinates, actuators, locks, contact spheres
(against the shared Falisse CSV), knee DOFs, CLI."""

from __future__ import annotations

import csv

import mujoco
import numpy as np
import pytest

from collocate import cli
from collocate.errors import ModelError
from collocate.osim.importer import import_osim
from tests.osim_import_helpers import DATASETS, MjEvaluator

METHOD_COORDINATES = {"pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz",
                      "lumbar_extension", "lumbar_bending", "lumbar_rotation"} | {
    f"{c}_{s}" for s in "rl" for c in ("hip_flexion", "hip_adduction", "hip_rotation", "knee_angle",
                                        "knee_adduction", "knee_rotation", "ankle_angle", "subtalar_angle")}
METHOD_FORCES = {"hip_flexion": 300, "hip_adduction": 200, "hip_rotation": 100, "knee_angle": 300,
                 "knee_adduction": 300, "knee_rotation": 300, "ankle_angle": 300, "subtalar_angle": 100,
                 "lumbar_extension": 200, "lumbar_bending": 200, "lumbar_rotation": 200}


def _model(shared_data, name, **kw):
    return import_osim(shared_data / DATASETS[name][0], **kw)


def _mj(report):
    return mujoco.MjModel.from_xml_string(report.mjcf)


def _name(m, kind, i):
    return mujoco.mj_id2name(m, kind, i)


@pytest.mark.parametrize("dataset", ["gait2392", "rcnl", "opencap"])
def test_add_knee_dofs_gives_method_coordinates_and_forces(shared_data, dataset):
    report = _model(shared_data, dataset, add_knee_dofs=True)
    assert set(report.coordinates) == METHOD_COORDINATES
    m = _mj(report)
    motors = {_name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a): a for a in range(m.nu)}
    assert set(motors) == METHOD_COORDINATES - {c for c in METHOD_COORDINATES if c.startswith("pelvis_")}
    for name, a in motors.items():
        assert _name(m, mujoco.mjtObj.mjOBJ_JOINT, m.actuator_trnid[a, 0]) == name
        assert m.actuator_gear[a, 0] == METHOD_FORCES[name.removesuffix("_r").removesuffix("_l")]
        np.testing.assert_array_equal(m.actuator_ctrlrange[a], [-1, 1])


def test_rcnl_uses_its_own_knee_adduction(shared_data):
    """RCNL's knee_load_{r,l} joints carry knee_adduction (locked in the .osim): unlocked and kept on tibia."""
    report = _model(shared_data, "rcnl", add_knee_dofs=True)
    m = _mj(report)
    for side, sign in (("r", 1), ("l", -1)):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"knee_adduction_{side}")
        assert _name(m, mujoco.mjtObj.mjOBJ_BODY, m.jnt_bodyid[j]) == f"tibia_{side}"
        np.testing.assert_allclose(m.jnt_axis[j], [sign, 0, 0], atol=1e-12)  # knee_load axis (±1 0 0)
    assert not any(n.startswith("added knee_adduction") for n in report.notices)
    assert sum(n.startswith("added knee_rotation") for n in report.notices) == 2


def test_knee_adduction_moves_the_ankle_medially_and_its_torque_is_the_distal_gravity_moment(shared_data):
    """Sign: +knee_adduction = varus (distal tibia medial). Static generalized force on knee_adduction =
    −(moment of the distal bodies' weight about the tibia X axis through the knee centre)."""
    report = _model(shared_data, "gait2392", add_knee_dofs=True)
    ev = MjEvaluator(report.mjcf)
    q = {n: 0.0 for n in report.coordinates}
    q["pelvis_ty"] = 1.0
    base, _ = ev.positions(q)
    for side, medial in (("r", -1.0), ("l", 1.0)):
        bent = dict(q, **{f"knee_adduction_{side}": 0.1})
        moved, _ = ev.positions(bent)
        assert medial * (moved[f"talus_{side}"][2] - base[f"talus_{side}"][2]) > 0.03
    m, d = ev.m, ev.d
    q["knee_angle_r"], q["hip_flexion_r"] = -0.6, 0.4
    tau = ev.inverse_dynamics(q, {n: 0.0 for n in q}, {n: 0.0 for n in q})
    tibia = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "tibia_r")
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "knee_adduction_r")
    knee = ev.to_ground(d.xanchor[j])
    axis = d.xaxis[j] @ ev.R_ground
    com, mass = ev.to_ground(d.subtree_com[tibia]), m.body_subtreemass[tibia]
    moment = np.cross(com - knee, mass * np.array([0, -9.80665, 0])) @ axis
    assert tau["knee_adduction_r"] == pytest.approx(-moment, abs=1e-9)


def test_default_locks_weld_arms_and_mtp_at_their_default_pose(shared_data):
    locked = _model(shared_data, "rajagopal")
    free = _model(shared_data, "rajagopal", lock=())
    arms = [n for n in free.coordinates if n not in locked.coordinates]
    assert set(arms) == {f"{c}_{s}" for s in "rl" for c in ("arm_flex", "arm_add", "arm_rot", "elbow_flex",
                                                              "pro_sup", "mtp_angle")}
    assert set(locked.locked) == set(arms)
    rng = np.random.default_rng(1)
    q = {n: rng.uniform(-0.3, 0.3) for n in locked.coordinates}
    q["knee_angle_r"] = q["knee_angle_l"] = 0.4
    a, sa = MjEvaluator(locked.mjcf).positions(q)
    b, sb = MjEvaluator(free.mjcf).positions(dict(q, **locked.locked))
    for name in b:
        np.testing.assert_allclose(a[name], b[name], atol=1e-12, err_msg=name)
    for name in sb:
        np.testing.assert_allclose(sa[name], sb[name], atol=1e-12, err_msg=name)


def test_free_toes_leave_mtp_free_with_mocos_passive_toe_torque(shared_data):
    """``free_toes``: the mtp joints free and actuated (the rest locked as by default), and MuJoCo's own passive
    force on each is Moco's example3DWalking ExpressionBasedCoordinateForce, −25·q − 2·q̇ (N·m)."""
    default = _model(shared_data, "rajagopal")
    toes = _model(shared_data, "rajagopal", free_toes=True)
    assert set(toes.coordinates) - set(default.coordinates) == {"mtp_angle_r", "mtp_angle_l"}
    assert set(default.locked) - set(toes.locked) == {"mtp_angle_r", "mtp_angle_l"}
    m = _mj(toes)
    data = mujoco.MjData(m)
    rng = np.random.default_rng(4)
    data.qpos[:], data.qvel[:] = m.qpos0 + rng.uniform(-0.3, 0.3, m.nq), rng.normal(size=m.nv)
    mujoco.mj_forward(m, data)
    for side in "rl":
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"mtp_angle_{side}")
        d, a = m.jnt_dofadr[j], m.jnt_qposadr[j]
        assert data.qfrc_passive[d] == pytest.approx(-25.0 * data.qpos[a] - 2.0 * data.qvel[d], rel=1e-12)
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"mtp_angle_{side}") >= 0
    others = [i for i in range(m.nv) if i not in {m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT,
                                                                                  f"mtp_angle_{s}")] for s in "rl"}]
    assert np.all(data.qfrc_passive[others] == 0.0)


def test_free_toes_without_toe_joints_is_a_clear_error():
    osim = ("<OpenSimDocument><Model name='m'><Ground name='ground'/><BodySet><objects/></BodySet>"
            "<JointSet><objects/></JointSet></Model></OpenSimDocument>")
    with pytest.raises(ModelError, match="free_toes: the model has no mtp_angle_r / mtp_angle_l"):
        import_osim(osim, free_toes=True)


def _set_a(shared_data):
    rows = [r for r in csv.reader(line for line in open(shared_data / "contact_spheres/falisse_contact_spheres.csv")
                                  if not line.startswith("#")) if r[0].startswith("A_")]
    return {r[1]: (r[2], np.array([float(v) for v in r[3:6]]), float(r[6])) for r in rows}


@pytest.mark.parametrize("strip_meshes", [False, True])
def test_falisse_spheres_scaled_with_the_foot(shared_data, strip_meshes):
    """gait2392 subject01's foot is scaled by 1.02708 (mesh scale factors = mtp offset / 0.1788)."""
    text = (shared_data / DATASETS["gait2392"][0]).read_text()
    if strip_meshes:
        text = text.replace("<scale_factors>1.02708 1.02708 1.02708</scale_factors>", "")
    m = _mj(import_osim(text))
    expected_scale = 1.02708 if not strip_meshes else np.linalg.norm([0.183643, -0.00205417, 0.00110925]) / \
        np.linalg.norm([0.1788, -0.002, 0.00108])
    for sphere, (body, pos, radius) in _set_a(shared_data).items():
        for side, mirror in (("r", 1), ("l", -1)):
            g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"contact_{side}_{sphere}")
            assert g >= 0
            assert _name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) == body[:-1] + side
            np.testing.assert_allclose(m.geom_pos[g], pos * [1, 1, mirror] * expected_scale, rtol=1e-6)
            assert m.geom_size[g, 0] == radius
            np.testing.assert_allclose(m.geom_user[g], [1e6, 2.0, 0.8, 0.8, 0.5, 0.2])
            assert (m.geom_contype[g], m.geom_conaffinity[g]) == (0, 0)


def test_mass_and_inertia_carry_over(shared_data):
    """Total mass = OpenSim's body masses (README: subject01 72.6 kg); body inertia about the COM = the .osim
    tensor rotated to MuJoCo's principal frame."""
    report = _model(shared_data, "gait2392", lock=())
    m = _mj(report)
    assert m.body_mass.sum() == pytest.approx(72.6, abs=0.05)
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.body_iquat[b])
    R = R.reshape(3, 3)
    full = R @ np.diag(m.body_inertia[b]) @ R.T
    import xml.etree.ElementTree as ET

    osim = ET.parse(shared_data / DATASETS["gait2392"][0]).getroot()
    xx, yy, zz, xy, xz, yz = (float(v) for v in osim.find(".//Body[@name='torso']/inertia").text.split())
    np.testing.assert_allclose(full, [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], rtol=1e-9, atol=1e-12)


def test_cli_writes_mjcf_and_reports_fits(shared_data, tmp_path, capsys):
    out = tmp_path / "subject01.xml"
    rc = cli.main(["import-osim", str(shared_data / DATASETS["gait2392"][0]), "-o", str(out), "--lock"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "knee_r_translation1 = spline(knee_angle_r): exact piecewise cubic" in text
    assert "dropped 92 forces" in text
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.njnt == 23 + 4  # 23 coordinates + 4 coupled knee translations, nothing locked
    assert str(tmp_path) not in text.replace(str(out), "")  # only the output path itself is echoed
    rc = cli.main(["import-osim", str(tmp_path / "missing.osim"), "-o", str(out)])
    assert rc == 2
