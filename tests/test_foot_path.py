"""The foot-path goal (collocate.problem.goals.FootPath) and its offsets (collocate.gait.foot_path): the
integrand's forward kinematics against MuJoCo's mj_kinematics, the offset fit against the analysis module's foot
progression angle on real toe-out trials and against a moved copy of a trial, and the must-show: a +15° toe-out
target on OpenCap subject 4 walking1 changes the solution's foot progression angle (measured by the analysis
module, not by the goal) by 15 ± 2°."""

from __future__ import annotations

import dataclasses
import json

import casadi as ca
import mujoco
import numpy as np
import pytest

from collocate.gait.summaries import foot_progression_angle
from collocate.api import solve
from collocate.conventions import FOOT_BODY
from collocate.data import Table
from collocate.errors import ProblemError
from collocate.model import load_model
from collocate.problem import load_problem
from collocate.problem.file import load_problem_model, load_problem_trial, window_times
from collocate.gait.foot_path import FootOffsets, fit_offsets, shifted_path, stance_in, vertical_rotation
from collocate.problem.goals import FOOT_PATH_VALUES, FootPath, Point
from collocate.gait.reference import trial_motion

from .conftest import ROOT

PROBLEM = ROOT / "problems" / "foot_path_tracking.yaml"
INVERSE = ROOT / "problems" / "foot_path_inverse.yaml"
SUBJECT = "opencap_subject4"


def _trial_sets(data, name):
    folder = data / SUBJECT
    return [f"trial.ik={folder / 'IK' / f'{name}_ik.mot'}", f"trial.grf={folder / 'ID' / f'{name}_grf.mot'}"]


def test_heading_turns_each_footfall_about_itself():
    """The other foot's path in a stance window holds two footfalls a step length apart (the end of one stance,
    the start of the next) with a swing between. A +15° heading must turn each footfall about its own place: every
    footfall keeps its mean position (a toe-out is not a wider or a crossed step), the orientations turn by 15°, and
    the swing moves continuously between them. One pivot for the whole window (the mean of both footfalls, 0.65 m
    from each) would move them sideways by ∓0.65·sin 15° = 17 cm."""
    n = 40
    x = np.concatenate([np.full(10, 0.0), np.linspace(0.0, 1.3, 22)[1:-1], np.full(10, 1.3)])
    origins = np.column_stack([x, 0.02 + 0.05 * np.sin(np.pi * np.clip((np.arange(n) - 9) / 21, 0, 1)),
                               np.full(n, 0.1)])  # right foot 10 cm right (+Z) of the line of progression (+X)
    loaded = np.r_[np.ones(10, bool), np.zeros(20, bool), np.ones(10, bool)]
    rotations = np.repeat(np.eye(3)[None], n, axis=0)
    moved, turned = shifted_path(origins, rotations, loaded, FootOffsets(heading_deg=15.0), "right",
                                 np.array([1.0, 0.0, 0.0]))
    for run in (slice(0, 10), slice(30, 40)):
        assert moved[run].mean(axis=0) == pytest.approx(origins[run].mean(axis=0), abs=1e-12)
    toe = turned[:, :, 0]  # the foot's long axis (x) in the ground frame
    assert np.degrees(np.arctan2(toe[:, 2], toe[:, 0])) == pytest.approx(np.full(n, 15.0))  # toes to the right
    assert np.max(np.linalg.norm(np.diff(moved, axis=0), axis=1)) < 0.07  # no jump in the swing (steps ≤ 6.2 cm)


def test_integrand_matches_mj_kinematics():
    """At a random configuration of gait3d, with a target = MuJoCo's own foot pose (mj_kinematics, world → ground
    frame) displaced by δ and turned by θ about the vertical, the integrand (weight w, loads ρ) is
    w·Σ ρ·(|δ|² + 2(1 − cos θ))."""
    model = load_model(ROOT / "models" / "gait3d.xml")
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.4, 0.4, model.n)
    mj = model.compile_fresh()
    data = mujoco.MjData(mj)
    data.qpos[:] = np.array(model.expansion_function(q, q, q)[0]).ravel()
    mujoco.mj_kinematics(mj, data)
    R_g, o_g = model.ground_rotation, model.ground_origin
    ref, expected, weight = [], 0.0, 7.0
    for side, delta, theta, rho in (("right", [0.01, -0.02, 0.005], 0.3, 1.0), ("left", [0.0, 0.03, -0.01], -0.2, 0.5)):
        b = model.body_id(FOOT_BODY[side])
        origin = R_g.T @ (data.xpos[b] - o_g)
        rotation = R_g.T @ data.xmat[b].reshape(3, 3)
        ref += [origin + delta, (vertical_rotation(theta) @ rotation).ravel(), [rho]]
        expected += rho * (np.sum(np.square(delta)) + 2 * (1 - np.cos(theta)))
    ref = np.concatenate(ref)
    assert ref.size == FOOT_PATH_VALUES * len(model.feet)
    zeros = ca.SX.zeros(model.n)
    point = Point(ca.DM(q), zeros, zeros, ca.SX.zeros(len(model.actuators)), None, None, None)
    value = float(ca.evalf(FootPath.integrand(model, point, ca.DM(ref), ca.DM([weight]))))
    assert value == pytest.approx(weight * expected, rel=1e-9)


@pytest.fixture(scope="module")
def subject4(shared_data):
    problem = load_problem(PROBLEM, _trial_sets(shared_data, "walking1"))
    return problem, load_problem_model(problem)


def _trial(problem, data, name):
    p = load_problem(PROBLEM, _trial_sets(data, name))
    return p, load_problem_trial(p)


def test_fitted_heading_follows_the_foot_progression_angle(subject4, shared_data):
    """For each natural → toe-out pair of subject 4, the fitted heading (mean over the stance, the foot's x axis)
    lies within 3.5° of the change of the analysis module's foot progression angle (at heel strike, heel → toes
    axis); both are toe-out (> 5°)."""
    problem, model = subject4
    for natural, modified in (("walking1", "walkingTO1"), ("walking2", "walkingTO2"), ("walking4", "walkingTO3")):
        angles = {}
        for name in (natural, modified):
            p, trial = _trial(problem, shared_data, name)
            start, end = window_times(p, trial)
            angles[name] = foot_progression_angle(model, trial_motion(model, trial, np.linspace(start, end, 80),
                                                                      p.filter, "left"), "left")
            if name == natural:
                own, stance = trial, stance_in(trial, "left", start, end)
        fitted = fit_offsets(model, own, trial, "left", stance)
        change = angles[modified] - angles[natural]
        assert change > 5 and fitted.heading_deg > 5
        assert fitted.heading_deg == pytest.approx(change, abs=3.5), (natural, modified)


def test_place_of_the_walk_in_the_lab_drops_out(subject4, shared_data):
    """The same trial walked 0.3 m further and 0.2 m to the side in the lab fits to zero offsets."""
    problem, model = subject4
    p, trial = _trial(problem, shared_data, "walking1")
    table = trial.coordinates
    moved = table.data.copy()
    moved[:, table.index("pelvis_tx")] += 0.3
    moved[:, table.index("pelvis_tz")] += 0.2
    other = dataclasses.replace(trial, coordinates=Table(table.time, table.labels, moved, table.in_degrees,
                                                         dict(table.header), table.name, table.source))
    start, end = window_times(p, trial)
    fitted = fit_offsets(model, trial, other, "left", stance_in(trial, "left", start, end))
    assert abs(fitted.heading_deg) < 1e-6 and abs(fitted.mediolateral_m) < 1e-6
    assert abs(fitted.anteroposterior_m) < 1e-6


def test_offsets_and_offsets_from_exclude_each_other(shared_data, tmp_path):
    text = PROBLEM.read_text().replace("  foot_path:\n    weight: 1000\n", "  foot_path:\n    weight: 1000\n    "
                                       "heading_deg: 5\n    offsets_from: {ik: x.mot, grf: y.mot}\n")
    assert "offsets_from: {ik" in text
    path = tmp_path / "both.yaml"
    path.write_text(text.replace("../../shared/data", str(shared_data)))
    with pytest.raises(ProblemError, match=r"goals\.foot_path\.heading_deg.*offsets or offsets_from, not both"):
        load_problem(path)


@pytest.mark.solve
@pytest.mark.slow
@pytest.mark.parametrize("path", [PROBLEM, INVERSE], ids=["collocation", "inverse"])
def test_toe_out_target_gives_the_foot_progression_angle(shared_data, tmp_path, path):
    """Must-show (issue 20): a +15° toe-out target on walking1 changes the solution's foot progression angle
    (summary.json's analysis, from the solved motion) by 15 ± 2°, in either formulation (the inverse one moves
    its own foot-path target by goals.foot_path's offsets). The change is against the same problem without the
    offsets (heading 0): the same model, contact and mesh, whose own angle differs from the trial's (collocation:
    by 1.8°, measured 2026-12-20, with the contact fit's CoP term)."""
    angles = {}
    for heading in (0, 15):
        problem = load_problem(path, _trial_sets(shared_data, "walking1") + [f"goals.foot_path.heading_deg={heading}"])
        solution = solve(problem, tmp_path / f"heading{heading}", verbose=False)
        assert solution.success
        summary = json.loads((tmp_path / f"heading{heading}" / "summary.json").read_text())
        angles[heading] = summary["analysis"]["foot_progression_angle_deg"]["post"]
    assert angles[15] - angles[0] == pytest.approx(15.0, abs=2.0)
    assert abs(angles[0] - summary["analysis"]["foot_progression_angle_deg"]["pre"]) < 3.0  # near the trial's


def test_loaded_mask_reads_the_problems_event_threshold(subject4, shared_data):
    """The goal tracks a foot only where the plate loads it above ``trial.event_threshold_n``: on walking1's GRF
    samples inside the window, the left foot's mask at 20 N and at 350 N is the raw GRF file's left vertical force
    (channel 2, read here without the trial loader) above each threshold; the two masks differ."""
    from types import SimpleNamespace

    from collocate.data import read_storage
    from collocate.gait.reference import trial_kinematics

    problem, model = subject4
    trial = load_problem_trial(problem)
    start, end = window_times(problem, trial)
    raw = read_storage(shared_data / SUBJECT / "ID" / "walking1_grf.mot")
    inside = (raw.time >= start) & (raw.time <= end)
    times, vertical = raw.time[inside], raw.data[inside, raw.index("ground_force_2_vy")]
    goal = FootPath(1.0, FootOffsets(10.0, 0.0, 0.0))
    left = list(model.feet).index("left")
    masks = {}
    for threshold in (20.0, 350.0):
        ctx = SimpleNamespace(model=model, trial=trial, body_weight_n=problem.mass_kg * 9.81,
                              reference=lambda t: trial_kinematics(trial, model, t, problem.filter),
                              event_threshold_n=threshold, filter=problem.filter)
        masks[threshold] = goal.reference(ctx, times)[:, FOOT_PATH_VALUES * left + 12] > 0.5
        np.testing.assert_array_equal(masks[threshold], vertical > threshold)
    assert masks[350.0].sum() < masks[20.0].sum() - 5


def test_fitted_offsets_read_the_problems_filter(subject4, shared_data):
    """``offsets_from`` fits both trials' IK filtered as the problem's ``trial.filter`` says (every shipped file:
    10 Hz), not the filter's default (6 Hz): the goal's target with fitted offsets, in a context with the problem's
    filter, is the one with the offsets fitted at 10 Hz given explicitly (heading 11.27° on walking1 → walkingTO1,
    against 11.34° at 6 Hz)."""
    from types import SimpleNamespace

    from collocate.data import load_trial
    from collocate.data.processing import FilterSpec
    from collocate.gait.reference import trial_kinematics

    problem, model = subject4
    assert problem.filter.cutoff_hz == 10.0
    trial = load_problem_trial(problem)
    start, end = window_times(problem, trial)
    times = np.linspace(start, end, 40)
    other = [str(shared_data / SUBJECT / "IK" / "walkingTO1_ik.mot"), str(shared_data / SUBJECT / "ID" /
                                                                          "walkingTO1_grf.mot")]
    fitted = FootPath(1.0, offsets_from=(*other, None))
    ctx = SimpleNamespace(model=model, trial=trial, body_weight_n=problem.mass_kg * 9.81, event_threshold_n=20.0,
                          reference=lambda t: trial_kinematics(trial, model, t, problem.filter), filter=problem.filter)
    stance = stance_in(trial, "left", start, end)
    modified = load_trial(*other, dict(trial.mapping), mass_kg=problem.mass_kg)
    offsets = {hz: fit_offsets(model, trial, modified, "left", stance, spec=FilterSpec(hz, 4)) for hz in (6.0, 10.0)}
    assert abs(offsets[10.0].heading_deg - offsets[6.0].heading_deg) > 0.03
    np.testing.assert_allclose(fitted.reference(ctx, times), FootPath(1.0, offsets[10.0]).reference(ctx, times),
                               atol=1e-12)
