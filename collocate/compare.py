"""``collocate compare``: one participant's trial solved by several formulations (one problem file each), reported
side by side over the affected stance, with an optional reference design and a check of whether the inverse
formulation's design can be walked (docs/formulations.md).

Each problem is built with :func:`collocate.formulations.build` and solved into ``DIR/<formulation>/`` (its native
window); :mod:`collocate.reports.compare_page` reads the folders back and writes ``DIR/compare.json`` and
``DIR/compare.html``. ``inverse_realized`` tracks the inverse design with the collocation formulation: the
collocation problem file with its trial replaced by the inverse solution (IK = its coordinates, GRF = its ground
reactions), tracking only (no knee penalties, no KFM bound), over an explicit window from the affected heel strike
to toe-off + ``window.after_s`` inside the cycle, on a mesh no finer than the inverse frames; its baseline is the
same collocation problem tracking the measured trial on the same window, mesh and model (the compare's collocation
model, contact calibrated on the measured trial, for both), so that the realized reduction compares like with like.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import formulations
from .reports import compare_page as cmp
from .gait import mechanics
from .reports.report import load_result
from .data import Table, read_storage, write_storage
from .errors import CollocateError, DataError, display_path
from .formulations.collocation import DEFAULT_THREADS
from .formulations.solution import analysis_or_error, check_output_folder
from .problem.description import Problem
from .problem.file import load_problem, problem_error, where

#: problem-file fields that must agree across the compared files (field → value of a Problem)
COMPARED_FIELDS = (
    ("model", lambda p: p.model),
    ("model.add_knee_dofs", lambda p: bool(p.import_options.get("add_knee_dofs"))),
    ("participant.mass_kg", lambda p: p.mass_kg),
    ("participant.height_m", lambda p: p.height_m),
    ("participant.affected_side", lambda p: p.affected_side),
    ("trial.ik", lambda p: p.ik),
    ("trial.grf", lambda p: p.grf),
    ("trial.mapping", lambda p: p.mapping),
    ("trial.event_threshold_n", lambda p: p.event_threshold_n),
    ("trial.filter", lambda p: (p.filter.cutoff_hz, p.filter.order)),
    ("trial.belt_velocity_m_s", lambda p: p.belt_velocity),
)
PATH_FIELDS = ("model", "trial.ik", "trial.grf")
REALIZED = "inverse_realized"
#: inverse_realized's two collocation runs: tracking the measured trial (its baseline) and the inverse design
REALIZED_RUNS = {"trial": "trial_tracking", "design": "design_tracking"}
REALIZED_IK = "design_ik.sto"  # the inverse design's coordinates as a plain IK file (no _speed columns)


def _show(field: str, value) -> str:
    return display_path(value) if field in PATH_FIELDS else repr(value)


def check_same_trial(problems) -> None:
    """Every problem points at the first one's participant, trial and model (:data:`COMPARED_FIELDS`); else a
    :class:`ProblemError` naming both files and the field."""
    first = problems[0]
    for other in problems[1:]:
        for name, value in COMPARED_FIELDS:
            a, b = value(first), value(other)
            if a != b:
                raise problem_error(other, name, f"{name} is {_show(name, b)} here but {_show(name, a)} in "
                                    f"{display_path(first.source)} ({where(first.locations, name)}): collocate "
                                    "compare solves one participant, trial and model with every formulation; point "
                                    "the problem files at the same ones (--set applies to all)")


def load_compared(files, overrides=()) -> dict[str, Problem]:
    """{formulation: Problem} of the problem files (``overrides``: ``--set`` strings applied to all), one file per
    formulation, all on one participant, trial and model (:func:`check_same_trial`)."""
    problems = [load_problem(f, overrides) for f in files]
    if not problems:
        raise CollocateError("no problem file given")
    out = {}
    for p in problems:
        if p.formulation in out:
            raise problem_error(p, "formulation", f"{p.formulation} is also the formulation of "
                                f"{display_path(out[p.formulation].source)}: give one problem file per formulation")
        out[p.formulation] = p
    check_same_trial(problems)
    return out


@dataclass
class Compared:
    """What :func:`compare` returns: compare.json's content, its text table and whether every solve succeeded."""

    compare: dict
    table: str
    success: bool
    folder: Path


def _shareable(overrides) -> list[str]:
    """``--set`` strings with machine-absolute path values shown relative to the working directory (or by name)."""
    out = []
    for text in overrides:
        key, sep, value = text.partition("=")
        out.append(f"{key}={display_path(value)}" if sep and os.path.isabs(value.strip()) else text)
    return out


def _solve(problem: Problem, out: Path, options: dict, overwrite: bool, verbose: bool, label: str,
           simulated_baseline: bool = True) -> str | None:
    """Build and solve ``problem`` into ``out``; None, or the error's message when the build or the solve refused."""
    if verbose:
        print(f"== {label}: {display_path(problem.source)} → {display_path(out)}")
    try:
        built = formulations.build(problem, verbose=verbose, **options)
        solution = built.solve(out, verbose=False, overwrite=overwrite, progress=False,
                               simulated_baseline=simulated_baseline)
    except CollocateError as exc:
        if verbose:
            print(f"{label}: error: {exc}")
        return str(exc)
    if verbose:
        print(solution.headline())
    return None


def _check_folders(out: Path, names, realized: bool, overwrite: bool) -> None:
    for name in names:
        check_output_folder(out / name, overwrite)
    if realized:
        for run in REALIZED_RUNS.values():
            check_output_folder(out / REALIZED / run, overwrite)
    if (out / "compare.json").is_file() and not overwrite:
        raise CollocateError("the output folder holds an earlier compare.json; choose another -o, or give "
                             "--overwrite to replace it", source=str(out))


def compare(files, output_dir, overrides=(), *, reference=None, reference_offset_s: float | None = None,
            compile_kernels: bool | str | None = None, overwrite: bool = False, threads: int | None = None,
            realized: bool = True, verbose: bool = True) -> Compared:
    """Solve each problem file into ``output_dir/<formulation>/``, then write compare.json and compare.html there
    (see the module docstring). ``reference``: an OpenSim solution folder (IKData/, IDData/, GRFData/) added as a
    column, its time shifted by ``reference_offset_s`` (default: the compared cycle's heel strike when its files
    start at 0); ``realized``: run ``inverse_realized`` when both formulations are compared."""
    out = Path(output_dir)
    problems = load_compared(files, overrides)
    realized = realized and {"collocation", "inverse"} <= set(problems)
    _check_folders(out, problems, realized, overwrite)
    if reference is not None:
        cmp.reference_files(reference)  # a bad folder fails before any solve
    threads = threads or DEFAULT_THREADS
    options = {"parallel": "thread" if threads > 1 else "serial", "threads": threads,
               "compile_kernels": compile_kernels}
    errors = {name: _solve(p, out / name, options, overwrite, verbose, name) for name, p in problems.items()}
    results, entries = {}, {}
    for name, error in errors.items():
        if error is None:
            results[name] = load_result(out / name)
            entries[name] = cmp.formulation_entry(results[name], name)
        else:
            entries[name] = {"status": "error", "error": error}
        entries[name]["problem"] = problems[name].name  # the problem file's name: what the page labels it by
    first = next(iter(problems.values()))
    data = {"problems": {name: os.path.basename(p.source) for name, p in problems.items()},
            "overrides": _shareable(overrides), "affected_side": first.affected_side,
            "stance_s": next((r.summary["stance_s"] for r in results.values()), None), "formulations": entries}
    ok = all(e["status"] == "success" for e in entries.values())
    trial = results.get("inverse") or next(iter(results.values()), None)  # the measured trial over a whole cycle
    series = {"measured": cmp.result_curves(trial, "pre")} if trial is not None else {}
    series.update({name: cmp.result_curves(r, "post") for name, r in results.items()})
    if reference is not None and trial is not None:
        data["reference"], series["reference"] = _reference(reference, reference_offset_s, trial, problems)
    if realized:
        data[REALIZED], curves = realize_inverse(problems["collocation"], overrides, out, options, overwrite,
                                                 verbose, ready=all(n in results for n in ("collocation", "inverse")))
        ok = ok and data[REALIZED]["status"] == "success"
        if curves is not None:
            series["realized"] = curves
    out.mkdir(parents=True, exist_ok=True)
    (out / "compare.json").write_text(json.dumps(data, indent=2, default=_json_number))
    images = cmp.figure_images(series, first.affected_side, {n: p.name for n, p in problems.items()})
    (out / "compare.html").write_text(cmp.html_page(data, images), encoding="utf-8")
    return Compared(data, cmp.text_table(data), ok, out)


def _json_number(value):
    return float(value) if isinstance(value, (np.floating, np.integer)) else str(value)


def _reference(folder, offset_s, trial, problems: dict) -> tuple[dict, dict]:
    """(compare.json's ``reference``, its curves over its stance) against ``trial`` (a solve output folder's
    Result: its measured trial, pre peaks and model)."""
    name = trial.summary.get("formulation", "collocation")
    problem = problems[name]
    default = (trial.summary["window_s"][0] if name == "inverse" else trial.summary["stance_s"][0])
    reference = cmp.read_reference(folder, trial.model, problem.affected_side, problem.mapping,
                                   problem.event_threshold_n, offset_s, default, trial.pre.belt_velocity)
    pre = {m: trial.summary[f"{m}_peaks_nm"]["pre"] for m in ("kam", "kfm")}
    analysis = analysis_or_error(trial.model, trial.pre, reference.motion, problem, pre)
    entry = cmp.reference_entry(reference, trial.model, trial.pre, trial.summary["stance_s"], pre, name, analysis,
                                problem.event_threshold_n)
    return entry, cmp.reference_curves(reference, trial.model)


# ---- inverse_realized -------------------------------------------------------------------------------------------
def _reduction_pct(before, after) -> list:
    return [100.0 * (a - b) / abs(a) if a else float("nan") for a, b in zip(before, after)]


def _stance_peaks(folder: Path, column: str, stance) -> list:
    """[first, second] peak (N·m) of knee_moments.sto's ``column`` over ``stance`` (s)."""
    table = read_storage(folder / "knee_moments.sto")
    return list(mechanics.peaks(table.time, table.column(column), *stance))


def _tracking(summary: dict) -> dict:
    quality = summary.get("tracking_quality") or {}
    return {"joint_angle_rms_deg": quality.get("joint_angle_rms_deg"),
            "vertical_grf_rms_pct_bw": quality.get("vertical_grf_rms_pct_bw_mean"),
            "vertical_grf_rms_pct_bw_by_foot": quality.get("vertical_grf_rms_pct_bw")}


def write_design_ik(states: Path, path: Path) -> float:
    """Write a solve's ``states.sto`` coordinates (no ``_speed`` columns; rad / m) as a plain IK file; return its
    median sample interval (s)."""
    table = read_storage(states)
    keep = [k for k, label in enumerate(table.labels) if not label.endswith("_speed")]
    write_storage(path, Table(table.time, [table.labels[k] for k in keep], table.data[:, keep], in_degrees=False),
                  name="design_ik")
    return float(np.median(np.diff(table.time)))


def realize_inverse(collocation: Problem, overrides, out: Path, options: dict, overwrite: bool = False,
                    verbose: bool = True, ready: bool = True) -> tuple[dict, dict | None]:
    """(compare.json's ``inverse_realized``, the design-tracking curves over the stance or None): see the module
    docstring. Needs ``out/inverse`` and ``out/collocation`` (``ready``: both solved)."""
    if not ready:
        return {"status": "skipped: needs both the collocation and the inverse solves"}, None
    inverse_dir, folder = out / "inverse", out / REALIZED
    inverse = json.loads((inverse_dir / "summary.json").read_text())
    hs, to = inverse["stance_s"]
    end = min(to + collocation.window.after_s, inverse["window_s"][1])
    folder.mkdir(parents=True, exist_ok=True)
    step = write_design_ik(inverse_dir / "states.sto", folder / REALIZED_IK)
    mesh = max(collocation.mesh_interval_s, step)
    # tracking only (the collocation problem's knee penalties, KFM ceiling and baseline start off): it starts from
    # the data, as a simulated baseline does
    common = [f"model={(out / 'collocation' / 'model.xml').resolve()}", "contact_calibration.enabled=false",
              "goals.effort.factors={}", "bounds.knee_flexion_moment_max_pct=null",
              "bounds.knee_flexion_moment_reference=trial", "initial_guess.states=data",
              f"window={{start_s: {hs!r}, end_s: {end!r}}}",
              f"mesh.interval_s={mesh!r}"]
    design = [f"trial.ik={(folder / REALIZED_IK).resolve()}", f"trial.grf={(inverse_dir / 'grf.mot').resolve()}",
              "trial.mapping=r=right,l=left", "trial.filter.cutoff_hz=null"]
    runs = {}
    for key, extra in (("trial", []), ("design", design)):
        run = folder / REALIZED_RUNS[key]
        try:
            problem = load_problem(collocation.source, list(overrides) + common + extra)
        except CollocateError as exc:
            return {"status": f"error: {exc}"}, None
        error = _solve(problem, run, options, overwrite, verbose, f"{REALIZED}/{REALIZED_RUNS[key]}",
                       simulated_baseline=False)
        if error is not None:
            return {"status": f"error ({REALIZED_RUNS[key]}): {error}"}, None
        runs[key] = run
    summaries = {k: json.loads((run / "summary.json").read_text()) for k, run in runs.items()}
    stance = (hs, to)
    peaks = {m: {"inverse_nominal": inverse["nominal"][f"{m}_peaks_nm"],
                 "inverse_design": inverse[f"{m}_peaks_nm"]["post"],
                 "tracking_trial": _stance_peaks(runs["trial"], f"{m}_post", stance),
                 "tracking_design": _stance_peaks(runs["design"], f"{m}_post", stance),
                 "design_inverse_dynamics": _stance_peaks(runs["design"], f"{m}_pre", stance)}
             for m in ("kam", "kfm")}
    predicted = _reduction_pct(peaks["kam"]["inverse_nominal"], peaks["kam"]["inverse_design"])
    realized = _reduction_pct(peaks["kam"]["tracking_trial"], peaks["kam"]["tracking_design"])
    status = [s["status"] for s in summaries.values()]
    entry = {
        "status": "success" if all(s == "success" for s in status) else "; ".join(
            f"{REALIZED_RUNS[k]}: {s['status']}" for k, s in summaries.items()),
        "folder": REALIZED, "runs": {k: REALIZED_RUNS[k] for k in runs},
        "window_s": [hs, end], "stance_s": [hs, to], "mesh_interval_s": mesh,
        "model": "collocation/model.xml (the compare's collocation model, contact calibrated on the measured trial "
                 "when its problem asks for it) for both runs, contact calibration off",
        "design_trial": {"ik": f"{REALIZED}/{REALIZED_IK}", "grf": "inverse/grf.mot",
                         "filter": "none (the inverse curves are smooth by construction)"},
        **{f"{m}_peaks_nm": peaks[m] for m in ("kam", "kfm")},
        "predicted_kam_reduction_pct": predicted,
        "realized_kam_reduction_pct": realized,
        "surviving_fraction": [r / p if p and math.isfinite(p) else float("nan") for r, p in zip(realized, predicted)],
        "predicted_kfm_change_pct": [-v for v in _reduction_pct(peaks["kfm"]["inverse_nominal"],
                                                                 peaks["kfm"]["inverse_design"])],
        "realized_kfm_change_pct": [-v for v in _reduction_pct(peaks["kfm"]["tracking_trial"],
                                                                peaks["kfm"]["tracking_design"])],
        "tracking": _tracking(summaries["design"]),
        "tracking_trial": _tracking(summaries["trial"]),
        "solve_seconds": {REALIZED_RUNS[k]: s.get("solve_seconds") for k, s in summaries.items()},
    }
    try:
        design = load_result(runs["design"])
        curves = cmp.motion_curves(design.model, design.post, stance,
                                   *(np.interp(design.post.time, design.moments.time,
                                               design.moments.column(f"{m}_post")) for m in ("kam", "kfm")),
                                   collocation.affected_side)
    except DataError:
        curves = None
    return entry, curves
