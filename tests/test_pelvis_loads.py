"""``dynamics.pelvis_loads: trial_residuals``: the trial's own pelvis residual loads applied to the simulation as known
loads. Checked against Newton's second law for the whole body, computed independently with MuJoCo (the trial's
centre of mass differentiated twice, gravity, the plates), and against MuJoCo's ``mj_inverse`` of the solution."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from collocate.api import solve
from collocate.formulations.consistency import residuals
from collocate.errors import ProblemError
from collocate.formulations import inverse
from collocate.formulations.collocation import _pelvis_loads
from collocate.problem.file import load_problem
from collocate.gait.reference import trial_kinematics

from .conftest import ROOT
from .newton_oracle import lacking_force

GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
RECOMMENDED = ROOT / "problems" / "kam_reduction.yaml"
TRACKING = ["goals.effort.factors={}", "dynamics.pelvis_loads=trial_residuals"]
#: the recommended problem as its own simulated baseline: tracking only, no KFM ceiling
RECOMMENDED_TRACKING = ["goals.effort.factors={}", "bounds.knee_flexion_moment_max_pct=null",
                        "bounds.knee_flexion_moment_reference=trial", "initial_guess.states=data"]


@pytest.fixture(scope="module", params=["trapezoidal", "hermite-simpson"])
def rcnl_prescribed(request, tmp_path_factory, shared_data):
    out = tmp_path_factory.mktemp("rcnl_prescribed")
    solution = solve(load_problem(GUPTA, TRACKING + [f"transcription={request.param}"]), out, verbose=False)
    return solution, json.loads((out / "summary.json").read_text())


def _newton_residual_force(solution, times) -> np.ndarray:
    """(len(times), 3) N, ground frame: the force the trial's motion needs beyond its plates, by Newton's second
    law for the whole body (model mass × the trial's COM acceleration − gravity − both plates' forces)."""
    model, setup = solution.model, solution.setup
    fine = np.linspace(times[0] - 0.02, times[-1] + 0.02, 8 * (len(times) - 1) + 33)
    q, qd, qdd = trial_kinematics(setup.trial, model, fine, setup.problem.filter)
    plates = sum(setup.trial.ground_reaction(side, fine).force for side in ("right", "left"))
    force = lacking_force(model, fine, q, qd, qdd, plates)
    return np.array([np.interp(times, fine, force[:, i]) for i in range(3)]).T

@pytest.mark.solve
@pytest.mark.slow
def test_the_simulation_carries_the_trials_pelvis_residuals(rcnl_prescribed):
    """At every collocation point (trapezoidal and Hermite–Simpson) MuJoCo's ``mj_inverse`` of the solution, minus
    its contact forces and actuator torques, leaves on pelvis_tx/ty/tz the force that Newton's law says the *trial*
    lacks (not zero, as without the option: ``test_solve_real.py::test_independent_mujoco_check_at_mesh_points``);
    summary.json's consistency check, which takes the prescribed loads out, is then at the constraint tolerance on
    all six pelvis rows at the mesh points."""
    solution, summary = rcnl_prescribed
    assert summary["status"] == "success" and summary["pelvis_loads"] == "trial_residuals"
    model = solution.model
    # every collocation point: the mesh points, and Hermite–Simpson's interval midpoints, each with its own loads
    raw = residuals(model, solution.q, solution.u, solution.a, solution.e, solution.floor_velocity)
    pelvis = [model.coordinates[model.coordinate_index(c)].dof_index for c in ("pelvis_tx", "pelvis_ty", "pelvis_tz")]
    newton = _newton_residual_force(solution, solution.times)
    inner = slice(3, -3)
    for axis in range(3):
        expected = newton[inner, axis]
        assert np.sqrt(np.mean(expected ** 2)) > 5.0  # the trial lacks force on every axis: zeros must fail
        error = np.sqrt(np.mean((raw[inner, pelvis[axis]] - expected) ** 2))
        assert error < 0.1 * np.sqrt(np.mean(expected ** 2)) + 2.0, (axis, error)
    checked = summary["consistency"]["mesh"]
    assert checked["pelvis_force_rms_n"] <= 1.0 and checked["pelvis_moment_rms_nm"] <= 1.0
    assert "prescribed pelvis loads" in summary["consistency"]["method"]
    assert "prescribed as known pelvis loads" in solution.setup.describe()


def test_pelvis_loads_refused_where_they_do_not_apply(shared_data):
    """The inverse formulation varies its ground reactions and penalizes its residuals, and a model without the six
    pelvis coordinates has nothing to load: each is a ProblemError naming dynamics.pelvis_loads."""
    problem = load_problem(ROOT / "problems" / "foot_path_inverse.yaml", ["dynamics.pelvis_loads=trial_residuals"])
    with pytest.raises(ProblemError, match=r"dynamics\.pelvis_loads.*collocation formulation"):
        inverse.build(problem, verbose=False)
    no_pelvis = SimpleNamespace(coordinate_names=("hip_flexion_r", "knee_angle_r"))
    with pytest.raises(ProblemError, match=r"dynamics\.pelvis_loads.*lacks pelvis_tx"):
        _pelvis_loads(load_problem(GUPTA), no_pelvis, None)
    with pytest.raises(ProblemError, match="pelvis_loads"):
        load_problem(GUPTA, ["dynamics.pelvis_loads=yes"])


@pytest.mark.solve
@pytest.mark.slow
@pytest.mark.parametrize("pelvis_loads, at_phase", [("trial_residuals", True), ("none", False)])
def test_recommended_simulated_baseline_has_the_trials_push_off_kam_peak(pelvis_loads, at_phase, tmp_path,
                                                                         shared_data):
    """problems/kam_reduction.yaml tracking only on RCNL right stance 0 (its simulated baseline): with the trial's
    pelvis residuals as known loads (the file's setting) the second KAM peak is the trial's push-off peak, within
    10 % of the stance of the trial's 75 % (measured 73 %; its value 23.9 against the trial's 27.0 N·m; 78 % and
    32.9 N·m before the file tracked the trial's joint torques); residual-free (``none``) the simulated KAM has no
    push-off hump and its "second peak" is the value at mid-stance (52 %; 54 % before)."""
    problem = load_problem(RECOMMENDED, RECOMMENDED_TRACKING + [f"dynamics.pelvis_loads={pelvis_loads}"])
    solve(problem, tmp_path, verbose=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "success" and summary["pelvis_loads"] == pelvis_loads
    phases = summary["peak_phases_pct_stance"]["kam"]
    assert 70 <= phases["pre"][1] <= 80  # the trial's own push-off peak
    assert (abs(phases["post"][1] - phases["pre"][1]) <= 10) == at_phase, phases
