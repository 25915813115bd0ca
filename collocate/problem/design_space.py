"""The design space: which coordinates a design may change and which it holds to the trial's IK
(``design_space:`` of a problem file; docs/problem-files.md, docs/walkable-designs.md).

A held coordinate is bounded to the IK within ± a tolerance (rad for hinges, m for slides) at every collocation
point, in the design and in its simulated baseline alike: it becomes a relative :class:`CoordinateBound` marked
``held``. The knee's frontal and transverse coordinates (``knee_adduction_*``, ``knee_rotation_*``, both legs: those
``model.add_knee_dofs`` adds) are held unless ``knee_alignment: free``; they stay in the model, so the KAM is still
the moment about the knee's adduction axis. A coordinate the IK lacks is held at 0 (the IK's value for it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .bounds import CoordinateBound

#: the knee's frontal and transverse coordinates, both legs
KNEE_ALIGNMENT_PATTERNS = ("knee_adduction_r", "knee_adduction_l", "knee_rotation_r", "knee_rotation_l")
#: the largest tolerance the design space accepts (deg): beyond it a "held" coordinate is a free one
MAX_TOLERANCE_DEG = 2.0
#: ``design_space.tolerance_deg`` by default (docs/walkable-designs.md, "The tolerance")
DEFAULT_TOLERANCE_DEG = 0.5
DEFAULT_TOLERANCE_M = 0.005


@dataclass(frozen=True)
class DesignSpace:
    """``knee_alignment``: ``"held"`` or ``"free"``; ``held``: further coordinate patterns held to the IK;
    ``tolerance_rad`` (hinges) and ``tolerance_m`` (slides): the ± around the IK a held coordinate keeps."""

    knee_alignment: str = "held"
    held: tuple[str, ...] = ()
    tolerance_rad: float = math.radians(DEFAULT_TOLERANCE_DEG)
    tolerance_m: float = DEFAULT_TOLERANCE_M

    @classmethod
    def from_spec(cls, spec: dict) -> DesignSpace:
        return cls(knee_alignment=spec["knee_alignment"], held=tuple(spec["held"]),
                   tolerance_rad=math.radians(float(spec["tolerance_deg"])), tolerance_m=float(spec["tolerance_m"]))

    def patterns(self) -> list[tuple[str, str, bool]]:
        """(pattern, field, required): the knee's (when held; not required: a model may lack them) and ``held``."""
        knee = [(p, "design_space.knee_alignment", False) for p in KNEE_ALIGNMENT_PATTERNS] \
            if self.knee_alignment == "held" else []
        return knee + [(p, f"design_space.held[{i}]", True) for i, p in enumerate(self.held)]

    def bound(self, coordinate: str, kind: str) -> CoordinateBound:
        """The held bound of one resolved coordinate (``kind``: "hinge" or "slide")."""
        half = self.tolerance_m if kind == "slide" else self.tolerance_rad
        return CoordinateBound(coordinate, -half, half, relative=True, held=True)

    @staticmethod
    def held_coordinates(bounds) -> list[str]:
        """The coordinates the resolved ``bounds`` hold."""
        return [b.coordinate for b in bounds if isinstance(b, CoordinateBound) and b.held]

    def summary(self, bounds) -> dict:
        """``summary.json["design_space"]``: the mode, tolerances and the held coordinates."""
        return {"knee_alignment": self.knee_alignment, "tolerance_deg": math.degrees(self.tolerance_rad),
                "tolerance_m": self.tolerance_m, "held": self.held_coordinates(bounds)}


def design_space_schema() -> dict:
    """The JSON Schema of ``design_space:``."""
    return {
        "type": "object", "additionalProperties": False, "default": {},
        "description": "which coordinates a design may change: a held coordinate stays within the tolerance of the "
                       "trial's IK at every collocation point, in the design and its simulated baseline",
        "properties": {
            "knee_alignment": {"enum": ["held", "free"], "default": "held",
                               "description": "held: the knee's frontal and transverse coordinates (knee_adduction_*, "
                                              "knee_rotation_*, both legs) are held to the IK (0 where the IK lacks "
                                              "them); free: a design may change the knee's alignment (paper 004 "
                                              "bounds it to ±10° with bounds.relative_to_data), and its summary "
                                              "says so"},
            "held": {"type": "array", "default": [], "items": {"type": "string", "minLength": 1},
                     "description": "further coordinates (names, groups or glob patterns) held to the IK"},
            "tolerance_deg": {"type": "number", "exclusiveMinimum": 0, "maximum": MAX_TOLERANCE_DEG,
                              "default": DEFAULT_TOLERANCE_DEG,
                              "description": "± around the IK a held hinge keeps, in degrees (at most 2; 0.5: "
                                             "docs/walkable-designs.md)"},
            "tolerance_m": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.02, "default": DEFAULT_TOLERANCE_M,
                            "description": "± around the IK a held slide keeps, in m"},
        },
    }
