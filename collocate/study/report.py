"""``DIR/report.html`` of a study: the jobs with their warnings, then one section per participant in the shape of
paper 004's Figures 1–2 (knee-moment peaks per trial: measured, simulated baseline, design; the consistent critical
coordinates as bars with mean ± SE; step length / width / time, foot progression angle and lever arm, pre vs post),
and for variants a trade-off plot (KAM reduction of each peak against the joint-angle RMS change, one point per
variant). Images are embedded; folders are named relative to the study's output folder (no machine paths).
"""

from __future__ import annotations

import html
import json
from pathlib import Path

from ..reports import figures
from ..reports.report import STYLE, image
from .summary import design_label, get, load_summaries, participant_summaries

REFERENCE = "vs_simulated"  # the reduction a trade-off shows (falls back to vs_measured without a baseline)


def _e(text) -> str:
    return html.escape(str(text), quote=True)


def _png(fig, alt: str) -> str:
    picture = image(figures.to_png(fig), "image/png", alt, "figure")
    return f"<figure>{picture}<figcaption>{_e(alt)}</figcaption></figure>"


def _fmt(stat: dict, scale: float = 1.0, digits: int = 1) -> str:
    if stat.get("mean") is None:
        return "–"
    se = f" ± {stat['se'] * scale:.{digits}f}" if stat.get("se") is not None else ""
    return f"{stat['mean'] * scale:.{digits}f}{se}"


def _warnings(record) -> str:
    """A job's warnings (its summary.json's, carried in study.json) as a list; – without any."""
    found = record.get("warnings") or []
    if not found:
        return "–"
    return "<ul class='warnings'>" + "".join(f"<li>{_e(w)}</li>" for w in found) + "</ul>"


def jobs_table(records) -> str:
    """One row per job: participant, trial, design, status, time, cache, result folder and its warnings."""
    rows = "".join(
        f"<tr><td>{_e(r['participant'])}</td><td>{_e(r['trial'])}</td><td>{_e(design_label(r))}</td>"
        f"<td class='status'>{_e(r['status'])}</td><td>{r.get('seconds', 0.0):.1f}</td>"
        f"<td>{'yes' if r.get('cached') else 'no'}</td><td>{_e(r.get('result_dir') or '–')}</td>"
        f"<td>{_warnings(r)}</td></tr>"
        for r in records)
    return ("<table><thead><tr><th>participant</th><th>trial</th><th>problem [variant]</th><th>status</th>"
            "<th>seconds</th><th>cached</th><th>result</th><th>warnings</th></tr></thead>"
            f"<tbody>{rows}</tbody></table>")


METRIC_ROWS = [  # (metric, label, scale, digits)
    ("vs_simulated_kam_reduction_first_pct", "KAM first-peak reduction vs simulated baseline (%)", 1, 1),
    ("vs_simulated_kam_reduction_second_pct", "KAM second-peak reduction vs simulated baseline (%)", 1, 1),
    ("vs_measured_kam_reduction_first_pct", "KAM first-peak reduction vs measured (%)", 1, 1),
    ("vs_measured_kam_reduction_second_pct", "KAM second-peak reduction vs measured (%)", 1, 1),
    ("vs_simulated_kfm_change_first_pct", "KFM first-peak change vs simulated baseline (%)", 1, 1),
    ("vs_simulated_kfm_change_second_pct", "KFM second-peak change vs simulated baseline (%)", 1, 1),
    ("vs_simulated_foot_progression_angle_change_deg", "foot progression angle change vs simulated baseline "
     "(deg, + toe-out)", 1, 1),
    ("vs_simulated_step_width_change_m", "step width change vs simulated baseline (cm)", 100, 1),
    ("vs_simulated_trunk_lean_change_deg", "trunk lean change vs simulated baseline (deg, toward the stance leg)",
     1, 1),
    ("vs_simulated_medial_thrust_change_m", "medial thrust change vs simulated baseline (mm)", 1000, 1),
    ("vs_simulated_knee_alignment_change_deg", "knee alignment change vs simulated baseline (deg)", 1, 2),
    ("measured_foot_progression_angle_deg", "foot progression angle, measured trial (deg)", 1, 1),
    ("measured_step_width_m", "step width, measured trial (cm)", 100, 1),
    ("vs_measured_step_length_change_m", "step length change vs measured (cm)", 100, 1),
    ("vs_measured_step_width_change_m", "step width change vs measured (cm)", 100, 1),
    ("vs_measured_step_time_change_s", "step time change vs measured (s)", 1, 3),
    ("vs_measured_foot_progression_angle_change_deg", "foot progression angle change vs measured (deg, + toe-out)",
     1, 1),
    ("vs_measured_frontal_lever_arm_change_m", "frontal lever-arm change vs measured (cm, mean |·|)", 100, 1),
    ("vs_simulated_lever_arm_change_pct", "frontal lever-arm change vs simulated baseline (%)", 1, 1),
    ("joint_angle_rms_change_deg", "joint-angle RMS change from the trial (deg)", 1, 2),
]


def _design_section(entry: dict, items) -> str:
    trials = [r["trial"] for r, _ in items]
    base = [get(s, ("simulated_baseline",)) for _, s in items]
    peaks = {m: {"pre": [get(s, (f"{m}_peaks_nm", "pre")) for _, s in items],
                 "simulated": ([get(b, (f"{m}_peaks_nm",)) for b in base] if any(base) else None),
                 "post": [get(s, (f"{m}_peaks_nm", "post")) for _, s in items]} for m in ("kam", "kfm")}
    parts = [_png(figures.peak_bars_figure(trials, peaks), "Knee-moment peaks per trial (N·m)")]
    consistent = entry["consistent_critical_coordinates"]
    if consistent:
        change = entry["critical_change_deg"]
        parts.append(_png(figures.coordinate_changes_figure({n: change[n]["mean"] for n in consistent}, consistent,
                                                            sd_deg={n: change[n]["se"] or 0.0 for n in consistent}),
                          "Consistent critical coordinates: mean change ± SE (deg)"))
    analyses = [s["analysis"] for _, s in items if "step" in s.get("analysis", {})]
    if analyses:
        parts.append(_png(figures.step_parameters_figure(analyses), "Step parameters and foot progression angle"))
        parts.append(_png(figures.lever_arms_figure(analyses), "GRF lever arms about the knee"))
    rows = "".join(f"<tr><th>{_e(label)}</th><td data-key='{key}'>{_fmt(entry['metrics'][key], scale, digits)}</td>"
                   f"<td>{entry['metrics'][key]['n']}</td></tr>" for key, label, scale, digits in METRIC_ROWS)
    met = entry["met"]
    head = (f"<p>Trials: {_e(', '.join(entry['trials']))}. Consistent critical coordinates (critical in ≥ 80 % of "
            f"{_e(', '.join(entry['consistency_over_trials']))}): <strong class='consistent'>"
            f"{_e(', '.join(consistent) or 'none')}</strong>. Paper 004's outcome met on {met['vs_simulated']} "
            f"(vs the simulated baseline) and {met['vs_measured']} (vs the measured trial) of {len(items)} "
            "trial(s).</p>")
    table = (f"<table><caption>Mean ± SE over the trials</caption><thead><tr><th>metric</th><th>mean ± SE</th>"
             f"<th>n</th></tr></thead><tbody>{rows}</tbody></table>")
    return f"<h3>{_e(entry['design'])}</h3>{head}{table}{''.join(parts)}"


def _tradeoffs(participant: str, items) -> str:
    """One trade-off plot per trial and problem with two or more variants."""
    chains: dict = {}
    for record, summary in items:
        if record.get("variant"):
            chains.setdefault((record["trial"], record["problem"]), []).append((record, summary))
    out = []
    for (trial, problem), runs in chains.items():
        if len(runs) < 2:
            continue
        reference = REFERENCE if all(get(s, ("outcome", REFERENCE)) for _, s in runs) else "vs_measured"
        points = [(", ".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in r["variant"].items()),
                   get(s, ("tracking_quality", "joint_angle_rms_deg")),
                   get(s, ("outcome", reference, "kam_reduction_pct"))) for r, s in runs]
        out.append(_png(figures.tradeoff_figure(points), f"{participant}/{trial}, {problem}: KAM reduction "
                        f"({reference.replace('_', ' ')}) against the joint-angle RMS change, one point per variant"))
    return "".join(out)


def build_study_page(study, records, out: Path) -> str:
    """The report page (text)."""
    found = load_summaries(records, out)
    entries = participant_summaries(records, out)
    failed = sum(r["status"] != "success" for r in records)
    sections = [f"<section id='jobs'><h2>Jobs</h2><p>{len(records)} job(s): {len(records) - failed} succeeded, "
                f"{failed} failed, {sum(bool(r.get('cached')) for r in records)} reused from an earlier run; "
                f"{sum(bool(r.get('warnings')) for r in records)} with warnings (why a result may not be trusted "
                "as it stands).</p>"
                f"{jobs_table(records)}</section>"]
    for participant in study.participants:
        mine = [e for e in entries if e["participant"] == participant]
        items = [(r, s) for r, s in found if r["participant"] == participant]
        body = "".join(_design_section(e, [(r, s) for r, s in items if design_label(r) == e["design"]])
                       for e in mine) or "<p>No successful job.</p>"
        sections.append(f"<section id='participant-{_e(participant)}'><h2>Participant {_e(participant)}</h2>"
                        f"{body}{_tradeoffs(participant, items)}</section>")
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>collocate study: {_e(study.name)}"
            f"</title><style>{STYLE}</style></head><body><h1>collocate study: {_e(study.name)}</h1>"
            f"<p>Study file {_e(Path(study.source).name)}; participants: {_e(', '.join(study.participants))}.</p>"
            f"{''.join(sections)}<script type='application/json' id='participants'>"
            f"{_e(json.dumps(entries, default=float))}</script></body></html>\n")


def write_study_report(study, out: Path, records) -> Path:
    """Write ``out/report.html``; return its path."""
    path = Path(out) / "report.html"
    path.write_text(build_study_page(study, records, Path(out)), encoding="utf-8")
    return path
