"""The settings of the inverse-dynamics optimization (papers 002, 001, 003; method.md §4): the ``inverse:`` section
of a problem file with ``formulation: inverse``, its JSON Schema entry and its paper-002 weight sets.

The cost is paper 002's Eq. 1, a weighted sum of squares over the frames of one gait cycle; each weight multiplies
the squared error in the papers' units (mm, deg, N, N·m): ``cost = Σ weight · error²``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: the cost terms of paper 002's Eq. 1, in its order (w1 … w7), and one that is not in the paper (joint_angles)
WEIGHT_KEYS = ("knee_adduction", "control_torques", "center_of_pressure", "foot_path", "trunk_orientation",
               "pelvis_residual_forces", "pelvis_residual_torques", "joint_angles")

#: paper 002's first weight set: 1 for knee adduction, control torques and CoP, 10 for foot path, trunk, residuals
PAPER_002_SET_1 = {"knee_adduction": 1.0, "control_torques": 1.0, "center_of_pressure": 1.0, "foot_path": 10.0,
                   "trunk_orientation": 10.0, "pelvis_residual_forces": 10.0, "pelvis_residual_torques": 10.0}
#: paper 002's second set: 50 % more on knee adduction, 50 % less on control torques and CoP
PAPER_002_SET_2 = {**PAPER_002_SET_1, "knee_adduction": 1.5, "control_torques": 0.5, "center_of_pressure": 0.5}
#: the defaults: paper 002's first set and a small joint-angle term (not in the paper; docs/inverse.md: without it
#: the pelvis yaws up to 48° between the fixed trunk and feet, joint angles change 9–13° RMS)
DEFAULT_WEIGHTS = {**PAPER_002_SET_1, "joint_angles": 0.1}

SOLVERS = ("levenberg-marquardt", "minpack", "ipopt")

_WEIGHT_DOCS = {
    "knee_adduction": "external knee adduction torque (N·m) of the affected knee (of both with knees: both)",
    "control_torques": "change of the hip (3), knee flexion and ankle (ankle, subtalar) torques from nominal (N·m), "
                       "both legs",
    "center_of_pressure": "change of each loaded foot's centre of pressure relative to the foot (calcaneus frame, "
                          "along and across the foot; mm)",
    "foot_path": "change of each foot's path (calcaneus origin, mm, and orientation, deg; lab frame), 6 per foot",
    "trunk_orientation": "change of the torso's orientation (deg, lab frame), 3",
    "pelvis_residual_forces": "change of the pelvis residual forces (N; generalized forces of pelvis_tx/ty/tz, "
                              "ground axes)",
    "pelvis_residual_torques": "change of the pelvis residual torques (N·m; generalized forces of the pelvis "
                               "rotations)",
    "joint_angles": "not in paper 002 (0 = the paper's cost): change of every varied rotational coordinate from "
                    "nominal (deg); the paper's terms leave the pelvis free to yaw between the fixed trunk and feet",
}


@dataclass(frozen=True)
class InverseSettings:
    """``inverse:`` of a problem file. ``frames``: frames over the gait cycle (heel strike to heel strike of the
    affected leg); ``harmonics``: Fourier harmonics on top of the cubic polynomial of every curve (4 + 2·N
    coefficients); ``weights``: :data:`WEIGHT_KEYS` → weight of the squared error (mm, deg, N, N·m);
    ``knees``: "affected" or "both" knee adduction torques in the cost; ``prescribed``: coordinate patterns whose
    curves keep their fit (the papers: the pelvis horizontal translations; arms always; [] shows their "hula
    walk");
    ``solver``: "levenberg-marquardt" (normal equations with CasADi's exact Jacobian), "minpack" (SciPy's
    MINPACK on the same Jacobian) or "ipopt" (on the same residuals, exact Hessian); ``max_iterations``;
    ``tolerance``: relative cost / step tolerance."""

    frames: int = 101
    harmonics: int = 8
    weights: dict = field(default_factory=lambda: dict(DEFAULT_WEIGHTS))
    knees: str = "affected"
    prescribed: tuple[str, ...] = ("pelvis_tx", "pelvis_tz")
    solver: str = "levenberg-marquardt"
    max_iterations: int = 200
    tolerance: float = 1e-8

    @property
    def coefficients(self) -> int:
        """Coefficients per curve: a cubic polynomial (4) and ``harmonics`` cosines and sines."""
        return 4 + 2 * self.harmonics

    @classmethod
    def from_spec(cls, spec: dict) -> InverseSettings:
        return cls(frames=int(spec["frames"]), harmonics=int(spec["harmonics"]),
                   weights={k: float(spec["weights"][k]) for k in WEIGHT_KEYS}, knees=spec["knees"],
                   prescribed=tuple(spec["prescribed"]), solver=spec["solver"],
                   max_iterations=int(spec["max_iterations"]), tolerance=float(spec["tolerance"]))


def inverse_schema() -> dict:
    """The JSON Schema of the ``inverse:`` section (weights: :data:`DEFAULT_WEIGHTS`)."""
    weight = lambda key: {"type": "number", "minimum": 0, "default": DEFAULT_WEIGHTS[key],  # noqa: E731
                          "description": _WEIGHT_DOCS[key]}
    return {
        "type": "object", "additionalProperties": False, "default": {},
        "description": "the inverse-dynamics optimization (formulation: inverse; paper 002): every varied curve is "
                       "a cubic polynomial plus Fourier harmonics over one gait cycle, inverse dynamics at every "
                       "frame, a weighted sum of squares",
        "properties": {
            "frames": {"type": "integer", "minimum": 21, "default": 101,
                       "description": "frames over the gait cycle (heel strike to heel strike)"},
            "harmonics": {"type": "integer", "minimum": 1, "maximum": 30, "default": 8,
                          "description": "Fourier harmonics per curve (coefficients: 4 + 2·harmonics)"},
            "weights": {"type": "object", "additionalProperties": False, "default": {},
                        "description": "weights of the squared errors (mm, deg, N, N·m); defaults: paper 002's "
                                       "first set and joint_angles 0.1",
                        "properties": {k: weight(k) for k in WEIGHT_KEYS}},
            "knees": {"enum": ["affected", "both"], "default": "affected",
                      "description": "whose knee adduction torque is minimized"},
            "prescribed": {"type": "array", "items": {"type": "string", "minLength": 1},
                           "default": ["pelvis_tx", "pelvis_tz"],
                           "description": "coordinates (names or glob patterns) whose curves keep their fit instead "
                                          "of being varied; arms always do (the papers prescribe the pelvis "
                                          "horizontal translations; [] gives their hula walk)"},
            "solver": {"enum": list(SOLVERS), "default": "levenberg-marquardt",
                       "description": "levenberg-marquardt (normal equations, exact Jacobian), minpack "
                                      "(SciPy's MINPACK LM, same Jacobian) or ipopt (same residuals)"},
            "max_iterations": {"type": "integer", "minimum": 1, "default": 200,
                               "description": "iterations (Levenberg–Marquardt: Jacobian evaluations)"},
            "tolerance": {"type": "number", "exclusiveMinimum": 0, "default": 1e-8,
                          "description": "relative change of the cost and of the coefficients at which to stop"},
        },
    }
