"""The JSON Schema (draft 2020-12) of study files (``docs/studies.md``): participants with their trials, the problem
files applied to every trial, a grid of variants over problem fields, and how the jobs run.

The participant and trial entries reuse the problem schema's own entries (:data:`collocate.problem.schema.SCHEMA`)
for ``model``, ``mass_kg``, ``height_m``, ``affected_side``, ``ik``, ``grf``, ``mapping``, ``filter``,
``event_threshold_n``, ``belt_velocity_m_s`` and ``window``, so a value means in a study what it means in a
problem file. Paths are relative to the study file.
"""

from __future__ import annotations

import copy

from ..problem.schema import SCHEMA as PROBLEM_SCHEMA

EXECUTORS = ("processes", "dask")


def _without_defaults(schema):
    """``schema`` without ``default`` values: a trial that leaves a key out takes it as documented in
    docs/studies.md, not a default filled in here."""
    if isinstance(schema, dict):
        return {k: _without_defaults(v) for k, v in schema.items() if k != "default"}
    if isinstance(schema, list):
        return [_without_defaults(v) for v in schema]
    return schema


_PROBLEM = PROBLEM_SCHEMA["properties"]
_PARTICIPANT = _PROBLEM["participant"]["properties"]
_TRIAL = _PROBLEM["trial"]["properties"]
_NAME = {"type": "string", "minLength": 1, "pattern": "^[A-Za-z0-9_.+-]+$",
         "description": "a name of letters, digits and _ . + - (it names the job's output folder)"}
_SETS = {"type": "array", "items": {"type": "string", "pattern": "^[^=]+=.*$"},
         "description": "FIELD=VALUE overrides of the problem files, as `collocate solve --set` (paths relative to "
                        "the study file)"}

TRIAL = {
    "type": "object", "additionalProperties": False, "required": ["name", "ik", "grf"],
    "description": "one trial of the participant; its settings replace the problem file's trial section",
    "properties": {
        "name": _NAME,
        **_without_defaults({k: copy.deepcopy(_TRIAL[k]) for k in ("ik", "grf", "mapping")}),
        "belt_velocity_m_s": _without_defaults(copy.deepcopy(_TRIAL["belt_velocity_m_s"])),
        "event_threshold_n": _without_defaults(copy.deepcopy(_TRIAL["event_threshold_n"])),
        "filter": _without_defaults(copy.deepcopy(_TRIAL["filter"])),
        "window": _without_defaults(copy.deepcopy(_PROBLEM["window"])),
        "set": _SETS,
    },
}

PARTICIPANT = {
    "type": "object", "additionalProperties": False,
    "required": ["name", "model", "mass_kg", "height_m", "affected_side", "trials"],
    "description": "one participant: model, body mass and height, affected leg, trials",
    "properties": {
        "name": _NAME,
        "model": copy.deepcopy(_PROBLEM["model"]),
        **copy.deepcopy(_PARTICIPANT),
        "trials": {"type": "array", "minItems": 1, "items": TRIAL, "description": "the participant's trials"},
    },
}

SCHEMA: dict = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://collocate.invalid/schema/study.json",
    "title": "collocate study file",
    "description": "Every participant and trial, under one or more problem files and a grid of variants (see "
                   "docs/studies.md). Paths are relative to the study file.",
    "type": "object", "additionalProperties": False, "required": ["participants", "problems"],
    "properties": {
        "name": {"type": "string", "description": "study name (default: the file name without .yaml)"},
        "description": {"type": "string", "description": "free text"},
        "participants": {"type": "array", "minItems": 1, "items": PARTICIPANT,
                         "description": "the participants, each with its trials"},
        "problems": {"type": "array", "minItems": 1, "items": {"type": "string", "minLength": 1},
                     "description": "problem files (collocation) applied to every trial, relative to the study file"},
        "variants": {"type": "object", "default": {},
                     "description": "a grid over problem fields: dotted field (as --set) → list of values; every "
                                    "combination is a job of every trial",
                     "additionalProperties": {"type": "array", "minItems": 1}},
        "set": _SETS,
        "executor": {"enum": list(EXECUTORS), "default": "processes",
                     "description": "processes: a local process pool; dask: a Dask LocalCluster (or the scheduler "
                                    "given by --scheduler)"},
        "workers": {"type": "integer", "minimum": 1, "default": 1,
                    "description": "parallel jobs (--workers overrides)"},
        "simulated_baseline": {"type": "boolean", "default": True,
                               "description": "solve each design's simulated baseline (issue 18; reused across "
                                              "variants that share it)"},
        "warm_start": {"type": "boolean", "default": True,
                       "description": "start each variant of a trial from the previous finished variant's solution"},
    },
}
