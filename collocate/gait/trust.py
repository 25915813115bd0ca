"""When a result should not be trusted as it stands: checks that turn into the sentences of
``summary.json["warnings"]`` (also printed by ``collocate solve`` and shown by the report). Thresholds are
documented here and in docs/validation.md."""

from __future__ import annotations

import numpy as np

from .cues import largest_sources

#: a fitted contact sphere this close to its offset limit (fraction of the limit) is "at the limit"
AT_LIMIT = 0.99
#: % body weight RMS: stance-foot vertical GRF farther than this from the plates is not a faithful stand-in
STANCE_VERTICAL_GRF_WARN_PCT_BW = 10.0
#: mm RMS: stance-foot CoP farther than this from the plates (where both loads exceed 100 N)
STANCE_COP_WARN_MM = 30.0
#: deg: a mean coordinate change smaller than this is not a design's "largest change"
CHANGE_WARN_DEG = 1.0
#: % of stance: a simulated knee-moment peak farther than this from the trial's is another event of the stance
PEAK_PHASE_WARN_PCT = 15.0
#: two values of a knee-moment peak agree within this percentage or this many N·m, whichever is larger (issue 18)
PEAK_AGREEMENT_PCT = 15.0
PEAK_AGREEMENT_NM = 3.0


def calibration_limit_warnings(offsets: dict, max_horizontal_m: float, max_vertical_m: float) -> list[str]:
    """Spheres the contact calibration moved to its limits (``offsets``: sphere → (dx, dy, dz) m, body frame; y is
    normal to the sole): the fit wanted them farther, so the generic spheres may not suit this foot."""
    limits = np.array([max_horizontal_m, max_vertical_m, max_horizontal_m])
    at = [name for name, d in offsets.items() if np.any(np.abs(np.asarray(d, float)) >= AT_LIMIT * limits)]
    if not at:
        return []
    return [f"contact calibration moved {len(at)} of {len(offsets)} spheres to its limits ({', '.join(at[:4])}"
            f"{', …' if len(at) > 4 else ''}; ±{1000 * max_horizontal_m:.0f} mm along/across the foot, "
            f"±{1000 * max_vertical_m:.0f} mm normal to the sole): the fit wanted them farther, so the contact may "
            "not suit this foot (contact_calibration.max_horizontal_offset_m / max_vertical_offset_m)"]


def grf_fit_warnings(quality: dict, side: str) -> list[str]:
    """The stance foot's vertical GRF or CoP farther from the plates than the documented thresholds
    (``quality``: ``summary.json["tracking_quality"]``)."""
    out = []
    vertical = quality["vertical_grf_rms_pct_bw"].get(side)
    cop = quality["cop_rms_mm"].get(side)
    if vertical is not None and vertical > STANCE_VERTICAL_GRF_WARN_PCT_BW:
        out.append(f"the {side} (stance) foot's simulated vertical GRF is {vertical:.1f} % BW RMS from the plates "
                   f"(> {STANCE_VERTICAL_GRF_WARN_PCT_BW:g} %): part of any knee-moment change is contact-model error")
    if cop is not None and np.isfinite(cop) and cop > STANCE_COP_WARN_MM:
        out.append(f"the {side} (stance) foot's simulated CoP is {cop:.0f} mm RMS from the plates (> "
                   f"{STANCE_COP_WARN_MM:g} mm): the knee moments' lever arms differ from the measured ones "
                   "(goals.cop_tracking)")
    return out


def untracked_change_warnings(names, delta_deg, measured_names) -> list[str]:
    """The largest mean change post − pre (deg, over the window, rotational coordinates ``names``) lies in a
    coordinate the trial's IK does not have (one the import added, e.g. knee adduction): not a change a patient
    can be taught from the measured kinematics."""
    delta = np.abs(np.asarray(delta_deg, float))
    if not delta.size:
        return []
    k = int(np.argmax(delta))
    if delta[k] < CHANGE_WARN_DEG or names[k] in set(measured_names):
        return []
    return [f"the largest change ({np.asarray(delta_deg, float)[k]:+.1f}° mean over the window) is in {names[k]}, "
            "a coordinate the trial's IK does not have (added on import): it is the model's, not a measured one"]


def unfinished_baseline_warnings(baseline) -> list[str]:
    """The simulated baseline's solve (a :class:`~collocate.formulations.solution.Solution`, or None) did not
    succeed: the changes reported against it compare with an unfinished solve."""
    if baseline is None or baseline.success:
        return []
    return [f"the simulated baseline did not converge ({baseline.status}): the changes against it compare with an "
            "unfinished solve; those against the measured trial stand beside them (solver.max_iterations, "
            "solver.tolerance)"]


def kinematic_moment_warnings(agreement: dict, moments=("kam",)) -> list[str]:
    """The trial's knee moments (``moments``; by default the KAM, the one a design lowers) from its plates farther,
    RMS over mid single support, from those its kinematics imply than :data:`PEAK_AGREEMENT_PCT` % of the plates'
    larger peak and :data:`PEAK_AGREEMENT_NM` (``agreement``:
    ``summary.json["trial_residuals"]["knee_moments_from_kinematics"]``, which has the KFM's figures too): there the
    plates' knee moments are not ones a residual-free simulation tracking this motion can reproduce."""
    if agreement.get("interval_s") is None:
        return []
    out = []
    for name in moments:
        rms, peak = agreement[f"{name}_rms_nm"], agreement[f"{name}_peak_nm"]
        if rms > max(PEAK_AGREEMENT_PCT / 100 * abs(peak), PEAK_AGREEMENT_NM):
            start, end = agreement["interval_s"]
            out.append(f"in mid single support ({start:.2f}–{end:.2f} s) the {name.upper()} the trial's kinematics "
                       f"imply (the stance foot's wrench from the pelvis equations) differs from its plates' by "
                       f"{rms:.1f} N·m RMS, up to {agreement[f'{name}_max_nm']:.1f} (peak {peak:.1f} N·m): the plates' "
                       "knee moments there are not ones a residual-free simulation of this motion has")
    return out


def peak_phase_warnings(phases: dict, post: str = "the simulated", pre: str = "the trial's") -> list[str]:
    """Simulated (post) knee-moment peaks at another phase of the stance than the trial's (pre), by more than
    :data:`PEAK_PHASE_WARN_PCT` (``phases``: :meth:`~collocate.formulations.solution.Solution.peak_phases`, % of
    the stance): the two numbers compare different events (peaks are the maxima over 0–50 % and 50–100 %).
    ``post`` and ``pre`` name the two curves in the message."""
    out = []
    for name, found in phases.items():
        for k, which in enumerate(("first", "second")):
            before, after = found["pre"][k], found["post"][k]
            if abs(after - before) > PEAK_PHASE_WARN_PCT:
                out.append(f"{post} {which} {name.upper()} peak lies at {after:.0f} % of the stance, {pre} "
                           f"at {before:.0f} %: the two peaks compare different events of the stance")
    return out


def design_space_warnings(names, change_deg, attribution, held, knee_alignment, mode: str) -> list[str]:
    """A design that leans on what no gait retraining teaches: its largest KAM source (``attribution``,
    :func:`collocate.gait.cues.kam_attribution`) is the knee's alignment; its largest mean change against the
    simulated baseline (``change_deg`` per coordinate of ``names``, deg) is in a held coordinate (``held``) or the
    knee's alignment (``knee_alignment``, the affected knee's coordinates); or the design space frees the knee's
    alignment (``mode`` = ``design_space.knee_alignment``) and the design changes it."""
    out = []
    if attribution:
        top = largest_sources(attribution, 1)
        if top and top[0]["source"] == "knee_alignment":
            first, second = top[0]["kam_change_nm"]
            out.append(f"the largest source of the KAM change is the knee's alignment ({first:+.1f}/{second:+.1f} N·m "
                       "of the first/second peak): the design bends the knee in the frontal plane, which no gait "
                       "retraining teaches (design_space.knee_alignment: held)")
    if change_deg is None or not len(names):
        return out
    delta = np.asarray(change_deg, float)
    k = int(np.argmax(np.abs(delta)))
    name = names[k]
    if abs(delta[k]) >= CHANGE_WARN_DEG and (name in set(held) or name in set(knee_alignment)):
        kind = "a held coordinate" if name in set(held) else "the knee's alignment"
        out.append(f"the design's largest change against the simulated baseline ({delta[k]:+.1f}° mean over the "
                   f"window) is in {name}, {kind}: not a change a person can be coached to make")
    if mode == "free":
        moved = [(n, d) for n, d in zip(names, delta) if n in set(knee_alignment)]
        if moved:
            text = ", ".join(f"{n} {d:+.1f}°" for n, d in moved)
            out.append(f"the design space frees the knee's alignment (design_space.knee_alignment: free): the design "
                       f"changes the knee's alignment ({text} mean against the simulated baseline), not only the gait")
    return out
