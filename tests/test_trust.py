"""The result warnings of collocate.gait.trust that need no solve (issue 18 item 4; the others are tested
where their data are: tests/test_goals.py, tests/test_contact_calibration.py, tests/test_first_hour.py)."""

from __future__ import annotations

import types

import numpy as np
import pytest

from collocate.gait.mechanics import peak_phases
from collocate.gait.trust import peak_phase_warnings, unfinished_baseline_warnings, untracked_change_warnings

NAMES = ["hip_flexion_r", "knee_angle_r", "knee_adduction_r", "ankle_angle_r"]
MEASURED = ["hip_flexion_r", "knee_angle_r", "ankle_angle_r"]  # the IK has no knee adduction


def test_largest_change_in_a_coordinate_the_ik_lacks_warns():
    found = untracked_change_warnings(NAMES, [0.4, -0.9, 2.6, 0.2], MEASURED)
    assert len(found) == 1 and "knee_adduction_r" in found[0] and "+2.6°" in found[0]


def test_largest_change_in_a_measured_coordinate_does_not_warn():
    assert untracked_change_warnings(NAMES, [3.1, -0.9, 2.6, 0.2], MEASURED) == []
    assert untracked_change_warnings(NAMES, [0.1, 0.2, 0.9, 0.1], MEASURED) == []  # below 1°: no design change


def test_a_simulated_baseline_that_did_not_converge_warns():
    """(The warning on a real solve whose baseline stopped at 3 iterations: tests/test_first_hour.py, test_4_5.)"""
    unfinished = types.SimpleNamespace(success=False, status="Maximum_Iterations_Exceeded")
    found = unfinished_baseline_warnings(unfinished)
    assert len(found) == 1 and "did not converge (Maximum_Iterations_Exceeded)" in found[0]


def test_a_converged_or_absent_simulated_baseline_does_not_warn():
    assert unfinished_baseline_warnings(types.SimpleNamespace(success=True, status="Solve_Succeeded")) == []
    assert unfinished_baseline_warnings(None) == []


def _two_humps(t, second_at):
    """A KAM-like curve over a 0–1 s stance: humps at 25 % and at ``second_at`` (fraction of the stance)."""
    return 30 * np.exp(-((t - 0.25) / 0.08) ** 2) + 20 * np.exp(-((t - second_at) / 0.08) ** 2)


def test_peak_phases_are_where_the_humps_are():
    t = np.linspace(0.0, 1.0, 401)
    assert peak_phases(t, _two_humps(t, 0.75), 0.0, 1.0) == (25.0, 75.0)
    falling = 30 * np.exp(-((t - 0.25) / 0.15) ** 2)  # one hump: the second half's maximum is its first sample
    assert peak_phases(t, falling, 0.0, 1.0) == (25.0, 50.0)


def test_a_simulated_peak_at_another_phase_warns():
    t = np.linspace(0.0, 1.0, 401)
    trial = peak_phases(t, _two_humps(t, 0.75), 0.0, 1.0)
    simulated = peak_phases(t, 30 * np.exp(-((t - 0.25) / 0.15) ** 2), 0.0, 1.0)  # no push-off hump
    found = peak_phase_warnings({"kam": {"pre": list(trial), "post": list(simulated)}})
    assert len(found) == 1 and "second KAM peak lies at 50 % of the stance, the trial's at 75 %" in found[0]


@pytest.mark.slow
def test_simulated_peaks_at_the_trials_phases_do_not_warn():
    t = np.linspace(0.0, 1.0, 401)
    trial, simulated = (peak_phases(t, _two_humps(t, at), 0.0, 1.0) for at in (0.75, 0.80))
    assert peak_phase_warnings({"kfm": {"pre": list(trial), "post": list(simulated)}}) == []
