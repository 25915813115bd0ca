"""A new user's first hour (issue 19): one test per stumble found on unseen data, each failing on the behaviour
that was reported and passing now. The numbers in the test names are the issue's."""

from __future__ import annotations

import html
import json
import re
import types
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from collocate.reports import figures, report
from collocate.cli import main
from collocate.data import DataWarning, load_trial, read_storage
from collocate.errors import ProblemError
from collocate.formulations.ipopt import ipopt_exit_message, run_ipopt
from collocate.problem import load_problem, resolve
from collocate.problem.file import load_problem_model, load_problem_trial, transient_warnings, window_times

from .conftest import ROOT

GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
RCNL = "rcnl_knee_oa/experimental/"
OPENCAP = ["model.path=../shared/data/opencap_subject4/Models/optimized_scale_and_markers.osim",
           "trial.ik=../shared/data/opencap_subject4/IK/walking1_ik.mot",
           "trial.grf=../shared/data/opencap_subject4/ID/walking1_grf.mot", "trial.mapping=1=right,2=left",
           "trial.belt_velocity_m_s=null", "participant.mass_kg=62.6", "participant.height_m=1.68"]
FEW_ITERATIONS = ["solver.max_iterations=3"]


# ---- 1. --set model=PATH and the missing knee DOF -----------------------------------------------------------
def test_1_set_model_path_keeps_the_import_options(shared_data):
    osim = "../shared/data/opencap_subject4/Models/optimized_scale_and_markers.osim"
    problem = load_problem(GUPTA, [f"model={osim}"])
    assert problem.model.endswith("optimized_scale_and_markers.osim")
    assert problem.import_options == {"add_knee_dofs": True, "contact": "falisse2019"}  # the file's model section
    assert "`--set model=PATH` keeps the import options" in GUPTA.read_text()


def test_1_missing_knee_dof_names_the_field_to_change(shared_data):
    problem = load_problem(GUPTA, ["model.add_knee_dofs=false"])
    with pytest.raises(ProblemError) as caught:
        resolve(problem, load_problem_model(problem))
    message = str(caught.value)
    assert "model.add_knee_dofs" in message and "did you mean" not in message


# ---- 2. no complete stance: both legs and what would work ----------------------------------------------------
def test_2_window_error_lists_both_legs_and_the_settings_that_work(shared_data):
    problem = load_problem(GUPTA, OPENCAP)  # the right stance starts before the recording
    with pytest.raises(ProblemError) as caught:
        window_times(problem, load_problem_trial(problem))
    message = str(caught.value)
    assert re.search(r"left 0\.5\d\d–1\.2\d\d s", message), message
    assert "--set participant.affected_side=left" in message and "window={start_s:" in message


def test_2_window_error_names_a_smaller_before_s(shared_data):
    problem = load_problem(GUPTA, OPENCAP + ["participant.affected_side=left", "window.before_s=0.6"])
    with pytest.raises(ProblemError, match=r"--set window\.before_s=0\.5\d\d \(the stance starts 0\.5\d\d s into"):
        window_times(problem, load_problem_trial(problem))


# ---- 3. --help ------------------------------------------------------------------------------------------------
def test_3_help_describes_every_command_and_its_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    listing = capsys.readouterr().out
    assert "see `collocate" not in listing
    for name in ("demo", "solve", "report", "baseline", "trial-info", "model-info", "import-osim", "schema"):
        line = re.search(rf"^\s+{name}\s*\n?\s+(\S.*)$", listing, flags=re.M)
        assert line and len(line.group(1)) > 20, name
    with pytest.raises(SystemExit):
        main(["solve", "--help"])
    solve_help = " ".join(capsys.readouterr().out.split())
    assert "results/<problem name> in the working directory" in solve_help and "beside" not in solve_help


# ---- 4. progress line, ipopt.log, --quiet, --verbose ---------------------------------------------------------
@pytest.mark.solve
def test_4_progress_reports_every_iteration():
    """Rosenbrock with a circle constraint: the callback sees every iteration, its last objective is the solver's
    and its infeasibility the constraint's violation there."""
    x = ca.MX.sym("x", 2)
    nlp = {"x": x, "f": (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2, "g": x[0] ** 2 + x[1] ** 2 - 1.5}
    tr = types.SimpleNamespace(nlp=nlp, derivatives={}, x0=np.array([-1.0, 2.0]), lbx=-np.inf * np.ones(2),
                               ubx=np.inf * np.ones(2), lbg=np.zeros(1), ubg=np.zeros(1))
    seen = []
    result = run_ipopt(tr, {"print_level": 0}, progress=lambda *row: seen.append(row))
    assert result.success and len(seen) == result.iterations + 1
    assert [row[0] for row in seen] == list(range(len(seen)))
    assert seen[-1][1] == pytest.approx(result.objective, rel=1e-12)
    g = float(result.x[0] ** 2 + result.x[1] ** 2 - 1.5)
    assert seen[-1][2] == pytest.approx(abs(g), abs=1e-12) and seen[0][2] == pytest.approx(3.5)


def _solve_cli(capsys, out, *extra):
    code = main(["solve", str(GUPTA), "-o", str(out), *(f"--set={s}" for s in FEW_ITERATIONS), *extra])
    return code, capsys.readouterr()


@pytest.mark.solve
@pytest.mark.slow
def test_4_each_warning_is_printed_once(shared_data, tmp_path, capsys):
    """Without --quiet the build's description prints its warnings (before the solve); the result then adds only
    the solve's own, so that every warning of summary.json is on the terminal exactly once."""
    out = tmp_path / "run"
    _, printed = _solve_cli(capsys, out)
    warned = [line for line in printed.out.splitlines() if line.startswith("warning: ")]
    summary = json.loads((out / "summary.json").read_text())
    assert sorted(warned) == sorted(f"warning: {w}" for w in summary["warnings"]) and summary["warnings"]


@pytest.mark.solve
@pytest.mark.slow
def test_4_5_quiet_run_prints_the_result_line_and_refuses_to_overwrite(shared_data, tmp_path, capsys):
    out = tmp_path / "run"
    code, printed = _solve_cli(capsys, out, "--quiet")
    assert code == 1  # 3 iterations: not converged, outputs written all the same
    lines = [line for line in printed.out.strip().splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 2 and "after 3 iterations" in lines[0] and lines[1] == f"outputs in {out}"
    # a failed solve says so and why, and claims no outcome for its last iterate
    assert "no solution (Maximum Number of Iterations Exceeded): the outputs are Ipopt's last iterate" in lines[0]
    assert "KFM peaks within +5 %" not in lines[0] and "not paper 004's outcome" not in lines[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["solver_message"] == "Maximum Number of Iterations Exceeded"
    assert any(w.startswith("the simulated baseline did not converge (Maximum_Iterations_Exceeded)")
               for w in summary["warnings"])  # its baseline had 3 iterations too
    warned = [line for line in printed.out.splitlines() if line.startswith("warning: ")]
    assert warned == [f"warning: {w}" for w in json.loads((out / "summary.json").read_text())["warnings"]]
    assert "This is Ipopt" not in printed.out
    log = (out / "ipopt.log").read_text()
    assert "This is Ipopt" in log and re.search(r"^\s+3\s+\S+", log, flags=re.M)  # the full log, iteration 3
    stamp = (out / "summary.json").stat().st_mtime_ns
    code, printed = _solve_cli(capsys, out, "--quiet")  # 5. the same folder again
    assert code == 2 and "earlier outputs" in printed.err and "--overwrite" in printed.err
    assert (out / "summary.json").stat().st_mtime_ns == stamp
    code, printed = _solve_cli(capsys, out, "--quiet", "--overwrite")
    assert code == 1 and (out / "summary.json").stat().st_mtime_ns != stamp


@pytest.mark.solve
@pytest.mark.slow
def test_4_verbose_shows_ipopts_own_log(shared_data, tmp_path, capfd):
    code = main(["solve", str(GUPTA), "-o", str(tmp_path / "v"), "--verbose", "--set=solver.max_iterations=1"])
    assert code == 1 and "This is Ipopt" in capfd.readouterr().out


# ---- 6, 7, 11. one trial, two schemes: designs, one "pre", the stance axis ------------------------------------
@pytest.fixture(scope="module")
def two_schemes(tmp_path_factory, shared_data):
    folders = []
    for scheme in ("trapezoidal", "hermite-simpson"):
        out = tmp_path_factory.mktemp(scheme)
        main(["solve", str(GUPTA), "-o", str(out), "--quiet", f"--set=transcription={scheme}",
              *(f"--set={s}" for s in FEW_ITERATIONS)])
        folders.append(out)
    page = tmp_path_factory.mktemp("report") / "report.html"
    assert main(["report", *map(str, folders), "-o", str(page), "--renderer", "matplotlib"]) == 0
    return folders, page.read_text()


@pytest.mark.solve
@pytest.mark.slow
def test_6_report_shows_schemes_of_one_trial_as_designs(two_schemes):
    folders, text = two_schemes
    assert "2 designs" in text and "Means over 2 trial(s)" not in text
    assert text.count("Means over 1 trial(s)") == 2
    assert "gupta2022_kam_reduction, trapezoidal" in text and "gupta2022_kam_reduction, hermite-simpson" in text


@pytest.mark.solve
@pytest.mark.slow
def test_7_pre_is_computed_once_and_the_report_reads_it(two_schemes, shared_data, tmp_path, capsys):
    folders, text = two_schemes
    summaries = [json.loads((f / "summary.json").read_text()) for f in folders]
    for key in ("kam_peaks_nm", "kfm_peaks_nm"):
        assert summaries[0][key]["pre"] == pytest.approx(summaries[1][key]["pre"], rel=1e-12)
    for i in range(2):
        shown = re.findall(rf'data-key="kam_peaks_nm\.pre\.{i}" data-unit="N·m" data-stat="mean">([-\d.]+)<', text)
        assert shown and all(float(v) == pytest.approx(summaries[0]["kam_peaks_nm"]["pre"][i], abs=0.006)
                             for v in shown)
    for s in summaries:  # the analyses' tables carry the same pre peaks, for both schemes
        for m in ("kam", "kfm"):
            table = s["analysis"][m]["pre"]
            assert [table["first_peak_nm"], table["second_peak_nm"]] == pytest.approx(s[f"{m}_peaks_nm"]["pre"],
                                                                                     rel=1e-12)
    # the baseline with the problem file's filter (10 Hz, order 4) gives the same first stance peaks
    code = main(["baseline", "--model", str(shared_data / "rcnl_knee_oa/models/Full_Body_Walking_Model-Post_JMP.osim"),
                 "--ik", str(shared_data / RCNL / "Trial12_Gait_IK_results_filtered.mot"),
                 "--grf", str(shared_data / RCNL / "Trial12_Gait_forces_filtered.mot"), "--mapping", "2=right,1=left",
                 "--cutoff-hz", "10", "--filter-order", "4", "--mass-kg", "72.8", "-o", str(tmp_path / "b")])
    assert code == 0
    stance = json.loads((tmp_path / "b" / "summary.json").read_text())["stances"]
    first_right = next(s for s in stance if s["side"] == "right")
    assert first_right["kam_peaks_nm"] == pytest.approx(summaries[0]["kam_peaks_nm"]["pre"], rel=0.01)


@pytest.mark.solve
@pytest.mark.slow
def test_11_knee_moment_curves_span_the_trials_stance(two_schemes):
    folders, _ = two_schemes
    result = report.load_result(folders[0])
    hs, to = result.summary["stance_s"]
    percent, kam, _ = report._stance_curves([result])
    post = read_storage(folders[0] / "knee_moments.sto")
    for phase in ("pre", "post"):
        column = post.column(f"kam_{phase}_pct_bwht")
        assert kam[phase][0][0] == pytest.approx(np.interp(hs, post.time, column), rel=1e-12)
        assert kam[phase][0][-1] == pytest.approx(np.interp(to, post.time, column), rel=1e-12)
    fig = figures.knee_moments_figure(percent, kam, kam)
    assert fig.axes[0].get_xlabel() == "stance of the trial (%, heel strike → toe-off)"


# ---- 8. ExternalLoads with both plates on one foot -----------------------------------------------------------
def test_8_external_loads_applying_both_channels_to_one_foot_warns(shared_data, tmp_path):
    loads = tmp_path / "both_right.xml"
    forces = "".join(f"<ExternalForce name='plate{c}'><applied_to_body>calcn_r</applied_to_body>"
                     f"<force_identifier>ground_force_{c}_v</force_identifier>"
                     f"<point_identifier>ground_force_{c}_p</point_identifier>"
                     f"<torque_identifier>ground_moment_{c}_m</torque_identifier></ExternalForce>" for c in "12")
    loads.write_text(f"<OpenSimDocument Version='40000'><ExternalLoads><objects>{forces}</objects>"
                     "<datafile>Trial12_Gait_forces_filtered.mot</datafile></ExternalLoads></OpenSimDocument>")
    ik = shared_data / RCNL / "Trial12_Gait_IK_results_filtered.mot"
    grf = shared_data / RCNL / "Trial12_Gait_forces_filtered.mot"
    with pytest.warns(DataWarning, match="to the right foot; the left foot gets no ground reaction"):
        load_trial(ik, grf, external_loads=loads)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        load_trial(ik, grf, "2=right,1=left")  # one channel per foot: no warning


# ---- 9. no note about a belt that was never asked for --------------------------------------------------------
def test_9_baseline_notes_the_belt_only_when_given(shared_data, tmp_path, capsys):
    args = ["baseline", "--model", str(ROOT / "models" / "gait3d.xml"),
            "--ik", str(shared_data / RCNL / "Trial12_Gait_IK_results_filtered.mot"),
            "--grf", str(shared_data / RCNL / "Trial12_Gait_forces_filtered.mot"), "--mapping", "2=right,1=left"]
    assert main([*args, "-o", str(tmp_path / "a")]) == 0
    assert "belt velocity" not in capsys.readouterr().out
    assert main([*args, "-o", str(tmp_path / "b"), "--belt-velocity=-1.2,0,0"]) == 0
    assert "note: belt velocity -1.2,0,0 m/s: not used" in capsys.readouterr().out


# ---- 10. an event inside the filter's transient ------------------------------------------------------------
@pytest.mark.solve
@pytest.mark.slow
def test_10_heel_strike_inside_the_filter_transient_warns(shared_data, tmp_path, capsys):
    """RCNL's first right heel strike is at 0.150 s: inside a 5 Hz filter's 0.2 s transient, outside a 10 Hz one's
    0.1 s. The warning reaches the terminal and summary.json."""
    slow = load_problem(GUPTA, ["trial.filter.cutoff_hz=5"])
    trial = load_problem_trial(slow)
    start, end = window_times(slow, trial)
    found = transient_warnings(slow, trial, start, end)
    assert len(found) == 1 and "heel strike at 0.150 s is 0.150 s after the start" in found[0]
    assert transient_warnings(load_problem(GUPTA, []), trial, start, end) == []
    out = tmp_path / "slow"
    main(["solve", str(GUPTA), "-o", str(out), "--quiet", "--set=trial.filter.cutoff_hz=5",
          "--set=solver.max_iterations=1"])
    assert "warning: right heel strike at 0.150 s" in capsys.readouterr().out
    assert any("filter's transient" in w for w in json.loads((out / "summary.json").read_text())["warnings"])
    assert Path(out / "summary.json").is_file()


@pytest.mark.solve
@pytest.mark.slow
def test_report_shows_every_warning_of_the_runs(two_schemes):
    """issue 18 item 4: the warnings of summary.json reach the report's headline."""
    folders, text = two_schemes
    shown = 0
    for folder in folders:
        for warning in json.loads((folder / "summary.json").read_text())["warnings"]:
            assert html.escape(warning) in text or warning in text
            shown += 1
    assert shown >= 2  # 3 iterations from the IK guess: the stance foot's fit is far from the plates


@pytest.mark.solve
def test_ipopt_exit_message_names_what_ended_the_run(tmp_path):
    """A real Ipopt log: a linear solver whose library this machine lacks (casadi's wheel has no HSL) ends the run
    before its first iteration; the message names the library, not just "Invalid_Option"."""
    x = ca.SX.sym("x")
    log = tmp_path / "ipopt.log"
    solver = ca.nlpsol("s", "ipopt", {"x": x, "f": (x - 1) ** 2},
                       {"ipopt": {"linear_solver": "ma27", "print_level": 0, "sb": "yes", "output_file": str(log),
                                  "file_print_level": 5}, "print_time": False, "error_on_fail": False})
    solver(x0=0)
    if solver.stats()["return_status"] != "Invalid_Option":
        pytest.skip("this Ipopt has HSL's MA27")
    message = ipopt_exit_message(log)
    assert message.startswith("Library loading failure: ") and "libhsl" in message
