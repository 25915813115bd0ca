"""Self-contained HTML report of solve output folders, one page per participant (docs/report.md).

A page holds the headline numbers, tables of the knee-moment peaks, step parameters, foot progression angle and
GRF lever arms (one row per trial plus the participant mean ± SD of
:func:`collocate.gait.summaries.participant_table`), the consistent critical coordinates, the figures of
:mod:`collocate.reports.figures` (PNG), the pre-vs-post animation of
:mod:`collocate.reports.animation` (GIF), the resolved problem file, solver statistics and the ``mj_inverse``
consistency check. Every image is embedded as a ``data:`` URI; the page names output folders by their base name
only (no machine paths). Every number taken from ``summary.json`` sits in an element with ``data-key`` (its
dotted key), ``data-unit`` (as displayed: values of ``*_m`` keys are shown in cm) and, for participant
statistics, ``data-stat`` ("mean" / "sd"), so the page can be checked against the files.
"""

from __future__ import annotations

import base64
import html
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..gait import mechanics, summaries
from . import figures
from ..gait.cues import describe_sources
from .animation import animate
from ..conventions import SIDES
from ..data import FootReaction, read_storage
from ..errors import DataError
from ..model.model import load_model

SCALE = {"cm": 100.0}  # displayed unit -> factor from the stored SI value
PCT_COLUMNS = [(f"{m}.{p}.{k}_peak_pct_bw_ht", f"{m.upper()} {k} peak {p} (%BW·Ht)", "%BW·Ht")
               for m in ("kam", "kfm") for k in ("first", "second") for p in ("pre", "post")]
STEP_COLUMNS = [(f"step.{p}.{k}", f"{label} {p} ({unit})", unit)
                for k, label, unit in (("step_length_m", "step length", "cm"), ("step_width_m", "step width", "cm"),
                                       ("step_time_s", "step time", "s")) for p in ("pre", "post", "change")]
FPA_COLUMNS = [(f"foot_progression_angle_deg.{p}", f"FPA {p} (deg, + toe-out)", "deg")
               for p in ("pre", "post", "change")]
LEVER_COLUMNS = [(f"lever_arm.{p}.{k}", f"{label} {p} (cm)", "cm")
                 for k, label in (("frontal_m", "frontal"), ("frontal_abs_m", "frontal |·|"),
                                  ("sagittal_m", "sagittal"), ("sagittal_abs_m", "sagittal |·|"))
                 for p in ("pre", "post", "change")]


# ---- reading an output folder ---------------------------------------------------------------------------
@dataclass
class Result:
    """One solve output folder: ``name`` (folder base name), ``summary`` (summary.json), ``problem``
    (problem.json), ``model``, ``pre`` / ``post`` motions (trial over the window / solution), ``moments``
    (knee_moments.sto) and ``ipopt_log`` (text)."""

    name: str
    summary: dict
    problem: dict
    model: object
    pre: mechanics.Motion
    post: mechanics.Motion
    moments: object
    ipopt_log: str

    @property
    def analysis(self) -> dict:
        return self.summary.get("analysis") or {}

    @property
    def threshold_n(self) -> float:
        return float(self.analysis.get("event_threshold_n", self.problem.get("event_threshold_n", 20.0)))


def _need(folder: Path, name: str) -> Path:
    path = folder / name
    if not path.is_file():
        raise DataError(f"{folder.name}: {name} is missing (written by `collocate solve`)", source=str(path))
    return path


def motion_from_files(model, states_path: Path, grf_path: Path, side: str, belt=None) -> mechanics.Motion:
    """A :class:`~collocate.gait.mechanics.Motion` from a states file (``<coordinate>``, ``<coordinate>_speed``,
    rad/m) and a ``ground_force_{r,l}_*`` GRF file (CoP written as 0 while unloaded is read back as nan)."""
    states, grf = read_storage(states_path), read_storage(grf_path)
    names = list(model.coordinate_names)
    q = states.data[:, [states.labels.index(c) for c in names]]
    qdot = states.data[:, [states.labels.index(f"{c}_speed") for c in names]]
    feet = {}
    for foot in SIDES:
        s = foot[0]
        cols = [f"ground_force_{s}_v{a}" for a in "xyz"] + [f"ground_force_{s}_p{a}" for a in "xyz"] + \
               [f"ground_torque_{s}_{a}" for a in "xyz"]
        if all(c in grf.labels for c in cols):
            data = grf.data[:, [grf.labels.index(c) for c in cols]]
            force, cop, moment = data[:, :3], data[:, 3:6].copy(), data[:, 6:]
            # grf_table writes an undefined CoP as 0: an unloaded foot, or a loaded one the source gave no CoP
            # (plates define it above their own load threshold)
            cop[(np.abs(force[:, 1]) < 1e-9) | np.all(cop == 0.0, axis=1)] = np.nan
            feet[foot] = FootReaction(foot, grf.time, force, cop, moment)
    return mechanics.Motion(states.time, tuple(names), q, feet, side, qdot,
                           belt_velocity=None if belt is None else np.asarray(belt, float))


def load_result(folder) -> Result:
    """Read a ``collocate solve`` output folder (needs model.xml, problem.json, trial_states.sto, trial_grf.mot)."""
    folder = Path(folder)
    summary = json.loads(_need(folder, "summary.json").read_text())
    problem = json.loads(_need(folder, "problem.json").read_text())
    model = load_model(_need(folder, "model.xml").read_text())
    side, belt = problem["affected_side"], summary.get("floor_velocity_m_s")
    pre = motion_from_files(model, _need(folder, "trial_states.sto"), _need(folder, "trial_grf.mot"), side, belt)
    post = motion_from_files(model, _need(folder, "states.sto"), _need(folder, "grf.mot"), side, belt)
    log = folder / "ipopt.log"
    return Result(folder.resolve().name, summary, problem, model, pre, post,
                  read_storage(_need(folder, "knee_moments.sto")), log.read_text(errors="replace") if log.is_file()
                  else "")


def participant_key(result: Result) -> str:
    """The participant a result belongs to: model file, mass, height and affected side of its problem."""
    p = result.problem
    return f"{Path(p['model']).stem}, {p['mass_kg']:g} kg, {p['height_m']:g} m, {p['affected_side']} leg"


def group_by_participant(results) -> dict:
    groups: dict = {}
    for r in results:
        groups.setdefault(participant_key(r), []).append(r)
    return groups


#: problem.json fields that say which participant and trial a run is of (the rest says which design it is)
TRIAL_FIELDS = ("model", "mass_kg", "height_m", "affected_side", "ik", "grf", "mapping", "window", "belt_velocity",
                "event_threshold_n", "source", "problem_file", "name", "import_options", "resolved")


def trial_key(result: Result) -> tuple:
    """The participant and trial a result is of: its participant, IK and GRF files and window."""
    p = result.problem
    return participant_key(result), p.get("ik"), p.get("grf"), json.dumps(p.get("window"), sort_keys=True)


def design_of(result: Result) -> dict:
    """What was solved, apart from the participant and trial: scheme, goals, bounds, mesh, solver, ..."""
    return {k: v for k, v in result.problem.items() if k not in TRIAL_FIELDS}


def group_by_design(results) -> dict:
    """Results of one participant grouped by design ({label: [results]}, in first-seen order). The label is the
    problem's name and scheme, plus the fields in which designs of the same name differ."""
    designs: dict = {}
    for r in results:
        designs.setdefault(json.dumps(design_of(r), sort_keys=True, default=str), []).append(r)
    names = [(d[0].problem.get("name", "problem"), design_of(d[0])) for d in designs.values()]
    labels = []
    for name, fields in names:
        label = f"{name}, {fields.get('transcription')}"
        same_name = [f for n, f in names if n == name and f is not fields]
        differing = sorted(k for k in fields if k != "transcription" and any(f.get(k) != fields[k] for f in same_name))
        if differing:
            label += " (" + "; ".join(f"{k}: {json.dumps(fields[k], default=str)[:60]}" for k in differing) + ")"
        labels.append(label)
    return dict(zip(labels, designs.values()))


# ---- small HTML helpers -------------------------------------------------------------------------------------
def _e(text) -> str:
    return html.escape(str(text), quote=True)


def _get(tree: dict, key: str):
    """The leaf at dotted ``key`` (a digit part indexes a list), or None."""
    for part in key.split("."):
        if isinstance(tree, list) and part.isdigit() and int(part) < len(tree):
            tree = tree[int(part)]
        elif isinstance(tree, dict) and part in tree:
            tree = tree[part]
        else:
            return None
    return tree


def _fmt(value, unit: str, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, int) and not isinstance(value, bool) and unit not in SCALE:
        return str(value)
    return f"{value * SCALE.get(unit, 1.0):.{digits}f}"


def number(value, key: str, unit: str, stat: str | None = None, trial: str | None = None) -> str:
    """A ``<span>`` holding one displayed number with its data-key / data-unit (/ data-stat / data-trial)."""
    attrs = f' data-key="{_e(key)}" data-unit="{_e(unit)}"'
    attrs += f' data-stat="{stat}"' if stat else ""
    attrs += f' data-trial="{_e(trial)}"' if trial else ""
    return f"<span class='num'{attrs}>{_fmt(value, unit)}</span>"


def image(data: bytes, mime: str, alt: str, kind: str) -> str:
    encoded = base64.b64encode(data).decode("ascii")
    return f"<img class='{kind}' alt='{_e(alt)}' data-kind='{kind}' src='data:{mime};base64,{encoded}'>"


def _section(title: str, body: str, anchor: str) -> str:
    return f"<section id='{anchor}'><h2>{_e(title)}</h2>\n{body}\n</section>"


# ---- tables -------------------------------------------------------------------------------------------------
def metric_table(results, columns, stats: dict, caption: str) -> str:
    """Rows: one per trial (values of summary.json ``analysis.<key>``), then the participant mean and SD."""
    head = "".join(f"<th>{_e(label)}</th>" for _, label, _ in columns)
    rows = []
    for r in results:
        cells = "".join(f"<td>{number(_get(r.analysis, k), 'analysis.' + k, u, trial=r.name)}</td>"
                        for k, _, u in columns)
        rows.append(f"<tr><th>{_e(r.name)}</th>{cells}</tr>")
    for stat in ("mean", "sd"):
        cells = "".join(f"<td>{number(stats.get(k, {}).get(stat), k, u, stat=stat)}</td>" for k, _, u in columns)
        rows.append(f"<tr class='stat'><th>participant {stat} (n={len(results)})</th>{cells}</tr>")
    return (f"<table><caption>{_e(caption)}</caption><thead><tr><th>trial</th>{head}</tr></thead>"
            f"<tbody>{''.join(rows)}</tbody></table>")


#: how a cue's value is displayed: its SI unit (summary.json ``cues``) -> the unit shown (:data:`SCALE`)
CUE_DISPLAY = {"m": "cm", "deg": "deg", "m/s": "m/s"}


def cues_table(results) -> str:
    """The cues of every trial (summary.json ``cues``): the design's change against the simulated baseline, with
    the measured trial, the simulated baseline and the design beside it; the mean change over the trials."""
    names = list(dict.fromkeys(n for r in results for n in (r.summary.get("cues") or {})))
    if not names:
        return "<p>No cues in summary.json (a solve without gait events for them, or from before they existed).</p>"
    head = ("<th>trial</th><th>cue</th><th>change vs the simulated baseline</th><th>measured trial</th>"
            "<th>simulated baseline</th><th>design</th><th>unit</th>")
    rows = []
    for name in names:
        changes = []
        for r in results:
            cue = (r.summary.get("cues") or {}).get(name)
            if cue is None:
                continue
            unit = CUE_DISPLAY.get(cue.get("unit"), cue.get("unit", ""))
            key = f"cues.{name}"
            cells = "".join(f"<td>{number(cue.get(part), f'{key}.{part}', unit, trial=r.name)}</td>"
                            for part in ("change_vs_baseline", "measured", "simulated_baseline", "design"))
            rows.append(f"<tr><th>{_e(r.name)}</th><td>{_e(name)}</td>{cells}<td>{_e(unit)}</td></tr>")
            if cue.get("change_vs_baseline") is not None:
                changes.append(float(cue["change_vs_baseline"]))
        if len(results) > 1 and changes:
            rows.append(f"<tr class='stat'><th>mean (n={len(changes)})</th><td>{_e(name)}</td>"
                        f"<td>{number(float(np.mean(changes)), f'cues.{name}.change_vs_baseline', unit, stat='mean')}"
                        f"</td><td></td><td></td><td></td><td>{_e(unit)}</td></tr>")
    return (f"<table class='cues'><caption>The cues a walker would be coached on (docs/walkable-designs.md): the "
            f"design against its simulated baseline, the measured trial beside it</caption><thead><tr>{head}</tr>"
            f"</thead><tbody>{''.join(rows)}</tbody></table>")


#: the peaks table's columns per peak: (summary.json key with {m} the moment and {i} the peak, header, unit)
PEAK_REFERENCES = (("{m}_peaks_nm.pre.{i}", "measured trial (N·m)", "N·m"),
                   ("simulated_baseline.{m}_peaks_nm.{i}", "simulated baseline (N·m)", "N·m"),
                   ("{m}_peaks_nm.post.{i}", "design (N·m)", "N·m"),
                   ("{m}_peaks_nm.change_pct.{i}", "design vs measured trial (%)", "%"))


def peak_table(results, moment: str) -> str:
    """The KAM or KFM (``moment``) peaks of each trial as summary.json states them (the solve computed each once):
    the measured trial's (its inverse dynamics), the simulated baseline's (where every trial has one), the
    design's and its change against the measured trial; then their mean and SD over the trials."""
    simulated = all(_get(r.summary, f"simulated_baseline.{moment}_peaks_nm") for r in results)
    columns = [(key.format(m=moment, i=i), f"{moment.upper()} {k} peak, {label}", unit)
               for i, k in enumerate(("first", "second")) for key, label, unit in PEAK_REFERENCES
               if simulated or not key.startswith("simulated_baseline")]
    head = "".join(f"<th>{_e(label)}</th>" for _, label, _ in columns)
    rows = ["<tr><th>" + _e(r.name) + "</th>" + "".join(f"<td>{number(_get(r.summary, k), k, u, trial=r.name)}</td>"
                                                        for k, _, u in columns) + "</tr>" for r in results]
    for stat in ("mean", "sd"):
        cells = []
        for key, _, unit in columns:
            values = [v for v in (_get(r.summary, key) for r in results) if v is not None]
            value = (float(np.mean(values)) if stat == "mean" else float(np.std(values, ddof=1))) \
                if len(values) > (stat == "sd") else None
            cells.append(f"<td>{number(value, key, unit, stat=stat)}</td>")
        rows.append(f"<tr class='stat'><th>participant {stat} (n={len(results)})</th>{''.join(cells)}</tr>")
    name = {"kam": "adduction (KAM)", "kfm": "flexion (KFM)"}[moment]
    return (f"<table><caption>External knee {_e(name)} moment peaks, N·m (summary.json {moment}_peaks_nm: "
            f"the measured trial's inverse dynamics, the simulated baseline, the design)</caption><thead><tr>"
            f"<th>trial</th>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>")


def participant_stats(results) -> tuple[dict, list]:
    """({metric: {"mean", "sd", "n"}}, consistent critical coordinates) of the trials' analyses."""
    table = summaries.participant_table([r.analysis for r in results if "kam" in r.analysis])
    stats = {row["metric"]: row for row in table if "mean" in row}
    return stats, table[-1]["names"] if table else []


def _peak_means(results, key: str) -> dict:
    """Means over the trials of summary.json's ``<key>`` (``kam_peaks_nm`` / ``kfm_peaks_nm``): pre, post and
    change_pct per peak — the solve's own numbers, never recomputed here."""
    out = {}
    for part in ("pre", "post", "change_pct"):
        values = [_get(r.summary, f"{key}.{part}") for r in results]
        values = [v for v in values if v]
        out[part] = [float(np.mean([v[i] for v in values])) if values else None for i in range(2)]
    return out


def headline(results, stats: dict) -> str:
    """The headline of one design: KAM / KFM peaks pre → post (summary.json, as the solve computed them), frontal
    lever-arm change, step-width change."""
    mean = lambda k, u: number(stats.get(k, {}).get("mean"), k, u, stat="mean")  # noqa: E731
    items = []
    for m, name in (("kam", "External knee adduction moment (KAM)"), ("kfm", "External knee flexion moment (KFM)")):
        peaks = _peak_means(results, f"{m}_peaks_nm")
        for i, k in enumerate(("first", "second")):
            show = lambda part, unit: number(peaks[part][i], f"{m}_peaks_nm.{part}.{i}", unit, stat="mean")  # noqa: E731
            items.append(f"<li>{name}, {k} peak: measured trial {show('pre', 'N·m')} → design "
                         f"{show('post', 'N·m')} N·m (change against the measured trial {show('change_pct', '%')} "
                         "%)</li>")
    items.append(f"<li>Frontal-plane GRF lever arm about the knee (mean |·| over stance): "
                 f"{mean('lever_arm.pre.frontal_abs_m', 'cm')} → {mean('lever_arm.post.frontal_abs_m', 'cm')} cm "
                 f"(change {mean('lever_arm.change.frontal_abs_m', 'cm')} cm)</li>")
    widths = [(r.summary.get("cues") or {}).get("step_width") for r in results]
    if all(w and w.get("change_vs_baseline") is not None for w in widths):
        part = lambda k: number(float(np.mean([w[k] for w in widths])), f"cues.step_width.{k}", "cm", stat="mean")  # noqa: E731
        items.append(f"<li>Step width: {part('simulated_baseline')} → {part('design')} cm against the simulated "
                     f"baseline (change {part('change_vs_baseline')} cm; measured trial {part('measured')} cm)</li>")
    else:
        items.append(f"<li>Step width: {mean('step.pre.step_width_m', 'cm')} → {mean('step.post.step_width_m', 'cm')} "
                     f"cm against the measured trial (change {mean('step.change.step_width_m', 'cm')} cm)</li>")
    simulated = all(_get(r.summary, "simulated_baseline.kam_peaks_nm") for r in results)
    if simulated:
        for m, name in (("kam", "KAM"), ("kfm", "KFM")):
            base = [float(np.mean([_get(r.summary, f"simulated_baseline.{m}_peaks_nm")[i] for r in results]))
                    for i in range(2)]
            post = _peak_means(results, f"{m}_peaks_nm")["post"]
            shown = "; ".join(f"{k} peak {number(base[i], f'simulated_baseline.{m}_peaks_nm.{i}', 'N·m', stat='mean')}"
                              f" → {number(post[i], f'{m}_peaks_nm.post.{i}', 'N·m', stat='mean')} N·m"
                              for i, k in enumerate(("first", "second")))
            items.insert(0, f"<li class='versus-simulated'>{name} against the simulated baseline (same model, contact "
                            f"and mesh, knee penalties off): {shown}</li>")
    for r in results:  # where the KAM change comes from (summary.json["attribution"], docs/walkable-designs.md)
        if r.summary.get("attribution"):
            sources = html.escape(describe_sources(r.summary["attribution"]))
            items.insert(1, f"<li class='attribution'>{html.escape(r.name)}: the KAM change against the simulated "
                            f"baseline comes mostly from {sources}</li>")
    criteria = "both KAM peaks lower, neither KFM peak more than 5 % higher"
    measured = [_get(r.summary, "paper_outcome.vs_measured.met") if _get(r.summary, "paper_outcome.vs_measured")
                else _get(r.summary, "paper_outcome.met") for r in results]
    against = [([_get(r.summary, "paper_outcome.met") for r in results], "the simulated baseline", "paper_outcome")]
    against = (against if simulated else []) + [(measured, "the measured trial", "paper_outcome.vs_measured"
                                                 if simulated else "paper_outcome")]
    for outcomes, label, key in against:
        if all(o is not None for o in outcomes):
            items.append(f"<li class='outcome'>Paper 004's outcome ({criteria}) against {label}: {sum(outcomes)} of "
                         f"{len(results)} trial(s) (summary.json {key})</li>")
    trials = len({trial_key(r) for r in results})
    reference = ("; the design is set against the simulated baseline first, the measured trial beside it"
                 if simulated else "")
    return (f"<p>Means over {trials} trial(s); pre = the trial's inverse dynamics over the window (summary.json, "
            f"the same for every scheme), post = the simulation{reference}.</p><ul class='headline'>"
            f"{''.join(items)}</ul>")


def critical_section(results, consistent: list) -> str:
    names = lambda r: ", ".join(_get(r.analysis, "critical_coordinates.critical") or [])  # noqa: E731
    rows = "".join(f"<tr><th>{_e(r.name)}</th><td>{_e(names(r))}</td>"
                   f"<td>{_fmt(_get(r.analysis, 'critical_coordinates.threshold_deg'), 'deg')}</td></tr>"
                   for r in results)
    return (f"<p>Consistent critical coordinates (critical in ≥ 80 % of the trials): "
            f"<strong class='consistent'>{_e(', '.join(consistent) or 'none')}</strong></p>"
            f"<table><thead><tr><th>trial</th><th>critical coordinates</th><th>threshold (deg)</th></tr></thead>"
            f"<tbody>{rows}</tbody></table>")


# ---- figures and animations -----------------------------------------------------------------------------------
def _stance_curves(results, unit_suffix: str = "_pct_bwht") -> tuple:
    """(% stance, kam, kfm) with ``{"pre": [...], "post": [...]}`` curves of knee_moments.sto per trial, both over
    the trial's affected stance (summary.json ``stance_s``: heel strike → toe-off of the measured trial), so that
    pre and post share one time axis even where the simulated foot touches earlier or leaves later."""
    kam, kfm = {"pre": [], "post": []}, {"pre": [], "post": []}
    percent = np.linspace(0.0, 100.0, summaries.STANCE_POINTS)
    for r in results:
        hs, to = r.summary.get("stance_s") or mechanics.stance(r.pre, r.pre.side, r.threshold_n)
        times = hs + percent / 100.0 * (to - hs)
        for phase in ("pre", "post"):
            for key, store in (("kam", kam), ("kfm", kfm)):
                column = r.moments.data[:, r.moments.labels.index(f"{key}_{phase}{unit_suffix}")]
                store[phase].append(np.interp(times, r.moments.time, column))
    return percent, kam, kfm


def figure_images(results) -> list:
    """[(title, PNG bytes)] of the knee-moment curves, coordinate changes, step parameters, lever arms."""
    analysed = [r for r in results if "kam" in r.analysis]
    if not analysed:
        return []
    percent, kam, kfm = _stance_curves(analysed)
    deltas = [r.analysis["critical_coordinates"]["delta_deg"] for r in analysed]
    names = list(deltas[0])
    stack = np.array([[d[n] for n in names] for d in deltas])
    sd = stack.std(axis=0, ddof=1) if len(deltas) > 1 else None
    _, consistent = participant_stats(analysed)
    threshold = float(np.mean([r.analysis["critical_coordinates"]["threshold_deg"] for r in analysed]))
    summaries = [r.analysis for r in analysed]
    return [("External knee moments over stance (%BW·Ht)", figures.to_png(figures.knee_moments_figure(
                percent, kam, kfm, "%BW·Ht"))),
            ("Mean coordinate change post − pre (deg)", figures.to_png(figures.coordinate_changes_figure(
                dict(zip(names, stack.mean(axis=0))), consistent, threshold,
                None if sd is None else dict(zip(names, sd))))),
            ("Step parameters", figures.to_png(figures.step_parameters_figure(summaries))),
            ("GRF lever arms about the knee (cm)", figures.to_png(figures.lever_arms_figure(summaries)))]


def animation_html(result: Result, renderer: str) -> str:

    anim = animate(result.model, result.pre, result.post, result.pre.side, renderer=renderer)
    alt = f"{result.name}: pre (trial) vs post (simulation), sagittal and frontal views"
    return (f"<figure>{image(anim.data, 'image/gif', alt, 'animation')}<figcaption>{_e(result.name)}: "
            f"{anim.frames} frames over {anim.span_s:.3f} s, {anim.frame_ms} ms per frame, "
            f"{anim.size[0]}×{anim.size[1]} px. Renderer: <span class='renderer' data-renderer='{anim.renderer}'>"
            f"{_e(anim.note)}</span></figcaption></figure>")


# ---- solver, consistency, problem ----------------------------------------------------------------------------
IPOPT_LINES = ("Number of Iterations", "Objective", "Constraint violation", "Overall NLP error",
               "Total seconds in IPOPT", "EXIT:")


def solver_section(results) -> str:
    goals = dict.fromkeys(k for r in results for k in r.summary.get("objective_terms", {}))  # one column per goal
    keys = [("iterations", "iterations", ""), ("objective", "objective", ""),
            *((f"objective_terms.{k}", f"{k} term", "") for k in goals),
            ("build_seconds", "build (s)", "s"), ("solve_seconds", "solve (s)", "s"),
            ("peak_memory_mb", "peak memory (MB)", "MB"), ("transcription.variables", "variables", ""),
            ("transcription.constraints", "constraints", ""), ("transcription.intervals", "intervals", ""),
            ("tracking_quality.joint_angle_rms_deg", "joint-angle RMS (deg)", "deg"),
            ("tracking_quality.vertical_grf_rms_pct_bw_mean", "vertical GRF RMS (%BW)", "%BW")]
    # one column per run, one row per quantity: a page 1280 px wide holds it whatever the number of goals
    head = "".join(f"<th>{_e(r.name)}</th>" for r in results)
    status = lambda s: (f"{s.get('status')} ({s.get('solver_status')}), "  # noqa: E731
                        f"{s.get('transcription', {}).get('scheme')}")
    rows = [f"<tr><th>status, scheme</th>{''.join(f'<td>{_e(status(r.summary))}</td>' for r in results)}</tr>"]
    rows += [f"<tr><th>{_e(label)}</th>"
             + "".join(f"<td>{number(_get(r.summary, k), k, u, trial=r.name)}</td>" for r in results) + "</tr>"
             for k, label, u in keys]
    logs = "".join(f"<details><summary>{_e(r.name)}: Ipopt summary</summary><pre>{_e(_ipopt_summary(r.ipopt_log))}"
                   f"</pre></details>" for r in results)
    versions = _e(json.dumps(results[0].summary.get("versions", {})))
    return (f"<table class='solver'><thead><tr><th>quantity</th>{head}</tr></thead><tbody>{''.join(rows)}</tbody>"
            f"</table>{logs}<p>Versions: <code>{versions}</code></p>")


def _ipopt_summary(log: str) -> str:
    return "\n".join(line for line in log.splitlines() if line.startswith(IPOPT_LINES)) or "(no ipopt.log)"


PELVIS_COLUMNS = (("pelvis_force_rms_n", "pelvis force RMS (N)", "N"),
                  ("pelvis_force_max_n", "pelvis force max (N)", "N"),
                  ("pelvis_moment_rms_nm", "pelvis moment RMS (N·m)", "N·m"),
                  ("pelvis_moment_max_nm", "pelvis moment max (N·m)", "N·m"))
KINEMATIC_COLUMNS = (("kam_rms_nm", "KAM difference RMS (N·m)"), ("kam_max_nm", "KAM difference max (N·m)"),
                     ("kfm_rms_nm", "KFM difference RMS (N·m)"), ("kfm_max_nm", "KFM difference max (N·m)"))


def _residual_table(results, cols) -> str:
    """One row per trial of summary.json numbers; ``cols``: (dotted key, header, unit)."""
    head = "".join(f"<th>{_e(label)}</th>" for _, label, _ in cols)
    rows = "".join(f"<tr><th>{_e(r.name)}</th>" + "".join(
        f"<td>{_sci(_get(r.summary, k), k, u, r.name)}</td>" for k, _, u in cols) + "</tr>" for r in results)
    return f"<table><thead><tr><th>trial</th>{head}</tr></thead><tbody>{rows}</tbody></table>"


def consistency_section(results) -> str:
    solution = [(f"consistency.{where}.{k}", f"{where} {label}", unit) for where in ("mesh", "midpoint")
                for k, label, unit in PELVIS_COLUMNS]
    trial = [(f"trial_residuals.{k}", label, unit) for k, label, unit in PELVIS_COLUMNS]
    kinematic = [(f"trial_residuals.knee_moments_from_kinematics.{k}", label, "N·m") for k, label in KINEMATIC_COLUMNS]
    method = _e(_get(results[0].summary, "consistency.method") or "")
    return (f"<p>Independent check with MuJoCo's own inverse dynamics: {method}. Residual force/moment the model "
            f"would need at the pelvis, at mesh points (≈ constraint tolerance) and midway between collocation "
            f"points (discretization error).</p>{_residual_table(results, solution)}"
            f"<p>The trial itself: pelvis residuals of its inverse dynamics with the measured ground reactions over "
            f"the window. The simulation has no residual actuators, so its ground reactions, and the knee moments "
            f"after, differ from the plates' by about these loads.</p>{_residual_table(results, trial)}"
            f"<p>The trial's knee moments from its plates against those its kinematics imply in mid single support "
            f"(the stance foot's wrench that zeroes the pelvis residuals): what a residual-free simulation tracking "
            f"this motion can reproduce.</p>{_residual_table(results, kinematic)}")


def _sci(value, key, unit, trial) -> str:
    text = "–" if value is None else f"{value:.3g}"
    return f"<span class='num' data-key='{_e(key)}' data-unit='{_e(unit)}' data-trial='{_e(trial)}'>{text}</span>"


def problem_section(results) -> str:
    return "".join(f"<details{' open' if k == 0 else ''}><summary>{_e(r.name)}: resolved problem "
                   f"(problem.json; paths relative to the problem file {_e(r.problem.get('problem_file'))})"
                   f"</summary><pre class='problem'>{_e(json.dumps(r.problem, indent=2))}</pre></details>"
                   for k, r in enumerate(results))


# ---- the page -----------------------------------------------------------------------------------------------
STYLE = """body{font-family:DejaVu Sans,Arial,sans-serif;max-width:1150px;margin:1.5em auto;color:#222}
table{border-collapse:collapse;margin:0.6em 0;font-size:12px;display:block;max-width:100%;overflow-x:auto}
th,td{border:1px solid #ccc;padding:3px 6px}
td{text-align:right}tr.stat{background:#f3f3f3}caption{text-align:left;font-weight:bold}
img.figure{max-width:100%;display:block;margin:0.4em 0}pre{background:#f7f7f7;padding:6px;font-size:11px;
overflow:auto;max-height:30em}ul.headline li{margin:0.2em 0}.note{color:#8a4b00}"""


def _notes(results) -> str:
    notes = [f"{r.name}: {r.analysis['note']}" for r in results if r.analysis.get("note")]
    notes += [f"{r.name}: analysis failed: {r.analysis['error']}" for r in results if r.analysis.get("error")]
    notes += [f"{r.name}: warning: {w}" for r in results for w in r.summary.get("warnings", [])]
    return "".join(f"<p class='note'>{_e(n)}</p>" for n in notes)


def _design_sections(results, renderer: str, title: str = "") -> list:
    """The sections of one design's runs (their statistics never pool another design)."""
    stats, consistent = participant_stats(results)
    figs = "".join(f"<figure>{image(png, 'image/png', title, 'figure')}<figcaption>{_e(title)}</figcaption></figure>"
                   for title, png in figure_images(results))
    suffix, anchor = (f": {title}", "-" + str(abs(hash(title)) % 10**8)) if title else ("", "")
    return [
        _section("Headline" + suffix, headline(results, stats) + _notes(results), "headline" + anchor),
        _section("Knee-moment peaks" + suffix, peak_table(results, "kam") + peak_table(results, "kfm")
                 + metric_table(results, PCT_COLUMNS, stats, "External knee moments, %BW·Ht (pre = the measured "
                                "trial, post = the design)"), "peaks" + anchor),
        _section("Cues against the simulated baseline" + suffix, cues_table(results), "cues" + anchor),
        _section("Step parameters and foot progression" + suffix, metric_table(results, STEP_COLUMNS, stats,
                 "Step: pre = the measured trial, post = the design, change = post − pre")
                 + metric_table(results, FPA_COLUMNS, stats,
                 "Foot progression angle: pre = the measured trial, post = the design"), "steps" + anchor),
        _section("GRF lever arms about the knee" + suffix, metric_table(results, LEVER_COLUMNS, stats,
                 "Frontal: + = line of action medial of the knee; sagittal: + = posterior"), "lever" + anchor),
        _section("Critical coordinates" + suffix, critical_section(results, consistent), "critical" + anchor),
        _section("Figures" + suffix, figs, "figures" + anchor)]


def designs_table(designs: dict) -> str:
    """Designs of the same trials side by side: per run its design, scheme, KAM and KFM peaks pre → post."""
    rows = []
    for label, results in designs.items():
        for r in results:
            keys = [f"{m}_peaks_nm.{part}.{i}" for m in ("kam", "kfm") for i in range(2) for part in ("pre", "post")]
            cells = "".join(f"<td>{number(_get(r.summary, k), k, 'N·m', trial=r.name)}</td>" for k in keys)
            rows.append(f"<tr><th>{_e(r.name)}</th><td class='design'>{_e(label)}</td>{cells}</tr>")
    head = "".join(f"<th>{m.upper()} {k} {part} (N·m)</th>" for m in ("kam", "kfm") for k in ("first", "second")
                   for part in ("pre", "post"))
    return (f"<p>{len(designs)} designs (different problems, schemes or bounds) of the same participant; each is "
            f"summarised on its own below, never pooled with another.</p><table><thead><tr><th>run</th>"
            f"<th>design</th>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>")


def build_page(participant: str, results, renderer: str = "auto") -> str:
    """The HTML page (text) of one participant's results: one block of sections per design."""
    designs = group_by_design(results)
    sections = [_section("Designs", designs_table(designs), "designs")] if len(designs) > 1 else []
    for label, runs in designs.items():
        sections += _design_sections(runs, renderer, label if len(designs) > 1 else "")
    sections += [
        _section("Animation", "".join(animation_html(r, renderer) for r in results), "animation"),
        _section("Solver statistics", solver_section(results), "solver"),
        _section("Consistency check", consistency_section(results), "consistency"),
        _section("Problem", problem_section(results), "problem")]
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>collocate report: "
            f"{_e(participant)}</title><style>{STYLE}</style></head><body><h1>collocate report</h1>"
            f"<p>Participant: <strong class='participant'>{_e(participant)}</strong>; runs: "
            f"{_e(', '.join(r.name for r in results))}</p>{''.join(sections)}</body></html>\n")


def write_reports(folders, output, renderer: str = "auto") -> list:
    """Write one page per participant of the output ``folders``; ``output`` is the page (one participant) or the
    stem of ``<stem>-<k>.html`` pages (several). Returns the pages written."""
    groups = group_by_participant([load_result(f) for f in folders])
    output = Path(output)
    pages = []
    for k, (participant, results) in enumerate(groups.items(), start=1):
        page = output if len(groups) == 1 else output.with_name(f"{output.stem}-{k}{output.suffix or '.html'}")
        page.parent.mkdir(parents=True, exist_ok=True)
        page.write_text(build_page(participant, results, renderer), encoding="utf-8")
        pages.append(page)
    return pages
