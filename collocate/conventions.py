"""Conventions every layer shares: sides, feet, gravity, the ground frame's vertical, gait-event defaults.

Frames: OpenSim's ground frame (Y up, X forward, Z right) for everything a user sees (docs/mjcf-conventions.md).
"""

from __future__ import annotations

import numpy as np

SIDES = ("right", "left")
#: OpenSim's side suffix of coordinate and body names (``knee_angle_r``)
SIDE_SUFFIX = {"right": "r", "left": "l"}
#: the body that carries a foot's ground reaction (OpenSim's calcaneus)
FOOT_BODY = {"right": "calcn_r", "left": "calcn_l"}
#: the floating base's coordinates (OpenSim's pelvis free joint): ground-frame translations (m), rotations (rad)
PELVIS_TRANSLATIONS = ("pelvis_tx", "pelvis_ty", "pelvis_tz")
PELVIS_ROTATIONS = ("pelvis_tilt", "pelvis_list", "pelvis_rotation")
GRAVITY = 9.80665  # m/s², standard gravity
UP = np.array([0.0, 1.0, 0.0])  # ground-frame vertical (OpenSim: Y up)
VERTICAL_AXIS = 1  # index of the vertical component of a ground-frame vector
#: N: vertical ground reaction above which a foot is loaded (heel strike / toe-off; method.md §1, choice)
DEFAULT_EVENT_THRESHOLD_N = 20.0
#: N: a foot's centre of pressure is tracked, fitted and compared where its measured vertical force exceeds this
COP_MIN_LOAD_N = 100.0


def other_side(side: str) -> str:
    """``"left"`` for ``"right"`` and the reverse."""
    return "left" if side == "right" else "right"


def side_sign(side: str) -> float:
    """+1 for the right leg, −1 for the left (the mirror of every medio-lateral quantity)."""
    return 1.0 if side == "right" else -1.0
