"""Studies (issue 17): study files, the process pool and Dask runners, cache and resume after SIGKILL, failures that
do not stop a study, trial settings that do not leak or do not fit, warm starts, the participant level."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from collocate.cli import main
from collocate.errors import ProblemError
from collocate.formulations import collocation
from collocate.formulations.solution import load_guess
from collocate.problem.file import load_problem
from collocate.study import load_study, run_study
from collocate.study.progress import Progress
from collocate.study.summary import participant_summaries

ROOT = Path(__file__).resolve().parents[1]
GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
RCNL = "rcnl_knee_oa/experimental/Trial12_Gait_"
#: quick jobs: a 30 ms mesh, paper 004's scaled spheres, no simulated baseline
QUICK = ["mesh.interval_s=0.03", "contact_calibration.enabled=false"]


def _rcnl_trial(data: Path, name: str, stance: int, **extra) -> dict:
    return {"name": name, "ik": str(data / f"{RCNL}IK_results_filtered.mot"),
            "grf": str(data / f"{RCNL}forces_filtered.mot"), "mapping": "2=right,1=left",
            "belt_velocity_m_s": [-1.2, 0, 0], "window": {"stance": stance}, **extra}


def _rcnl(data: Path, trials) -> dict:
    return {"name": "rcnl", "model": str(data / "rcnl_knee_oa/models/Full_Body_Walking_Model-Post_JMP.osim"),
            "mass_kg": 72.8, "height_m": 1.70, "affected_side": "right", "trials": trials}


def _opencap(data: Path, trials) -> dict:
    return {"name": "opencap4", "model": str(data / "opencap_subject4/Models/optimized_scale_and_markers.osim"),
            "mass_kg": 62.6, "height_m": 1.68, "affected_side": "left", "trials": trials}


def _opencap_trial(data: Path, name: str, **extra) -> dict:
    return {"name": name, "ik": str(data / f"opencap_subject4/IK/{name}_ik.mot"),
            "grf": str(data / f"opencap_subject4/ID/{name}_grf.mot"), "mapping": "1=right,2=left", **extra}


def _write(folder: Path, name: str, participants, **extra) -> Path:
    study = {"name": name, "problems": [str(GUPTA)], "simulated_baseline": False, "set": QUICK,
             "participants": participants, **extra}
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


def _results(out: Path) -> dict:
    """key → (status, objective, KAM peaks post, KFM peaks post) of every finished job."""
    found = {}
    for job in json.loads((out / "study.json").read_text())["jobs"]:
        if job["result_dir"]:
            s = json.loads((out / job["result_dir"] / "summary.json").read_text())
            found[job["key"]] = (s["status"], s["objective"], s["kam_peaks_nm"]["post"], s["kfm_peaks_nm"]["post"])
    return found


def _same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        assert a[key][0] == b[key][0]
        assert a[key][1] == pytest.approx(b[key][1], rel=1e-9)
        assert np.allclose(a[key][2] + a[key][3], b[key][2] + b[key][3], rtol=1e-9)


# ---- the study file ---------------------------------------------------------------------------------------------

def test_study_file_errors_name_file_line_and_field(tmp_path, shared_data):
    path = _write(tmp_path, "bad", [_rcnl(shared_data, [_rcnl_trial(shared_data, "s0", 0)])])
    text = path.read_text()
    (tmp_path / "typo.yaml").write_text(text.replace("affected_side:", "afected_side:"))
    with pytest.raises(ProblemError) as err:
        load_study(tmp_path / "typo.yaml")
    assert "typo.yaml" in str(err.value) and "afected_side" in str(err.value) and "line" in str(err.value)
    twice = _write(tmp_path, "twice", [_rcnl(shared_data, [_rcnl_trial(shared_data, "s0", k) for k in (0, 1)])])
    with pytest.raises(ProblemError, match="trial name 's0' is used twice"):
        load_study(twice)
    (tmp_path / "variant.yaml").write_text(text + "variants:\n  goals..weight: [1, 2]\n")
    with pytest.raises(ProblemError, match="bad field"):
        load_study(tmp_path / "variant.yaml")
    (tmp_path / "missing.yaml").write_text(text.replace(str(GUPTA), "nowhere.yaml"))
    with pytest.raises(ProblemError, match="file not found: nowhere.yaml"):
        load_study(tmp_path / "missing.yaml")


def test_trial_settings_replace_the_problem_files_and_never_leak(tmp_path, shared_data):
    """The Gupta file's treadmill belt and channel mapping belong to RCNL; an OpenCap trial that gives neither is
    overground with mapping from the data, and its own filter wins over the file's."""
    gupta = load_problem(GUPTA)
    assert gupta.belt_velocity == (-1.2, 0.0, 0.0) and gupta.mapping
    trials = [_opencap_trial(shared_data, "walking1"), _opencap_trial(shared_data, "walking2",
                                                                      filter={"cutoff_hz": 6, "order": 2})]
    for trial in trials:
        del trial["mapping"]
    study = load_study(_write(tmp_path, "leak", [_opencap(shared_data, trials)],
                              variants={"goals.effort.weight": [5, 20], "goals.tracking[0].weight": [2000]}))
    assert [j.error for j in study.jobs] == [None] * 4
    problems = [load_problem(j.problem_path, j.overrides) for j in study.jobs]
    assert [p.goal("tracking").groups[0].weight for p in problems] == [2000] * 4  # a list field as a variant
    assert all(p.belt_velocity is None and p.mapping == {} and p.affected_side == "left" for p in problems)
    assert [p.filter.cutoff_hz for p in problems] == [gupta.filter.cutoff_hz] * 2 + [6.0] * 2
    assert [p.goal("effort").weight for p in problems] == [5, 20, 5, 20]
    assert [p.mesh_interval_s for p in problems] == [0.03] * 4
    assert len({j.key for j in study.jobs}) == 4 and len({j.result_dir() for j in study.jobs}) == 4


# ---- participant level ------------------------------------------------------------------------------------------

def test_participant_level_takes_the_five_highest_kam_trials(tmp_path):
    """Seven trials: the two with the lowest KAM have 'hip_flexion_r' critical, the five highest have
    'knee_adduction_r' critical in four of five (80 %) and 'ankle_angle_r' in three (60 %)."""
    records = []
    for k in range(7):
        critical = ["hip_flexion_r"] if k < 2 else (["knee_adduction_r"] if k != 6 else [])
        critical += ["ankle_angle_r"] if k in (2, 3, 4) else []
        folder = tmp_path / f"t{k}"
        folder.mkdir()
        summary = {"status": "success", "kam_peaks_nm": {"pre": [10.0 + k, 5.0], "post": [5.0, 2.0]},
                   "analysis": {"critical_coordinates": {"critical": critical,
                                                         "delta_deg": {"knee_adduction_r": float(k)}}}}
        (folder / "summary.json").write_text(json.dumps(summary))
        records.append({"participant": "p", "trial": f"t{k}", "problem": "x", "variant": {}, "status": "success",
                        "result_dir": f"t{k}"})
    (entry,) = participant_summaries(records, tmp_path)
    assert sorted(entry["consistency_over_trials"]) == ["t2", "t3", "t4", "t5", "t6"]
    assert entry["consistent_critical_coordinates"] == ["knee_adduction_r"]
    change = entry["critical_change_deg"]["knee_adduction_r"]  # 0..6 over all seven trials
    assert change["mean"] == pytest.approx(3.0) and change["se"] == pytest.approx(math.sqrt(28 / 6) / math.sqrt(7))
    assert entry["metrics"]["kam_first_pre_nm"]["mean"] == pytest.approx(13.0)


# ---- warm starts and baseline reuse -----------------------------------------------------------------------------

@pytest.mark.solve
@pytest.mark.slow
def test_warm_start_from_a_solution_and_reused_baseline(tmp_path, shared_data):
    """Started from its own solution, a solve ends within a few iterations (Ipopt re-enters the barrier) at the
    same optimum; a reused simulated baseline
    reports what the solved one did."""
    problem = load_problem(GUPTA, QUICK)
    first = collocation.build(problem).solve(tmp_path / "a", verbose=False)
    guess = load_guess(tmp_path / "a" / "solution.npz")
    again = collocation.build(problem).solve(tmp_path / "b", verbose=False, initial_guess=guess,
                                             simulated_baseline=tmp_path / "a" / "simulated_baseline.npz")
    assert first.success and again.success and first.iterations > 5
    assert again.iterations <= min(4, first.iterations // 4)
    assert again.objective == pytest.approx(first.objective, rel=1e-6)
    a, b = (json.loads((tmp_path / f / "summary.json").read_text())["simulated_baseline"] for f in "ab")
    assert b["kam_peaks_nm"] == a["kam_peaks_nm"] and b["kfm_peaks_nm"] == a["kfm_peaks_nm"]
    assert b["objective"] == a["objective"]


# ---- running: failures, resume after SIGKILL, Dask -----------------------------------------------------------------

@pytest.mark.solve
@pytest.mark.slow
def test_failed_jobs_are_recorded_and_the_rest_completes(tmp_path, shared_data, capsys):
    """A window with no complete stance, a belt given for an overground trial and a belt far from the
    treadmill's own estimate fail with the trial and the field named; the good job succeeds; exit status 1."""
    path = _write(tmp_path, "failing", [
        _rcnl(shared_data, [_rcnl_trial(shared_data, "good", 0), _rcnl_trial(shared_data, "no_stance", 9),
                            _rcnl_trial(shared_data, "slow_belt", 0, belt_velocity_m_s=[-0.5, 0, 0])]),
        _opencap(shared_data, [_opencap_trial(shared_data, "walking1", belt_velocity_m_s=[-1.2, 0, 0])])])
    code = main(["study", str(path), "-o", str(tmp_path / "out"), "--workers", "2"])
    out = capsys.readouterr().out
    assert code == 1 and "1 of 4 job(s) succeeded" in out
    jobs = {j["trial"]: j for j in json.loads((tmp_path / "out" / "study.json").read_text())["jobs"]}
    assert jobs["good"]["status"] == "success" and jobs["good"]["result_dir"]
    assert "participants[0].trials[1] (rcnl/no_stance)" in jobs["no_stance"]["status"]
    assert "window.stance" in jobs["no_stance"]["status"]
    for trial, words in (("walking1", "overground"), ("slow_belt", "auto")):
        status = jobs[trial]["status"]
        assert status.startswith("error: ") and f"/{trial})" in status and "trial.belt_velocity_m_s" in status
        assert words in status and jobs[trial]["result_dir"] is None
    report = (tmp_path / "out" / "report.html").read_text()
    assert "no_stance" in report and "1 succeeded, 3 failed" in report


@pytest.fixture(scope="module")
def three_stances(tmp_path_factory, shared_data):
    """(study file, its clean run's folder): RCNL right stances 0–2, one worker."""
    folder = tmp_path_factory.mktemp("three")
    path = _write(folder, "three", [_rcnl(shared_data, [_rcnl_trial(shared_data, f"s{k}", k) for k in range(3)])])
    run = run_study(load_study(path), folder / "clean", workers=1, progress=False, report=False)
    assert not run.failed
    return path, folder / "clean"


@pytest.mark.solve
@pytest.mark.slow
def test_sigkill_mid_study_then_rerun_runs_only_the_unfinished_jobs(three_stances, tmp_path):
    path, clean = three_stances
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "collocate.cli", "study", str(path), "-o", str(out),
                             "--workers", "1", "--no-report"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline and not list(out.glob("jobs/*/*/*/job.json")):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = {p.parent.relative_to(out).as_posix() for p in out.glob("jobs/*/*/*/job.json")}
    assert 1 <= len(finished) < 3, finished  # killed mid-way
    assert not (out / "study.json").is_file() or not json.loads((out / "study.json").read_text())["complete"]
    run = run_study(load_study(path), out, workers=1, progress=False, report=False)
    assert {r["result_dir"] for r in run.records if r["cached"]} == finished
    assert len([r for r in run.records if not r["cached"]]) == 3 - len(finished)
    assert not (out / ".partial").exists() or not any((out / ".partial").iterdir())
    _same(_results(out), _results(clean))


@pytest.mark.solve
@pytest.mark.slow
def test_dask_local_cluster_gives_the_process_pools_results(three_stances, tmp_path, shared_data):
    pytest.importorskip("distributed")
    path, clean = three_stances
    two = _write(tmp_path, "two", [_rcnl(shared_data, [_rcnl_trial(shared_data, f"s{k}", k) for k in range(2)])],
                 executor="dask", workers=2)
    run = run_study(load_study(two), tmp_path / "dask", progress=False, report=False)
    assert not run.failed and not any(r["cached"] for r in run.records)
    dask = _results(tmp_path / "dask")
    _same(dask, {k: v for k, v in _results(clean).items() if k in dask})
    assert len(dask) == 2


def test_progress_bar_on_a_terminal_and_lines_otherwise(capsys):
    ok = {"participant": "p", "trial": "t1", "problem": "x", "variant": {}, "status": "success", "seconds": 2.0}
    bad = {**ok, "trial": "t2", "status": "error: no window"}
    bar = Progress(3, live=True)
    bar.started()
    bar.started()
    bar.finished(ok, ran=True)
    bar.finished(bad, ran=True)
    bar.close()
    err = capsys.readouterr().err
    assert "2/3" in err and "done 2, running 0, failed 1" in err
    lines = Progress(2, live=False)
    lines.finished({**ok, "cached": True})
    lines.finished(bad)
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("[1/2] p/t1/x: success (cached") and out[1].startswith("[2/2] p/t2/x: error: no window")
