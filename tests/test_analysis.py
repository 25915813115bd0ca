"""Post-hoc analyses (collocate.gait) on constructed cases whose answers the tests work out themselves:
hand arithmetic, or MuJoCo's own ``mj_kinematics`` (never the analysis code) for landmark positions."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from collocate.gait import summaries as A
from collocate.gait import mechanics as M
from collocate import load_model
from collocate.data import FootReaction

from .conftest import MODELS

GAIT3D = MODELS / "gait3d.xml"
N, DT = 101, 0.01  # test motions: 0–1 s at 100 Hz
UP = np.array([0.0, 1.0, 0.0])


@pytest.fixture(scope="module")
def model():
    return load_model(GAIT3D)


@pytest.fixture(scope="module")
def zero_g_model():
    return load_model(GAIT3D.read_text().replace('gravity="0 0 -9.80665"', 'gravity="0 0 0"'))


# ---- construction helpers (independent of collocate.gait) -------------------------------------------
def _mj_posed(model, q_row):
    """MjData after mj_kinematics at one configuration, and the ground frame's rotation and origin (world)."""
    data = mujoco.MjData(model.mjmodel)
    for name, value in zip(model.coordinate_names, q_row):
        data.joint(name).qpos[0] = value
    mujoco.mj_kinematics(model.mjmodel, data)
    ground = data.body("ground")
    return data, ground.xmat.reshape(3, 3), ground.xpos


def mj_ground_positions(model, q_row, bodies):
    """Ground-frame origins (m) of ``bodies`` at one configuration, straight from MuJoCo's mj_kinematics."""
    data, R, o = _mj_posed(model, q_row)
    return {b: R.T @ (data.body(b).xpos - o) for b in bodies}


def mj_knee_anchor(model, q_row, side):
    """Ground-frame anchor (m) of the knee_angle joint from MuJoCo."""
    data, R, o = _mj_posed(model, q_row)
    return R.T @ (data.joint(f"knee_angle_{side[0]}").xanchor - o)


def heading_axes(heading_deg):
    """Direction of travel d and the right-of-travel axis m (ground frame) for a heading about +Y."""
    h = math.radians(heading_deg)
    return np.array([math.cos(h), 0.0, -math.sin(h)]), np.array([math.sin(h), 0.0, math.cos(h)])


def walking_q(model, heading_deg=0.0, speed=1.2, sway_m=0.0, **coordinates):
    """(N, n) coordinates: pelvis translating at ``speed`` (m/s) along the heading, facing it (pelvis_rotation),
    with a medio-lateral sway ``sway_m``·sin(2πt) that returns to zero at t = 1 s; other coordinates constant."""
    t = np.arange(N) * DT
    d, m = heading_axes(heading_deg)
    path = speed * t[:, None] * d + sway_m * np.sin(2 * np.pi * t)[:, None] * m
    q = np.zeros((N, model.n))
    names = list(model.coordinate_names)
    q[:, names.index("pelvis_tx")], q[:, names.index("pelvis_tz")] = path[:, 0], path[:, 2]
    q[:, names.index("pelvis_ty")] = 0.93
    q[:, names.index("pelvis_rotation")] = math.radians(heading_deg)
    for name, value in coordinates.items():
        q[:, names.index(name)] = value
    return q


def loaded_mask(foot, first="right"):
    """Foot ``first`` loaded for samples 10–69 (HS 0.10 s, TO 0.70 s); the other for 0–4 and from 60 (HS 0.60 s)."""
    i = np.arange(N)
    return (i >= 10) & (i < 70) if foot == first else (i < 5) | (i >= 60)


def vertical_feet(model, q, force_n=700.0, first="right"):
    """Both feet loaded vertically (N) under their ankle while in stance (CoP from MuJoCo); nan CoP unloaded."""
    t = np.arange(N) * DT
    feet = {}
    for foot in ("right", "left"):
        mask = loaded_mask(foot, first)
        cop = np.array([mj_ground_positions(model, row, [f"talus_{foot[0]}"])[f"talus_{foot[0]}"] for row in q])
        cop[:, 1] = 0.0
        force = np.where(mask[:, None], force_n * UP, 0.0)
        feet[foot] = FootReaction(foot, t, force, np.where(mask[:, None], cop, np.nan), np.zeros((N, 3)))
    return feet


def motion(model, q, feet, side="right", static=False):
    zeros = np.zeros_like(q) if static else None
    return M.Motion(np.arange(len(q)) * DT, model.coordinate_names, q, feet, side, zeros, zeros)


# ---- peaks ----------------------------------------------------------------------------------------------
def test_peaks_of_an_analytic_double_hump():
    # Stance 0.2–1.0 s; s = stance fraction; curve = 0.7 sin²(2πs) on the first half, 0.9 sin²(2πs) on the
    # second: maxima 0.7 at s = 0.25 (t = 0.4 s) and 0.9 at s = 0.75 (t = 0.8 s); 10 outside the stance.
    t = np.arange(0, 1.2 + 1e-9, 0.005)
    s = (t - 0.2) / 0.8
    curve = np.where(s < 0.5, 0.7, 0.9) * np.sin(2 * np.pi * s) ** 2
    curve = np.where((s < 0) | (s > 1), 10.0, curve)
    first, second = M.peaks(t, curve, 0.2, 1.0)
    assert first == pytest.approx(0.7, abs=1e-12)
    assert second == pytest.approx(0.9, abs=1e-12)


def test_peak_changes_absolute_and_percent():
    out = A.peak_changes((2.0, 1.0), (1.0, 1.5))
    assert out["first"]["change"] == -1.0 and out["first"]["change_percent"] == pytest.approx(-50.0)
    assert out["second"]["change"] == 0.5 and out["second"]["change_percent"] == pytest.approx(50.0)


# ---- knee moments ---------------------------------------------------------------------------------------
def static_knee_case(model, side, medial_m=0.03, posterior_m=0.05, force_n=700.0):
    """Standing still (q = 0 but pelvis height), only ``side`` loaded by a vertical force whose line passes
    ``medial_m`` medial and ``posterior_m`` posterior of the knee centre (from MuJoCo)."""
    q = np.zeros((N, model.n))
    q[:, model.coordinate_index("pelvis_ty")] = 0.93
    knee = mj_knee_anchor(model, q[0], side)
    lateral = np.array([0.0, 0.0, 1.0 if side == "right" else -1.0])  # ground +Z is the right leg's lateral
    cop = knee + np.array([-posterior_m, -knee[1], 0.0]) - medial_m * lateral
    feet = {f: FootReaction(f, np.arange(N) * DT, np.zeros((N, 3)), np.full((N, 3), np.nan), np.zeros((N, 3)))
            for f in ("right", "left")}
    feet[side] = FootReaction(side, np.arange(N) * DT, np.tile(force_n * UP, (N, 1)), np.tile(cop, (N, 1)),
                              np.zeros((N, 3)))
    return motion(model, q, feet, side, static=True)


@pytest.mark.parametrize("side", ["right", "left"])
def test_vertical_force_medial_and_posterior_of_the_knee_gives_positive_kam_and_kfm(zero_g_model, side):
    # No gravity, no motion: the knee moments are the ground reaction's alone. 700 N up, 3 cm medial, 5 cm
    # posterior of the knee centre: external varus moment 700 × 0.03 = 21 N·m, external flexion 700 × 0.05 = 35.
    out = M.external_knee_moments(zero_g_model, static_knee_case(zero_g_model, side), side)
    np.testing.assert_allclose(out["kam"], 21.0, atol=1e-9)
    np.testing.assert_allclose(out["kfm"], 35.0, atol=1e-9)


def test_lateral_force_gives_negative_kam_and_gravity_only_shifts_it(model):
    # With gravity the shank and foot weights add a small moment; the sign still follows the force's side.
    lateral = M.external_knee_moments(model, static_knee_case(model, "right", medial_m=-0.03), "right")["kam"]
    medial = M.external_knee_moments(model, static_knee_case(model, "right", medial_m=0.03), "right")["kam"]
    assert np.all(lateral < -15) and np.all(medial > 15)
    np.testing.assert_allclose(medial - lateral, 700 * 0.06, atol=1e-9)


def test_kfm_sign_comes_from_the_model(zero_g_model):
    # Flip the right knee's flexion axis (flexion positive, as in Rajagopal): the external KFM must not change.
    text = GAIT3D.read_text().replace('gravity="0 0 -9.80665"', 'gravity="0 0 0"').replace(
        '<joint name="knee_angle_r" type="hinge" axis="0 0 1" range="-2.0943951 0.17453293"/>',
        '<joint name="knee_angle_r" type="hinge" axis="0 0 -1" range="-0.17453293 2.0943951"/>')
    flipped = load_model(text)
    assert M.coordinate_sign(zero_g_model, "knee_angle_r", "right", "flexion") == -1.0
    assert M.coordinate_sign(flipped, "knee_angle_r", "right", "flexion") == 1.0
    out = M.external_knee_moments(flipped, static_knee_case(flipped, "right"), "right")
    np.testing.assert_allclose(out["kfm"], 35.0, atol=1e-9)


@pytest.mark.parametrize("side", ["right", "left"])
def test_grf_moment_kam_matches_inverse_dynamics_without_gravity(zero_g_model, side):
    case = static_knee_case(zero_g_model, side)
    np.testing.assert_allclose(M.grf_knee_adduction_moment(zero_g_model, case, side), 21.0, atol=1e-9)


def test_moment_normalisations():
    # 50 N·m for 70 kg, 1.75 m: 100·50/(70·9.80665·1.75) = 4.1621 %BW·Ht; 50/70 = 0.7143 N·m/kg.
    assert M.percent_bw_ht(50.0, 70.0, 1.75) == pytest.approx(5000 / (70 * 9.80665 * 1.75))
    assert M.per_kg(50.0, 70.0) == pytest.approx(50 / 70)


# ---- critical coordinates -------------------------------------------------------------------------------
def test_critical_coordinates_worked_by_hand():
    # Δ (deg) of the five rotations: hip_flexion −4, knee_angle 0, ankle 2, hip_adduction 3, subtalar 4;
    # pelvis_tx (a translation, +0.5 m) takes no part.
    # mean = (−4 + 0 + 2 + 3 + 4)/5 = 1; deviations −5, −1, 1, 2, 3; squares 25+1+1+4+9 = 40;
    # population SD = √(40/5) = √8 = 2.828; threshold = |1| + 2.828 = 3.828 → |−4| and |4| are critical, 3 is not.
    # (The sample SD √(40/4) = 3.162 would give 4.162 and no critical coordinate: the test pins the choice.)
    names = ["hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_adduction_r", "subtalar_angle_r", "pelvis_tx"]
    delta = np.array([-4.0, 0.0, 2.0, 3.0, 4.0])
    k = np.arange(40)
    rng = np.random.default_rng(1)
    q_pre = rng.normal(size=(40, 6))
    wiggle = 0.1 * np.sin(2 * np.pi * k / 40)[:, None]  # zero mean over the window
    q_post = q_pre + np.concatenate([np.radians(delta), [0.5]]) + wiggle
    out = A.critical_coordinates(names, q_pre, q_post)
    assert out["threshold_deg"] == pytest.approx(1 + math.sqrt(8))
    assert out["critical"] == ["hip_flexion_r", "subtalar_angle_r"]
    assert set(out["delta_deg"]) == set(names[:5])
    assert out["delta_deg"]["ankle_angle_r"] == pytest.approx(2.0, abs=1e-9)
    assert A.critical_coordinates(names, q_pre, q_post, ddof=1)["critical"] == []


def test_consistent_critical_coordinates():
    trials = [["ankle", "hip"], ["ankle", "hip"], ["ankle"], ["ankle", "knee"], ["hip", "knee"]]
    # ankle 4/5 = 80 % ✓, hip 3/5 = 60 %, knee 2/5 = 40 %
    assert A.consistent_critical_coordinates(trials) == ["ankle"]
    assert A.consistent_critical_coordinates(trials, threshold=0.6) == ["ankle", "hip"]
    assert A.consistent_critical_coordinates([]) == []


# ---- step parameters, foot progression angle ------------------------------------------------------------
def test_step_parameters_from_constructed_ankle_positions(model):
    # Walking at 1.2 m/s along a 30° heading, pelvis swaying 2 cm·sin(2πt) to the right of travel, all joints
    # at 0. The ankles sit at a fixed offset from the pelvis; the hips are ±0.0835 m apart along the pelvis z axis
    # (gait3d), so at right HS (t = 0.1 s) and left HS (t = 0.6 s):
    # step length = 1.2 × 0.5 = 0.6 m; step width = 2 × 0.0835 + 0.02 (sin 0.2π − sin 1.2π) = 0.167 + 0.04 sin 36°;
    # step time = 0.5 s.
    hip_z = model.mjmodel.body("femur_r").pos[2]
    assert hip_z == pytest.approx(0.0835) and model.mjmodel.body("femur_l").pos[2] == pytest.approx(-0.0835)
    q = walking_q(model, heading_deg=30.0, sway_m=0.02)
    out = A.step_parameters(model, motion(model, q, vertical_feet(model, q)), "right")
    assert out["step_length_m"] == pytest.approx(0.6, abs=1e-9)
    assert out["step_width_m"] == pytest.approx(0.167 + 0.04 * math.sin(math.radians(36)), abs=1e-9)
    assert out["step_time_s"] == pytest.approx(0.5, abs=1e-12)


def test_step_width_is_positive_whichever_leg_is_affected(model):
    # Left leg affected and landing first (HS 0.1 s), right HS at 0.6 s, no sway.
    q = walking_q(model, heading_deg=0.0)
    out = A.step_parameters(model, motion(model, q, vertical_feet(model, q, first="left"), "left"), "left")
    # left HS 0.1 s, right HS 0.6 s; width = right − left along right-of-travel = 2 × 0.0835 (no sway)
    assert out["step_width_m"] == pytest.approx(0.167, abs=1e-9)
    assert out["step_length_m"] == pytest.approx(0.6, abs=1e-9)


def test_step_parameters_on_a_treadmill(model):
    # The overground walk of the previous test seen from the subject: pelvis held in place (no sway), the belt
    # moving at 1.2 m/s backwards along a 30° heading. In the belt's frame the right footfall (t = 0.1 s) has
    # moved 1.2 × 0.5 = 0.6 m back by the left one (t = 0.6 s): step length 0.6 m, width 0.167 m, time 0.5 s.
    d, _ = heading_axes(30.0)
    q = walking_q(model, heading_deg=30.0, speed=0.0)
    mo = motion(model, q, vertical_feet(model, q))
    mo = M.Motion(mo.time, mo.coordinate_names, mo.q, mo.feet, "right", belt_velocity=-1.2 * d)
    out = A.step_parameters(model, mo, "right")
    assert out["step_length_m"] == pytest.approx(0.6, abs=1e-9)
    assert out["step_width_m"] == pytest.approx(0.167, abs=1e-9)
    np.testing.assert_allclose(M.progression_direction(model, mo), d, atol=1e-12)


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("heading_deg", [0.0, -40.0])
def test_foot_rotated_15_degrees_outward_reads_plus_15(model, side, heading_deg):
    # The foot's heel→toe axis (calcn → toes origin) already points β = atan(0.00108/0.1788) lateral in gait3d;
    # rotating the hip externally by 15° − β (negative hip_rotation on both sides: the left axis is mirrored)
    # points it 15° lateral of the direction of travel. Checked here with MuJoCo's kinematics.
    s = side[0]
    toes = model.mjmodel.body(f"toes_{s}").pos
    beta = math.atan2(abs(toes[2]), toes[0])
    assert (toes[2] > 0) == (side == "right")  # the offset is lateral on both sides
    q = walking_q(model, heading_deg, **{f"hip_rotation_{s}": -(math.radians(15.0) - beta)})
    at_hs = mj_ground_positions(model, q[10], [f"calcn_{s}", f"toes_{s}"])  # heel strike at 0.1 s
    axis = at_hs[f"toes_{s}"] - at_hs[f"calcn_{s}"]
    d, right_of_travel = heading_axes(heading_deg)
    lateral = right_of_travel if side == "right" else -right_of_travel
    assert math.degrees(math.atan2(axis @ lateral, axis @ d)) == pytest.approx(15.0, abs=1e-9)
    feet = vertical_feet(model, q, first=side)
    assert A.foot_progression_angle(model, motion(model, q, feet, side), side) == pytest.approx(15.0, abs=1e-9)


def test_toe_in_reads_negative(model):
    q = walking_q(model, 0.0, hip_rotation_r=math.radians(10.0))  # internal rotation
    assert A.foot_progression_angle(model, motion(model, q, vertical_feet(model, q)), "right") < -9.0


# ---- lever arms -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("side", ["right", "left"])
def test_grf_line_3cm_lateral_and_5cm_posterior_of_the_knee(model, side):
    # Walking along a 20° heading; in stance the foot's force F = 80 d + 700 up − 60 m (N, d = travel,
    # m = right of travel). Offset a = a_d d + a_l l from the knee centre K (MuJoCo), l = lateral axis of the leg:
    # in the frontal plane (⟂ d) the line through K + a along (F_up, F_l) passes |a_l|·F_up/√(F_up² + F_l²) from K,
    # so a_l = e·√(F_up² + F_l²)/F_up gives the distance e; e runs 2 → 4 cm over stance (mean 3 cm), lateral.
    # Sagittal (⟂ m): a_d = −0.05·√(F_d² + F_up²)/F_up: 5 cm posterior. The CoP is that point slid along F to y = 0.
    # Expected: frontal −3 cm signed (lateral, valgus-producing), 3 cm absolute; sagittal +5 cm (posterior).
    d, m = heading_axes(20.0)
    lat = m if side == "right" else -m
    q = walking_q(model, 20.0)
    feet = vertical_feet(model, q, first=side)
    mask = loaded_mask(side, side)
    f_d, f_up, f_m = 80.0, 700.0, -60.0
    force = f_d * d + f_up * UP + f_m * m
    f_lat = force @ lat
    e = np.linspace(0.02, 0.04, mask.sum())
    cop = np.full((N, 3), np.nan)
    for k, i in enumerate(np.flatnonzero(mask)):
        point = (mj_knee_anchor(model, q[i], side) + e[k] * math.hypot(f_up, f_lat) / f_up * lat
                 - 0.05 * math.hypot(f_d, f_up) / f_up * d)
        cop[i] = point - point[1] / force[1] * force
    feet[side] = FootReaction(side, feet[side].time, np.where(mask[:, None], force, 0.0), cop, np.zeros((N, 3)))
    out = A.grf_lever_arm(model, motion(model, q, feet, side), side)
    assert out["frontal_m"] == pytest.approx(-0.03, abs=1e-9)
    assert out["frontal_abs_m"] == pytest.approx(0.03, abs=1e-9)
    assert out["sagittal_m"] == pytest.approx(0.05, abs=1e-9)
    assert out["sagittal_abs_m"] == pytest.approx(0.05, abs=1e-9)


# ---- from a solution's states, summaries and tables -----------------------------------------------------
def test_motion_from_states_sums_the_contact_spheres(model):
    q = walking_q(model, 0.0)
    q[:, model.coordinate_index("pelvis_ty")] = 0.93 - 0.015  # feet pressed into the floor
    qd = np.zeros_like(q)
    mo = M.motion_from_states(model, np.arange(3) * DT, q[:3], qd[:3], "right")
    forces, points = model.contact_function(q[1], qd[1], np.zeros(3), model.sphere_positions)
    forces, points = np.array(forces), np.array(points)
    right = [k for k, s in enumerate(model.contact_spheres) if s.body.endswith("_r")]
    np.testing.assert_allclose(mo.feet["right"].force[1], forces[:, right].sum(axis=1), rtol=1e-12)
    total_moment = np.cross(points[:, right].T, forces[:, right].T).sum(axis=0)
    r = mo.feet["right"]
    np.testing.assert_allclose(np.cross(r.cop[1], r.force[1]) + r.free_moment[1], total_moment, atol=1e-9)
    assert abs(r.cop[1][1]) < 1e-12


def test_summarize_and_participant_table(model):
    q = walking_q(model, 0.0)
    pre = motion(model, q, vertical_feet(model, q))
    q2 = walking_q(model, 0.0, hip_rotation_r=math.radians(-10.0), hip_adduction_r=math.radians(-2.0))
    post = motion(model, q2, vertical_feet(model, q2))
    summary = A.summarize(model, pre, post, "right", height_m=1.75, mass_kg=model.total_mass)
    assert summary["critical_coordinates"]["critical"] == ["hip_rotation_r"]
    # 10° external hip rotation turns the foot 10° out (the 2° hip abduction tilts it by a few hundredths)
    assert summary["foot_progression_angle_deg"]["change"] == pytest.approx(10.0, abs=0.05)
    assert summary["kam"]["pre"]["first_peak_pct_bw_ht"] == pytest.approx(
        M.percent_bw_ht(summary["kam"]["pre"]["first_peak_nm"], model.total_mass, 1.75))
    json.dumps(summary)
    rows = A.participant_table([summary, summary])
    by = {r["metric"]: r for r in rows}
    assert by["step.pre.step_length_m"]["mean"] == pytest.approx(0.6) and by["step.pre.step_length_m"]["sd"] == 0.0
    assert by["consistent_critical_coordinates"]["names"] == ["hip_rotation_r"]


# ---- figures --------------------------------------------------------------------------------------------
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def walk_summaries(model):
    q = walking_q(model, 0.0)
    pre = motion(model, q, vertical_feet(model, q))
    out = []
    for rotation in (-8.0, -10.0, -12.0):
        q2 = walking_q(model, 0.0, hip_rotation_r=math.radians(rotation), sway_m=0.01)
        out.append(A.summarize(model, pre, motion(model, q2, vertical_feet(model, q2)), "right", 1.75, 70.0))
    return out


@pytest.mark.slow
def test_each_figure_is_a_png(walk_summaries, tmp_path):
    from collocate.reports import figures as F

    percent = np.linspace(0, 100, 101)
    hump = np.sin(np.pi * percent / 100) ** 2
    kam = {"pre": [hump * a for a in (40, 45, 42)], "post": [hump * a for a in (5, 8, 6)]}
    kfm = {"pre": [hump * a for a in (30, 35, 32)], "post": [hump * a for a in (28, 33, 30)]}
    first = walk_summaries[0]["critical_coordinates"]
    figs = {"moments": F.knee_moments_figure(percent, kam, kfm),
            "coordinates": F.coordinate_changes_figure(first["delta_deg"], first["critical"], first["threshold_deg"]),
            "steps": F.step_parameters_figure(walk_summaries),
            "levers": F.lever_arms_figure(walk_summaries)}
    for name, fig in figs.items():
        png = F.to_png(fig)
        assert png.startswith(PNG_SIGNATURE) and len(png) > 5000, name
    F.save(F.lever_arms_figure(walk_summaries), tmp_path / "levers.png")
    assert (tmp_path / "levers.png").read_bytes().startswith(PNG_SIGNATURE)
