"""Formulations side by side on one trial (``collocate compare``, docs/formulations.md): the metrics of each solve
output folder over the trial's affected stance, a reference design read from OpenSim files, the text table and the
self-contained HTML page. Everything here reads output folders (:func:`collocate.reports.report.load_result`) and
files; the solves themselves are run by :mod:`collocate.compare`.

Each formulation keeps its native window (collocation: one stance with margins; inverse: one gait cycle); every
number and curve here is over the **affected stance of the measured trial** (summary.json ``stance_s``), curves
resampled to 0–100 % of it (:data:`~collocate.gait.summaries.STANCE_POINTS` samples). A reference keeps its own
stance (from its ground reactions), which a designed gait may have changed.
"""

from __future__ import annotations

import html
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..gait import mechanics, summaries
from . import figures
from .report import STYLE, Result, image
from ..conventions import DEFAULT_EVENT_THRESHOLD_N, SIDE_SUFFIX, SIDES
from ..data import FootReaction, load_trial, read_storage
from ..errors import DataError
from ..model.model import Model

DEG, MM = 180.0 / math.pi, 1000.0
#: coordinates drawn over the stance (``{s}``: the affected side's suffix)
KEY_COORDINATES = ("pelvis_list", "pelvis_rotation", "hip_adduction_{s}", "hip_rotation_{s}", "knee_angle_{s}",
                   "lumbar_bending")
#: per formulation: the key of its own baseline in summary.json and what it is
BASELINES = {"collocation": ("simulated_baseline", "the same collocation problem without the design's knee "
                             "penalties (same model, contact and mesh)"),
             "inverse": ("nominal", "the fit of the trial's curves: the inverse formulation without the design")}


# ---- curves over the stance ---------------------------------------------------------------------------------
def stance_times(stance, points: int = summaries.STANCE_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(% stance 0–100, times s) of ``points`` samples from heel strike to toe-off."""
    hs, to = stance
    percent = np.linspace(0.0, 100.0, points)
    return percent, hs + percent / 100.0 * (to - hs)


def resample(time, values, times) -> np.ndarray:
    """``values`` (N,) or (N, m) on ``time`` (s) linearly at ``times``; a nan sample stays nan around it (no gap is
    bridged) and times outside ``time`` are nan."""
    values = np.asarray(values, float)
    flat = values.reshape(len(time), -1)
    out = np.column_stack([np.interp(times, time, column, left=np.nan, right=np.nan) for column in flat.T])
    return out.reshape((len(times),) + values.shape[1:])


def _model_q(model: Model, motion: mechanics.Motion) -> np.ndarray:
    return np.asarray(motion.q, float)[:, motion.columns(model)]


def hinge_names(model: Model) -> list[str]:
    """The model's rotational coordinates (hinges)."""
    return [c.name for c in model.coordinates if c.kind == "hinge"]


def joint_angle_change(model: Model, pre: mechanics.Motion, pre_stance, post: mechanics.Motion,
                       post_stance) -> tuple[float, dict]:
    """(RMS deg over every rotational coordinate and stance sample, {coordinate: RMS deg}) of post − pre, each
    motion over its own stance (0–100 %)."""
    names = hinge_names(model)
    index = [model.coordinate_index(n) for n in names]
    a = resample(pre.time, _model_q(model, pre)[:, index], stance_times(pre_stance)[1])
    b = resample(post.time, _model_q(model, post)[:, index], stance_times(post_stance)[1])
    d = DEG * (b - a)
    return float(np.sqrt(np.nanmean(d ** 2))), {n: float(np.sqrt(np.nanmean(d[:, k] ** 2))) for k, n in
                                                  enumerate(names)}


def cop_in_foot(model: Model, motion: mechanics.Motion, side: str,
                threshold_n: float = DEFAULT_EVENT_THRESHOLD_N) -> np.ndarray:
    """(N, 2) m: the ``side`` foot's CoP in its calcaneus frame (x forward along the foot, z lateral for the right
    foot), nan where the foot carries ``threshold_n`` or less."""
    origins, rotations = mechanics.body_frames(model, _model_q(model, motion))
    b = model.body_id(f"calcn_{SIDE_SUFFIX[side]}")
    r = motion.foot(side)
    local = np.einsum("nji,nj->ni", rotations[:, b], r.cop - origins[:, b])
    local[r.force[:, 1] <= threshold_n] = np.nan
    return local[:, [0, 2]]


def cop_shift_mm(model: Model, pre: mechanics.Motion, pre_stance, post: mechanics.Motion, post_stance, side: str,
                 threshold_n: float = DEFAULT_EVENT_THRESHOLD_N) -> float:
    """RMS (mm) over the stance (0–100 %, samples where both feet are loaded) of the change of the affected foot's
    CoP relative to the foot (calcaneus frame, x and z): post vs pre, each over its own stance."""
    a = resample(pre.time, cop_in_foot(model, pre, side, threshold_n), stance_times(pre_stance)[1])
    b = resample(post.time, cop_in_foot(model, post, side, threshold_n), stance_times(post_stance)[1])
    d = np.sum((b - a) ** 2, axis=1)
    d = d[np.isfinite(d)]
    return float(MM * np.sqrt(np.mean(d))) if d.size else float("nan")


def motion_curves(model: Model, motion: mechanics.Motion, stance, kam, kfm, side: str) -> dict:
    """A series over the stance: ``kam``/``kfm`` (N·m, given on ``motion.time``), ``q_deg`` of
    :data:`KEY_COORDINATES` the model has, the affected foot's vertical and mediolateral (ground z, + right) force
    (N)."""
    times = stance_times(stance)[1]
    names = [c.format(s=SIDE_SUFFIX[side]) for c in KEY_COORDINATES]
    q = _model_q(model, motion)
    foot = motion.foot(side)
    return {"kam": resample(motion.time, kam, times), "kfm": resample(motion.time, kfm, times),
            "q_deg": {n: DEG * resample(motion.time, q[:, model.coordinate_index(n)], times)
                      for n in names if n in model.coordinate_names},
            "grf_vertical_n": resample(foot.time, foot.force[:, 1], times),
            "grf_mediolateral_n": resample(foot.time, foot.force[:, 2], times)}


def result_curves(result: Result, phase: str) -> dict:
    """:func:`motion_curves` of a solve output folder over its ``stance_s``: ``phase`` "pre" (the measured trial on
    the solve's times) or "post" (the design)."""
    moments = result.moments
    column = lambda key: moments.data[:, moments.labels.index(f"{key}_{phase}")]  # noqa: E731
    motion = result.pre if phase == "pre" else result.post
    kam, kfm = (np.interp(motion.time, moments.time, column(k)) for k in ("kam", "kfm"))
    return motion_curves(result.model, motion, result.summary["stance_s"], kam, kfm, result.problem["affected_side"])


# ---- one formulation ----------------------------------------------------------------------------------------
def _pre_post(analysis: dict, *keys):
    """``{"pre": analysis[pre][keys...], "post": ...}`` of a summaries.summarize block, None when it failed."""
    out = {}
    for phase in ("pre", "post"):
        value = analysis
        for key in keys[:1] + (phase,) + keys[1:]:
            value = value.get(key) if isinstance(value, dict) else None
        out[phase] = value
    return out if any(v is not None for v in out.values()) else None


def analysis_entries(analysis: dict) -> dict:
    """The compared entries of a :func:`summaries.summarize` block (summary.json ``analysis``)."""
    lever = analysis.get("lever_arm") or {}
    return {"critical_coordinates": (analysis.get("critical_coordinates") or {}).get("critical"),
            "step_width_m": _pre_post(analysis, "step", "step_width_m"),
            "foot_progression_angle_deg": ({k: analysis["foot_progression_angle_deg"][k] for k in ("pre", "post")}
                                           if "foot_progression_angle_deg" in analysis else None),
            "frontal_lever_arm": ({p: {k: lever[p][k] for k in ("frontal_m", "frontal_abs_m")} for p in ("pre", "post")}
                                  if lever else None),
            **({"analysis_error": analysis["error"]} if "error" in analysis else {}),
            **({"analysis_note": analysis["note"]} if "note" in analysis else {})}


def formulation_entry(result: Result, folder: str) -> dict:
    """compare.json's entry of one solve output folder (``folder``: its name relative to the compare's)."""
    s, model, side = result.summary, result.model, result.problem["affected_side"]
    formulation = s.get("formulation", "collocation")
    stance = s["stance_s"]
    rms, by_coordinate = joint_angle_change(model, result.pre, stance, result.post, stance)
    key, what = BASELINES.get(formulation, (None, None))
    base = s.get(key) or {}
    entry = {
        "status": s["status"], "folder": folder, "solve_seconds": s.get("solve_seconds"),
        "window_s": s.get("window_s"), "stance_s": stance,
        **{f"{m}_peaks_nm": {"pre": s[f"{m}_peaks_nm"]["pre"], "post": s[f"{m}_peaks_nm"]["post"]}
           for m in ("kam", "kfm")},
        "baseline": ({"what": key, "description": what, "kam_peaks_nm": base["kam_peaks_nm"],
                      "kfm_peaks_nm": base["kfm_peaks_nm"]} if base.get("kam_peaks_nm") else None),
        "joint_angle_change_rms_deg": rms,
        "joint_angle_change_rms_deg_by_coordinate": by_coordinate,
        **analysis_entries(result.analysis),
        "cop_shift_mm": cop_shift_mm(model, result.pre, stance, result.post, stance, side,
                                     float(result.problem.get("event_threshold_n", DEFAULT_EVENT_THRESHOLD_N))),
        "warnings": s.get("warnings", []),
    }
    if formulation == "inverse":
        entry["residual_loads"] = s.get("residual_loads")
    else:
        entry["consistency"] = s.get("consistency")
    return entry


# ---- a reference design from OpenSim files ------------------------------------------------------------------
REFERENCE_FOLDERS = {"ik": "IKData", "id": "IDData", "grf": "GRFData"}
#: in a GRFData folder holding several files, the one in CoP form (force, centre of pressure, free moment) wins:
#: the RCNL lab's Trial12_Gait.sto there gives the moment about another moving point
COP_FILE = "CoP.sto"


def reference_files(folder) -> dict:
    """The IK, ID and GRF files (role → Path) of an OpenSim solution folder: one ``.sto``/``.mot`` in each of
    IKData, IDData and GRFData (in GRFData, :data:`COP_FILE` when there are several)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise DataError("not a folder (expected IKData/, IDData/ and GRFData/ with OpenSim .sto files)",
                        source=str(folder))
    out = {}
    for role, name in REFERENCE_FOLDERS.items():
        files = sorted(p for p in (folder / name).glob("*") if p.suffix.lower() in (".sto", ".mot"))
        if role == "grf" and len(files) > 1 and (folder / name / COP_FILE).is_file():
            files = [folder / name / COP_FILE]
        if len(files) != 1:
            found = ", ".join(p.name for p in files) or "none"
            raise DataError(f"expected one .sto/.mot file in {name}/ (found: {found})", source=str(folder))
        out[role] = files[0]
    return out


def reference_stance(time, vertical_n, threshold_n: float) -> tuple[tuple[float, float], bool]:
    """((heel strike, toe-off) s, complete) of one foot's vertical force (N): its longest loaded run (above
    ``threshold_n``), from its first loaded sample to the first unloaded one after it (as
    :func:`collocate.data.detect_events`), or to the last sample when it is still loaded there. ``complete``: the
    run ends inside the file and starts either inside it or at its first sample (a gait cycle from its heel
    strike, as the lab's one-cycle files)."""
    time, vertical_n = np.asarray(time, float), np.asarray(vertical_n, float)
    loaded = vertical_n > threshold_n
    if not loaded.any():
        raise DataError(f"the foot never carries more than {threshold_n:g} N")
    edges = np.flatnonzero(np.diff(np.concatenate([[0], loaded.astype(int), [0]])))
    runs = [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2])]  # [first loaded, first unloaded) samples
    span = lambda run: time[min(run[1], time.size - 1)] - time[run[0]]  # noqa: E731
    a, b = max(runs, key=span)
    return (float(time[a]), float(time[min(b, time.size - 1)])), bool(b < time.size)


@dataclass
class Reference:
    """A solution given as OpenSim files, on the trial's time base (its own + ``offset_s``): the motion in the
    model's coordinates (those its IK lacks at 0: ``missing``) with its ground reactions, the external KAM and
    KFM (N·m) of its inverse-dynamics file and the affected stance from its ground reactions."""

    name: str
    files: dict  # role -> file name relative to the folder
    offset_s: float
    motion: mechanics.Motion
    kam: np.ndarray  # N·m on motion.time
    kfm: np.ndarray
    stance: tuple[float, float]  # s, trial time base
    complete_stance: bool
    missing: list = field(default_factory=list)

    def peaks(self) -> dict:
        """{"kam"|"kfm": [first, second]} N·m over the reference's stance."""
        return {m: list(mechanics.peaks(self.motion.time, getattr(self, m), *self.stance)) for m in ("kam", "kfm")}


def read_reference(folder, model: Model, side: str, mapping=None, threshold_n: float = DEFAULT_EVENT_THRESHOLD_N,
                   offset_s: float | None = None, default_offset_s: float = 0.0,
                   belt_velocity=None) -> Reference:
    """Read an OpenSim solution folder (:func:`reference_files`): IK (degrees or radians per its header), ground
    reactions (channels → feet by ``mapping``, as the problem's ``trial.mapping``) and inverse dynamics, whose
    ``knee_adduction_<s>_moment`` / ``knee_angle_<s>_moment`` give the external KAM = −a·τ and KFM = −f·τ (a, f: the
    model's :func:`mechanics.coordinate_sign`, +1 where the coordinate is absent). Time: + ``offset_s`` when given;
    else + ``default_offset_s`` when the files start at 0 (re-zeroed), else as stored. ``belt_velocity`` (3,) m/s:
    the walking surface's, as the trial's (None: detected from the motion)."""
    files = reference_files(folder)
    trial = load_trial(files["ik"], files["grf"], mapping or None, threshold_n=threshold_n)
    ik = trial.coordinates
    own = np.asarray(ik.time, float)
    offset = float(offset_s) if offset_s is not None else (default_offset_s if abs(own[0]) < 1e-6 else 0.0)
    time = own + offset
    q = np.zeros((own.size, model.n))
    missing = []
    for k, name in enumerate(model.coordinate_names):
        if name in ik.labels:
            q[:, k] = ik.column(name)
        else:
            missing.append(name)
    feet = {}
    for foot in SIDES:
        if foot in trial.feet:
            r = trial.ground_reaction(foot, own)
            feet[foot] = FootReaction(foot, time, r.force, r.cop, r.free_moment, r.channels)
    if side not in feet:
        raise DataError(f"no ground reaction of the {side} foot (mapping {mapping or 'inferred'})",
                        source=str(files["grf"]))
    table = read_storage(files["id"])
    s = SIDE_SUFFIX[side]
    moments = {}
    for key, coordinate, kind in (("kam", f"knee_adduction_{s}", "adduction"), ("kfm", f"knee_angle_{s}", "flexion")):
        sign = (mechanics.coordinate_sign(model, coordinate, side, kind) if coordinate in model.coordinate_names
                else 1.0)
        moments[key] = -sign * np.interp(own, table.time, table.column(f"{coordinate}_moment"))
    (hs, to), complete = reference_stance(own, feet[side].force[:, 1], threshold_n)
    motion = mechanics.Motion(time, model.coordinate_names, q, feet, side,
                              belt_velocity=None if belt_velocity is None else np.asarray(belt_velocity, float))
    base = Path(folder)
    return Reference(base.resolve().name, {k: p.relative_to(base).as_posix() for k, p in files.items()}, offset,
                     motion, moments["kam"], moments["kfm"], (hs + offset, to + offset), complete, missing)


def reference_entry(reference: Reference, model: Model, trial: mechanics.Motion, trial_stance, pre_peaks: dict,
                    pre_from: str, analysis: dict, threshold_n: float = DEFAULT_EVENT_THRESHOLD_N) -> dict:
    """compare.json's ``reference``: its KAM/KFM peaks (N·m, its own ID over its stance) with the measured trial's
    as ``pre`` (``pre_peaks``: {"kam"|"kfm": [first, second]}, taken from ``pre_from``'s summary), and its changes
    from the measured ``trial`` motion (over the trial's stance; the reference over its own); ``analysis``: a
    :func:`summaries.summarize` block of the trial (pre) vs the reference (post)."""
    side = reference.motion.side
    peaks = reference.peaks()
    rms, by_coordinate = joint_angle_change(model, trial, trial_stance, reference.motion, reference.stance)
    return {
        "status": "reference", "folder": reference.name, "files": reference.files, "offset_s": reference.offset_s,
        "stance_s": list(reference.stance), "complete_stance": reference.complete_stance,
        **{f"{m}_peaks_nm": {"pre": pre_peaks[m], "post": peaks[m]} for m in ("kam", "kfm")},
        "pre_from": pre_from,
        "peak_kam_nm": max(peaks["kam"]),
        "joint_angle_change_rms_deg": rms, "joint_angle_change_rms_deg_by_coordinate": by_coordinate,
        **analysis_entries(analysis),
        "cop_shift_mm": cop_shift_mm(model, trial, trial_stance, reference.motion, reference.stance, side,
                                     threshold_n),
        "missing_coordinates": reference.missing,
    }


def reference_curves(reference: Reference, model: Model) -> dict:
    return motion_curves(model, reference.motion, reference.stance, reference.kam, reference.kfm,
                         reference.motion.side)


# ---- the table -----------------------------------------------------------------------------------------------
def _pair(values, scale: float = 1.0, digits: int = 1) -> str:
    if not values or any(v is None for v in values):
        return "–"
    return "/".join(f"{scale * v:.{digits}f}" for v in values)


def _arrow(entry: dict, key: str, scale: float = 1.0, digits: int = 1) -> str:
    """``pre → post`` of an entry's ``{"pre": x, "post": y}`` (scalars or [first, second])."""
    pair = entry.get(key)
    if not pair:
        return "–"
    show = lambda v: _pair(v, scale, digits) if isinstance(v, list) else _pair([v], scale, digits)  # noqa: E731
    return f"{show(pair['pre'])} → {show(pair['post'])}"


def _num(value, digits: int = 1) -> str:
    return "–" if value is None or (isinstance(value, float) and not math.isfinite(value)) else f"{value:.{digits}f}"


def _change_pct(entry: dict, key: str) -> str:
    pair = entry.get(key)
    if not pair:
        return "–"
    return "/".join(f"{100.0 * (b - a) / abs(a):+.0f}" if a else "–" for a, b in zip(pair["pre"], pair["post"]))


def _residuals(entry: dict) -> str:
    if entry.get("residual_loads"):
        r = entry["residual_loads"]
        return f"{r['pelvis_force_rms_n']:.1f} N / {r['pelvis_moment_rms_nm']:.1f} N·m (ID of the design)"
    if entry.get("consistency"):
        r = entry["consistency"].get("mesh", {})
        force, moment = (r.get(k, float("nan")) for k in ("pelvis_force_rms_n", "pelvis_moment_rms_nm"))
        return f"{force:.1e} N / {moment:.1e} N·m (mj_inverse)"
    return "–"


def _lever(entry: dict) -> str:
    lever = entry.get("frontal_lever_arm")
    if not lever:
        return "–"
    return _arrow({"abs": {p: lever[p]["frontal_abs_m"] for p in ("pre", "post")}}, "abs", 100.0, 2)


ROWS = (
    ("status", lambda e: str(e.get("status"))),
    ("solve (s)", lambda e: _num(e.get("solve_seconds"))),
    ("KAM peaks pre → post (N·m)", lambda e: _arrow(e, "kam_peaks_nm")),
    ("KAM change vs measured (%)", lambda e: _change_pct(e, "kam_peaks_nm")),
    ("KAM own baseline (N·m)", lambda e: _pair((e.get("baseline") or {}).get("kam_peaks_nm"))),
    ("KFM peaks pre → post (N·m)", lambda e: _arrow(e, "kfm_peaks_nm")),
    ("KFM change vs measured (%)", lambda e: _change_pct(e, "kfm_peaks_nm")),
    ("KFM own baseline (N·m)", lambda e: _pair((e.get("baseline") or {}).get("kfm_peaks_nm"))),
    ("joint-angle change RMS (deg)", lambda e: _num(e.get("joint_angle_change_rms_deg"), 2)),
    ("critical coordinates", lambda e: ", ".join(e.get("critical_coordinates") or []) or "–"),
    ("step width pre → post (cm)", lambda e: _arrow(e, "step_width_m", 100.0)),
    ("foot progression pre → post (deg)", lambda e: _arrow(e, "foot_progression_angle_deg")),
    ("frontal lever arm |·| pre → post (cm)", _lever),
    ("CoP shift in the foot RMS (mm)", lambda e: _num(e.get("cop_shift_mm"))),
    ("pelvis residual RMS", _residuals),
)


def table_rows(compare: dict) -> tuple[list[str], list[list[str]]]:
    """(column names, rows of cells) of compare.json: one column per formulation, then the reference."""
    columns = {(f"{name}: {e['problem']}" if e.get("problem") else name): e
               for name, e in compare.get("formulations", {}).items()}
    if compare.get("reference"):
        columns["reference"] = compare["reference"]
    rows = []
    for label, cell in ROWS:
        rows.append([label] + [cell(e) if "error" not in e else ("error" if label == "status" else "")
                               for e in columns.values()])
    return list(columns), rows


def realized_lines(realized: dict | None) -> list[str]:
    """Text lines of compare.json's ``inverse_realized``."""
    if not realized:
        return []
    if realized.get("status") != "success" and "realized_kam_reduction_pct" not in realized:
        return [f"inverse realized: {realized.get('status')}"]
    pct = lambda v: "/".join(_num(x, 0) for x in v)  # noqa: E731
    frac = lambda v: "/".join(_num(x, 2) for x in v)  # noqa: E731
    t = realized.get("tracking") or {}
    return [f"inverse realized ({realized['status']}): KAM reduction predicted "
            f"{pct(realized['predicted_kam_reduction_pct'])} % (inverse nominal → design), realized "
            f"{pct(realized['realized_kam_reduction_pct'])} % (collocation tracking the trial → tracking the inverse "
            f"design), surviving fraction {frac(realized['surviving_fraction'])}; tracking the design: joint angles "
            f"{_num(t.get('joint_angle_rms_deg'), 2)}° RMS, vertical GRF {_num(t.get('vertical_grf_rms_pct_bw'))} "
            "% BW RMS"]


def text_table(compare: dict) -> str:
    """compare.json as a text table (one column per formulation and the reference) and the realized line."""
    names, rows = table_rows(compare)
    head = [""] + names
    widths = [max(len(r[k]) for r in rows + [head]) for k in range(len(head))]
    line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()  # noqa: E731
    out = [line(head), line(["-" * w for w in widths])] + [line(r) for r in rows]
    for name, entry in compare.get("formulations", {}).items():
        if "error" in entry:
            out.append(f"{name}: error: {entry['error']}")
    return "\n".join(out + realized_lines(compare.get("inverse_realized")))


# ---- the page ------------------------------------------------------------------------------------------------
def figure_images(series: dict, side: str, problems: dict | None = None) -> list:
    """[(title, PNG)] of the series' curves over the stance (``series``: name → :func:`motion_curves` dict;
    "measured" first): knee moments, key coordinates, the affected foot's ground reaction. ``problems``:
    formulation → its problem's name, which labels its curves."""
    if not series:
        return []
    styles = {name: (*figures.COMPARE_SERIES.get(name, (None, "-"))[:2], f"{name}: {problem}")
              for name, problem in (problems or {}).items()}
    percent = stance_times((0.0, 1.0))[0]
    pick = lambda key: {n: c[key] for n, c in series.items()}  # noqa: E731
    names = [n for n in next(iter(series.values()))["q_deg"]]
    coordinate = lambda n: {k: c["q_deg"][n] for k, c in series.items() if n in c["q_deg"]}  # noqa: E731
    return [("External knee moments over the affected stance (N·m)", figures.to_png(figures.overlay_figure(
                percent, [("Knee adduction moment (KAM)", "external KAM (N·m)", pick("kam")),
                          ("Knee flexion moment (KFM)", "external KFM (N·m)", pick("kfm"))], series=styles))),
            ("Key coordinates over the affected stance (deg)", figures.to_png(figures.overlay_figure(
                percent, [(n, f"{n} (deg)", coordinate(n)) for n in names], ncols=3, series=styles))),
            (f"Ground reaction of the {side} foot (N, ground frame)", figures.to_png(figures.overlay_figure(
                percent, [("Vertical", "vertical GRF (N)", pick("grf_vertical_n")),
                          ("Mediolateral", "mediolateral GRF (N, + right)", pick("grf_mediolateral_n"))],
                series=styles)))]


def html_page(compare: dict, images: list) -> str:
    """compare.html (text): the table, the realized-design check, the figures (PNG as data: URIs) and compare.json;
    folders are named relative to the compare's output folder, never by machine paths."""
    e = lambda text: html.escape(str(text), quote=True)  # noqa: E731
    names, rows = table_rows(compare)
    head = "".join(f"<th>{e(n)}</th>" for n in names)
    body = "".join("<tr><th>" + e(r[0]) + "</th>" + "".join(f"<td>{e(c)}</td>" for c in r[1:]) + "</tr>"
                   for r in rows)
    realized = "".join(f"<p class='realized'>{e(line)}</p>" for line in realized_lines(compare.get("inverse_realized")))
    errors = "".join(f"<p class='note'>{e(n)}: error: {e(x['error'])}</p>"
                     for n, x in compare.get("formulations", {}).items() if "error" in x)
    figs = "".join(f"<figure>{image(png, 'image/png', title, 'figure')}<figcaption>{e(title)}</figcaption></figure>"
                   for title, png in images)
    problems = ", ".join(f"{k}: {v}" for k, v in compare.get("problems", {}).items())
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>collocate compare</title>"
            f"<style>{STYLE}</style></head><body><h1>collocate compare</h1><p>Problems: {e(problems)}; "
            f"affected side {e(compare.get('affected_side'))}; measured stance "
            f"{e(_pair(compare.get('stance_s'), 1.0, 3))} s. Every number is over the affected stance (pre = the "
            f"measured trial's inverse dynamics on each formulation's own times; own baseline: the collocation's "
            f"simulated baseline, the inverse's nominal fit).</p>{errors}"
            f"<table><thead><tr><th></th>{head}</tr></thead><tbody>{body}</tbody></table>{realized}"
            f"<h2>Figures</h2>{figs}<h2>compare.json</h2><details><summary>compare.json</summary><pre>"
            f"{e(json.dumps(compare, indent=2, default=float))}</pre></details></body></html>\n")
