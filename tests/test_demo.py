"""`collocate demo`: one run (session fixture, in a temporary folder), checked against independent references.

* The synthetic GRF is dynamically consistent with the synthetic kinematics: inverse dynamics of the written IK
  file with the written GRF file applied (read back through ``load_trial``, the path real data take) leaves small
  pelvis residual forces. The synthesis never computed this (it solved the implicit dynamics at its own mesh
  points with its own accelerations), so the check can fail.
* The written trial has one complete right stance inside the data, as real data must for the KAM window.
* The KAM solve succeeded, lowered both KAM peaks, and wrote its outputs; the run took less than the budget.
* No path under ``../shared`` was opened, and the problem file names no machine-absolute path.
* The participant is physiological (issue 18 item 6), from the written files against fixed targets: no swing-foot
  vertical force above 20 N, heel-strike peaks at most 1.5 body weights, the trial's KFM peaks at most 80 N·m; and
  the headline reports the outcome against the simulated baseline.
"""

from __future__ import annotations

import builtins
import io
import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

from collocate import demo
from collocate.data import load_trial, read_storage
from collocate.problem.file import load_problem
from collocate.gait.reference import trial_inverse_dynamics
from collocate.conventions import GRAVITY

SHARED = (Path(__file__).resolve().parents[2] / "shared").as_posix()
SWING_FORCE_MAX_N = 20.0  # N: method.md's event threshold; a swing foot must not reach it
HEEL_STRIKE_PEAK_MAX_BW = 1.5  # body weights: vertical GRF over the first 15 % of the stance
KFM_PEAK_MAX_NM = 80.0  # N·m: normal walking ≈ 30–60 N·m for 75 kg
SWING_GUARD_S = 0.03  # s: the synthetic events may differ from the curves' by a few 10-ms samples
BUDGET_S = 300.0  # s: loose on purpose (CI machines vary); the target on a 2-core machine is 120 s


@pytest.fixture(scope="session")
def demo_run(tmp_path_factory):
    """Run the demo once, recording every file opened (builtins.open and io.open)."""
    folder = tmp_path_factory.mktemp("demo") / "collocate-demo"
    opened, real_open = [], builtins.open

    def recording_open(file, *args, **kwargs):
        if isinstance(file, (str, os.PathLike)):
            opened.append(os.path.abspath(os.fspath(file)))
        return real_open(file, *args, **kwargs)

    mp = pytest.MonkeyPatch()
    mp.setattr(builtins, "open", recording_open)
    mp.setattr(io, "open", recording_open)
    t0 = time.perf_counter()
    try:
        result = demo.run_demo(folder, verbose=False)
    finally:
        mp.undo()
    elapsed = time.perf_counter() - t0
    print(f"\ncollocate demo: {elapsed:.1f} s\n{demo.headline(result)}")
    return result, opened, elapsed


def _trial(folder: Path):
    problem = load_problem(folder / demo.PROBLEM_FILE)
    trial = load_trial(folder / demo.IK_FILE, folder / demo.GRF_FILE, external_loads=folder / demo.LOADS_FILE,
                       mass_kg=problem.mass_kg)
    return problem, trial


@pytest.mark.solve
@pytest.mark.slow
def test_synthetic_grf_is_consistent_with_synthetic_kinematics(demo_run):
    result, _, _ = demo_run
    problem, trial = _trial(result.folder)
    model = result.solution.model
    t0, t1 = trial.span
    times = trial.coordinates.time[(trial.coordinates.time > t0 + 0.02) & (trial.coordinates.time < t1 - 0.02)]
    tau = trial_inverse_dynamics(model, trial, times, problem.filter)
    body_weight = problem.mass_kg * GRAVITY
    forces = [model.coordinate_index(c) for c in ("pelvis_tx", "pelvis_ty", "pelvis_tz")]
    rms_pct = 100 * np.sqrt(np.mean(tau[:, forces] ** 2, axis=0)) / body_weight
    # q̈ here comes from a spline through the written 10 ms samples, not the collocation solution's own
    # accelerations, which differ most at the synthetic heel-strike impact: measured ~8 % BW fore-aft, ~2.5 %
    # vertical. Wrong or swapped feet, or GRF off by a factor, give tens of % BW.
    assert np.all(rms_pct < 12.0), f"pelvis residual force RMS {rms_pct} % BW"


@pytest.mark.solve
@pytest.mark.slow
def test_synthetic_trial_has_one_complete_right_stance(demo_run):
    result, _, _ = demo_run
    _, trial = _trial(result.folder)
    stances = trial.events("right", demo.DEMO_EVENT_THRESHOLD_N).stances()
    assert len(stances) == 1
    hs, to = stances[0]
    assert trial.span[0] + 0.05 <= hs and to + 0.04 <= trial.span[1]
    assert 0.5 < to - hs < 0.9  # s: stance of walking at ~1.2 m/s
    peak_bw = trial.peak_vertical_n("right") / trial.body_weight_n
    assert 0.9 < peak_bw < 3.0


@pytest.mark.solve
@pytest.mark.slow
def test_kam_solve_succeeds_and_lowers_both_kam_peaks(demo_run):
    result, _, _ = demo_run
    summary = json.loads((result.folder / "kam" / "summary.json").read_text())
    assert summary["status"] == "success"
    pre, post = summary["kam_peaks_nm"]["pre"], summary["kam_peaks_nm"]["post"]
    assert all(b < a for a, b in zip(pre, post)), (pre, post)
    assert "KAM peaks" in demo.headline(result) and "→" in demo.headline(result)


@pytest.mark.solve
@pytest.mark.slow
def test_outputs_exist(demo_run):
    result, _, _ = demo_run
    folder = result.folder
    for name in (demo.IK_FILE, demo.GRF_FILE, demo.LOADS_FILE, demo.PROBLEM_FILE, "gait3d.xml", "synthesis.json",
                 "demo_summary.json", "kam/states.sto", "kam/controls.sto", "kam/grf.mot", "kam/knee_moments.sto",
                 "kam/summary.json"):
        assert (folder / name).is_file(), name
    assert json.loads((folder / "synthesis.json").read_text())["success"]


@pytest.mark.solve
@pytest.mark.slow
def test_no_shared_file_read_and_no_absolute_paths(demo_run):
    result, opened, _ = demo_run
    assert opened, "the recording of opened files did not work"
    assert not [p for p in opened if Path(p).as_posix().startswith(SHARED)]
    text = (result.folder / demo.PROBLEM_FILE).read_text()
    assert "/shared" not in text.split("\n# Rerun")[-1] and str(Path.cwd()) not in text
    assert str(result.folder) not in (result.folder / "demo_summary.json").read_text()


@pytest.mark.solve
@pytest.mark.slow
def test_time_budget(demo_run):
    _, _, elapsed = demo_run
    assert elapsed < BUDGET_S


def _vertical_grf(folder: Path):
    """Time (s) and vertical force (N) per foot of the written synthetic GRF file."""
    grf = read_storage(folder / demo.GRF_FILE)
    return grf.time, {side: grf.data[:, grf.labels.index(f"ground_force_{side[0]}_vy")] for side in ("right", "left")}


@pytest.mark.solve
@pytest.mark.slow
def test_swing_foot_clears_the_floor(demo_run):
    result, _, _ = demo_run
    time, vertical = _vertical_grf(result.folder)
    gait = demo.load_normative()
    # the curves' own gait cycle: right heel strike at SYNTHESIS_MARGIN_S into the file, the left half a stride later
    since_hs = {"right": (time - demo.SYNTHESIS_MARGIN_S) % gait.stride_s,
                "left": (time - demo.SYNTHESIS_MARGIN_S - gait.stride_s / 2) % gait.stride_s}
    for side, phase in since_hs.items():
        swing = (phase > gait.toe_off_s + SWING_GUARD_S) & (phase < gait.stride_s - SWING_GUARD_S)
        assert swing.sum() >= 10, side
        peak = float(np.max(vertical[side][swing]))
        assert peak <= SWING_FORCE_MAX_N, f"{side} swing foot carries {peak:.0f} N"


@pytest.mark.solve
@pytest.mark.slow
def test_heel_strike_peak_and_kfm_are_physiological(demo_run):
    result, _, _ = demo_run
    problem, trial = _trial(result.folder)
    time, vertical = _vertical_grf(result.folder)
    body_weight = problem.mass_kg * GRAVITY
    stance_s = demo.load_normative().toe_off_s
    strikes = 0
    for side in ("right", "left"):
        for hs in trial.events(side, SWING_FORCE_MAX_N).heel_strike:
            first = (time >= hs) & (time <= hs + 0.15 * stance_s)
            peak_bw = float(np.max(vertical[side][first])) / body_weight
            assert peak_bw <= HEEL_STRIKE_PEAK_MAX_BW, f"{side} heel strike at {hs:.2f} s: {peak_bw:.2f} BW"
            strikes += 1
    assert strikes >= 2  # the right one of the KAM window and the left one in mid-trial
    summary = json.loads((result.folder / "kam" / "summary.json").read_text())
    kfm = summary["kfm_peaks_nm"]["pre"]
    assert max(kfm) <= KFM_PEAK_MAX_NM, f"synthetic trial's KFM peaks {kfm} N·m"


@pytest.mark.solve
@pytest.mark.slow
def test_headline_reports_the_outcome_against_the_simulated_baseline(demo_run):
    result, _, _ = demo_run
    summary = json.loads((result.folder / "kam" / "summary.json").read_text())
    text = demo.headline(result)
    first = text.splitlines()[0]
    assert "simulated baseline" in first
    base = summary["simulated_baseline"]["kam_peaks_nm"]
    post = summary["kam_peaks_nm"]["post"]
    reduction = summary["outcome"]["vs_simulated"]["kam_reduction_pct"]
    for a, b, r in zip(base, post, reduction):
        assert f"{a:.1f} → {b:.1f} N·m ({-r:+.0f} %)" in first, (first, a, b, r)
    assert "measured" in text.splitlines()[1]
