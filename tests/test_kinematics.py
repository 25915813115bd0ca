"""Body/site positions, point velocities and Jacobians against mj_kinematics, mj_objectVelocity and mj_jac."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import collocate

from .conftest import MODELS
from .random_models import random_tree_xml


def _models():
    xml = random_tree_xml(8, contact=True)
    for k in range(3):
        xml = xml.replace("<inertial", f'<site name="s{k}" pos="0.05 -0.02 0.1"/><Inertial', 1)
    xml = xml.replace("<Inertial", "<inertial")
    return [("random", xml, lambda: mujoco.MjModel.from_xml_string(xml)),
            ("gait3d", str(MODELS / "gait3d.xml"), lambda: mujoco.MjModel.from_xml_path(str(MODELS / "gait3d.xml")))]


@pytest.mark.parametrize("name,source,compile_model", _models(), ids=["random", "gait3d"])
def test_positions_velocities_jacobians_match_mujoco(name, source, compile_model):
    model = collocate.load_model(source)
    mj = compile_model()
    data = mujoco.MjData(mj)
    R, p0 = model.ground_rotation, model.ground_origin
    rng = np.random.default_rng(3)
    funcs = {}
    for _ in range(20):
        q = mj.qpos0 + rng.normal(scale=0.5, size=mj.nq)
        qd = rng.normal(size=mj.nv)
        data.qpos[:], data.qvel[:] = q, qd
        mujoco.mj_forward(mj, data)
        origins = model.body_origins(q)
        for b, body in enumerate(model.body_names):
            np.testing.assert_allclose(p0 + R @ origins[body], data.xpos[b], atol=1e-10)
        for s, site in enumerate(model.site_names):
            np.testing.assert_allclose(p0 + R @ model.site_positions(q)[site], data.site_xpos[s], atol=1e-10)
        for g in range(mj.ngeom):  # geom centres as body-fixed points
            if mj.geom_bodyid[g] == 0:
                continue
            body = model.body_names[mj.geom_bodyid[g]]
            if g not in funcs:
                funcs[g] = model.point_function(body, mj.geom_pos[g])
            fn = funcs[g]
            position, velocity, jacobian = (np.array(x) for x in fn(q, qd))
            vel6 = np.zeros(6)
            mujoco.mj_objectVelocity(mj, data, mujoco.mjtObj.mjOBJ_GEOM, g, vel6, 0)
            np.testing.assert_allclose(p0 + R @ position.ravel(), data.geom_xpos[g], atol=1e-10)
            np.testing.assert_allclose(R @ velocity.ravel(), vel6[3:], atol=1e-10)
            jacp = np.zeros((3, mj.nv))
            mujoco.mj_jacGeom(mj, data, jacp, None, g)
            np.testing.assert_allclose(R @ jacobian, jacp, atol=1e-10)
    assert len(funcs) >= 2
