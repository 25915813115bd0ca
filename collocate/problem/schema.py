"""The JSON Schema (draft 2020-12) of problem files: the one place that lists every key, its type, units and default.

:func:`collocate.problem.file.load_problem` validates against it and fills its ``default`` values;
``collocate schema`` prints it for editors (e.g. the YAML language server's ``# yaml-language-server: $schema=``).
Field names carry their units (``_s``, ``_kg``, ``_m``, ``_deg``, ``_hz``, ``_n``); ``lower``/``upper`` without a
suffix are in model units (rad for hinges, m for slides). See ``docs/problem-files.md``.
"""

from __future__ import annotations

from ..data.processing import DEFAULT_CUTOFF_HZ, DEFAULT_ORDER
from .description import PELVIS_LOADS
from .design_space import design_space_schema
from .goals import goals_schema
from .inverse import inverse_schema

PLACEHOLDERS = ("{affected}", "{unaffected}")

_ACTUATOR_DOC = ("an actuator name or glob pattern (*, ?, [...]); {affected} and {unaffected} become the "
                 "OpenSim side suffix r or l")


def _obj(description: str, properties: dict, required=(), **extra) -> dict:
    schema = {"type": "object", "description": description, "properties": properties,
              "additionalProperties": False}
    if required:
        schema["required"] = list(required)
    schema.update(extra)
    return schema


def _num(description: str, **extra) -> dict:
    return {"type": "number", "description": description, **extra}


def _str(description: str, **extra) -> dict:
    return {"type": "string", "description": description, **extra}


_MODEL_MAP = _obj("the model with options for importing an OpenSim .osim file", {
    "path": _str("MJCF (.xml) or OpenSim (.osim) file, relative to the problem file"),
    "add_knee_dofs": {"type": "boolean", "description": ".osim only: add knee_adduction/knee_rotation hinges at "
                      "the knee centre (default false)"},
    "contact": {"enum": ["falisse2019", "model"], "description": ".osim only: contact spheres, Falisse 2019 set A "
                "scaled to the foot, or the model's ContactGeometrySet (default falisse2019)"},
    "lock": {"type": "array", "items": {"type": "string"}, "description": ".osim only: coordinates fixed at their "
             "default value (default: the model's locked ones plus arms, wrists and mtp; [] locks nothing)"},
    "free_toes": {"type": "boolean", "description": ".osim only: leave the mtp joints free, with a passive spring "
                  "(25 N·m/rad) and damper (2 N·m·s/rad) as Moco's example3DWalking model, and an actuator "
                  "(default false: locked)"},
}, required=["path"])

_BOUND = _obj("bounds of one coordinate pattern: give lower or lower_deg, and upper or upper_deg", {
    "lower": _num("lower bound in model units (rad for hinges, m for slides)"),
    "upper": _num("upper bound in model units (rad for hinges, m for slides)"),
    "lower_deg": _num("lower bound in degrees (hinges only)"),
    "upper_deg": _num("upper bound in degrees (hinges only)"),
})

SCHEMA: dict = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://collocate.invalid/schema/problem.json",
    "title": "collocate problem file",
    "description": "A direct-collocation tracking problem (see docs/problem-files.md). Paths are relative to the "
                   "problem file; angles are in degrees where the key ends in _deg, otherwise rad; lengths m; "
                   "times s.",
    "type": "object",
    "additionalProperties": False,
    "required": ["model", "participant", "trial"],
    "properties": {
        "name": _str("problem name used in outputs (default: the file name without .yaml)"),
        "description": _str("free text"),
        "model": {"description": "MJCF (.xml) or OpenSim (.osim, imported on the fly) file relative to the problem "
                  "file, or a map with path and import options",
                  "anyOf": [_str("MJCF (.xml) or OpenSim (.osim) file, relative to the problem file"), _MODEL_MAP]},
        "participant": _obj("the participant", {
            "mass_kg": _num("body mass in kg", exclusiveMinimum=0),
            "height_m": _num("body height in m", exclusiveMinimum=0),
            "affected_side": {"enum": ["right", "left"], "description": "the knee-OA affected leg"},
        }, required=["mass_kg", "height_m", "affected_side"]),
        "trial": _obj("the experimental trial", {
            "ik": _str("inverse-kinematics coordinates (.mot/.sto), relative to the problem file"),
            "grf": _str("ground reactions (.mot/.sto or .c3d), relative to the problem file"),
            "mapping": {"description": "force channel → foot, as \"1=right,2=left\" or a map {1: right, 2: left} "
                        "(default: from channel names, else inferred from the centre of pressure)",
                        "anyOf": [_str("CHANNEL=FOOT pairs separated by commas, e.g. 1=right,2=left"),
                                  {"type": "object", "description": "channel → foot",
                                   "additionalProperties": {"enum": ["right", "left", "r", "l"]}}]},
            "filter": _obj("low-pass Butterworth filter of the IK coordinates (zero lag)", {
                "cutoff_hz": {"type": ["number", "null"], "exclusiveMinimum": 0, "default": DEFAULT_CUTOFF_HZ,
                              "description": "cut-off frequency in Hz; null: no filtering"},
                "order": {"type": "integer", "minimum": 1, "default": DEFAULT_ORDER, "description": "filter order"},
            }, default={}),
            "event_threshold_n": _num("vertical ground reaction threshold in N for heel strike / toe-off",
                                      exclusiveMinimum=0, default=20.0),
            "belt_velocity_m_s": {"default": None, "description":
                                  "velocity of the walking surface in m/s, ground frame (treadmill belt), as "
                                  "[vx, vy, vz]; \"auto\": detected from the data (zero overground); "
                                  "null: overground (at rest)",
                                  "anyOf": [{"type": "null"}, {"const": "auto"},
                                            {"type": "array", "items": {"type": "number"}, "minItems": 3,
                                             "maxItems": 3}]},
        }, required=["ik", "grf"]),
        "window": _obj("the time window: a stance of the affected leg (default) or explicit start_s and end_s", {
            "stance": {"type": "integer", "minimum": 0, "default": 0,
                       "description": "which complete stance of the affected leg (0 = first)"},
            "before_s": _num("window start before heel strike, in s", minimum=0, default=0.050),
            "after_s": _num("window end after toe-off, in s", minimum=0, default=0.040),
            "start_s": _num("explicit window start in s of the data's time base (with end_s)"),
            "end_s": _num("explicit window end in s of the data's time base (with start_s)"),
        }, default={}, dependentRequired={"start_s": ["end_s"], "end_s": ["start_s"]}),
        "mesh": _obj("the collocation mesh", {
            "interval_s": _num("mesh interval in s; not finer than the IK sampling interval", exclusiveMinimum=0,
                               default=0.01),
        }, default={}),
        "formulation": {"enum": ["collocation", "inverse"], "default": "collocation",
                        "description": "collocation: paper 004's direct collocation with the contact model; inverse: "
                                       "the inverse-dynamics optimization of papers 002, 001 and 003 (section "
                                       "inverse)"},
        "transcription": {"enum": ["trapezoidal", "hermite-simpson"], "default": "trapezoidal",
                          "description": "collocation scheme"},
        "dynamics": _obj("the simulation's dynamics beyond the model (collocation formulation)", {
            "pelvis_loads": {"enum": list(PELVIS_LOADS), "default": "none",
                             "description": "none: no residual actuators (paper 004), the contact supplies every "
                                            "load on the pelvis; trial_residuals: the pelvis rows of the trial's own "
                                            "inverse dynamics (filtered IK, measured GRF; N on pelvis_tx/ty/tz, "
                                            "ground axes, N·m on the pelvis rotations) applied as known "
                                            "time-varying loads, the same in the design and its simulated "
                                            "baseline, so that the trial itself is a dynamically consistent "
                                            "motion of the simulation (docs/validation.md)"},
        }, default={}),
        "inverse": inverse_schema(),
        "goals": goals_schema(),
        "contact_calibration": _obj("participant-specific contact: before the solve, move each contact sphere "
                                    "(body frame) so that the contact model's vertical force under the trial's IK "
                                    "matches the measured one over the window (not part of paper 004, which names "
                                    "the unpersonalised contact model as a limitation; default off)", {
            "enabled": {"type": "boolean", "default": False, "description": "fit the sphere positions"},
            "max_horizontal_offset_m": _num("largest move along and across the foot (body x, z), in m",
                                            exclusiveMinimum=0, default=0.03),
            "max_vertical_offset_m": _num("largest move normal to the sole (body y), in m", exclusiveMinimum=0,
                                          default=0.04),
            "regularization": _num("λ of the fit's λ·Σ|offset / 1 cm|² term, which pulls every sphere toward its "
                                   "generic position", minimum=0, default=3e-4),
            "cop_weight": _num("weight of the centre-of-pressure misfit under the trial's IK, per (horizontal CoP "
                               "error / 1 cm)², mean over the frames where a foot's measured vertical force "
                               "exceeds 100 N, beside the vertical force's (error / body weight)² (0: vertical "
                               "force only)", minimum=0, default=0.0),
            "kinematics_weight": _num("fit the legs' kinematics with the spheres: every coordinate between the "
                                      "pelvis and a foot may deviate from the IK per frame (within 5°), at this "
                                      "weight per (deviation / 1°)² and (0.02 s × its rate / 1°)², mean over frames "
                                      "and coordinates (0: the IK fixed)", minimum=0, default=0.0),
        }, default={}),
        "design_space": design_space_schema(),
        "bounds": _obj("coordinate bounds, in addition to the model's ranges", {
            "absolute": {"type": "object", "default": {}, "additionalProperties": _BOUND,
                         "description": "coordinate pattern → lower ≤ q ≤ upper (inside the coordinate's range)"},
            "relative_to_data": {"type": "object", "default": {}, "additionalProperties": _BOUND,
                                 "description": "coordinate pattern → lower ≤ q − q_data(t) ≤ upper"},
            "around_data_default": _obj("± around the data for every coordinate not bounded above", {
                "rotations_deg": _num("± in degrees for hinges", minimum=0),
                "translations_m": _num("± in m for slides", minimum=0),
            }, required=["rotations_deg", "translations_m"]),
            "knee_flexion_moment_max_pct": {
                "type": ["number", "null"], "exclusiveMinimum": 0, "default": None,
                "description": "not in paper 004: the affected knee's external flexion moment (N·m) at most this "
                               "percent of the trial's peak, in each half of the stance (e.g. 105); a bound on the "
                               "knee flexion actuator's excitation. null: no bound"},
            "knee_flexion_moment_reference": {
                "enum": ["trial", "simulated_baseline"], "default": "trial",
                "description": "what knee_flexion_moment_max_pct is a percent of: the trial's KFM peaks (its inverse "
                               "dynamics), or the simulated baseline's (the same problem without knee penalties, "
                               "solved first)"},
        }, default={}),
        "initial_guess": _obj("the initial guess", {
            "states": {"enum": ["data", "simulated_baseline"], "default": "data",
                       "description": "data: q from IK, q̇ from a smooth fit (excitations as below); "
                                      "simulated_baseline: the simulated baseline's solution (states and excitations; "
                                      "it is solved first, from the data)"},
            "excitations": {"enum": ["inverse_dynamics", "zero"], "default": "inverse_dynamics",
                            "description": "inverse_dynamics: ID torque / optimal force; zero: all zero"},
            "zero_excitations": {"type": "array", "default": [], "items": _str(_ACTUATOR_DOC, minLength=1),
                                 "description": "actuators whose initial excitation is zero"},
        }, default={}),
        "solver": _obj("Ipopt settings", {
            "tolerance": _num("Ipopt tol (scaled NLP error)", exclusiveMinimum=0, default=1e-4),
            "constraint_tolerance": _num("Ipopt constr_viol_tol (absolute constraint violation)",
                                         exclusiveMinimum=0, default=1e-4),
            "max_iterations": {"type": "integer", "minimum": 1, "default": 3000,
                               "description": "Ipopt max_iter"},
            "ipopt": {"type": "object", "default": {}, "description": "further Ipopt options by their Ipopt name",
                      "additionalProperties": {"type": ["string", "number", "boolean"]}},
        }, default={}),
    },
}

#: Ipopt option names set by the solver section's own keys (they may not be repeated under solver.ipopt)
SOLVER_KEYS = {"tolerance": "tol", "constraint_tolerance": "constr_viol_tol", "max_iterations": "max_iter"}
