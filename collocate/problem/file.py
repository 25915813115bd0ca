"""Problem files: YAML → :class:`~collocate.problem.Problem` in three stages (see ``docs/problem-files.md``).

1. :func:`load_problem` — parse (line numbers from ``yaml.compose`` marks), apply ``--set`` overrides, validate
   against :data:`~collocate.problem.schema.SCHEMA`, resolve paths relative to the problem file, fill defaults.
2. :func:`resolve` — expand coordinate / actuator patterns against a model and check them.
3. :func:`load_problem_trial` — load the trial, checking the participant's mass against its plates and the model;
   :func:`check_against_trial` — check the mesh and the window against the trial data.

Every error is a one-line :class:`ProblemError` naming the file, the line (or the ``--set``) and the field.
"""

from __future__ import annotations

import copy
import difflib
import fnmatch
import math
import os
import re
from dataclasses import replace

import numpy as np
import yaml
from jsonschema import Draft202012Validator

from .bounds import CoordinateBound, KneeFlexionMomentCeiling
from ..conventions import SIDE_SUFFIX
from ..data import load_trial, parse_mapping
from ..data.processing import FilterSpec
from ..errors import DataError, ProblemError, display_path
from ..gait.mass import mass_mismatch
from .goals import goals_from_spec, unserved_goal
from .inverse import InverseSettings
from .ipopt_options import ipopt_option_problem, ipopt_value
from ..model.model import Model, load_model
from ..osim.importer import import_osim
from .description import Problem, Window
from .design_space import DesignSpace
from .schema import PLACEHOLDERS, SCHEMA, SOLVER_KEYS

MODEL_SUFFIXES = (".xml", ".osim")
_VALIDATOR = Draft202012Validator(SCHEMA)
_GLOB = re.compile(r"[*?\[]")
_PLACEHOLDER = re.compile(r"\{[^{}]*\}")
_KNEE_DOF = re.compile(r"knee_(adduction|rotation)_[rl]")  # added to an .osim by model.add_knee_dofs


def coordinate_groups(side: str) -> dict[str, tuple[str, ...]]:
    """Group shorthands → glob patterns; ``side`` is ``r`` or ``l`` (the leg groups exist for both sides)."""
    groups = {"pelvis": ("pelvis_*",), "trunk": ("lumbar_*",)}
    for s in SIDE_SUFFIX.values():
        groups[f"leg_{s}"] = tuple(f"{j}_*_{s}" for j in ("hip", "knee", "ankle", "subtalar"))
    return groups


# --- errors and locations --------------------------------------------------------------------------------------

def _parent(path: str) -> str:
    index = re.search(r"\[\d+\]$", path)
    return path[:index.start()] if index else path.rpartition(".")[0]


def _nearest(locations: dict, path: str):
    """The location (line number, or ``"--set FIELD"``) of ``path`` or of its nearest located parent."""
    while path not in locations and path:
        path = _parent(path)
    return locations.get(path, 1)


def where(locations: dict, path: str) -> str:
    """``"line 12, field 'a.b'"`` (or ``"--set a, field 'a.b'"``) from the nearest located prefix of ``path``."""
    loc = _nearest(locations, path)
    head = f"line {loc}" if isinstance(loc, int) else "--set" if loc == f"--set {path}" else loc
    return f"{head}, field '{path}'" if path else head


def _error(source, locations: dict, path: str, message: str) -> ProblemError:
    return ProblemError(message, source=source, where=where(locations, path))


def problem_error(problem: Problem, path: str, message: str) -> ProblemError:
    """A :class:`ProblemError` about field ``path`` of ``problem``'s file (for later stages, e.g. transcription)."""
    return _error(problem.source, problem.locations, path, message)


def _from_set(locations: dict, path: str) -> bool:
    return not isinstance(_nearest(locations, path), int)


# --- stage 1: parse, override, validate, build ----------------------------------------------------------------

class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats without a dot (``1e-6``), which YAML 1.1 leaves as strings."""


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9][0-9_]*(\.[0-9_]*)?[eE][-+]?[0-9]+$"),
                              list("-+0123456789"))


def _record_lines(node, path: str, locations: dict, source) -> None:
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            child = f"{path}.{key.value}" if path else str(key.value)
            if child in locations:
                raise _error(source, {child: key.start_mark.line + 1}, child,
                             f"duplicate key {key.value!r} (first at line {locations[child]})")
            locations[child] = key.start_mark.line + 1
            _record_lines(value, child, locations, source)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            locations[f"{path}[{i}]"] = item.start_mark.line + 1
            _record_lines(item, f"{path}[{i}]", locations, source)


def _string_keys(value):
    if isinstance(value, dict):
        return {str(k): _string_keys(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_string_keys(v) for v in value]
    return value


def read_yaml(source: str, kind: str, expected: str = "model, participant, trial, ...") -> tuple[dict, dict]:
    """:func:`parse_yaml` of the file ``source``; ``kind`` names it in the error when it cannot be read."""
    try:
        with open(source, encoding="utf-8") as f:
            text = f.read()
    except OSError as exc:
        raise ProblemError(f"cannot read {kind}: {exc.strerror}", source=source) from None
    return parse_yaml(text, source, expected)


def parse_yaml(text: str, source, expected: str = "model, participant, trial, ...") -> tuple[dict, dict]:
    """(document with string keys, {dotted field: line}) of YAML ``text``; errors name ``source`` and the line."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise ProblemError(f"empty file; expected a map with {expected}", source, "line 1")
        locations = {"": node.start_mark.line + 1}
        _record_lines(node, "", locations, source)
        return _string_keys(loader.construct_document(node)), locations
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise ProblemError(f"YAML syntax error: {exc.problem or exc.context}", source,
                           f"line {mark.line + 1}" if mark else None) from None
    except yaml.YAMLError as exc:
        raise ProblemError(f"YAML error: {exc}", source) from None
    finally:
        loader.dispose()


_FIELD = re.compile(r"[^.\[\]=]+(\[\d+\])*(\.[^.\[\]=]+(\[\d+\])*)*")


def _split_field(key: str, source) -> list:
    if not _FIELD.fullmatch(key):
        raise ProblemError(f"bad field {key!r}: expected dotted keys with [index], e.g. goals.tracking[0].weight",
                           source, where=f"--set {key}")
    return [name or int(index) for name, index in re.findall(r"([^.\[\]]+)|\[(\d+)\]", key)]


def check_field(key: str, source=None) -> None:
    """Raise a :class:`ProblemError` naming ``source`` unless ``key`` is a dotted field with [index] (the syntax of
    ``--set``); whether the field exists is checked where it is applied to a problem."""
    _split_field(key, source)


def _set(data: dict, key: str, value, source) -> None:
    """Set ``key`` (dotted, with [index]) in ``data``, creating missing maps on the way."""
    parts, node = _split_field(key, source), data
    for depth, part in enumerate(parts):
        above = _join(parts[:depth]) or "the file"
        if isinstance(part, int) != isinstance(node, list):
            kind = "a list" if isinstance(node, list) else "a map" if isinstance(node, dict) else f"{_show(node)}"
            raise ProblemError(f"cannot set {key}: {above} is {kind}", source, where=f"--set {key}")
        if isinstance(part, int) and part >= len(node):
            raise ProblemError(f"cannot set {key}: {above} has {len(node)} item(s)", source, where=f"--set {key}")
        if depth == len(parts) - 1:
            node[part] = value
        else:
            if isinstance(node, dict) and not isinstance(node.get(part), (dict, list)):
                node[part] = {}
            node = node[part]


def _join(parts) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else p) for i, p in enumerate(parts))


#: fields that are a path or a map with a ``path`` and import options: ``--set FIELD=PATH.osim`` on the map form sets
#: its path and keeps the options (``--set model=my.osim`` keeps ``model.add_knee_dofs``); an MJCF path, to which
#: import options do not apply, replaces the map
PATH_OR_MAP_FIELDS = ("model",)


def apply_overrides(data: dict, overrides, locations: dict, source=None) -> None:
    """Apply ``FIELD=VALUE`` overrides (``--set``) to the parsed file; values are parsed as YAML."""
    for text in overrides:
        key, sep, raw = text.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ProblemError(f"--set {text!r}: expected FIELD=VALUE, e.g. trial.ik=walk.mot", source,
                               where="--set")
        try:
            value = _string_keys(yaml.load(raw, Loader=_Loader)) if raw.strip() else None
        except yaml.YAMLError:
            value = raw
        if key in PATH_OR_MAP_FIELDS and isinstance(value, str) and value.lower().endswith(".osim") \
                and isinstance(data.get(key), dict):
            key = f"{key}.path"
        _set(data, key, value, source)
        for path in [p for p in locations if p == key or p.startswith((key + ".", key + "["))]:
            del locations[path]
        parts = _split_field(key, source)
        for depth in range(1, len(parts) + 1):
            locations.setdefault(_join(parts[:depth]), f"--set {key}")
        locations[key] = f"--set {key}"


_TYPE_WORDS = {"number": "a number", "integer": "an integer", "string": "a string", "object": "a map",
               "array": "a list", "boolean": "true or false", "null": "null"}


def _show(value) -> str:
    if isinstance(value, dict):
        return "a map"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    return repr(value)


def _describe(schema: dict) -> str:
    if "const" in schema:
        return repr(schema["const"])
    if "enum" in schema:
        return "one of " + ", ".join(map(str, schema["enum"]))
    types = schema.get("type", [])
    types = [types] if isinstance(types, str) else types
    words = " or ".join(_TYPE_WORDS[t] for t in types if t != "null") or "a value"
    for key, sign in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤")):
        if key in schema:
            words += f" {sign} {schema[key]:g}"
    return words + (" or null" if "null" in types else "")


def _fits(schema: dict, value) -> bool:
    types = schema.get("type", [])
    types = [types] if isinstance(types, str) else types
    if "const" in schema or "enum" in schema:
        return value in schema.get("enum", [schema.get("const")])
    return any(_VALIDATOR.is_type(value, t) for t in types)


def _explain(err) -> tuple[str, str]:
    """(field path, message) of a jsonschema error."""
    path, v, value = _join(err.absolute_path), err.validator, err.instance
    if v in ("anyOf", "oneOf"):
        fitting = [i for i, b in enumerate(err.validator_value) if _fits(b, value)]
        sub = [c for c in err.context if fitting and c.relative_schema_path[0] == fitting[0]]
        if len(fitting) == 1 and sub:
            return _explain(sub[0])
        return path, f"expected {' or '.join(_describe(b) for b in err.validator_value)}, got {_show(value)}"
    if v == "additionalProperties":
        allowed = list(err.schema.get("properties", {}))
        extra = next(k for k in value if k not in allowed)
        close = difflib.get_close_matches(extra, allowed, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        return _join([*err.absolute_path, extra]), f"unknown key {extra!r}; {hint}allowed keys: {', '.join(allowed)}"
    if v == "required":
        missing = next(k for k in err.validator_value if k not in value)
        doc = err.schema["properties"][missing].get("description", "")
        return _join([*err.absolute_path, missing]), f"missing required key {missing!r} ({doc})"
    if v == "dependentRequired":
        key, needs = next((k, d) for k, d in err.validator_value.items() if k in value and d[0] not in value)
        return _join([*err.absolute_path, key]), f"{key!r} needs {needs[0]!r} as well"
    if v in ("type", "minimum", "exclusiveMinimum", "maximum", "enum", "const"):
        return path, f"expected {_describe(err.schema)}, got {_show(value)}"
    if v == "minItems":
        return path, f"expected at least {err.validator_value} item(s), got none"
    if v in ("minLength", "propertyNames"):
        return path, "expected a non-empty string"
    return path, err.message


def validate_document(data, locations: dict, source, validator=_VALIDATOR) -> None:
    """Raise the first error of ``validator`` (a jsonschema validator; default: the problem schema's) on ``data``,
    by line, missing keys last, as a one-line :class:`ProblemError`."""
    errors = [(e.validator == "required", *_explain(e)) for e in validator.iter_errors(data)]
    if not errors:
        return
    _, path, message = min(errors, key=lambda e: (e[0], _line_number(locations, e[1])))
    more = f" ({len(errors) - 1} more error(s) in the file)" if len(errors) > 1 else ""
    raise _error(source, locations, path, message + more)


def _line_number(locations: dict, path: str) -> int:
    loc = _nearest(locations, path)
    return loc if isinstance(loc, int) else 0


def fill_defaults(schema: dict, data):
    """Fill the schema's ``default`` values into ``data`` (in place, recursively), return ``data``."""
    if isinstance(data, dict):
        for key, sub in schema.get("properties", {}).items():
            if key not in data and "default" in sub:
                data[key] = copy.deepcopy(sub["default"])
            if key in data:
                fill_defaults(sub, data[key])
        extra = schema.get("additionalProperties")
        if isinstance(extra, dict):
            for key in set(data) - set(schema.get("properties", {})):
                fill_defaults(extra, data[key])
    elif isinstance(data, list) and isinstance(schema.get("items"), dict):
        for item in data:
            fill_defaults(schema["items"], item)
    return data


def _belt(value):
    """None (overground), "auto", or a ground-frame velocity tuple (m/s)."""
    if value is None or value == "auto":
        return value
    return tuple(float(v) for v in value)


def _float_or_none(value):
    return None if value is None else float(value)


class _Builder:
    """Turns the validated document into a :class:`Problem` (stage 1), raising errors that name the field."""

    def __init__(self, source: str, locations: dict):
        self.source, self.locations = source, locations
        self.base = os.path.dirname(os.path.abspath(source))

    def error(self, path: str, message: str) -> ProblemError:
        return _error(self.source, self.locations, path, message)

    def path(self, value: str, field: str) -> str:
        from_set = _from_set(self.locations, field)
        full = os.path.normpath(os.path.join(os.getcwd() if from_set else self.base, os.path.expanduser(value)))
        if not os.path.isfile(full):
            relative = "the working directory" if from_set else "the problem file's folder"
            raise self.error(field, f"file not found: {value} (relative to {relative})")
        return full

    def patterns(self, field: str, values) -> tuple[str, ...]:
        for i, text in enumerate(values):
            self.placeholders(f"{field}[{i}]", text)
        return tuple(values)

    def placeholders(self, field: str, text: str) -> str:
        for found in _PLACEHOLDER.findall(text):
            if found not in PLACEHOLDERS:
                raise self.error(field, f"unknown placeholder {found} in {text!r}; allowed: {', '.join(PLACEHOLDERS)}")
        return text

    def model(self, spec) -> tuple[str, dict]:
        spec = {"path": spec} if isinstance(spec, str) else dict(spec)
        field = "model.path" if "model.path" in self.locations else "model"
        path = self.path(spec.pop("path"), field)
        if not path.lower().endswith(MODEL_SUFFIXES):
            raise self.error(field, f"expected an MJCF (.xml) or OpenSim (.osim) file, got {os.path.basename(path)}")
        if spec and not path.lower().endswith(".osim"):
            raise self.error(f"model.{next(iter(spec))}", "import options apply to .osim models only")
        return path, spec

    def mapping(self, spec) -> dict:
        try:
            return parse_mapping(spec) if spec is not None else {}
        except DataError as exc:
            raise self.error("trial.mapping", exc.detail) from None

    def window(self, raw: dict, filled: dict) -> Window:
        if "start_s" not in raw:
            return Window(stance=filled["stance"], before_s=filled["before_s"], after_s=filled["after_s"])
        clash = [k for k in ("stance", "before_s", "after_s") if k in raw]
        if clash:
            raise self.error(f"window.{clash[0]}", "explicit start_s/end_s exclude stance, before_s and after_s")
        if raw["end_s"] <= raw["start_s"]:
            raise self.error("window.end_s", f"end_s {raw['end_s']:g} s must be after start_s {raw['start_s']:g} s")
        return Window(start=float(raw["start_s"]), end=float(raw["end_s"]))

    def bound_value(self, field: str, spec: dict, side: str) -> float:
        given = [k for k in (side, f"{side}_deg") if k in spec]
        if len(given) != 1:
            problem = "not both" if given else "one is required"
            raise self.error(f"{field}.{given[-1]}" if given else field,
                             f"give {side} (rad or m) or {side}_deg (degrees), {problem}")
        value = float(spec[given[0]])
        return math.radians(value) if given[0].endswith("_deg") else value

    def bounds(self, spec: dict) -> tuple:
        found = []
        for kind in ("absolute", "relative_to_data"):
            for pattern, b in spec[kind].items():
                field = f"bounds.{kind}.{pattern}"
                lower, upper = (self.bound_value(field, b, side) for side in ("lower", "upper"))
                if lower >= upper:
                    raise self.error(field, f"lower bound {lower:g} must be below upper bound {upper:g} (rad or m)")
                found.append(CoordinateBound(self.placeholders(field, pattern), lower, upper,
                                             relative=kind != "absolute"))
        if spec["knee_flexion_moment_max_pct"] is not None:
            found.append(KneeFlexionMomentCeiling(float(spec["knee_flexion_moment_max_pct"]),
                                                  spec["knee_flexion_moment_reference"]))
        elif spec["knee_flexion_moment_reference"] != "trial":
            raise self.error("bounds.knee_flexion_moment_reference", "needs bounds.knee_flexion_moment_max_pct")
        return tuple(found)

    def solver(self, spec: dict) -> dict:
        options = {ipopt: spec[key] for key, ipopt in SOLVER_KEYS.items()}
        extra = {name: ipopt_value(value) for name, value in spec["ipopt"].items()}
        for name, value in extra.items():
            if name in options:
                key = next(k for k, v in SOLVER_KEYS.items() if v == name)
                raise self.error(f"solver.ipopt.{name}", f"{name} is set by solver.{key}; give it there")
            problem = ipopt_option_problem(name, value)
            if problem:
                raise self.error(f"solver.ipopt.{name}", problem)
        return {**options, **extra}

    def goals(self, raw: dict, data: dict) -> tuple:
        """The goals; one given in the file (or by ``--set``) that the problem's formulation cannot serve
        (:attr:`Goal.formulations`) is an error naming it."""
        formulation = data["formulation"]
        goal = unserved_goal((raw.get("goals") or {}).keys(), formulation)
        if goal is not None:
            counterpart = goal.counterparts.get(formulation)
            hint = (f"; its own term for it is {counterpart}" if counterpart
                    else "; its cost terms are inverse.weights" if formulation == "inverse" else "")
            raise self.error(f"goals.{goal.key}", f"a goal of the {' and '.join(goal.formulations)} formulation; "
                             f"formulation: {formulation} cannot serve it{hint}")
        return goals_from_spec(data["goals"], self)

    def build(self, raw: dict) -> Problem:
        data = fill_defaults(SCHEMA, copy.deepcopy(raw))
        part, trial = data["participant"], data["trial"]
        model, import_options = self.model(data["model"])
        around = data["bounds"].get("around_data_default")
        return Problem(
            model=model, import_options=import_options, mass_kg=float(part["mass_kg"]),
            height_m=float(part["height_m"]), affected_side=part["affected_side"],
            ik=self.path(trial["ik"], "trial.ik"), grf=self.path(trial["grf"], "trial.grf"),
            mapping=self.mapping(trial.get("mapping")),
            filter=FilterSpec(_float_or_none(trial["filter"]["cutoff_hz"]), int(trial["filter"]["order"])),
            event_threshold_n=float(trial["event_threshold_n"]),
            belt_velocity=_belt(trial.get("belt_velocity_m_s")),
            window=self.window(raw.get("window", {}), data["window"]),
            design_space=DesignSpace.from_spec(data["design_space"]),
            mesh_interval_s=float(data["mesh"]["interval_s"]), transcription=data["transcription"],
            formulation=data["formulation"], inverse=InverseSettings.from_spec(data["inverse"]),
            pelvis_loads=data["dynamics"]["pelvis_loads"],
            goals=self.goals(raw, data),
            calibrate_contact=bool(data["contact_calibration"]["enabled"]),
            calibration_max_offset_m=(float(data["contact_calibration"]["max_horizontal_offset_m"]),
                                      float(data["contact_calibration"]["max_vertical_offset_m"])),
            calibration_regularization=float(data["contact_calibration"]["regularization"]),
            calibration_cop_weight=float(data["contact_calibration"]["cop_weight"]),
            calibration_kinematics_weight=float(data["contact_calibration"]["kinematics_weight"]),
            bounds=self.bounds(data["bounds"]),
            around_data_default=None if around is None else (math.radians(around["rotations_deg"]),
                                                             float(around["translations_m"])),
            initial_states=data["initial_guess"]["states"], initial_excitations=data["initial_guess"]["excitations"],
            zero_initial_excitations=self.patterns("initial_guess.zero_excitations",
                                                   data["initial_guess"]["zero_excitations"]),
            solver=self.solver(data["solver"]), source=os.path.abspath(self.source),
            name=data.get("name") or os.path.splitext(os.path.basename(self.source))[0], locations=self.locations)


def load_problem(path: str | os.PathLike, overrides=()) -> Problem:
    """Stage 1: read a YAML problem file; ``overrides`` are ``"FIELD=VALUE"`` strings (``--set``).

    Paths in the file are relative to the file's folder, paths given by ``--set`` relative to the working
    directory. Coordinate and actuator patterns stay unexpanded until :func:`resolve`.
    """
    source = os.fspath(path)
    data, locations = read_yaml(source, "problem file")
    apply_overrides(data, overrides, locations, source)
    validate_document(data, locations, source)
    return _Builder(source, locations).build(data)


# --- stage 2: expand patterns against a model -------------------------------------------------------------------

class _Names:
    """Expands patterns of one kind (coordinate / actuator) to a model's names, in model order."""

    def __init__(self, problem: Problem, kind: str, names, groups: dict):
        self.problem, self.kind, self.names, self.groups = problem, kind, list(names), groups
        self.sides = {"{affected}": SIDE_SUFFIX[problem.affected_side],
                      "{unaffected}": SIDE_SUFFIX[problem.unaffected_side]}

    def error(self, field: str, message: str) -> ProblemError:
        return problem_error(self.problem, field, message)

    def expand(self, pattern: str, field: str) -> list[str]:
        text = _PLACEHOLDER.sub(lambda m: self.sides.get(m.group(0), m.group(0)), pattern)
        members = self.groups.get(text, (text,))
        hits = [n for n in self.names if any(fnmatch.fnmatchcase(n, m) for m in members)]
        if hits:
            return hits
        shown = repr(pattern) + (f" (= {text!r})" if text != pattern else "")
        model = display_path(self.problem.model)
        if text in self.groups or _GLOB.search(text):
            raise problem_error(self.problem, field, f"pattern {shown} matches no {self.kind} of {model}")
        if _KNEE_DOF.fullmatch(text) and str(self.problem.model).lower().endswith(".osim") \
                and not self.problem.import_options.get("add_knee_dofs"):
            raise problem_error(self.problem, field, f"unknown {self.kind} {shown} in {model}: the .osim has no "
                                f"{text.rsplit('_', 1)[0]} coordinate; it is added on import with "
                                "model.add_knee_dofs: true (--set model.add_knee_dofs=true)")
        close = difflib.get_close_matches(text, self.names, n=3)
        allowed = f"did you mean {', '.join(close)}?" if close else f"{self.kind}s: {', '.join(self.names)}"
        raise problem_error(self.problem, field, f"unknown {self.kind} {shown} in {model}; {allowed}")

    def expand_all(self, patterns, field: str) -> tuple[str, ...]:
        hits = {n for i, p in enumerate(patterns) for n in self.expand(p, f"{field}[{i}]")}
        return tuple(n for n in self.names if n in hits)

    def expand_map(self, mapping: dict, field: str) -> dict:
        owner, out = {}, {}
        for pattern, value in mapping.items():
            for name in self.expand(pattern, f"{field}.{pattern}"):
                if name in owner:
                    raise problem_error(self.problem, f"{field}.{pattern}",
                                        f"{self.kind} {name} is matched by both {owner[name]!r} and {pattern!r}")
                owner[name], out[name] = pattern, value
        return out


def _fmt_bound(value: float, kind: str) -> str:
    return f"{value:.4g} m" if kind == "slide" else f"{value:.4g} rad ({math.degrees(value):.1f}°)"


def _check_bound(problem: Problem, coordinate, bound: CoordinateBound, field: str) -> None:
    if coordinate.kind == "slide" and any(f"{field}.{s}_deg" in problem.locations for s in ("lower", "upper")):
        raise problem_error(problem, field, f"{coordinate.name} is a slide: give lower/upper in m, not in degrees")
    if bound.relative or coordinate.range is None:
        return
    lo, hi = coordinate.range
    if bound.lower < lo - 1e-9 or bound.upper > hi + 1e-9:
        k = coordinate.kind
        raise problem_error(problem, field,
                            f"absolute bound [{_fmt_bound(bound.lower, k)}, {_fmt_bound(bound.upper, k)}]"
                            f" on {coordinate.name} lies outside its range [{_fmt_bound(lo, k)}, {_fmt_bound(hi, k)}] "
                            f"in {display_path(problem.model)}")


def _resolve_bounds(problem: Problem, names: _Names, coordinates: dict) -> tuple:
    out, seen = [], set()
    for bound in problem.bounds:
        if not isinstance(bound, CoordinateBound):
            out.append(bound)
            continue
        field = f"bounds.{'relative_to_data' if bound.relative else 'absolute'}.{bound.coordinate}"
        for name in names.expand(bound.coordinate, field):
            if (name, bound.relative) in seen:
                raise problem_error(problem, field, f"coordinate {name} is bounded twice in the same section")
            seen.add((name, bound.relative))
            resolved = replace(bound, coordinate=name)
            _check_bound(problem, coordinates[name], resolved, field)
            out.append(resolved)
    out += _held_bounds(problem, names, coordinates, seen)
    if problem.around_data_default is not None:
        rotation, translation = problem.around_data_default
        for name, c in coordinates.items():
            if (name, True) not in seen:
                half = translation if c.kind == "slide" else rotation
                out.append(CoordinateBound(name, -half, half, relative=True))
    return tuple(out)


def _held_bounds(problem: Problem, names: _Names, coordinates: dict, seen: set) -> list:
    """The design space's held coordinates as relative bounds (added to ``seen``); a held coordinate with a
    ``bounds.relative_to_data`` entry of its own is an error naming both fields."""
    out, held, space = [], set(), problem.design_space
    explicit = [b.coordinate for b in problem.bounds if isinstance(b, CoordinateBound) and b.relative]
    for pattern, field, required in space.patterns():
        if not required and pattern not in coordinates:
            continue  # the model has no such knee coordinate
        for name in names.expand(pattern, field):
            if name in held:
                continue
            if (name, True) in seen:
                given = next(p for p in explicit if name in names.expand(p, "bounds.relative_to_data"))
                raise problem_error(problem, f"bounds.relative_to_data.{given}",
                                    f"{name} is held by {field} (within ±{math.degrees(space.tolerance_rad):g}° / "
                                    f"±{space.tolerance_m:g} m of the IK), so it takes no bound of its own: free it "
                                    "(design_space.knee_alignment: free, or drop it from design_space.held), or drop "
                                    f"bounds.relative_to_data.{given}")
            held.add(name)
            seen.add((name, True))
            out.append(space.bound(name, coordinates[name].kind))
    return out


def resolve(problem: Problem, model) -> Problem:
    """Stage 2: expand coordinate and actuator patterns against ``model`` (a :class:`collocate.Model`), check
    them (unknown names, patterns matching nothing, overlapping tracking groups, absolute bounds outside the
    coordinate's range) and turn ``around_data_default`` into explicit relative bounds."""
    coordinates = {c.name: c for c in model.coordinates}
    coords = _Names(problem, "coordinate", coordinates, coordinate_groups(SIDE_SUFFIX[problem.affected_side]))
    actuators = _Names(problem, "actuator", [a.name for a in model.actuators], {})
    goals = tuple(g.resolve(coords, actuators) for g in problem.goals)
    zero = actuators.expand_all(problem.zero_initial_excitations, "initial_guess.zero_excitations")
    return replace(problem, goals=goals, bounds=_resolve_bounds(problem, coords, coordinates),
                   zero_initial_excitations=zero, resolved=True)


# --- stage 3: check against the trial ---------------------------------------------------------------------------

def load_problem_model(problem: Problem) -> Model:
    """The problem's model: an MJCF, or an .osim imported with the problem's import options."""
    if str(problem.model).lower().endswith(".osim"):
        return load_model(import_osim(problem.model, **problem.import_options).mjcf, origin=problem.model)
    return load_model(problem.model)


def load_problem_trial(problem: Problem, model: Model | None = None):
    """The :class:`~collocate.data.Trial` of ``problem`` (IK, GRF, mapping, mass, height, event threshold); its
    ``trial.mapping`` checked against the side of the pelvis each plate's CoP lies on
    (:meth:`~collocate.data.Trial.mapping_mismatch`), its ``participant.mass_kg`` against the plates and, given
    ``model``, the model's total mass
    (:func:`collocate.gait.mass.mass_mismatch`): a mass that does not fit is a :class:`ProblemError` at that
    field."""
    trial = load_trial(problem.ik, problem.grf, problem.mapping or None, mass_kg=problem.mass_kg,
                       height_m=problem.height_m, threshold_n=problem.event_threshold_n)
    swapped = trial.mapping_mismatch()
    if swapped:  # before the mass, belt and window checks, which a swapped mapping also fails, less clearly
        raise problem_error(problem, "trial.mapping", f"{swapped}; the CoP implies --set "
                            f"trial.mapping={trial.implied_mapping}")
    mismatch = mass_mismatch(problem.mass_kg, trial, None if model is None else model.total_mass,
                             problem.event_threshold_n, display_path(problem.model))
    if mismatch:
        raise problem_error(problem, "participant.mass_kg", mismatch)
    return trial


def window_times(problem: Problem, trial) -> tuple[float, float]:
    """The window (t0, t1) in s: explicit, or from the affected leg's gait events. When the asked stance has no
    complete window, the error lists the complete stances of both legs with their times and names the settings
    that would work."""
    w = problem.window
    if w.start is not None:
        return float(w.start), float(w.end)
    side, threshold = problem.affected_side, problem.event_threshold_n
    windows = trial.windows(side, threshold, w.before_s, w.after_s)
    if -len(windows) <= w.stance < len(windows):
        return windows[w.stance]
    raise problem_error(problem, "window.stance", _no_window_message(problem, trial))


def _stances_text(trial, side: str, threshold: float) -> str:
    stances = trial.events(side, threshold).stances() if side in trial.feet else []
    return ", ".join(f"{hs:.3f}–{to:.3f} s" for hs, to in stances) or "none"


def _no_window_message(problem: Problem, trial) -> str:
    """Why stance ``window.stance`` of the affected leg has no window, and what would give one."""
    w, side, threshold = problem.window, problem.affected_side, problem.event_threshold_n
    other = problem.unaffected_side
    lo, hi = trial.span
    have = trial.windows(side, threshold, w.before_s, w.after_s)
    text = (f"{side} leg: {len(have)} complete stance window(s) (heel strike − {w.before_s:g} s … toe-off + "
            f"{w.after_s:g} s inside the data {lo:g}–{hi:g} s), window {w.stance} requested. Complete stances "
            f"(vertical GRF > {threshold:g} N): {side} {_stances_text(trial, side, threshold)}; "
            f"{other} {_stances_text(trial, other, threshold)}")
    hints = []
    if have:
        hints.append(f"--set window.stance={len(have) - 1} (the last one)")
    if other in trial.feet and trial.windows(other, threshold, w.before_s, w.after_s):
        hints.append(f"--set participant.affected_side={other}")
    for hs, to in trial.events(side, threshold).stances() if side in trial.feet else []:
        if hs - w.before_s < lo and to + w.after_s <= hi:
            hints.append(f"--set window.before_s={max(0.0, hs - lo):.3f} (the stance starts {hs - lo:.3f} s into "
                         "the data)")
        if to + w.after_s > hi and hs - w.before_s >= lo:
            hints.append(f"--set window.after_s={max(0.0, hi - to):.3f} (the stance ends {hi - to:.3f} s before the "
                         "data)")
    hints.append(f"an explicit window: --set 'window={{start_s: {lo:g}, end_s: {hi:g}}}'")
    return text + ". What would work: " + "; ".join(hints)


def check_against_trial(problem: Problem, trial) -> tuple[float, float]:
    """Stage 3: the mesh is not finer than the IK sampling and the window lies inside the data (coordinates
    missing from the IK data are left to the transcription). Returns the window (t0, t1) in s."""
    time = np.asarray(trial.coordinates.time, float)
    step = float(np.median(np.diff(time)))
    ik = display_path(problem.ik)
    if problem.mesh_interval_s < step * (1 - 1e-6):
        raise problem_error(problem, "mesh.interval_s", f"mesh interval {problem.mesh_interval_s:g} s is finer than "
                            f"the IK sampling interval {step:g} s of {ik}; allowed: ≥ {step:g} s")
    t0, t1 = window_times(problem, trial)
    lo, hi = trial.span
    if t0 < lo - 1e-9 or t1 > hi + 1e-9:
        field = "window.start_s" if t0 < lo - 1e-9 else "window.end_s"
        raise problem_error(problem, field, f"window {t0:g}–{t1:g} s is not inside the data {lo:g}–{hi:g} s of {ik}")
    return t0, t1


def transient_warnings(problem: Problem, trial, start: float, end: float) -> list[str]:
    """Warnings for gait events of the affected leg inside the window [start, end] (s) that lie within one period
    of the filter's cut-off (1/cutoff_hz s) of either end of the IK record: there the filtered kinematics, and the
    knee moments from them, lean on the filter's padding rather than on data."""
    cutoff = problem.filter.cutoff_hz
    if cutoff is None:
        return []
    settle = 1.0 / cutoff
    time = np.asarray(trial.coordinates.time, float)
    ik = display_path(problem.ik)
    events = trial.events(problem.affected_side, problem.event_threshold_n)
    out = []
    for kind, times in (("heel strike", events.heel_strike), ("toe-off", events.toe_off)):
        for t in np.asarray(times, float):
            if not start - 1e-9 <= t <= end + 1e-9:
                continue
            if t - time[0] < settle or time[-1] - t < settle:
                edge = "after the start" if t - time[0] < settle else "before the end"
                gap = t - time[0] if t - time[0] < settle else time[-1] - t
                out.append(f"{problem.affected_side} {kind} at {t:.3f} s is {gap:.3f} s {edge} of {ik}, inside the "
                           f"{cutoff:g} Hz filter's transient ({settle:.3f} s = 1/cut-off): the kinematics and the "
                           "knee moments there lean on the filter's padding (trial.filter, or another stance)")
    return out
