"""collocate.build: a problem resolved and transcribed before it is solved — sizes counted here from the scheme's
definition, the goals and bounds as the problem file gives them."""

from __future__ import annotations

import pytest

import collocate
from collocate.problem.bounds import CoordinateBound, KneeFlexionMomentCeiling

from .conftest import ROOT

GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"


@pytest.mark.solve
@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite-simpson"])
def test_build_sizes_goals_and_bounds(scheme, shared_data):
    built = collocate.build(GUPTA, [f"transcription={scheme}", "bounds.knee_flexion_moment_max_pct=105"])
    model, K = built.model, built.intervals
    n, na = model.n, len(model.actuators)
    # the window is heel strike − 50 ms … toe-off + 40 ms, one interval per 10 ms (paper 004)
    hs, to = built.knee_moments_pre["stance"]
    assert built.start <= hs - 0.050 + 0.005 and built.end >= to + 0.040 - 0.005  # s (events at 200 Hz samples)
    assert K == round((built.end - built.start) / 0.010)
    points = K + 1 if scheme == "trapezoidal" else 2 * K + 1
    # per mesh point [q, u, a, e] (condensed Hermite–Simpson: no midpoint variables, the midpoint q, u and e are
    # the mesh points' interpolants and a the u defect solved for it); per point n dynamics rows; per interval 2n
    # defects (condensed Hermite–Simpson: n, the q defect)
    variables = (3 * n + na) * (K + 1)
    defects = 2 * n * K if scheme == "trapezoidal" else n * K
    sizes = built.sizes()
    assert (sizes["variables"], sizes["constraints"], sizes["points"]) == (variables, n * points + defects, points)
    assert [g.key for g in built.ocp.goals] == ["tracking", "effort"]
    assert built.ocp.goal("effort").factors == {"knee_adduction_r": 100.0, "knee_angle_r": "kfm_rule"}
    ceilings = [b for b in built.problem.bounds if isinstance(b, KneeFlexionMomentCeiling)]
    around = [b for b in built.problem.bounds if isinstance(b, CoordinateBound) and b.relative]
    assert [c.max_pct for c in ceilings] == [105.0] and len(around) == n
    text = str(built)
    for expected in (f"{scheme} transcription: {K} intervals", f"{sizes['variables']:,} variables",
                     "pelvis (weight 1000", "affected_leg (weight 100", "effort (weight 10; knee_adduction_r × 100",
                     "knee flexion moment ≤ 105 %"):
        assert expected in text, expected
