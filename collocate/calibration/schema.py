"""The JSON Schema (draft 2020-12) of calibration files (``docs/calibration.md``): the inner problem, the weights to
calibrate with their ranges, the participant, the natural → modified pair to calibrate on and the pairs to test on,
and the search's settings. The participant and trial entries are the study schema's
(:mod:`collocate.study.schema`), so a value means here what it means in a study file. Paths are relative to the
calibration file."""

from __future__ import annotations

import copy

from ..study.schema import PARTICIPANT, TRIAL

_PARTICIPANT = copy.deepcopy(PARTICIPANT)
_PARTICIPANT["required"] = [k for k in _PARTICIPANT["required"] if k not in ("name", "trials")]
del _PARTICIPANT["properties"]["trials"]
_PARTICIPANT["properties"]["name"]["description"] = "participant name (labels the inner solves; default participant)"

PAIR = {"type": "object", "additionalProperties": False, "required": ["natural", "modified"],
        "description": "a natural trial and a modified (e.g. toe-out) trial of the participant",
        "properties": {"natural": TRIAL, "modified": TRIAL}}

SEARCH_METHODS = ("surrogate", "lhs")
PREDICTIONS = ("absolute", "change")

SCHEMA: dict = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://collocate.invalid/schema/calibration.json",
    "title": "collocate calibration file",
    "description": "Calibrate cost-function weights of an inner problem on natural → modified pairs, then "
                   "predict the modified gait's KAM peaks of other pairs (paper 000; docs/calibration.md).",
    "type": "object", "additionalProperties": False,
    "required": ["inner_problem", "weights", "participant", "calibrate_on", "test_on"],
    "properties": {
        "name": {"type": "string", "description": "calibration name (default: the file name without .yaml)"},
        "description": {"type": "string", "description": "free text"},
        "inner_problem": {"type": "string", "minLength": 1,
                          "description": "the inner problem file (either formulation), relative to this file; its "
                                         "trial is replaced by each pair's natural trial and its goals.foot_path "
                                         "fitted to the modified trial"},
        "weights": {"type": "object", "minProperties": 1,
                    "description": "dotted problem field (as --set) → [low, high]: the weights to calibrate, "
                                   "searched on a log scale",
                    "propertyNames": {"minLength": 1},
                    "additionalProperties": {"type": "array", "minItems": 2, "maxItems": 2,
                                             "items": {"type": "number", "exclusiveMinimum": 0},
                                             "description": "[low, high], 0 < low < high"}},
        "participant": _PARTICIPANT,
        "calibrate_on": {"oneOf": [PAIR, {"type": "array", "items": PAIR, "minItems": 1,
                                          "description": "several natural → modified pairs, calibrated on "
                                                         "together: E is the sum over the pairs"}],
                         "description": "the natural → modified pair the weights are calibrated on (or a list of "
                                        "pairs: the weights minimise the sum of their errors)"},
        "test_on": {"type": "array", "items": PAIR, "default": [],
                    "description": "more natural → modified pairs, predicted with the calibrated weights"},
        "prediction": {"enum": list(PREDICTIONS), "default": "absolute",
                       "description": "absolute: the inner solution's KAM peaks are the prediction (paper 000); "
                                      "change: the natural trial's measured peaks plus the change the inner problem "
                                      "predicts, the solution toward the modified foot path minus the same problem "
                                      "on the natural trial's own foot path (offsets 0), so that the model's own "
                                      "error on the natural trial cancels; two inner solves per weight sample"},
        "set": {"type": "array", "items": {"type": "string", "pattern": "^[^=]+=.*$"}, "default": [],
                "description": "FIELD=VALUE overrides of the inner problem for every solve (paths relative to "
                               "this file)"},
        "search": {
            "type": "object", "additionalProperties": False, "default": {},
            "description": "how the weights are searched",
            "properties": {
                "method": {"enum": list(SEARCH_METHODS), "default": "surrogate",
                           "description": "surrogate: Latin hypercube, a Gaussian process per KAM peak, its minimum "
                                          "verified by an inner solve and added until the verified error stops "
                                          "improving; lhs: the best of a plain Latin hypercube (no surrogate)"},
                "samples": {"type": "integer", "minimum": 2, "default": 20,
                            "description": "Latin-hypercube samples (for lhs: the whole budget)"},
                "infill_rounds": {"type": "integer", "minimum": 0, "default": 4,
                                  "description": "most rounds of surrogate minima verified by inner solves"},
                "infill_per_round": {"type": "integer", "minimum": 1, "default": 2,
                                     "description": "inner solves per round: the surrogate's minimum, then minima "
                                                    "of more optimistic bounds (mean − k·SD)"},
                "seed": {"type": "integer", "minimum": 0, "default": 0, "description": "random seed"}}},
        "workers": {"type": "integer", "minimum": 1, "default": 2,
                    "description": "parallel inner solves (--workers overrides)"},
    },
}
