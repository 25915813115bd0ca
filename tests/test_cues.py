"""Cues and the KAM attribution (collocate.gait.cues) on synthetic poses of gait3d whose answer is known:
the lever and force are moved one way at a time by forward kinematics (MuJoCo's), and the attribution must put the
change where the move was."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from collocate import load_model
from collocate.gait import cues as C
from collocate.gait.mechanics import body_frames

from .conftest import MODELS

SIDE = "right"
FORCE = np.array([25.0, 700.0, -40.0])  # N, ground frame: a stance foot's load, pushing medially (−Z, right foot)
COP_IN_CALCN = np.array([0.10, -0.02, 0.01])  # m, calcn frame


@pytest.fixture(scope="module")
def model():
    return load_model(MODELS / "gait3d.xml")


def _pose(model, **deg):
    q = np.zeros(model.n)
    q[model.coordinate_index("pelvis_ty")] = 0.95
    q[model.coordinate_index("knee_angle_r")] = math.radians(-15)  # flexion is negative in gait3d
    for name, value in deg.items():
        q[model.coordinate_index(name)] = math.radians(value)
    return q


def _cop(model, q, point=COP_IN_CALCN):
    origins, rotations = body_frames(model, q[None])
    b = model.body_id("calcn_r")
    return origins[0, b] + rotations[0, b] @ point


def _true_change(model, qb, qx, cop_b, cop_x, force_b, force_x):
    """KAM change of the frontal moment about the knee, s·(lever × F)·x (each pose's tibia axis), computed
    directly."""
    b, x = C.leg_landmarks(model, qb, SIDE), C.leg_landmarks(model, qx, SIDE)
    return (C.frontal_moment(cop_x - x.knee[0], force_x, x.tibia_axis[0], SIDE)
            - C.frontal_moment(cop_b - b.knee[0], force_b, b.tibia_axis[0], SIDE))


def _attribute(model, qb, qx, cop_b, cop_x, force_b=FORCE, force_x=FORCE):
    change = _true_change(model, qb, qx, cop_b, cop_x, force_b, force_x)
    base = C.peak_inputs(model, qb, force_b, cop_b, SIDE)
    design = C.peak_inputs(model, qx, force_x, cop_x, SIDE, qb)
    return change, C.attribute_peak(base, design, change, SIDE)


def test_foot_placed_wider_is_foot_placement(model):
    """The stance foot and its CoP moved laterally relative to the knee by abducting the hip (the leg a straight
    line, the force unchanged): ≥ 90 % of the KAM change is foot placement."""
    qb, qx = _pose(model), _pose(model, hip_adduction_r=-4.0)
    change, parts = _attribute(model, qb, qx, _cop(model, qb), _cop(model, qx))
    lateral = (_cop(model, qx) - _cop(model, qb))[2]
    assert lateral > 0.02  # the foot moved ≥ 2 cm laterally (+Z for the right foot)
    assert abs(change) > 5.0  # N·m: a change worth attributing
    assert parts["foot_placement"] / change >= 0.9
    assert abs(sum(parts.values()) - change) < 1e-9
    assert abs(parts["remainder"]) < 1e-9  # the sources add up to the ground reaction's moment change exactly


def test_knee_bent_in_the_frontal_plane_is_knee_alignment(model):
    """The knee moved medially off the hip–ankle line by the knee's adduction angle, the hip turned so that the
    ankle stays where it was (the foot on the ground), the CoP and force unchanged: ≥ 90 % knee alignment."""
    qb = _pose(model)
    ankle_z = C.leg_landmarks(model, qb, SIDE).ankle[0, 2]

    def ankle_miss(hip_deg):
        return C.leg_landmarks(model, _pose(model, knee_adduction_r=-6.0, hip_adduction_r=hip_deg),
                               SIDE).ankle[0, 2] - ankle_z

    qx = _pose(model, knee_adduction_r=-6.0, hip_adduction_r=brentq(ankle_miss, -20, 20, xtol=1e-10))
    cop = _cop(model, qb)
    change, parts = _attribute(model, qb, qx, cop, cop)
    thrust = C.medial_thrust_m(model, np.stack([qb, qx]), SIDE, np.array([1.0, 0, 0]))
    assert thrust[1] - thrust[0] > 0.015  # the knee ≥ 1.5 cm more medial of the hip–ankle line
    assert change < -3.0  # the KAM falls
    assert parts["knee_alignment"] / change >= 0.9
    assert C.largest_sources([{"source": k, "kam_change_nm": [v, v]} for k, v in parts.items()], 1)[0]["source"] \
        == "knee_alignment"


def test_medial_thrust_by_hip_rotation_is_hip(model):
    """Hip internal rotation with the knee flexed moves the knee medially off the hip–ankle line (medial thrust):
    the knee's own alignment coordinates unchanged, so none of it is knee alignment."""
    qb = _pose(model, knee_angle_r=-30.0)
    qx = _pose(model, knee_angle_r=-30.0, hip_rotation_r=8.0)
    cop_b, cop_x = _cop(model, qb), _cop(model, qx)
    change, parts = _attribute(model, qb, qx, cop_b, cop_x)
    assert abs(parts["knee_alignment"]) < 1e-9
    assert abs(parts["hip"]) > 0.2 * abs(change)


def test_force_and_cop_changes(model):
    """A smaller force is grf_magnitude; a CoP moved in the foot is cop_in_foot; a turned force is grf_direction;
    each whole, and the remainder nil."""
    q = _pose(model)
    cop = _cop(model, q)
    change, parts = _attribute(model, q, q, cop, cop, FORCE, 0.8 * FORCE)
    assert parts["grf_magnitude"] == pytest.approx(change, rel=1e-9) and abs(parts["remainder"]) < 1e-9
    moved = _cop(model, q, COP_IN_CALCN + [0.0, 0.0, -0.015])
    change, parts = _attribute(model, q, q, cop, moved)
    assert parts["cop_in_foot"] == pytest.approx(change, rel=1e-9) and abs(change) > 5
    turned = FORCE + [0.0, 0.0, 30.0]
    turned *= np.linalg.norm(FORCE) / np.linalg.norm(turned)
    change, parts = _attribute(model, q, q, cop, cop, FORCE, turned)
    assert parts["grf_direction"] == pytest.approx(change, rel=1e-9)


def test_toe_out_is_foot_progression_angle(model):
    """The foot turned out about the vertical (hip external rotation of a straight leg turns the foot; here the
    CoP rotates about the ankle): the heading term carries most of the lever's change."""
    qb, qx = _pose(model, knee_angle_r=0.0), _pose(model, knee_angle_r=0.0, hip_rotation_r=10.0)
    change, parts = _attribute(model, qb, qx, _cop(model, qb), _cop(model, qx))
    assert parts["foot_progression_angle"] / change >= 0.9


def test_cues_of_a_pose(model):
    """medial thrust and trunk lean of known poses: a straight leg has no medial thrust; a lumbar bend of 5° leans
    the torso 5° in the frontal plane (toward the right leg for negative lumbar_bending in gait3d, whichever
    way, |lean| = 5°)."""
    forward = np.array([1.0, 0.0, 0.0])
    straight = _pose(model, knee_angle_r=0.0)
    assert abs(C.medial_thrust_m(model, straight[None], SIDE, forward)[0]) < 1e-4
    lean = C.trunk_lean_deg(model, np.stack([straight, _pose(model, knee_angle_r=0.0, lumbar_bending=5.0)]), SIDE,
                            forward)
    assert abs(lean[0]) < 1e-6 and abs(lean[1]) == pytest.approx(5.0, abs=1e-6)
