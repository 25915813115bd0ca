"""Calibration files: YAML → :class:`Calibration` (``docs/calibration.md``).

The inner problem is any problem file; every inner solve replaces its participant and trial by the calibration's
(as a study's job does, :func:`collocate.study.file.trial_overrides`), fits its ``goals.foot_path`` offsets to the
pair's modified trial and sets the weights. Errors name the calibration file, the line and the field (one line).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field

from jsonschema import Draft202012Validator

from ..errors import ProblemError, display_path
from ..problem.file import fill_defaults, load_problem, read_yaml, validate_document, where
from ..problem.goals import FOOT_PATH_OFFSET_KEYS, FootPath
from ..study.file import absolute_sets, trial_overrides
from .schema import SCHEMA

_VALIDATOR = Draft202012Validator(SCHEMA)


@dataclass(frozen=True)
class Pair:
    """A natural trial and a modified trial (study-file trial entries, paths absolute); ``field`` locates it in
    the calibration file (``calibrate_on`` or ``calibrate_on[1]``, ``test_on[1]``)."""

    natural: dict
    modified: dict
    field: str

    @property
    def label(self) -> str:
        return f"{self.natural['name']} → {self.modified['name']}"


@dataclass(frozen=True)
class Calibration:
    """A validated calibration file: paths absolute, defaults filled."""

    name: str
    source: str
    inner_problem: str
    weights: dict  # dotted field → (low, high)
    participant: dict
    calibrate_on: tuple  # the Pairs calibrated on (one, or the file's list)
    test_on: tuple
    sets: tuple
    method: str
    samples: int
    infill_rounds: int
    infill_per_round: int
    seed: int
    workers: int
    prediction: str = "absolute"  # "absolute" | "change" (calibration/schema.py)
    calibrate_on_list: bool = False  # the file gave calibrate_on as a list (calibration.json mirrors it)
    locations: dict = field(default_factory=dict, compare=False, repr=False)

    def error(self, path: str, message: str) -> ProblemError:
        return ProblemError(message, self.source, where(self.locations, path))

    def pair_overrides(self, pair: Pair, trial: dict, own_foot_path: bool = False) -> list[str]:
        """The inner problem's overrides for ``trial`` (one of ``pair``'s) with the foot path fitted to the pair's
        modified trial, or (``own_foot_path``) on the trial's own foot path, every offset 0: the baseline of a
        ``prediction: change`` calibration. The weights come after these."""
        base = os.path.dirname(self.source)
        sets = trial_overrides(base, self.participant, trial, self.inner_problem) + list(self.sets)
        if own_foot_path:
            return sets + [f"goals.foot_path.{key}=0" for key in FOOT_PATH_OFFSET_KEYS]
        modified = pair.modified
        source = {"ik": modified["ik"], "grf": modified["grf"]}
        if "mapping" in modified:
            source["mapping"] = modified["mapping"]
        return sets + [f"goals.foot_path.offsets_from={json.dumps(source)}"]

    def weight_overrides(self, weights: dict) -> list[str]:
        return [f"{k}={json.dumps(v)}" for k, v in weights.items()]

    def load_inner(self, pair: Pair, trial: dict, weights: dict | None = None):
        """The inner problem on ``trial`` of ``pair`` (weights: the problem file's, or ``weights``)."""
        return load_problem(self.inner_problem, self.pair_overrides(pair, trial) + self.weight_overrides(weights or {}))


def _absolute_trial(base: str, trial: dict) -> dict:
    out = dict(trial)
    for key in ("ik", "grf"):
        out[key] = os.path.normpath(os.path.join(base, os.path.expanduser(trial[key])))
    return out


def load_calibration(path: str | os.PathLike) -> Calibration:
    """Read and check a calibration file: its schema, the files it names, the weights' ranges and fields (each
    set on the inner problem at the middle of its range), and that the inner problem has a foot-path goal."""
    source = os.fspath(path)
    data, locations = read_yaml(source, "calibration file", expected="inner_problem, weights, participant, ...")
    validate_document(data, locations, source, _VALIDATOR)
    data = fill_defaults(SCHEMA, data)
    base = os.path.dirname(os.path.abspath(source))

    def fail(path_, message):
        return ProblemError(message, source, where(locations, path_))

    problem = os.path.normpath(os.path.join(base, data["inner_problem"]))
    if not os.path.isfile(problem):
        raise fail("inner_problem", f"file not found: {data['inner_problem']} (relative to the calibration file's "
                                    "folder)")
    listed = isinstance(data["calibrate_on"], list)
    calibrated = ([(f"calibrate_on[{i}]", p) for i, p in enumerate(data["calibrate_on"])] if listed
                  else [("calibrate_on", data["calibrate_on"])])
    pairs, seen = [], {}
    for name, pair in calibrated + [(f"test_on[{i}]", p) for i, p in enumerate(data["test_on"])]:
        trials = {}
        for role in ("natural", "modified"):
            trials[role] = _absolute_trial(base, pair[role])
            for key in ("ik", "grf"):
                if not os.path.isfile(trials[role][key]):
                    raise fail(f"{name}.{role}.{key}", f"file not found: {pair[role][key]} (relative to the "
                                                       "calibration file's folder)")
        if trials["natural"]["name"] == trials["modified"]["name"]:
            raise fail(f"{name}.modified.name", f"the natural and the modified trial are both named "
                                                f"{trials['natural']['name']!r}")
        names = (trials["natural"]["name"], trials["modified"]["name"])
        if names in seen:
            raise fail(f"{name}.modified.name", f"the pair {names[0]} → {names[1]} is {seen[names]} already"
                                                + (": a pair calibrated on is no test" if name.startswith("test")
                                                   and seen[names].startswith("calibrate") else ""))
        seen[names] = name
        pairs.append(Pair(trials["natural"], trials["modified"], name))
    weights = {}
    for key, (low, high) in data["weights"].items():
        if not low < high:
            raise fail(f"weights.{key}", f"expected [low, high] with low < high, got [{low:g}, {high:g}]")
        weights[key] = (float(low), float(high))
    participant = {"name": "participant", **data["participant"]}
    model = participant["model"]
    path_of = model if isinstance(model, str) else model["path"]
    if not os.path.isfile(os.path.join(base, path_of)):
        raise fail("participant.model", f"file not found: {path_of} (relative to the calibration file's folder)")
    cal = Calibration(
        name=data.get("name") or os.path.splitext(os.path.basename(source))[0], source=os.path.abspath(source),
        inner_problem=problem, weights=weights, participant=participant,
        calibrate_on=tuple(pairs[:len(calibrated)]), test_on=tuple(pairs[len(calibrated):]),
        sets=tuple(absolute_sets(base, data["set"])), method=data["search"]["method"],
        samples=int(data["search"]["samples"]), infill_rounds=int(data["search"]["infill_rounds"]),
        infill_per_round=int(data["search"]["infill_per_round"]), seed=int(data["search"]["seed"]),
        workers=int(data["workers"]), prediction=data["prediction"], calibrate_on_list=listed,
        locations=locations)
    _check_inner(cal)
    return cal


def _check_inner(cal: Calibration) -> None:
    """The inner problem loads on the calibration pair with every weight at its range's middle (log scale), and
    has a foot-path goal; a problem error names the calibration field that caused it where it can."""
    middle = {k: math.sqrt(lo * hi) for k, (lo, hi) in cal.weights.items()}
    first = cal.calibrate_on[0]
    for key, value in middle.items():
        try:
            cal.load_inner(first, first.natural, {key: value})
        except ProblemError as exc:
            mine = f"--set {key}" in str(exc.where or "")
            raise cal.error(f"weights.{key}" if mine else "inner_problem",
                            f"{display_path(cal.inner_problem)}: {exc}" if not mine else exc.detail) from None
    problem = cal.load_inner(first, first.natural, middle)
    if not any(isinstance(g, FootPath) for g in problem.goals):
        raise cal.error("inner_problem", f"{display_path(cal.inner_problem)} has no foot-path goal "
                                         "(goals.foot_path.weight is 0): the inner solve would not follow the "
                                         "modified trial's feet")


__all__ = ["Pair", "Calibration", "load_calibration"]
