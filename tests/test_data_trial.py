"""Trials from every shared dataset with IK and GRF: events, windows, mapping, kinematics, processing."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from collocate.data import Table, detect_events, load_trial, lowpass, resample, spline_derivatives
from tests.data_helpers import raw_table, threshold_events

OPENCAP = [("opencap_subject4", t) for t in ("walking1", "walking2", "walking4", "walkingTO1", "walkingTO2",
                                             "walkingTO3")] + [("opencap_unfiltered", t) for t in
                                                               ("walking2", "walking3", "walking4")]
RCNL_SIM = ["TO_tracking", "VO_verification_MTG", "DO_designed_medial_thrust_gait", "DO_designed_HTO_opt"]
# (IK, GRF, channel -> foot as the README states it)
DATASETS = [(f"{f}/IK/{t}_ik.mot", f"{f}/ID/{t}_grf.mot", {"1": "right", "2": "left"}) for f, t in OPENCAP] + [
    ("rcnl_knee_oa/experimental/Trial12_Gait_IK_results.mot",
     "rcnl_knee_oa/experimental/Trial12_Gait_forces_filtered.mot", {"2": "right", "1": "left"}),
    ("rcnl_knee_oa/experimental/Trial12_Gait_IK_results_filtered.mot",
     "rcnl_knee_oa/experimental/Trial12_Gait_forces_filtered_cop.mot", {"2": "right", "1": "left"}),
    ("rcnl_knee_oa/TO_inputData_one_cycle/IKData/Trial12_Gait.sto",
     "rcnl_knee_oa/TO_inputData_one_cycle/GRFData/Trial12_Gait.sto", {"2": "right", "1": "left"}),
    ("rajagopal_walk/moco_example3DWalking/coordinates.sto",
     "rajagopal_walk/moco_example3DWalking/grf_walk.mot", {"r": "right", "l": "left"}),
    ("gait2392_subject01/subject01_walk1_ik.mot", "gait2392_subject01/subject01_walk1_grf.mot",
     {"0": "right", "1": "left"}),
] + [(f"rcnl_knee_oa/simulation_results/{s}/IKData/Trial12_Gait.sto",
      f"rcnl_knee_oa/simulation_results/{s}/GRFData/Trial12_Gait.sto", {"2": "right", "1": "left"}) for s in RCNL_SIM]


def _load(shared_data, ik, grf, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the Moco coordinates file has a wrong nColumns and degree-valued betas
        return load_trial(shared_data / ik, shared_data / grf, **kw)


@pytest.mark.parametrize("ik, grf, readme_mapping", DATASETS, ids=[d[0].split("/")[0] + ":" + d[0].split("/")[-1]
                                                                 for d in DATASETS])
def test_dataset_loads_with_events_and_mapping(shared_data, ik, grf, readme_mapping):
    trial = _load(shared_data, ik, grf)
    assert trial.mapping == readme_mapping  # inferred from CoP vs pelvis_tz (or names) = the README's check
    labels, raw = raw_table(shared_data / grf)
    for channel, foot in readme_mapping.items():
        names = [f"ground_force_{channel}_vy", f"{channel}_ground_force_vy"] + ["ground_force_vy"] * (channel == "0")
        fy_label = next(name for name in names if name in labels)
        hs, to = threshold_events(raw[:, 0], raw[:, labels.index(fy_label)])
        ev = trial.events(foot)
        dt = np.median(np.diff(raw[:, 0]))
        assert len(ev.heel_strike) == len(hs) and len(ev.toe_off) == len(to)
        assert np.all(np.abs(ev.heel_strike - hs) <= dt * 1.01) and np.all(np.abs(ev.toe_off - to) <= dt * 1.01)
    assert np.all(np.isfinite(trial.coordinates.data))
    hip = trial.coordinates.column("hip_flexion_r")
    assert 0.2 < np.ptp(hip) < 1.6  # radians whatever the file's unit


def test_explicit_mapping_overrides_wrong_external_loads(shared_data):
    ik, grf = "opencap_subject4/IK/walking1_ik.mot", "opencap_subject4/ID/walking1_grf.mot"
    xml = shared_data / "opencap_subject4/ID/walking1_external_forces.xml"
    wrong = _load(shared_data, ik, grf, external_loads=xml)
    assert list(wrong.feet) == ["right"] and wrong.feet["right"].channels == ["1", "2"]
    right = _load(shared_data, ik, grf, mapping="1=right,2=left", external_loads=xml)
    assert right.mapping == {"1": "right", "2": "left"}


def test_rcnl_treadmill_windows(shared_data):
    """Appendix A loaded intervals: plate 2 (right) 4 stances, plate 1 (left) 3 complete ones inside 0–4 s."""
    trial = _load(shared_data, *DATASETS[len(OPENCAP)][:2])
    right, left = trial.windows("right"), trial.windows("left")
    assert len(right) >= 3 and len(left) >= 3
    for (t0, t1), (hs, to) in zip(right, [(0.15, 0.81), (1.2, 1.86), (2.24, 2.9), (3.285, 3.95)]):
        assert abs(t0 - (hs - 0.05)) <= 0.0051 and abs(t1 - (to + 0.04)) <= 0.0051  # TO = first sample below
    assert [round(w[0] + 0.05, 3) for w in left] == [0.68, 1.725, 2.765]


@pytest.mark.parametrize("folder, name", OPENCAP)
def test_opencap_left_stance_window(shared_data, folder, name):
    trial = _load(shared_data, f"{folder}/IK/{name}_ik.mot", f"{folder}/ID/{name}_grf.mot")
    (t0, t1), = trial.windows("left")
    assert 0.4 < t0 + 0.05 < 0.65 and 1.15 < t1 - 0.04 < 1.3  # left stance ≈0.55–1.25 s (README §1)
    assert trial.windows("right") == []  # right stance starts before / ends after the recording


def test_one_call_inputs_for_a_problem(shared_data):
    trial = _load(shared_data, *DATASETS[len(OPENCAP)][:2], mass_kg=72.8)
    t0, t1 = trial.window("left", 1)
    grid = np.arange(t0, t1 + 1e-9, 0.01)
    kin = trial.kinematics(grid, ["knee_angle_l", "pelvis_ty"])
    q, qd, qdd = kin["knee_angle_l"]
    assert q.shape == qd.shape == qdd.shape == grid.shape
    # derivative agrees with a finite difference of the filtered values
    fine = np.arange(t0, t1, 0.001)
    qf = trial.kinematics(fine, ["knee_angle_l"]).q[:, 0]
    np.testing.assert_allclose(np.gradient(qf, fine)[5:-5], trial.kinematics(fine, ["knee_angle_l"]).qdot[5:-5, 0],
                               atol=0.02)
    reaction = trial.ground_reaction("left", grid)
    assert reaction.force.shape == (len(grid), 3) and reaction.cop.shape == (len(grid), 3)
    assert np.nanmax(reaction.force[:, 1]) / trial.body_weight_n == pytest.approx(822.4 / (72.8 * 9.80665), rel=0.02)
    stance = (grid > t0 + 0.06) & (grid < t1 - 0.05)
    assert not np.isnan(reaction.cop[stance]).any()


def test_model_mass(shared_data):
    trial = _load(shared_data, *DATASETS[0][:2],
                  model=shared_data / "opencap_subject4/Models/optimized_scale_and_markers.osim")
    assert trial.mass_kg == pytest.approx(62.6, abs=0.01)  # README: body-mass sum 62.6 kg


def test_lowpass_passes_slow_and_removes_fast():
    t = np.arange(0, 4, 0.005)
    slow, fast = np.sin(2 * np.pi * 1.0 * t), 0.5 * np.sin(2 * np.pi * 40.0 * t)
    out = lowpass(t, slow + fast, 6.0, 4)
    np.testing.assert_allclose(out[100:-100], slow[100:-100], atol=0.01)


def test_spline_derivatives_of_known_function():
    t = np.linspace(0, 2, 201)
    y = np.sin(3 * t)
    grid = np.linspace(0.1, 1.9, 37)
    q, qd, qdd = spline_derivatives(t, y, grid)
    np.testing.assert_allclose(q, np.sin(3 * grid), atol=1e-8)
    np.testing.assert_allclose(qd, 3 * np.cos(3 * grid), atol=1e-5)
    np.testing.assert_allclose(qdd, -9 * np.sin(3 * grid), atol=1e-3)
    np.testing.assert_allclose(resample(t, y, grid), np.sin(3 * grid), atol=1e-6)


def test_threshold_is_configurable():
    t = np.arange(10) * 0.01
    fy = np.array([0, 10, 30, 60, 60, 45, 25, 5, 0, 0.0])
    assert detect_events(t, fy).heel_strike.tolist() == [0.02]
    ev = detect_events(t, fy, threshold_n=50)
    assert ev.heel_strike.tolist() == [0.03] and ev.toe_off.tolist() == [0.05]


def test_kinematics_on_synthetic_table():
    """Coordinates given as a Table (rad): the one-call kinematics returns the analytic derivatives."""
    from collocate.data.grf import Channel, GroundReactions
    t = np.arange(0, 2.0001, 0.01)
    coords = Table(time=t, labels=["hip_flexion_r", "pelvis_tz"], data=np.stack([0.3 * np.sin(2 * t), 0 * t], 1),
                   in_degrees=False)
    force = np.zeros((len(t), 3))
    force[50:150, 1] = 700.0
    point = np.zeros((len(t), 3))
    point[:, 2] = 0.1
    grf = GroundReactions(time=t, channels={"7": Channel("7", force, point, np.zeros_like(force), "cop")})
    trial = load_trial(coords, grf)
    assert trial.mapping == {"7": "right"}
    kin = trial.kinematics(t[20:-20], cutoff_hz=None)
    np.testing.assert_allclose(kin.qdot[:, 0], 0.6 * np.cos(2 * t[20:-20]), atol=1e-6)
    assert trial.windows("right") == [(0.45, 1.54)]
