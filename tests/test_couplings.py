"""Exact coupling splines (collocate.model.couplings.PiecewiseCubic): the truncated-power form reproduces OpenSim's
spline functions and their derivatives, survives the MJCF round trip, and drives the model's kinematics."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from collocate.model.couplings import PiecewiseCubic
from collocate.osim.functions import affine, piecewise_linear, simm_spline

KNOTS = np.array([-2.0944, -1.75, -1.2, -0.7, -0.3, 0.0, 0.1745])
VALUES = 0.01 * np.sin(2.5 * KNOTS) + 0.003 * KNOTS**2


@pytest.mark.parametrize("builder", [simm_spline, piecewise_linear])
def test_piecewise_cubic_is_the_spline_and_its_derivatives(builder):
    f = builder(KNOTS, VALUES)
    pc = PiecewiseCubic.interpolate(f, KNOTS, KNOTS[0], KNOTS[-1])
    x = np.linspace(-3.0, 1.0, 4001)  # beyond both ends: linear extrapolation like OpenSim
    np.testing.assert_allclose(pc.derivative(x), f(x), atol=1e-13)
    away = np.min(np.abs(x[:, None] - KNOTS[None]), axis=1) > 1e-3  # central differences straddle no knot
    h = 1e-5
    np.testing.assert_allclose(pc.derivative(x, 1)[away], ((f(x + h) - f(x - h)) / (2 * h))[away], atol=1e-8)
    np.testing.assert_allclose(pc.derivative(x, 2)[away], ((f(x + h) - 2 * f(x) + f(x - h)) / h**2)[away], atol=2e-4)
    assert PiecewiseCubic.from_data(pc.data) == pc


def test_breakpoints_follow_affine_compositions():
    spline = affine(0.0, 0.0).__class__("SimmSpline", simm_spline(KNOTS, VALUES), None, tuple(KNOTS))
    composed = affine(-1.5, 0.2).then(spline).then(affine(2.0, 0.01))  # 2·s(−1.5x + 0.2) + 0.01
    expected = sorted((k - 0.2) / -1.5 for k in KNOTS)
    np.testing.assert_allclose(composed.breaks, expected)
    pc = PiecewiseCubic.interpolate(composed, composed.breaks, -1, 1.5)
    x = np.linspace(-2, 2.5, 3001)
    np.testing.assert_allclose(pc.derivative(x), composed(x), atol=1e-13)


def test_casadi_evaluation_matches_numpy_and_its_autodiff():
    pc = PiecewiseCubic.interpolate(simm_spline(KNOTS, VALUES), KNOTS, KNOTS[0], KNOTS[-1])
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [pc.derivative(x), pc.derivative(x, 1), pc.derivative(x, 2),
                               ca.jacobian(pc.derivative(x), x), ca.jacobian(pc.derivative(x, 1), x)])
    for v in np.linspace(-2.5, 0.5, 37):
        out = [float(o) for o in f(v)]
        assert out[0] == pytest.approx(float(pc.derivative(np.array(v))), abs=1e-15)
        assert out[3] == pytest.approx(out[1], abs=1e-12) and out[4] == pytest.approx(out[2], abs=1e-12)


def test_imported_spline_coupling_drives_the_model(shared_data, tmp_path):
    """gait2392's knee translations: collocate's body positions at the dependent joints follow the exact spline
    (the MJCF's quartic polycoef is off by up to 0.24 mm), checked with MuJoCo's mj_kinematics."""
    import mujoco

    from collocate import load_model
    from collocate.osim.importer import import_osim

    report = import_osim(shared_data / "gait2392_subject01/models/subject01_simbody.osim")
    assert report.quartic_errors["knee_r_translation1"] > 1e-4 and report.fit_errors["knee_r_translation1"][1] < 1e-12
    path = tmp_path / "gait2392.xml"
    path.write_text(report.mjcf)
    model = load_model(path)
    coupling = next(c for c in model.couplings if c.dependent == "knee_r_translation1")
    assert coupling.spline is not None
    mj = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = np.zeros(model.n)
        q[model.coordinate_index("knee_angle_r")] = rng.uniform(-2.0, 0.1)
        qpos, _, _ = (np.array(v).ravel() for v in model.expansion_function(q, q, q))
        j = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, "knee_r_translation1")
        knee = q[model.coordinate_index("knee_angle_r")]
        assert qpos[mj.jnt_qposadr[j]] == pytest.approx(float(coupling.spline.derivative(np.array(knee))), abs=1e-15)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(mj, data)
        origins = np.array(model.kinematics_function(q)[0])
        tibia = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, "tibia_r")
        np.testing.assert_allclose(origins[:, tibia], np.array(model.to_ground(data.xpos[tibia])).ravel(), atol=1e-12)
