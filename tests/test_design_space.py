"""The design space (collocate.problem.design_space): held coordinates become bounds around the IK in the design
and its simulated baseline alike, conflicts and mistakes are errors naming the fields, and the warnings that say a
design leans on the knee's alignment."""

from __future__ import annotations

import math

import numpy as np
import pytest

from collocate.gait import trust
from collocate.errors import ProblemError
from collocate.problem.description import simulated_baseline_problem
from collocate.problem.file import load_problem, resolve

from collocate import load_model

from .test_problem_file import BASE, GAIT3D, write_problem

HELD = BASE.replace("design_space:\n  knee_alignment: free\n", "").replace(
    'bounds:\n  relative_to_data:\n    "knee_adduction_{affected}": {lower_deg: -10, upper_deg: 10}\n', "")


@pytest.fixture(scope="module")
def gait3d():
    return load_model(GAIT3D)


KNEES = {"knee_adduction_r", "knee_adduction_l", "knee_rotation_r", "knee_rotation_l"}


def _held(problem):
    return {b.coordinate: b for b in problem.coordinate_bounds if b.held}


def test_knee_alignment_is_held_by_default_within_half_a_degree(tmp_path, gait3d):
    problem = resolve(load_problem(write_problem(tmp_path, HELD)), gait3d)
    held = _held(problem)
    assert set(held) == KNEES
    assert all(b.relative and (b.lower, b.upper) == pytest.approx((-math.radians(0.5), math.radians(0.5)))
               for b in held.values())
    # the simulated baseline keeps them: the same design space for both
    baseline = simulated_baseline_problem(problem)
    assert baseline is not None and _held(baseline) == held


def test_tolerance_and_further_held_coordinates(tmp_path, gait3d):
    path = write_problem(tmp_path, HELD)
    sets = ["design_space.tolerance_deg=0.25", "design_space.held=[pelvis_list, pelvis_tz]",
            "design_space.tolerance_m=0.002"]
    problem = resolve(load_problem(path, sets), gait3d)
    held = _held(problem)
    assert set(held) == KNEES | {"pelvis_list", "pelvis_tz"}
    assert held["knee_adduction_r"].upper == pytest.approx(math.radians(0.25))
    assert held["pelvis_tz"].upper == pytest.approx(0.002)  # a slide: m
    # around_data_default adds no second bound to a held coordinate
    assert sum(b.coordinate == "pelvis_list" for b in problem.coordinate_bounds) == 1


def test_free_knee_alignment_holds_nothing(tmp_path, gait3d):
    problem = resolve(load_problem(write_problem(tmp_path)), gait3d)  # BASE frees it and bounds it ±10°
    assert not _held(problem)
    knee = [b for b in problem.coordinate_bounds if b.coordinate == "knee_adduction_r"]
    assert len(knee) == 1 and knee[0].upper == pytest.approx(math.radians(10))


def test_a_bound_on_a_held_coordinate_names_both_fields(tmp_path, gait3d):
    text = BASE.replace("design_space:\n  knee_alignment: free\n", "")
    with pytest.raises(ProblemError) as err:
        resolve(load_problem(write_problem(tmp_path, text)), gait3d)
    message = str(err.value)
    assert "bounds.relative_to_data.knee_adduction_{affected}" in message
    assert "design_space.knee_alignment" in message


@pytest.mark.parametrize("setting, field", [("design_space.tolerance_deg=3", "design_space.tolerance_deg"),
                                            ("design_space.knee_alignment=loose", "design_space.knee_alignment"),
                                            ("design_space.held=[no_such_joint]", "design_space.held[0]")])
def test_mistakes_name_the_field(tmp_path, gait3d, setting, field):
    with pytest.raises(ProblemError) as err:
        resolve(load_problem(write_problem(tmp_path, HELD), [setting]), gait3d)
    assert field in str(err.value)


def test_a_locked_ik_column_counts_as_unmeasured():
    """RCNL's IK has a knee_adduction_r column held at 0: the largest change in it still warns."""
    from collocate.data.storage import Table
    from collocate.data.trial import Trial

    time = np.linspace(0, 1, 11)
    table = Table(time, ["hip_flexion_r", "knee_adduction_r"], np.column_stack([np.sin(time), 0 * time]), False)
    trial = Trial(table, {}, {})
    assert trial.measured_coordinate_names() == ["hip_flexion_r"]
    found = trust.untracked_change_warnings(["hip_flexion_r", "knee_adduction_r"], [0.5, -8.0],
                                            trial.measured_coordinate_names())
    assert found and "knee_adduction_r" in found[0]
    assert not trust.untracked_change_warnings(["hip_flexion_r", "knee_adduction_r"], [0.5, -8.0],
                                               trial.coordinate_names)  # the old check: no warning


def test_design_space_warnings():
    names = ["hip_adduction_r", "knee_adduction_r"]
    rows = lambda knee, hip: [{"source": "knee_alignment", "kam_change_nm": knee},  # noqa: E731
                              {"source": "hip", "kam_change_nm": hip},
                              {"source": "remainder", "kam_change_nm": [9.0, 9.0]}]
    knee = ("knee_adduction_r", "knee_rotation_r")
    relies = trust.design_space_warnings(names, [0.2, -7.0], rows([-8.0, -5.0], [-1.0, -1.0]), [], knee, "free")
    assert any("largest source of the KAM change is the knee's alignment" in w for w in relies)
    assert any("largest change against the simulated baseline" in w for w in relies)
    assert any("frees the knee's alignment" in w for w in relies)
    walkable = trust.design_space_warnings(names, [2.0, -0.3], rows([-0.5, -0.2], [-4.0, -3.0]), list(knee), knee,
                                           "held")
    assert walkable == []
