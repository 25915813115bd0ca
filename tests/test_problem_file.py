"""Problem files: the Gupta 2022 file against method.md §2, --set, paths, every kind of mistake, the schema."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml
from jsonschema import Draft202012Validator

from collocate import ProblemError, load_model
from collocate.cli import main
from collocate.data import Table, grf_table, write_storage
from collocate.problem.goals import Effort, TrackingGroup
from collocate.problem import Problem, Window, problem_hash, problem_to_dict
from collocate.problem.file import check_against_trial, load_problem, load_problem_trial, resolve
from collocate.model.contact_calibration import MAX_HORIZONTAL_OFFSET_M, MAX_VERTICAL_OFFSET_M, REGULARIZATION

from .conftest import MODELS, ROOT
from .data_helpers import threshold_events

GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
GAIT3D = MODELS / "gait3d.xml"

# method.md §1: per-side coordinate names; §2: the groups and numbers of paper 004 Eq. 1
LEG = ["hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "knee_adduction", "knee_rotation",
       "ankle_angle", "subtalar_angle"]
PELVIS = {"pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz"}
TRUNK = {"lumbar_extension", "lumbar_bending", "lumbar_rotation"}


def leg(side: str) -> set[str]:
    return {f"{c}_{side}" for c in LEG}


@pytest.fixture(scope="module")
def gait3d():
    return load_model(GAIT3D)


def write_trial(folder: Path, ik_step_s: float = 0.01) -> tuple[Path, Path]:
    """A 2 s trial: IK of gait3d's coordinates every ``ik_step_s``, GRF at 1 kHz with one right stance."""
    folder.mkdir(parents=True, exist_ok=True)
    t_ik = np.arange(0.0, 2.0 + 1e-9, ik_step_s)
    names = ["pelvis_tz", "pelvis_tx", *sorted(leg("r") | leg("l"))]
    write_storage(folder / "ik.mot", Table(time=t_ik, labels=names, data=0.01 * np.ones((len(t_ik), len(names))),
                                           in_degrees=False))
    t = np.arange(0.0, 2.0 + 1e-9, 0.001)

    def foot(phase):
        fy = np.clip(800 * np.sin(2 * np.pi * (t - phase) / 1.2), 0, None)
        return np.stack([0 * t, fy, 0 * t], 1), np.zeros((len(t), 3)), np.zeros((len(t), 3))

    write_storage(folder / "grf.mot", grf_table(t, {"right": foot(0.2), "left": foot(0.8)}))
    return folder / "ik.mot", folder / "grf.mot"


BASE = f"""\
model: {GAIT3D}
participant:
  mass_kg: 70
  height_m: 1.75
  affected_side: right
trial:
  ik: ik.mot
  grf: grf.mot
mesh:
  interval_s: 0.01
transcription: trapezoidal
goals:
  tracking:
    - name: legs
      coordinates: ["leg_{{affected}}"]
      weight: 100
  effort:
    weight: 10
    factors:
      "knee_adduction_{{affected}}": 100
design_space:
  knee_alignment: free
bounds:
  relative_to_data:
    "knee_adduction_{{affected}}": {{lower_deg: -10, upper_deg: 10}}
"""


def write_problem(folder: Path, text: str = BASE, name: str = "problem.yaml") -> Path:
    write_trial(folder)
    (folder / name).write_text(text, encoding="utf-8")
    return folder / name


def gupta_overrides(tmp_path: Path) -> list[str]:
    ik, grf = write_trial(tmp_path / "data")
    return [f"model={GAIT3D}", f"trial.ik={ik}", f"trial.grf={grf}", "trial.mapping=r=right,l=left"]


# --- the Gupta 2022 problem ------------------------------------------------------------------------------------

def test_gupta_file_resolves_to_method_md_numbers(tmp_path, gait3d):
    p = resolve(load_problem(GUPTA, gupta_overrides(tmp_path)), gait3d)
    assert (p.mass_kg, p.height_m, p.affected_side) == (72.8, 1.70, "right")
    assert p.window == Window(stance=0, before_s=0.050, after_s=0.040)
    assert p.mesh_interval_s == 0.010 and p.transcription == "trapezoidal"
    groups = {g.weight: g for g in p.goal("tracking").groups}
    assert sorted(groups) == [100, 500, 1000]
    assert set(groups[1000].coordinates) == PELVIS
    assert set(groups[500].coordinates) == TRUNK | leg("l")
    assert set(groups[100].coordinates) == leg("r")
    assert all(g.velocity_factor == pytest.approx(1 / 5) for g in p.goal("tracking").groups)
    assert p.goal("effort") == Effort(weight=10, factors={"knee_adduction_r": 100, "knee_angle_r": "kfm_rule"})
    knee = [b for b in p.coordinate_bounds if b.coordinate == "knee_adduction_r"]
    assert len(knee) == 1 and knee[0].relative
    assert (knee[0].lower, knee[0].upper) == pytest.approx((-10 * math.pi / 180, 10 * math.pi / 180))
    assert p.zero_initial_excitations == ("knee_adduction_r",)
    assert (p.initial_states, p.initial_excitations) == ("data", "inverse_dynamics")
    assert p.event_threshold_n == 20.0
    # the file's own choices for the RCNL trial (not method.md's): 10 Hz on provider-filtered IK, the documented belt
    assert (p.filter.cutoff_hz, p.filter.order, p.belt_velocity) == (10.0, 4, (-1.2, 0.0, 0.0))
    assert p.resolved and p.name == "gupta2022_kam_reduction"


def test_gupta_file_left_affected_swaps_the_groups(tmp_path, gait3d):
    p = resolve(load_problem(GUPTA, gupta_overrides(tmp_path) + ["participant.affected_side=left"]), gait3d)
    assert {g.weight: set(g.coordinates) for g in p.goal("tracking").groups}[100] == leg("l")
    assert {g.weight: set(g.coordinates) for g in p.goal("tracking").groups}[500] == TRUNK | leg("r")
    assert set(p.goal("effort").factors) == {"knee_adduction_l", "knee_angle_l"}
    assert p.zero_initial_excitations == ("knee_adduction_l",)


def test_gupta_file_on_the_rcnl_patient(shared_data, gait3d):
    folder = shared_data / "rcnl_knee_oa"
    p = load_problem(GUPTA)
    assert Path(p.model).resolve() == (folder / "models" / "Full_Body_Walking_Model-Post_JMP.osim").resolve()
    assert Path(p.ik).resolve() == (folder / "experimental" / "Trial12_Gait_IK_results_filtered.mot").resolve()
    assert Path(p.grf).resolve() == (folder / "experimental" / "Trial12_Gait_forces_filtered.mot").resolve()
    assert p.mapping == {"2": "right", "1": "left"}
    assert p.import_options == {"add_knee_dofs": True, "contact": "falisse2019"}
    p = resolve(p, gait3d)
    trial = load_problem_trial(p)
    t0, t1 = check_against_trial(p, trial)
    right = trial.foot("right")
    hs, to = threshold_events(right.time, right.force[:, 1], 20.0)
    assert t0 == pytest.approx(hs[0] - 0.050, abs=1e-3) and t1 == pytest.approx(to[to > hs[0]][0] + 0.040, abs=1e-3)


# --- overrides, paths, outputs ---------------------------------------------------------------------------------

@pytest.mark.solve
def test_set_overrides_any_field_with_yaml_values(tmp_path, monkeypatch):
    path = write_problem(tmp_path / "p")
    other = tmp_path / "elsewhere"
    write_trial(other)
    monkeypatch.chdir(tmp_path)
    p = load_problem(path, ["mesh.interval_s=0.02", "participant.affected_side=left", "trial.filter.cutoff_hz=null",
                            "goals.tracking[0].weight=250", "trial.mapping=r=left,l=right",
                            "trial.ik=elsewhere/ik.mot", "solver.ipopt.linear_solver=ma57", "window.start_s=0.5",
                            "window.end_s=1.25"])
    assert p.mesh_interval_s == 0.02 and p.affected_side == "left" and p.filter.cutoff_hz is None
    assert p.goal("tracking").groups[0].weight == 250 and p.mapping == {"r": "left", "l": "right"}
    assert Path(p.ik).resolve() == (other / "ik.mot").resolve()  # --set paths are relative to the working directory
    assert Path(p.grf).resolve() == (tmp_path / "p" / "grf.mot").resolve()
    assert p.solver["linear_solver"] == "ma57" and p.window == Window(start=0.5, end=1.25)


@pytest.mark.solve
def test_yaml_booleans_reach_ipopt_as_its_yes_and_no(tmp_path):
    """YAML reads ``yes`` as a boolean, and Ipopt's yes/no options take the strings: CasADi's own type check
    fails on True (an assertion from inside nlpsol) unless the file reader hands Ipopt "yes"."""
    p = load_problem(write_problem(tmp_path), ["solver.ipopt.print_timing_statistics=yes",
                                               "solver.ipopt.warm_start_init_point=false"])
    assert p.solver["print_timing_statistics"] == "yes" and p.solver["warm_start_init_point"] == "no"
    x = ca.SX.sym("x")
    ca.nlpsol("s", "ipopt", {"x": x, "f": x ** 2}, {"ipopt": {**p.solver, "print_level": 0, "sb": "yes"},
                                                     "print_time": False})
    with pytest.raises(RuntimeError, match="type mismatch"):  # what the reader protects the user from
        ca.nlpsol("s", "ipopt", {"x": x, "f": x ** 2}, {"ipopt": {"print_timing_statistics": True}})


def test_paths_are_relative_to_the_problem_file_and_never_absolute_in_outputs(tmp_path, monkeypatch):
    write_trial(tmp_path / "data")
    text = BASE.replace("ik: ik.mot", "ik: ../data/ik.mot").replace("grf: grf.mot", "grf: ../data/grf.mot")
    (tmp_path / "problems").mkdir()
    (tmp_path / "problems" / "walk.yaml").write_text(text, encoding="utf-8")
    monkeypatch.chdir(tmp_path / "data")
    p = load_problem("../problems/walk.yaml")
    assert Path(p.ik).resolve() == (tmp_path / "data" / "ik.mot").resolve()
    out = problem_to_dict(p)
    assert (out["ik"], out["grf"], out["problem_file"]) == ("../data/ik.mot", "../data/grf.mot", "walk.yaml")
    assert str(tmp_path) not in json.dumps(out) and "locations" not in out


def test_problem_hash_ignores_the_folder_and_sees_every_change(tmp_path, gait3d):
    first = resolve(load_problem(write_problem(tmp_path / "a")), gait3d)
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    moved = resolve(load_problem(tmp_path / "b" / "problem.yaml"), gait3d)
    assert moved.source != first.source
    assert len(problem_hash(first)) == 64 and problem_hash(moved) == problem_hash(first)
    heavier = resolve(load_problem(tmp_path / "a" / "problem.yaml", ["goals.effort.weight=11"]), gait3d)
    assert problem_hash(heavier) != problem_hash(first)


def test_schema_defaults_agree_with_the_dataclasses(tmp_path):
    text = "\n".join(line for line in BASE.splitlines() if not line.startswith(("mesh", "  interval", "transc")))
    p = load_problem(write_problem(tmp_path, text))
    plain = Problem(model="m", mass_kg=1, height_m=1, affected_side="right", ik="i", grf="g", mapping={})
    for name in ("mesh_interval_s", "transcription", "filter", "event_threshold_n",
                 "window", "initial_states", "initial_excitations", "calibrate_contact",
                 "calibration_max_offset_m", "calibration_regularization"):
        assert getattr(p, name) == getattr(plain, name), name
    assert p.calibration_max_offset_m == (MAX_HORIZONTAL_OFFSET_M, MAX_VERTICAL_OFFSET_M)
    assert p.calibration_regularization == REGULARIZATION  # the problem file's default is the fit's
    assert p.goal("tracking").groups[0].velocity_factor == TrackingGroup("g", (), 1.0).velocity_factor
    assert p.goal("effort").weight == Effort().weight


# --- every kind of mistake: one line naming the file, the line and the field -----------------------------------

def line_of(text: str, marker: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if marker in line)


MISTAKES = {  # kind: (old, new, stage, field, line marker, words the message must contain)
    "unknown key": ("  height_m: 1.75", "  height_m: 1.75\n  weight_kg: 70", "load", "participant.weight_kg",
                    "weight_kg", ["unknown key 'weight_kg'", "allowed keys: mass_kg, height_m, affected_side"]),
    "wrong type": ("weight: 100", "weight: heavy", "load", "goals.tracking[0].weight", "heavy",
                   ["expected a number", "got 'heavy'"]),
    "bad enum": ("transcription: trapezoidal", "transcription: euler", "load", "transcription", "euler",
                 ["trapezoidal, hermite-simpson", "'euler'"]),
    "missing key": ("  height_m: 1.75\n", "", "load", "participant.height_m", "participant:", ["missing", "height_m"]),
    "bad number": ("interval_s: 0.01", "interval_s: -0.01", "load", "mesh.interval_s", "interval_s",
                   ["expected a number > 0", "-0.01"]),
    "missing file": ("ik: ik.mot", "ik: missing.mot", "load", "trial.ik", "missing.mot",
                     ["file not found: missing.mot"]),
    "bad placeholder": ('["leg_{affected}"]', '["leg_{afected}"]', "load", "goals.tracking[0].coordinates[0]",
                        "afected", ["{afected}", "{affected}, {unaffected}"]),
    "duplicate key": ("  mass_kg: 70", "  mass_kg: 70\n  mass_kg: 71", "load", "participant.mass_kg", "mass_kg: 71",
                      ["duplicate key 'mass_kg'"]),
    "unknown coordinate": ('["leg_{affected}"]', '["leg_{affected}", knee_adduction_x]', "resolve",
                           "goals.tracking[0].coordinates[1]", "knee_adduction_x",
                           ["unknown coordinate 'knee_adduction_x'", "knee_adduction_r"]),
    "unknown actuator": ('"knee_adduction_{affected}": 100', "knee_abduction_r: 100", "resolve",
                         "goals.effort.factors.knee_abduction_r", "knee_abduction_r",
                         ["unknown actuator 'knee_abduction_r'", "did you mean"]),
    "pattern matching nothing": ('["leg_{affected}"]', '["leg_{affected}", "arm_*"]', "resolve",
                                 "goals.tracking[0].coordinates[1]", "arm_*",
                                 ["pattern 'arm_*' matches no coordinate"]),
    "overlapping groups": ("      weight: 100", "      weight: 100\n    - coordinates: [knee_angle_r]\n      weight: 5",
                           "resolve", "goals.tracking[1].coordinates", "[knee_angle_r]",
                           ["knee_angle_r", "'legs' and 'group_1'"]),
    "bound outside range": ('relative_to_data:\n    "knee_adduction_{affected}": {lower_deg: -10',
                            'absolute:\n    "knee_adduction_{affected}": {lower_deg: -30',
                            "resolve", "bounds.absolute.knee_adduction_{affected}",
                            "lower_deg", ["outside its range", "knee_adduction_r", "(-30.0°)", "(-20.0°)"]),
    "degrees on a slide": ("relative_to_data:",
                           "absolute:\n    pelvis_ty: {lower_deg: 1, upper_deg: 2}\n  relative_to_data:",
                           "resolve", "bounds.absolute.pelvis_ty", "pelvis_ty", ["pelvis_ty is a slide"]),
    "bad calibration limit": ("mesh:", "contact_calibration: {enabled: true,\n  max_vertical_offset_m: 0}\nmesh:",
                              "load", "contact_calibration.max_vertical_offset_m", "max_vertical_offset_m",
                              ["expected a number > 0", "got 0"]),
    "negative calibration regularization": ("mesh:",
                                            "contact_calibration: {enabled: true,\n  regularization: -1}\nmesh:",
                                            "load", "contact_calibration.regularization", "regularization",
                                            ["expected a number ≥ 0", "got -1"]),
    "non-positive KFM bound": ("relative_to_data:", "knee_flexion_moment_max_pct: 0\n  relative_to_data:", "load",
                               "bounds.knee_flexion_moment_max_pct", "knee_flexion_moment_max_pct",
                               ["expected a number > 0", "got 0"]),
    "unknown Ipopt option": ("mesh:", "solver:\n  ipopt: {mu_stratgy: adaptive}\nmesh:", "load",
                             "solver.ipopt.mu_stratgy", "mu_stratgy", ["Ipopt has no option 'mu_stratgy'"]),
    "Ipopt option of the wrong type": ("mesh:", "solver:\n  ipopt: {acceptable_tol: small}\nmesh:", "load",
                                       "solver.ipopt.acceptable_tol", "acceptable_tol",
                                       ["Ipopt's acceptable_tol does not take 'small'"]),
    "Ipopt setting it does not offer": ("mesh:", "solver:\n  ipopt: {mu_strategy: fast}\nmesh:", "load",
                                        "solver.ipopt.mu_strategy", "mu_strategy",
                                        ["Ipopt rejects mu_strategy = 'fast'"]),
    "mesh finer than data": ("interval_s: 0.01", "interval_s: 0.005", "trial", "mesh.interval_s", "interval_s",
                             ["0.005 s is finer than the IK sampling interval 0.01 s", "≥ 0.01 s"]),
    "window outside data": ("mesh:", "window: {start_s: 1.5,\n  end_s: 2.5}\nmesh:", "trial", "window.end_s", "end_s",
                            ["window 1.5–2.5 s is not inside the data 0–2 s"]),
}


@pytest.mark.solve
@pytest.mark.parametrize("kind", list(MISTAKES))
def test_each_mistake_gives_a_one_line_error_naming_file_line_and_field(kind, tmp_path, gait3d):
    old, new, stage, field, marker, words = MISTAKES[kind]
    assert old in BASE
    text = BASE.replace(old, new, 1)
    path = write_problem(tmp_path, text, "walk.yaml")
    with pytest.raises(ProblemError) as caught:
        problem = load_problem(path)
        if stage != "load":
            problem = resolve(problem, gait3d)
        if stage == "trial":
            check_against_trial(problem, load_problem_trial(problem))
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"walk.yaml: line {line_of(text, marker)}, field '{field}': "), message
    for word in words:
        assert word in message, message


def test_syntax_errors_and_bad_overrides_name_the_line_or_the_set(tmp_path):
    path = write_problem(tmp_path, BASE.replace("  mass_kg: 70", "  mass_kg: [70"), "walk.yaml")
    with pytest.raises(ProblemError, match=r"^walk\.yaml: line \d+: YAML syntax error"):
        load_problem(path)
    path = write_problem(tmp_path)
    with pytest.raises(ProblemError, match=r"^problem\.yaml: --set, field 'goals\.tracking\[0\]\.weight': expected a"):
        load_problem(path, ["goals.tracking[0].weight=heavy"])
    with pytest.raises(ProblemError, match=r"--set: .*expected FIELD=VALUE"):
        load_problem(path, ["mesh.interval_s"])
    with pytest.raises(ProblemError, match=r"--set goals.tracking\[3\].weight: .*has 1 item"):
        load_problem(path, ["goals.tracking[3].weight=1"])
    with pytest.raises(ProblemError, match=r"--set, field 'trial\.grf': file not found: nowhere\.mot \(relative to "
                                           r"the working directory\)"):
        load_problem(path, ["trial.grf=nowhere.mot"])


# --- `collocate schema` ----------------------------------------------------------------------------------------

def _fields(schema: dict, path: str = ""):
    for key, sub in schema.get("properties", {}).items():
        yield f"{path}.{key}".lstrip("."), sub
        yield from _fields(sub, f"{path}.{key}")
    for key in ("items", "additionalProperties"):
        if isinstance(schema.get(key), dict):
            yield from _fields(schema[key], f"{path}[]")
    for sub in schema.get("anyOf", []):
        yield from _fields(sub, path)


def test_schema_command_prints_a_valid_json_schema_that_accepts_the_gupta_file(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    Draft202012Validator.check_schema(schema)
    assert list(Draft202012Validator(schema).iter_errors(yaml.safe_load(GUPTA.read_text()))) == []
    undocumented = [path for path, sub in _fields(schema) if not sub.get("description")]
    assert undocumented == []
    for fixed in ("model", "transcription", "participant", "trial", "mesh"):
        assert fixed in schema["properties"]
    assert {"mass_kg", "height_m", "affected_side"} <= set(schema["properties"]["participant"]["properties"])
    assert {"ik", "grf", "mapping"} <= set(schema["properties"]["trial"]["properties"])
    assert schema["properties"]["participant"]["properties"]["affected_side"]["enum"] == ["right", "left"]
    assert "interval_s" in schema["properties"]["mesh"]["properties"]
    bad = yaml.safe_load(GUPTA.read_text())
    bad["goals"]["tracking"][0]["weight"] = "heavy"
    assert list(Draft202012Validator(schema).iter_errors(bad))


# ---- the new participant's template --------------------------------------------------------------------------

TEMPLATE = ROOT / "problems" / "template.yaml"


def test_the_template_names_the_fields_left_to_fill_in():
    with pytest.raises(ProblemError) as err:
        load_problem(TEMPLATE)
    assert "template.yaml" in str(err.value) and "participant.mass_kg" in str(err.value)


def test_the_template_filled_in_is_the_recommended_problem():
    """problems/template.yaml with the RCNL participant's facts is problems/kam_reduction.yaml, field for field:
    the template cannot drift from the recommended settings."""
    data = ROOT.parent / "shared" / "data" / "rcnl_knee_oa"
    facts = [f"model.path={data / 'models' / 'Full_Body_Walking_Model-Post_JMP.osim'}",
             f"trial.ik={data / 'experimental' / 'Trial12_Gait_IK_results_filtered.mot'}",
             f"trial.grf={data / 'experimental' / 'Trial12_Gait_forces_filtered.mot'}",
             "participant.mass_kg=72.8", "participant.height_m=1.70", "trial.mapping=2=right,1=left",
             "trial.belt_velocity_m_s=[-1.2, 0, 0]", "name=kam_reduction"]
    filled = problem_to_dict(load_problem(TEMPLATE, facts))
    recommended = problem_to_dict(load_problem(ROOT / "problems" / "kam_reduction.yaml"))
    assert {k: v for k, v in filled.items() if k != "problem_file"} == \
        {k: v for k, v in recommended.items() if k != "problem_file"}


# ---- which formulation serves a goal ------------------------------------------------------------------------------

def test_every_goal_names_formulations_the_schema_knows():
    from collocate.problem.goals import GOALS
    from collocate.problem.schema import SCHEMA

    known = set(SCHEMA["properties"]["formulation"]["enum"])
    assert all(g.formulations and set(g.formulations) <= known for g in GOALS)


@pytest.mark.parametrize("setting", ["goals.grf_tracking.weight=10", "goals.torque_tracking.weight=10",
                                     "goals.cop_tracking.weight=1"])
def test_a_goal_the_inverse_formulation_cannot_serve_is_an_error_naming_it(setting):
    key = setting.split(".")[1].split("[")[0]
    with pytest.raises(ProblemError, match=rf"field 'goals\.{key}'.*formulation: inverse cannot serve it"):
        load_problem(ROOT / "problems" / "fregly2007_set1.yaml", [setting])


def test_the_foot_path_goal_serves_the_inverse_formulation():
    problem = load_problem(ROOT / "problems" / "foot_path_inverse.yaml", ["goals.foot_path.weight=2"])
    assert any(g.key == "foot_path" for g in problem.goals)
