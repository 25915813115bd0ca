"""Goals (collocate.problem.goals): the centre-of-pressure tracking goals against independent references — an
analytic case on MuJoCo's own sphere positions, a rigid move of the whole body that the foot-frame goal must not
see, and the plates' CoP in the raw GRF file after a real solve."""

from __future__ import annotations

import json
from types import SimpleNamespace

import casadi as ca
import mujoco
import numpy as np
import pytest

from collocate.gait.mechanics import motion_from_states
from collocate.api import solve
from collocate.data import read_storage
from collocate.model import load_model
from collocate.problem import load_problem
from collocate.problem.goals import COP_MIN_LOAD_N, CopInFootTracking, CopTracking, GoalContext, GrfTracking, Point

from .conftest import ROOT

GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
RCNL_GRF = "rcnl_knee_oa/experimental/Trial12_Gait_forces_filtered.mot"
RCNL_CHANNEL = {"right": "2", "left": "1"}  # the Gupta problem's mapping
TRACKING_ONLY = ["goals.effort.factors={}"]


@pytest.fixture(scope="module")
def gait3d():
    return load_model(ROOT / "models" / "gait3d.xml")


def _pressed_feet(model, frames=12):
    """Both feet pressed 5–25 mm into the floor, ankles and subtalar joints rocking (rad, m; rad/s, m/s)."""
    t = np.linspace(0.0, 1.0, frames)
    q = np.zeros((frames, model.n))
    lowest = min(model.point_function(s.body, s.position)(q[0], q[0])[0][1] - s.radius for s in model.contact_spheres)
    q[:, model.coordinate_index("pelvis_ty")] = -float(lowest) - 0.015 - 0.010 * np.sin(2 * np.pi * 2 * t)
    for side, phase in (("r", 0.0), ("l", 1.3)):
        q[:, model.coordinate_index(f"ankle_angle_{side}")] = 0.12 * np.sin(2 * np.pi * 3 * t + phase)
        q[:, model.coordinate_index(f"subtalar_angle_{side}")] = 0.10 * np.sin(2 * np.pi * 5 * t + phase)
    return q, np.gradient(q, t, axis=0)


def test_cop_goal_is_the_squared_cop_distance(gait3d):
    """At states with both feet on the floor, the goal's integrand (weight 1) equals Σ_feet (F_y,sim/F_y,meas)²·
    |c_sim − c_meas|² for a 'measured' CoP displaced by a known vector and a measured load 0.8 × the simulated one;
    the simulated CoP is checked against one computed here from the sphere centres of MuJoCo's own mj_kinematics
    (points of application half the indentation below the floor, as the Hunt–Crossley model puts them)."""
    model = gait3d
    q, qd = _pressed_feet(model)
    motion = motion_from_states(model, np.arange(len(q)), q, qd, "right")
    mj = model.compile_fresh()
    data = mujoco.MjData(mj)
    qpos = np.array(model.expansion_function.map(len(q))(q.T, qd.T, qd.T)[0]).T
    forces, _ = model.sphere_loads(q, qd)
    feet = np.array(model.sphere_feet)
    shift = {"right": np.array([0.012, 0.0, -0.007]), "left": np.array([-0.02, 0.0, 0.004])}  # m
    for k in range(len(q)):
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(mj, data)
        ref, expected = [], 0.0
        for side in model.feet:
            sim = motion.feet[side]
            assert sim.force[k, 1] > 20.0  # N: the foot is loaded
            mine = [i for i, f in enumerate(feet) if f == side]
            centres = np.array([model.ground_rotation.T @ (data.geom_xpos[mj.geom(model.contact_spheres[i].name).id]
                                                          - model.ground_origin) for i in mine])  # ground frame, m
            radius = np.array([model.contact_spheres[i].radius for i in mine])
            depth = radius - centres[:, 1]  # indentation below the floor y = 0
            points = centres - (radius - depth / 2)[:, None] * np.array([0.0, 1.0, 0.0])  # the contact model's
            force = forces[k, mine]  # points of application
            moment = np.cross(points, force).sum(axis=0)
            independent = np.array([moment[2], 0.0, -moment[0]]) / force[:, 1].sum()  # CoP on y = 0
            assert np.linalg.norm((sim.cop[k] - independent)[[0, 2]]) < 1e-9
            measured_load = 0.8 * sim.force[k, 1]
            ref += [*(sim.cop[k] + shift[side])[[0, 2]], 1.0 / measured_load ** 2]
            expected += (1 / 0.8) ** 2 * float(shift[side] @ shift[side])
        tau, force, moment = model.point_dynamics_function(q[k], qd[k], np.zeros(model.n), np.zeros(3),
                                                           model.sphere_positions)
        point = Point(q[k], qd[k], None, None, force, moment, None)
        value = float(CopTracking.integrand(model, point, ca.DM(ref), ca.DM([1.0])))
        assert value == pytest.approx(expected, rel=1e-9)


def test_grf_goal_weights_the_vertical_error_by_its_factor(gait3d):
    """The GRF goal's integrand (weight 1) at pressed feet, against each foot's simulated force moved by a known
    error (N): (|e_horizontal|² + vertical_factor·e_vertical²) / BW², so vertical_factor 0 tracks the shear forces
    alone."""
    model = gait3d
    q, qd = _pressed_feet(model)
    error = {"right": np.array([12.0, -30.0, 5.0]), "left": np.array([-4.0, 50.0, 9.0])}  # N, ground frame
    body_weight = 700.0
    _, force, moment = model.point_dynamics_function(q[0], qd[0], np.zeros(model.n), np.zeros(3),
                                                     model.sphere_positions)
    point = Point(q[0], qd[0], None, None, force, moment, body_weight)
    simulated = np.array(force)
    ref = np.concatenate([simulated[:, k] + error[side] for k, side in enumerate(model.feet)])
    for factor in (0.0, 0.25, 1.0):
        expected = sum(e[0] ** 2 + factor * e[1] ** 2 + e[2] ** 2 for e in error.values()) / body_weight ** 2
        value = float(GrfTracking.integrand(model, point, ca.DM([*ref, 1.0]), ca.DM([1.0, factor])))
        assert value == pytest.approx(expected, rel=1e-12)
        # outside the tracked phase (its reference's last value 0) the same error costs nothing
        assert float(GrfTracking.integrand(model, point, ca.DM([*ref, 0.0]), ca.DM([1.0, factor]))) == 0.0


def test_grf_goal_in_double_support_tracks_where_both_plates_carry_the_body(gait3d):
    """Plates that load the right foot over 0–0.62 s and the left over 0.50–1.10 s (a weight transfer from 0.50 to
    0.62 s, the vertical forces ramping through 20 N at each end): ``phase: double_support`` tracks the forces at
    the times between 0.50 and 0.62 s only (within one 10 ms sample of the ends), ``stance`` at every time; with
    the problem's event threshold at 350 N (half the plateau) the double support is 0.525–0.595 s."""

    class Plates:
        def ground_reaction(self, side, times):
            on, off = {"right": (0.0, 0.62), "left": (0.50, 1.10)}[side]
            vertical = 700.0 * np.clip(np.minimum(times - on, off - times) / 0.05, 0.0, 1.0)  # N; > 20 N inside
            return SimpleNamespace(force=np.column_stack([0.1 * vertical, vertical, -0.05 * vertical]))

    times = np.arange(0.0, 1.1001, 0.01)
    ctx = SimpleNamespace(trial=Plates(), model=gait3d, event_threshold_n=20.0)
    stance = GrfTracking(1.0).reference(ctx, times)
    double = GrfTracking(1.0, phase="double_support").reference(ctx, times)
    plates = np.hstack([ctx.trial.ground_reaction(side, times).force for side in gait3d.feet])
    np.testing.assert_allclose(stance[:, :-1], plates)  # the forces are the plates' in either phase
    np.testing.assert_allclose(double[:, :-1], plates)
    assert np.all(stance[:, -1] == 1.0)
    inside = (times > 0.50 + 0.011) & (times < 0.62 - 0.011)
    outside = (times < 0.50 - 0.001) | (times > 0.62 + 0.001)
    assert np.all(double[inside, -1] == 1.0) and np.all(double[outside, -1] == 0.0)
    assert GrfTracking.reference_count(gait3d) == double.shape[1] == 3 * len(gait3d.feet) + 1
    high = GrfTracking(1.0, phase="double_support").reference(SimpleNamespace(**{**vars(ctx), "event_threshold_n":
                                                                                  350.0}), times)[:, -1]
    assert np.all(high[(times > 0.525 + 0.011) & (times < 0.595 - 0.011)] == 1.0)
    assert np.all(high[(times < 0.525 - 0.001) | (times > 0.595 + 0.001)] == 0.0)


def _cop_goal_values(model, q, qd, ref):
    """Per frame, (CopTracking, CopInFootTracking) integrands (weight 1) at the states q, qd and references."""
    values = []
    for k in range(len(q)):
        _, force, moment = model.point_dynamics_function(q[k], qd[k], np.zeros(model.n), np.zeros(3),
                                                         model.sphere_positions)
        point = Point(ca.DM(q[k]), qd[k], None, None, force, moment, None)
        values.append([float(goal.integrand(model, point, ca.DM(r[k]), ca.DM([1.0])))
                       for goal, r in zip((CopTracking, CopInFootTracking), ref)])
    return np.array(values)


def test_cop_in_foot_goal_follows_the_foot_not_the_floor(gait3d):
    """The 'measured' CoP is the simulated one at the reference states displaced by a known vector, under a load
    1.25 × the simulated one. At the reference states both CoP goals are Σ_loaded feet (1/1.25)²·|shift|² (loaded:
    measured vertical force above COP_MIN_LOAD_N). Then the whole body is moved rigidly — 3 cm forward, 2 cm
    sideways and turned 20° about the vertical — which moves the simulated CoP with the feet (the floor is flat and
    level, friction depends on velocity only): the foot-frame goal must still be (1/1.25)²·|shift|² per loaded foot
    (its target moves with the foot, and the rocking ankles make the foot frames' rotation non-trivial), while the
    ground-frame goal grows by the move."""
    model = gait3d
    q, qd = _pressed_feet(model)
    frames = np.arange(len(q), dtype=float)
    motion = motion_from_states(model, frames, q, qd, "right")
    shift = {"right": np.array([0.012, 0.0, -0.007]), "left": np.array([-0.02, 0.0, 0.004])}  # m, ground frame
    plates = {side: SimpleNamespace(force=1.25 * motion.feet[side].force, cop=motion.feet[side].cop + shift[side])
              for side in model.feet}
    trial = SimpleNamespace(ground_reaction=lambda side, times: plates[side])
    ctx = GoalContext(model, lambda times: (q, qd, np.zeros_like(q)), 600.0, trial)
    ref = [goal(1.0).reference(ctx, frames) for goal in (CopTracking, CopInFootTracking)]
    loaded = {side: plates[side].force[:, 1] > COP_MIN_LOAD_N for side in model.feet}
    expected = sum(loaded[side] * (1 / 1.25) ** 2 * float(shift[side] @ shift[side]) for side in model.feet)
    assert all(loaded[side].sum() >= len(q) // 2 for side in model.feet)  # the check is not vacuous
    np.testing.assert_allclose(_cop_goal_values(model, q, qd, ref), np.column_stack([expected, expected]),
                               rtol=1e-9)

    moved = q.copy()
    moved[:, model.coordinate_index("pelvis_tx")] += 0.03
    moved[:, model.coordinate_index("pelvis_tz")] += 0.02
    moved[:, model.coordinate_index("pelvis_rotation")] += np.radians(20.0)
    moved_motion = motion_from_states(model, frames, moved, qd, "right")
    for side in model.feet:  # the move carries the simulated CoP (checked, not assumed) and keeps the loads
        np.testing.assert_allclose(moved_motion.feet[side].force[:, 1], motion.feet[side].force[:, 1], rtol=1e-9)
        assert np.min(np.linalg.norm((moved_motion.feet[side].cop - motion.feet[side].cop)[:, [0, 2]], axis=1)) > 0.005
    values = _cop_goal_values(model, moved, qd, ref)
    np.testing.assert_allclose(values[:, 1], expected, rtol=1e-6)
    assert np.all((values[:, 0] > 2.0 * expected)[expected > 0])


def _cop_rms_mm_from_files(out, data_root) -> dict:
    """Per foot, the RMS horizontal distance (mm) between the CoP in grf.mot and the plates' CoP computed here from
    the raw RCNL force file (channel by the problem's mapping, linear interpolation): the file gives force F, a
    point p on the floor and the moment M about it, so CoP = p + (M_z/F_y, 0, −M_x/F_y). Where both vertical forces
    exceed COP_MIN_LOAD_N."""
    written, raw = read_storage(out / "grf.mot"), read_storage(data_root / RCNL_GRF)
    out_rms = {}
    for side, s in (("right", "r"), ("left", "l")):
        channel = RCNL_CHANNEL[side]
        at = lambda name: np.interp(written.time, raw.time, raw.column(name))  # noqa: E731
        fy_plate = at(f"ground_force_{channel}_vy")
        safe = np.where(fy_plate > COP_MIN_LOAD_N, fy_plate, 1.0)
        plate = np.column_stack([at(f"ground_force_{channel}_px") + at(f"ground_moment_{channel}_mz") / safe,
                                 at(f"ground_force_{channel}_pz") - at(f"ground_moment_{channel}_mx") / safe])
        sim = np.column_stack([written.column(f"ground_force_{s}_p{a}") for a in "xz"])
        loaded = (fy_plate > COP_MIN_LOAD_N) & (written.column(f"ground_force_{s}_vy") > COP_MIN_LOAD_N)
        out_rms[side] = float(1000 * np.sqrt(np.mean(np.sum((sim - plate)[loaded] ** 2, axis=1))))
    return out_rms


@pytest.fixture(scope="module")
def rcnl_cop(tmp_path_factory, shared_data):
    """RCNL right stance 0, tracking only, without and with CoP tracking (weight 1e4 per m²)."""
    results = {}
    for name, extra in (("off", []), ("on", ["goals.cop_tracking.weight=1e4"])):
        out = tmp_path_factory.mktemp(f"rcnl_cop_{name}")
        solution = solve(load_problem(GUPTA, TRACKING_ONLY + extra), out, verbose=False)
        results[name] = (solution, json.loads((out / "summary.json").read_text()), out)
    return results


@pytest.mark.solve
@pytest.mark.slow
def test_cop_tracking_brings_the_cop_closer_to_the_plates(rcnl_cop, shared_data):
    """Measured 2026-12-17: right 38.5 → 21.8 mm, left 48.6 → 19.5 mm RMS (docs/validation.md)."""
    off, on = (_cop_rms_mm_from_files(rcnl_cop[k][2], shared_data) for k in ("off", "on"))
    assert rcnl_cop["on"][1]["status"] == "success"
    assert "cop_tracking" in rcnl_cop["on"][1]["objective_terms"]
    for side in ("right", "left"):
        assert on[side] < 0.75 * off[side], (side, off[side], on[side])
        assert on[side] == pytest.approx(rcnl_cop["on"][1]["tracking_quality"]["cop_rms_mm"][side], rel=0.05)


@pytest.mark.solve
@pytest.mark.slow
def test_stance_foot_fit_warnings(rcnl_cop):
    """issue 18: tracking only, the stance foot's CoP is 38.5 mm RMS from the plates (> 30 mm: warned) and its
    vertical GRF 9.4 % BW (≤ 10 %: not); with CoP tracking (1e4) the CoP is 21.8 mm (not warned) and the vertical
    GRF 16.9 % BW (warned). The warnings are in summary.json."""
    off, on = (rcnl_cop[k][1]["warnings"] for k in ("off", "on"))
    cop = lambda found: [w for w in found if "CoP is" in w]  # noqa: E731
    grf = lambda found: [w for w in found if "vertical GRF is" in w]  # noqa: E731
    assert len(cop(off)) == 1 and not grf(off)
    assert not cop(on) and len(grf(on)) == 1
