"""The participant level of a study (paper 004 §2.4): per participant, problem and variant, the consistent
critical coordinates and the mean ± standard error of each metric over the trials.

Consistent critical coordinates are critical (method.md §3) in at least 80 % of the participant's successful
trials; with more than five trials, of its five trials with the highest measured KAM peak, as paper 004 chose
them. SE = sample SD / √n (n = trials). Metrics come from each job's ``summary.json``: knee-moment peaks pre /
post (N·m), the outcome against the measured trial and against the simulated baseline (KAM reduction %, KFM
change %, step-width change m, lever-arm change %), step length / width / time changes (m, s), foot progression
angle change (deg), frontal lever-arm change (m), joint-angle RMS change (deg) and the critical coordinates'
mean changes (deg).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..gait.cues import CUE_UNITS
from ..gait.summaries import consistent_critical_coordinates

CONSISTENT_FRACTION = 0.8
MOST_TRIALS = 5  # paper 004: the five trials with the highest KAM

#: cue → the unit suffix of its metrics (collocate.gait.cues.CUE_UNITS: deg, m, m/s)
_CUE_SUFFIX = {cue: "_" + unit.replace("/", "_") for cue, unit in CUE_UNITS.items()}

#: metric name → path into summary.json (ints index lists)
METRICS = {
    **{f"{m}_{p}_{part}_nm": (f"{m}_peaks_nm", part, i) for m in ("kam", "kfm")
       for i, p in enumerate(("first", "second")) for part in ("pre", "post")},
    **{f"{ref}_{name}_{p}_pct": ("outcome", ref, key, i) for ref in ("vs_measured", "vs_simulated")
       for name, key in (("kam_reduction", "kam_reduction_pct"), ("kfm_change", "kfm_change_pct"))
       for i, p in enumerate(("first", "second"))},
    **{f"{ref}_lever_arm_change_pct": ("outcome", ref, "lever_arm_change_pct") for ref in ("vs_measured",
                                                                                          "vs_simulated")},
    # gait parameters of summary.json analysis: the design against the measured trial
    **{f"vs_measured_{key}_change{unit}": ("analysis", "step", "change", f"{key}{unit}")
       for key, unit in (("step_length", "_m"), ("step_width", "_m"), ("step_time", "_s"))},
    "vs_measured_foot_progression_angle_change_deg": ("analysis", "foot_progression_angle_deg", "change"),
    "vs_measured_frontal_lever_arm_change_m": ("analysis", "lever_arm", "change", "frontal_abs_m"),
    "joint_angle_rms_change_deg": ("tracking_quality", "joint_angle_rms_deg"),
    # the cues (summary.json cues): the design's change against the simulated baseline, the measured trial's value
    **{f"vs_simulated_{cue}_change{unit}": ("cues", cue, "change_vs_baseline") for cue, unit in _CUE_SUFFIX.items()},
    **{f"measured_{cue}{unit}": ("cues", cue, "measured") for cue, unit in _CUE_SUFFIX.items()},
}


def get(tree, path):
    """The value at ``path`` (keys and list indices) of ``tree``, None where it is missing."""
    for part in path:
        try:
            tree = tree[part]
        except (KeyError, IndexError, TypeError):
            return None
    return tree


def mean_se(values) -> dict:
    """``{"mean", "se", "n"}`` of the finite values (se None for fewer than two)."""
    v = np.array([x for x in values if isinstance(x, (int, float)) and math.isfinite(x)], float)
    if not v.size:
        return {"mean": None, "se": None, "n": 0}
    se = float(np.std(v, ddof=1) / math.sqrt(v.size)) if v.size > 1 else None
    return {"mean": float(v.mean()), "se": se, "n": int(v.size)}


def design_label(record: dict) -> str:
    """The problem and variant of a job, e.g. ``gupta2022_kam_reduction [goals.effort…=30]``."""
    variant = ", ".join(f"{k}={json.dumps(v)}" for k, v in (record.get("variant") or {}).items())
    return record["problem"] + (f" [{variant}]" if variant else "")


def load_summaries(records, out: Path) -> list[tuple[dict, dict]]:
    """(record, summary.json) of every successful job with a result folder."""
    found = []
    for r in records:
        if r["status"] == "success" and r.get("result_dir"):
            path = Path(out) / r["result_dir"] / "summary.json"
            if path.is_file():
                found.append((r, json.loads(path.read_text())))
    return found


def participant_summaries(records, out: Path) -> list[dict]:
    """One entry per participant × problem × variant: its trials, the trials the consistency is taken over, the
    consistent critical coordinates, ``metrics`` (name → mean/se/n, :data:`METRICS`), the critical coordinates'
    mean ± SE change (deg), and how many trials meet paper 004's outcome against each reference."""
    groups: dict = {}
    for record, summary in load_summaries(records, out):
        groups.setdefault((record["participant"], design_label(record)), []).append((record, summary))
    result = []
    for (participant, design), items in groups.items():
        chosen = sorted(items, key=lambda it: -max(get(it[1], ("kam_peaks_nm", "pre")) or [0.0]))[:MOST_TRIALS]
        sets = [get(s, ("analysis", "critical_coordinates", "critical")) or [] for _, s in chosen]
        consistent = consistent_critical_coordinates(sets, CONSISTENT_FRACTION)
        changes = {name: mean_se([get(s, ("analysis", "critical_coordinates", "delta_deg", name)) for _, s in items])
                   for name in consistent}
        result.append({
            "participant": participant, "problem": items[0][0]["problem"], "variant": items[0][0]["variant"],
            "design": design, "trials": [r["trial"] for r, _ in items],
            "consistency_over_trials": [r["trial"] for r, _ in chosen],
            "consistent_critical_coordinates": consistent, "critical_change_deg": changes,
            "metrics": {name: mean_se([get(s, path) for _, s in items]) for name, path in METRICS.items()},
            "met": {ref: sum(bool(get(s, ("outcome", ref, "met"))) for _, s in items)
                    for ref in ("vs_measured", "vs_simulated")},
        })
    return result
