"""A new user's first hour, second round (issue 43): one test per stumble, each failing on the behaviour that was
reported and passing now. The numbers in the test names are the issue's items."""

from __future__ import annotations

import html
import json
import re
import types
from pathlib import Path

import numpy as np
import pytest
import yaml

from collocate import load_model
from collocate.cli import main
from collocate.data import load_trial, model_mass_kg
from collocate.errors import ProblemError
from collocate.formulations.inverse import InverseSolution
from collocate.formulations.solution import Solution
from collocate.gait.mass import mass_mismatch, plate_mass_kg
from collocate.problem import load_problem
from collocate.problem.file import load_problem_model, load_problem_trial
from collocate.study import load_study, run_study

from .conftest import MODELS, ROOT

GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
TWELVE = ROOT / "studies" / "twelve_trials.yaml"
OPENCAP = "opencap_subject4/"
OPENCAP_WALKING1 = [f"model.path=../shared/data/{OPENCAP}Models/optimized_scale_and_markers.osim",
                    f"trial.ik=../shared/data/{OPENCAP}IK/walking1_ik.mot",
                    f"trial.grf=../shared/data/{OPENCAP}ID/walking1_grf.mot", "trial.mapping=1=right,2=left",
                    "trial.belt_velocity_m_s=null", "participant.height_m=1.68", "participant.affected_side=left"]


# ---- 1. a participant mass that fits neither the plates nor the model -----------------------------------------
@pytest.mark.parametrize("mass_kg", [62600, 31.3])
def test_1_a_mass_in_grams_or_halved_is_an_error_naming_the_field_and_both_masses(shared_data, mass_kg,
                                                                                  monkeypatch):
    """OpenCap subject 4 weighs 62.6 kg (its model's body masses sum to that, ../shared/data/README.md): 62600 (grams)
    and 31.3 kg are errors at participant.mass_kg that give both masses; 62.6 kg loads."""
    monkeypatch.chdir(ROOT)
    problem = load_problem(GUPTA, OPENCAP_WALKING1 + [f"participant.mass_kg={mass_kg}"])
    model = load_problem_model(problem)
    with pytest.raises(ProblemError) as caught:
        load_problem_trial(problem, model)
    message = str(caught.value)
    assert "--set, field 'participant.mass_kg'" in message
    assert f"{mass_kg:g} kg" in message and "62.6 kg" in message, message
    fits = load_problem(GUPTA, OPENCAP_WALKING1 + ["participant.mass_kg=62.6"])
    assert load_problem_trial(fits, model).mass_kg == 62.6


def test_1_the_plates_give_the_body_mass_over_whole_cycles(shared_data, tmp_path, capsys):
    """RCNL's treadmill trial (72.8 kg, 4 gait cycles on the belts): a mass in grams is an error naming the plates'
    implied mass, within 2 % of 72.8 kg, for a problem file without the model's mass to compare and for
    ``collocate baseline --mass-kg``."""
    data = shared_data / "rcnl_knee_oa"
    ik = data / "experimental/Trial12_Gait_IK_results_filtered.mot"
    grf = data / "experimental/Trial12_Gait_forces_filtered.mot"
    trial = load_trial(ik, grf, "2=right,1=left", mass_kg=72800)
    message = mass_mismatch(72800, trial)
    implied = float(re.search(r"implies ([\d.]+) kg", message).group(1))
    assert implied == pytest.approx(72.8, rel=0.02), message
    problem = load_problem(GUPTA, ["participant.mass_kg=72800"])
    with pytest.raises(ProblemError, match=r"field 'participant\.mass_kg'.*72800 kg.*implies 7\d\.\d+ kg"):
        load_problem_trial(problem)
    code = main(["baseline", "--model", str(data / "models/Full_Body_Walking_Model-Post_JMP.osim"), "--ik", str(ik),
                 "--grf", str(grf), "--mapping", "2=right,1=left", "-o", str(tmp_path / "id"), "--mass-kg", "72800"])
    err = capsys.readouterr().err
    assert code == 2 and "--mass-kg" in err and "72800 kg" in err and "72.8 kg" in err, err
    assert not (tmp_path / "id").exists()


def _twelve_trials():
    """(participant, trial, mass kg, model .osim, IK, GRF, mapping) of studies/twelve_trials.yaml."""
    study = yaml.safe_load(TWELVE.read_text())
    base = TWELVE.parent
    return [(p["name"], t["name"], p["mass_kg"], (base / p["model"]).resolve(), (base / t["ik"]).resolve(),
             (base / t["grf"]).resolve(), t["mapping"]) for p in study["participants"] for t in p["trials"]]


@pytest.mark.filterwarnings("ignore::collocate.data.DataWarning")  # Rajagopal's header, not the masses
def test_1_the_twelve_shared_trials_fit_their_documented_masses(shared_data):
    """The documented masses of the twelve trials fit their plates and their models: the check never fires; RCNL's
    and gait2392's plates (whole cycles on the plates) imply their documented masses within 2 %."""
    rows = _twelve_trials()
    assert len(rows) == 12
    implied = {}
    for participant, name, mass, model, ik, grf, mapping in rows:
        trial = load_trial(ik, grf, mapping, mass_kg=mass)
        assert mass_mismatch(mass, trial, model_mass_kg(model)) is None, (participant, name)
        implied[participant, name] = plate_mass_kg(trial)[0]
    assert implied["rcnl_knee_oa", "stance0"] == pytest.approx(72.8, rel=0.02)
    assert implied["gait2392_subject01", "walk1"] == pytest.approx(72.6, rel=0.02)


# ---- 3. (issue item 3) model-info on an .osim ----------------------------------------------------------------
def test_3_model_info_on_an_osim_says_how_to_import_it(tmp_path, capsys):
    osim = tmp_path / "walker.osim"
    osim.write_text("<?xml version='1.0'?><OpenSimDocument Version='40000'><Model name='walker'/></OpenSimDocument>")
    assert main(["model-info", str(osim)]) == 2
    err = capsys.readouterr().err
    assert "collocate import-osim walker.osim -o walker.xml [--add-knee-dofs]" in err, err
    assert "solve" in err and "baseline" in err and "XML Error" not in err
    renamed = tmp_path / "walker_opensim.xml"  # an OpenSim file named .xml: MuJoCo's own error is replaced too
    renamed.write_text(osim.read_text())
    assert main(["model-info", str(renamed)]) == 2
    err = capsys.readouterr().err
    assert "collocate import-osim walker_opensim.xml" in err and "Unrecognized XML model type" not in err, err


# ---- 7. the result line names the reference of every change -----------------------------------------------------
def _peaks(pre, post):
    return {"pre": list(pre), "post": list(post)}


def _collocation_solution(baseline: bool, met: bool):
    """A stand-in with what :meth:`Solution.headline` reads: KAM 40/30 → 30/25 N·m, KFM 50/40 → 51/41 N·m (within
    +5 %) or → 60/41 N·m (+20 %), against the simulated baseline when ``baseline``."""
    kfm_post = (51.0, 41.0) if met else (60.0, 41.0)
    peaks = {"kam_peaks_nm": _peaks((45, 35), (30, 25)), "kfm_peaks_nm": _peaks((52, 42), kfm_post)}
    versus = {"kam_peaks_nm": _peaks((40, 30), (30, 25)), "kfm_peaks_nm": _peaks((50, 40), kfm_post)}
    sources = [{"source": "foot_progression_angle", "kam_change_nm": [-6.0, -3.0]},
               {"source": "trunk_pelvis", "kam_change_nm": [-3.0, -2.0]}]
    return types.SimpleNamespace(
        peak_summary=lambda: peaks, versus_simulated=lambda: versus if baseline else None,
        attribution=lambda: sources if baseline else None, status="Solve_Succeeded", success=True, iterations=20,
        solve_seconds=3.0, build_seconds=2.0, solver_message="",
        setup=types.SimpleNamespace(problem=types.SimpleNamespace(kfm_max_pct=5.0)))


def test_7_the_result_line_names_the_reference_of_every_change():
    line = Solution.headline(_collocation_solution(baseline=True, met=True))
    assert ("both KAM peaks below the simulated baseline's, KFM peaks within +5 % of the simulated baseline's"
            in line), line
    assert "the KAM change from the simulated baseline's comes mostly from foot progression angle" in line
    line = Solution.headline(_collocation_solution(baseline=True, met=False))
    assert "not paper 004's outcome against the simulated baseline" in line, line
    line = Solution.headline(_collocation_solution(baseline=False, met=True))
    assert "both KAM peaks below the trial's, KFM peaks within +5 % of the trial's" in line, line
    assert "simulated baseline" not in line
    for line in [Solution.headline(_collocation_solution(b, m)) for b in (True, False) for m in (True, False)]:
        for verdict in re.findall(r"(?:lower|below|within \+5 %)[^;,]*", line):
            assert "'s" in verdict, (verdict, line)
    inverse = types.SimpleNamespace(
        peaks=lambda: {"kam": {"pre": [45, 35], "nominal": [40, 30], "post": [30, 25]},
                       "kfm": {"pre": [52, 42], "nominal": [50, 40], "post": [51, 41]}},
        status="success", success=True, iterations=12, solve_seconds=1.0, solver="ipopt",
        setup=types.SimpleNamespace(build_seconds=2.0))
    line = InverseSolution.headline(inverse)
    assert "both KAM peaks below the nominal fit's, KFM peaks within +5 % of the nominal fit's" in line, line


# ---- 12. repr of an imported model ----------------------------------------------------------------------------
def test_12_repr_of_an_imported_model_names_its_osim(shared_data, monkeypatch):
    monkeypatch.chdir(ROOT)
    problem = load_problem(GUPTA)  # RCNL's Full_Body_Walking_Model-Post_JMP.osim, imported on the fly
    text = repr(load_problem_model(problem))
    assert text.startswith("Model(Full_Body_Walking_Model-Post_JMP.osim, imported: ") and "<string>" not in text
    assert repr(load_model(MODELS / "gait3d.xml")).startswith("Model(models/gait3d.xml: ")
    assert repr(load_model((MODELS / "gait3d.xml").read_text())).startswith("Model(<string>: ")


# ---- 9. the study keeps every job's warnings --------------------------------------------------------------------
def _study(folder: Path, data: Path) -> Path:
    rcnl = "rcnl_knee_oa/experimental/Trial12_Gait_"
    trial = {"name": "s0", "ik": str(data / f"{rcnl}IK_results_filtered.mot"),
             "grf": str(data / f"{rcnl}forces_filtered.mot"), "mapping": "2=right,1=left",
             "belt_velocity_m_s": [-1.2, 0, 0], "window": {"stance": 0}}
    study = {"name": "warned", "problems": [str(GUPTA)], "simulated_baseline": False,
             "set": ["mesh.interval_s=0.03", "contact_calibration.enabled=false"],
             "participants": [{"name": "rcnl", "model": str(data / "rcnl_knee_oa/models/"
                                                                  "Full_Body_Walking_Model-Post_JMP.osim"),
                               "mass_kg": 72.8, "height_m": 1.70, "affected_side": "right", "trials": [trial]}]}
    path = folder / "warned.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


def test_9_study_json_and_report_carry_each_jobs_warnings(shared_data, tmp_path):
    """A finished job of an earlier run (its job.json without warnings) is reused: study.json and report.html show
    the warnings of its summary.json."""
    study = load_study(_study(tmp_path, shared_data))
    (job,) = study.jobs
    folder = tmp_path / "out" / job.result_dir()
    folder.mkdir(parents=True)
    warned = ["the left heel strike at 0.030 s is inside the filter's transient", "contact calibration <limits>"]
    (folder / "summary.json").write_text(json.dumps({"status": "success", "warnings": warned}))
    (folder / "job.json").write_text(json.dumps({"participant": "rcnl", "trial": "s0", "problem": job.problem,
                                                 "variant": {}, "key": job.key, "status": "success",
                                                 "seconds": 1.0}))
    run = run_study(study, tmp_path / "out", workers=1, progress=False)
    (record,) = json.loads(run.study_json.read_text())["jobs"]
    assert record["cached"] and record["warnings"] == warned
    page = run.report.read_text()
    assert "1 with warnings" in page
    assert all(html.escape(w) in page for w in warned)


@pytest.mark.slow
@pytest.mark.solve
def test_9_a_solved_jobs_warnings_reach_study_json(shared_data, tmp_path):
    """The same job solved (30 ms mesh, no simulated baseline): its record's warnings are its summary.json's."""
    run = run_study(load_study(_study(tmp_path, shared_data)), tmp_path / "out", workers=1, progress=False)
    (record,) = json.loads(run.study_json.read_text())["jobs"]
    summary = json.loads((tmp_path / "out" / record["result_dir"] / "summary.json").read_text())
    assert record["status"] == "success" and not record["cached"]
    assert record["warnings"] == summary["warnings"] and np.size(summary["warnings"]) > 0


# ---- item 2: a swapped channel mapping ----------------------------------------------------------------------------

def test_a_swapped_mapping_is_an_error_naming_the_mapping_the_cop_implies(shared_data):
    """Issue 43 item 2: RCNL with its plates swapped (2=left,1=right) was stopped by the belt check, which said
    nothing of the mapping; the window error offered settings that solved the swapped trial."""
    problem = load_problem(ROOT / "problems" / "kam_reduction.yaml", ["trial.mapping=2=left,1=right"])
    with pytest.raises(ProblemError, match=r"field 'trial\.mapping'.*looks swapped.*"
                                           r"--set trial\.mapping=2=right,1=left"):
        load_problem_trial(problem)


def test_the_shared_trials_mappings_agree_with_the_cop(shared_data):
    """The documented mapping of each of the twelve shared trials: every channel's loaded CoP on its own foot's
    side of the pelvis (medians 4.5–9.6 cm), so no error."""
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from solve import DATA, TRIALS

    for name, (_, ik, grf, mapping, mass, _, _) in TRIALS.items():
        trial = load_trial(DATA / ik, DATA / grf, mapping, mass_kg=mass)
        assert trial.mapping_mismatch() is None, name
        assert set(trial.cop_sides) == set(trial.mapping), name  # every channel gave clear evidence


# ---- item 8: gait changes against the simulated baseline, the measured trial beside them --------------------------

def _cued_summary(design_fpa: float) -> dict:
    """A summary.json with the trunk-sway trial's case: the simulated baseline already toes out +6.6° and widens the
    step 2.2 cm against the measured trial; the design's own change is small."""
    cue = lambda measured, base, design, unit: {"measured": measured, "simulated_baseline": base,  # noqa: E731
                                                "design": design, "change_vs_baseline": design - base, "unit": unit}
    return {"cues": {"foot_progression_angle": cue(2.0, 8.6, design_fpa, "deg"),
                     "step_width": cue(0.100, 0.122, 0.126, "m")},
            "analysis": {"foot_progression_angle_deg": {"pre": 2.0, "post": design_fpa, "change": design_fpa - 2.0},
                         "step": {"change": {"step_width_m": 0.026}}}}


def test_the_report_shows_the_cues_against_the_simulated_baseline():
    from collocate.reports.report import cues_table

    result = types.SimpleNamespace(name="trunk_sway", summary=_cued_summary(9.2))
    page = cues_table([result])
    cell = re.search(r"<th>trunk_sway</th><td>foot_progression_angle</td><td>(.*?)</td>", page).group(1)
    assert ">0.60<" in cell  # the design's own change (9.2 − 8.6), not the +7.2° against the measured trial
    width = re.search(r"<th>trunk_sway</th><td>step_width</td><td>(.*?)</td>", page).group(1)
    assert ">0.40<" in width  # cm: 12.6 − 12.2
    assert "simulated baseline" in page and "measured trial" in page


def test_study_metrics_name_their_reference(tmp_path):
    from collocate.study.summary import participant_summaries

    folder = tmp_path / "jobs" / "p" / "t" / "x"
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps(_cued_summary(9.2)))
    record = {"participant": "p", "trial": "t", "problem": "x", "variant": {}, "status": "success",
              "result_dir": "jobs/p/t/x"}
    (entry,) = participant_summaries([record], tmp_path)
    metrics = entry["metrics"]
    assert metrics["vs_simulated_foot_progression_angle_change_deg"]["mean"] == pytest.approx(0.6)
    assert metrics["measured_foot_progression_angle_deg"]["mean"] == pytest.approx(2.0)
    assert metrics["vs_measured_foot_progression_angle_change_deg"]["mean"] == pytest.approx(7.2)
    assert not any(k.startswith(("step_", "foot_progression")) for k in metrics)  # no change without its reference


# ---- item 13: the problem files say what to change for other data -------------------------------------------------

@pytest.mark.parametrize("name", ["kam_reduction.yaml", "gupta2022_kam_reduction.yaml", "template.yaml"])
def test_the_filter_comment_says_what_to_change_for_other_data(name):
    """Issue 43 item 13: the filter's comment spoke of RCNL's data only."""
    lines = (ROOT / "problems" / name).read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if line.strip().startswith("filter:"))
    comment = " ".join(line for line in lines[max(0, at - 6):at + 2] if "#" in line)
    assert re.search(r"other data|walking IK", comment) and re.search(r"null", comment), comment


# ---- item 12: the report fits 1280 px; the animation shows before and after side by side --------------------------

def test_the_animation_shows_the_trial_and_the_design_in_panels_of_their_own():
    """Issue 43 item 12: pre and post were overlaid in each 240 × 270 view, a few centimetres apart. Now each
    panel holds one of them: the trial's panels have its colour and none of the design's, and the reverse."""
    from matplotlib.colors import to_rgb

    from collocate.reports.animation import PANEL, PANELS, render_matplotlib
    from collocate.reports.figures import COLOURS

    model = load_model(MODELS / "gait3d.xml")
    q = np.zeros((1, model.n))
    q[0, model.coordinate_names.index("pelvis_ty")] = 0.95  # standing, inside the panels' 0–1.9 m
    no_arrows = [[]]
    (frame,) = render_matplotlib(model, q, q.copy(), no_arrows, no_arrows, np.zeros((1, 3)), "right")
    assert frame.shape == (2 * PANEL[1], 2 * PANEL[0], 3)
    colour = {p: np.array(to_rgb(COLOURS[p])) * 255 for p in ("pre", "post")}
    for i, (_, phase) in enumerate(PANELS):
        row, col = divmod(i, 2)
        panel = frame[row * PANEL[1]:(row + 1) * PANEL[1], col * PANEL[0]:(col + 1) * PANEL[0]].reshape(-1, 3)
        near = {p: int((np.abs(panel - c).max(axis=1) < 40).sum()) for p, c in colour.items()}
        other = "post" if phase == "pre" else "pre"
        assert near[phase] > 20 and near[other] == 0, (i, near)


def test_the_solver_table_has_one_column_per_run_not_per_goal():
    from collocate.reports.report import STYLE, solver_section

    summary = {"objective_terms": {f"goal_{k}": 1.0 for k in range(12)}, "versions": {}, "status": "success"}
    runs = [types.SimpleNamespace(name=f"run{k}", summary=summary, ipopt_log="") for k in range(2)]
    head = re.search(r"<thead><tr>(.*?)</tr></thead>", solver_section(runs)).group(1)
    assert head.count("<th>") == 3  # quantity, run0, run1: twelve goals make rows, not 24 columns
    assert "overflow-x:auto" in STYLE  # a wider table scrolls inside the page instead of widening it


# ---- 6. the result line gives every solve's time and the whole command's --------------------------------------
@pytest.mark.slow
@pytest.mark.solve
def test_6_the_result_line_counts_the_simulated_baseline_and_the_whole_command(shared_data, tmp_path, capsys,
                                                                               monkeypatch):
    """`collocate solve` on a terminal: a progress line for the simulated baseline's solve and for the design's;
    the result line gives the design's solve, the baseline's, the build and the whole command (summary.json's
    ``seconds`` too), the parts adding up to less than the whole."""
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(__import__("sys").stdout, "isatty", lambda: True)
    code = main(["solve", str(GUPTA), "--set", "mesh.interval_s=0.03", "--set", "contact_calibration.enabled=false",
                 "-o", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 0, out
    labels = set(re.findall(r"\r([^\r\n]*?): iteration", out))
    assert any(label.startswith("simulated baseline: ") for label in labels), labels
    assert any(not label.startswith("simulated baseline") for label in labels), labels
    seconds = json.loads((tmp_path / "out" / "summary.json").read_text())["seconds"]
    assert set(seconds) == {"build", "simulated_baseline", "design", "total", "command"}
    assert seconds["simulated_baseline"] > 0 and seconds["design"] > 0
    assert seconds["build"] + seconds["simulated_baseline"] + seconds["design"] < seconds["total"] < seconds["command"]
    line = next(line for line in out.splitlines() if line.startswith("Solve_Succeeded after"))
    match = re.search(r"in ([\d.]+) s \(simulated baseline ([\d.]+) s, build ([\d.]+) s; ([\d.]+) s in all\)", line)
    assert match, line
    design, baseline, build, in_all = map(float, match.groups())
    assert baseline == pytest.approx(seconds["simulated_baseline"], abs=0.051)
    assert in_all >= design + baseline + build and in_all <= seconds["command"] + 0.051


# ---- 10. study progress shows from the start ---------------------------------------------------------------------
def test_10_study_progress_shows_the_start_and_every_job_start(shared_data, tmp_path, capsys, monkeypatch):
    """Without a terminal: a line when the study starts and one when a job starts, each with the counts and the
    elapsed time, before the job's end; on a terminal the bar shows the study and its queue at once."""
    import concurrent.futures as cf

    from collocate.study import runner
    from collocate.study.progress import Progress

    class Pool:  # a job that ends at once, without a solve
        def __init__(self, workers):
            pass

        def submit(self, spec):
            print("(the job runs)")
            future = cf.Future()
            future.set_result({k: spec[k] for k in ("participant", "trial", "problem", "variant", "key")}
                              | {"status": "error: stand-in", "seconds": 0.5})
            return future

        @staticmethod
        def wait(futures):
            return list(futures)

        def close(self):
            pass

    monkeypatch.setattr(runner, "_ProcessPool", Pool)
    run_study(load_study(_study(tmp_path, shared_data)), tmp_path / "out", workers=1, progress=False, report=False)
    lines = capsys.readouterr().out.splitlines()
    assert re.fullmatch(r"study warned: 1 jobs on 1 worker\(s\): queued 1, running 0, done 0, failed 0; elapsed "
                        r"\d+ s", lines[0]), lines
    assert lines[1] == "(the job runs)"
    assert re.fullmatch(r"\[0/1\] rcnl/s0/gupta2022_kam_reduction: started \(queued 0, running 1, done 0, failed 0; "
                        r"elapsed \d+ s\)", lines[2]), lines
    assert re.match(r"\[1/1\] rcnl/s0/gupta2022_kam_reduction: error.*stand-in \(0\.5 s; queued 0, running 0, "
                    r"done 1, failed 1; elapsed \d+ s\)", lines[3]), lines
    bar = Progress(3, live=True)
    bar.begin("twelve", 2)
    bar.started("p/t/x")
    err = capsys.readouterr().err
    bar.close()
    assert "study twelve" in err and "0/3" in err and "queued 2, done 0, running 1, failed 0" in err, err


# ---- 4. the demo prints as `collocate solve` does ------------------------------------------------------------------
class _Stop(Exception):
    pass


@pytest.mark.parametrize("flags, terminal, expected", [
    ([], True, {"verbose": False, "progress": True, "ipopt_output": False, "describe": True}),
    ([], False, {"verbose": False, "progress": False, "ipopt_output": False, "describe": True}),
    (["--verbose"], True, {"verbose": True, "progress": False, "ipopt_output": True, "describe": True}),
    (["--quiet"], True, {"verbose": False, "progress": False, "ipopt_output": False, "describe": False})])
def test_4_the_demo_shows_ipopt_only_with_verbose_and_a_progress_line_on_a_terminal(tmp_path, monkeypatch, capsys,
                                                                                     flags, terminal, expected):
    """What `collocate demo` hands its three solves (the synthesis, the simulated baseline and the design, stood in
    for here): Ipopt's own output only with --verbose, a progress line on a terminal, with --quiet neither nor
    the problem summary; and the synthesis's progress reaches its Ipopt run."""
    import sys

    from collocate import demo

    seen = {}
    monkeypatch.setattr(sys.stdout, "isatty", lambda: terminal)

    def participant(folder, model, verbose=False, progress=False):
        seen.update(verbose=verbose, progress=progress)
        for name in (demo.IK_FILE, demo.GRF_FILE):  # the problem file names them
            (folder / name).write_text("")
        return {"status": "stand-in"}

    class Built:
        def solve(self, output_dir=None, **options):
            seen.update(ipopt_output=options.get("ipopt_output", False), solve_progress=options.get("progress"))
            raise _Stop

    def build(problem, verbose=False, **_):
        seen["describe"] = verbose
        return Built()

    monkeypatch.setattr(demo, "build_participant", participant)
    monkeypatch.setattr(demo.collocation, "build", build)
    with pytest.raises(_Stop):
        main(["demo", "-o", str(tmp_path / "demo"), *flags])
    assert seen.pop("solve_progress") == seen["progress"]
    assert seen == expected
    assert capsys.readouterr().out == ""

    def ipopt(tr, options, progress=None):  # the synthesis's own Ipopt run
        seen.update(print_level=options["print_level"], reports=progress)
        raise _Stop

    monkeypatch.setattr(demo, "transcribe", lambda ocp: None)
    monkeypatch.setattr(demo, "run_ipopt", ipopt)
    with pytest.raises(_Stop):
        demo.synthesize(load_model(demo.MODEL_FILE), demo.load_normative(), verbose=seen["verbose"],
                        progress=seen["progress"])
    assert seen["print_level"] == (5 if seen["verbose"] else 0)
    assert (seen["reports"] is not None) == seen["progress"]


# ---- 5. the report states each peak once -------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.solve
def test_5_the_report_states_each_knee_moment_peak_once_naming_its_reference(shared_data, tmp_path):
    """A solved folder (30 ms mesh, with its simulated baseline) and its report: every number the page shows for a
    knee-moment peak in N·m (headline, table, trial and mean) is summary.json's ``kam_peaks_nm`` / ``kfm_peaks_nm``
    / ``simulated_baseline`` value of that peak, and the analysis's peaks are the solve's; the table's headers name
    the reference of each column."""
    from .test_report import Page

    folder = tmp_path / "solved"
    import collocate

    collocate.build(GUPTA, ["mesh.interval_s=0.03", "contact_calibration.enabled=false"]).solve(folder)
    summary = json.loads((folder / "summary.json").read_text())
    for m in ("kam", "kfm"):
        for i, k in enumerate(("first", "second")):
            for part in ("pre", "post"):
                assert summary["analysis"][m][part][f"{k}_peak_nm"] == pytest.approx(
                    summary[f"{m}_peaks_nm"][part][i], abs=1e-9), (m, k, part)
            assert summary["simulated_baseline"]["analysis"][m]["post"][f"{k}_peak_nm"] == pytest.approx(
                summary[f"{m}_peaks_nm"]["post"][i], abs=1e-9)
    page_file = tmp_path / "report.html"
    assert main(["report", str(folder), "-o", str(page_file)]) == 0
    text = page_file.read_text(encoding="utf-8")
    shown = {}  # (moment, peak, reference) -> the values the page shows for it
    for attrs, value in Page(text).numbers:
        if attrs.get("data-stat") == "sd":  # one trial: no SD
            continue
        key = attrs["data-key"].removeprefix("analysis.")
        found = (re.fullmatch(r"(kam|kfm)_peaks_nm\.(pre|post)\.([01])", key)
                 or re.fullmatch(r"simulated_baseline\.(kam|kfm)_peaks_nm\.()([01])", key))
        old = re.fullmatch(r"(kam|kfm)\.(pre|post)\.(first|second)_peak_nm", key)  # the analysis's, in N·m
        if found:
            m, part, i = found.groups()
            shown.setdefault((m, int(i), part or "simulated_baseline"), set()).add(value)
        elif old:
            m, part, k = old.groups()
            shown.setdefault((m, ("first", "second").index(k), part), set()).add(value)
    for m in ("kam", "kfm"):
        for i in range(2):
            for part, expected in (("pre", summary[f"{m}_peaks_nm"]["pre"][i]),
                                   ("post", summary[f"{m}_peaks_nm"]["post"][i]),
                                   ("simulated_baseline", summary["simulated_baseline"][f"{m}_peaks_nm"][i])):
                values = shown.get((m, i, part), set())
                assert values and all(abs(float(v) - expected) <= 0.0051 for v in values), (m, i, part, values,
                                                                                           expected)
    headers = html.unescape(text)
    for label in ("KFM second peak, measured trial (N·m)", "KFM second peak, simulated baseline (N·m)",
                  "KFM second peak, design (N·m)", "KFM second peak, design vs measured trial (%)"):
        assert label in headers, label


def test_4_the_demo_poses_the_recommended_problem_and_paper_004s_one_option_away():
    """Issue 43 item 4 (second part): the demo ran paper 004's file, whose design bends the knee's alignment."""
    from collocate import demo

    model = load_model(MODELS / "gait3d.xml")
    recommended = yaml.safe_load((ROOT / "problems" / "kam_reduction.yaml").read_text())
    posed = demo.problem_data(model, "trapezoidal")
    for section in ("goals", "design_space", "bounds", "initial_guess", "contact_calibration", "dynamics"):
        assert posed[section] == recommended[section], section
    assert posed["design_space"]["knee_alignment"] == "held"
    paper = demo.problem_data(model, "trapezoidal", "gupta2022")
    assert paper["design_space"]["knee_alignment"] == "free" and "torque_tracking" not in paper["goals"]
    import argparse

    from collocate.commands import demo as command

    parser = argparse.ArgumentParser()
    command.add_arguments(parser)
    assert parser.parse_args([]).problem == "recommended"
    assert parser.parse_args(["--problem", "gupta2022"]).problem == "gupta2022"
