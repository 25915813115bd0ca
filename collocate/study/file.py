"""Study files: YAML → :class:`Study` → one :class:`Job` per participant × trial × problem × variant.

A job is a problem file plus ``--set`` overrides, so every setting is checked as in ``collocate solve``. The
overrides, in order: the participant's model, mass, height and affected side; the trial's section, which
*replaces* the problem file's ``trial`` (its IK, GRF and mapping; its belt velocity, or null = overground when
the trial gives none, so a treadmill speed never leaks into another trial; its filter and event threshold, or the
problem file's); the trial's window when it gives one; the study's ``set``; the trial's ``set``; the variant's
fields; the command line's ``--set``. Errors name the study file, the line and the field (one line).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import re
from dataclasses import dataclass, field, replace

import casadi
import mujoco
from jsonschema import Draft202012Validator

from .. import __version__
from ..errors import CollocateError, ProblemError, display_path
from ..problem.description import problem_to_dict, simulated_baseline_problem
from ..problem.file import check_field, fill_defaults, load_problem, read_yaml, validate_document, where
from .schema import SCHEMA

_VALIDATOR = Draft202012Validator(SCHEMA)
#: override fields whose values are paths: relative to the study file in a study, made absolute for the job
PATH_OVERRIDES = ("model", "model.path", "trial.ik", "trial.grf")


@dataclass(frozen=True)
class Job:
    """One solve of a study: ``problem`` (path) with ``overrides`` (``FIELD=VALUE``), its labels, and where it
    comes from in the study file (``field``, e.g. ``participants[0].trials[2]``)."""

    participant: str
    trial: str
    problem: str  # the problem's name (its file name without .yaml)
    problem_path: str
    variant: dict  # dotted problem field → value ({} without variants)
    overrides: tuple
    field: str
    key: str | None = None  # :func:`job_key`; None when the problem does not load (then ``error``)
    baseline_key: str | None = None  # the simulated baseline's key (None: the problem has no knee penalties)
    error: str | None = None

    @property
    def chain(self) -> tuple:
        """Jobs of one chain differ only by their variant (warm starts run along a chain)."""
        return self.participant, self.trial, self.problem

    @property
    def variant_label(self) -> str:
        return ", ".join(f"{k}={json.dumps(v)}" for k, v in self.variant.items())

    @property
    def name(self) -> str:
        """``participant/trial/problem[/variant]`` (for progress lines and errors)."""
        return "/".join([self.participant, self.trial, self.problem] + ([self.variant_label] if self.variant else []))

    def result_dir(self) -> str:
        """The job's output folder relative to the study's output folder: its labels and the start of its key,
        so a job with other inputs never lands on an earlier result."""
        slug = [self.problem] + [_slug(f"{k.rsplit('.', 1)[-1]}-{v}") for k, v in self.variant.items()]
        return "/".join(["jobs", self.participant, self.trial, ".".join(slug) + f".{(self.key or 'none')[:10]}"])


@dataclass(frozen=True)
class Study:
    """A validated study file: paths absolute, defaults filled, the jobs expanded."""

    name: str
    source: str
    jobs: tuple
    executor: str = "processes"
    workers: int = 1
    simulated_baseline: bool = True
    warm_start: bool = True
    participants: tuple = ()  # participant names, in file order
    locations: dict = field(default_factory=dict, compare=False, repr=False)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.+-]+", "_", text.replace("{", "").replace("}", "")).strip("_")


def _flow(value) -> str:
    """A YAML flow value (JSON is YAML) for an override."""
    return json.dumps(value)


def _absolute(base: str, value: str) -> str:
    return os.path.normpath(os.path.join(base, os.path.expanduser(value)))


def absolute_sets(base: str, sets) -> list[str]:
    """Study-file ``set`` entries with path values made absolute (relative to the study file)."""
    out = []
    for text in sets:
        key, _, value = text.partition("=")
        if key.strip() in PATH_OVERRIDES and value.strip() and value.strip() != "null":
            value = _absolute(base, value.strip())
        out.append(f"{key.strip()}={value}")
    return out


def _problem_trial(path: str) -> dict:
    """The ``trial`` section of a problem file as written (for the filter and event threshold a trial keeps)."""
    data, _ = read_yaml(path, "problem file")
    return (data.get("trial") or {}) if isinstance(data, dict) else {}


def _trial_overrides(base: str, participant: dict, trial: dict, problem_trial: dict) -> list[str]:
    model = participant["model"]
    model = (_absolute(base, model) if isinstance(model, str)
             else {**model, "path": _absolute(base, model["path"])})
    section = {"ik": _absolute(base, trial["ik"]), "grf": _absolute(base, trial["grf"]),
               "belt_velocity_m_s": trial.get("belt_velocity_m_s")}
    for key in ("mapping", "filter", "event_threshold_n"):
        if key in trial:
            section[key] = trial[key]
        elif key != "mapping" and key in problem_trial:
            section[key] = problem_trial[key]
    sets = [f"model={_flow(model)}", f"participant.mass_kg={participant['mass_kg']}",
            f"participant.height_m={participant['height_m']}",
            f"participant.affected_side={participant['affected_side']}", f"trial={_flow(section)}"]
    window = trial.get("window", {})
    if "start_s" in window:  # an explicit window replaces the problem's stance window
        sets.append(f"window={_flow(window)}")
    else:  # a stance window keeps the problem's margins unless the trial gives its own
        sets += [f"window.{k}={_flow(v)}" for k, v in window.items()]
    return sets


def trial_overrides(base: str, participant: dict, trial: dict, problem_path: str) -> list[str]:
    """The ``--set`` overrides that put a study file's participant and trial entries (paths relative to ``base``)
    into the problem file ``problem_path``, as a study's job does (the module docstring's first overrides)."""
    return _trial_overrides(base, participant, trial, _problem_trial(problem_path))


def _variants(spec: dict) -> list[dict]:
    fields = list(spec)
    return [dict(zip(fields, values)) for values in itertools.product(*(spec[f] for f in fields))] or [{}]


class _Digests:
    """sha256 of input files, read once each."""

    def __init__(self):
        self.known: dict = {}

    def __call__(self, path: str) -> str:
        if path not in self.known:
            digest = hashlib.sha256()
            with open(path, "rb") as f:
                for block in iter(lambda: f.read(1 << 20), b""):
                    digest.update(block)
            self.known[path] = digest.hexdigest()
        return self.known[path]


VERSIONS = {"collocate": __version__, "casadi": casadi.__version__, "mujoco": mujoco.__version__}


def job_key(problem, digests, simulated_baseline: bool, initial_guess: str | None = None) -> str:
    """sha256 (hex) of what a job's result depends on: the resolved problem (:func:`problem_to_dict`, paths as
    written), the bytes of its model, IK and GRF files, the collocate/casadi/mujoco versions, whether the simulated
    baseline is solved, and the key of the job whose solution is its initial guess (None: the default guess)."""
    data = problem_to_dict(problem)
    data.pop("problem_file")
    payload = {"problem": data, "files": {k: digests(getattr(problem, k)) for k in ("model", "ik", "grf")},
               "versions": VERSIONS, "simulated_baseline": simulated_baseline, "initial_guess": initial_guess}
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _keyed(jobs: list[Job], digests, simulated_baseline: bool, warm_start: bool) -> list[Job]:
    """The jobs with their keys (each variant's key names its chain predecessor's when warm-started)."""
    out, previous = [], {}
    for job in jobs:
        try:
            problem = load_problem(job.problem_path, job.overrides)
        except CollocateError as exc:
            out.append(replace(job, error=str(exc)))
            continue
        guess = previous.get(job.chain) if warm_start else None
        key = job_key(problem, digests, simulated_baseline, guess)
        base = simulated_baseline_problem(problem) if simulated_baseline else None
        base_key = job_key(base, digests, True) if base is not None else None
        out.append(replace(job, key=key, baseline_key=base_key))
        previous[job.chain] = key
    return out


def keyed_jobs(jobs, simulated_baseline: bool = False, warm_start: bool = False) -> list[Job]:
    """``jobs`` with their keys (:func:`job_key`); a job whose problem does not load carries its ``error``."""
    return _keyed(list(jobs), _Digests(), simulated_baseline, warm_start)


def problem_name(path: str) -> str:
    """A problem file's name as it labels jobs (its file name without .yaml)."""
    return _problem_name(path)


def load_study(path: str | os.PathLike, overrides=(), problems=None) -> Study:
    """Read a study file; ``overrides`` (``FIELD=VALUE``, ``collocate study --set``) apply to every job's problem
    (paths relative to the working directory); ``problems`` (``--problem``, paths relative to the working
    directory) replace the file's ``problems``. Problem errors of one job do not stop the study: the job carries
    its ``error``."""
    source = os.fspath(path)
    data, locations = read_yaml(source, "study file", expected="participants, problems, ...")
    validate_document(data, locations, source, _VALIDATOR)
    data = fill_defaults(SCHEMA, data)
    base = os.path.dirname(os.path.abspath(source))
    if problems:
        data["problems"] = [os.path.abspath(p) for p in problems]
        for p in data["problems"]:
            if not os.path.isfile(p):
                raise ProblemError(f"--problem {display_path(p)}: file not found", source)
    problems = []
    for i, name in enumerate(data["problems"]):
        full = _absolute(base, name)
        if not os.path.isfile(full):
            raise ProblemError(f"file not found: {name} (relative to the study file's folder)", source,
                               where(locations, f"problems[{i}]"))
        problems.append(full)
    _check_names(data, locations, source)
    for field_name in data["variants"]:  # a malformed field fails here, once, rather than in every job
        check_field(field_name, source)
    study_sets = absolute_sets(base, data.get("set", []))
    jobs = []
    for p_index, participant in enumerate(data["participants"]):
        for t_index, trial in enumerate(participant["trials"]):
            for problem in problems:
                trial_sets = _trial_overrides(base, participant, trial, _problem_trial(problem))
                trial_sets += study_sets + absolute_sets(base, trial.get("set", []))
                for variant in _variants(data["variants"]):
                    sets = trial_sets + [f"{k}={_flow(v)}" for k, v in variant.items()] + list(overrides)
                    jobs.append(Job(participant["name"], trial["name"], _problem_name(problem), problem, variant,
                                    tuple(sets), f"participants[{p_index}].trials[{t_index}]"))
    jobs = _keyed(jobs, _Digests(), data["simulated_baseline"], data["warm_start"])
    return Study(name=data.get("name") or os.path.splitext(os.path.basename(source))[0], source=os.path.abspath(source),
                 jobs=tuple(jobs), executor=data["executor"], workers=int(data["workers"]),
                 simulated_baseline=data["simulated_baseline"], warm_start=data["warm_start"],
                 participants=tuple(p["name"] for p in data["participants"]), locations=locations)


def _problem_name(path: str) -> str:
    return _slug(os.path.splitext(os.path.basename(path))[0])


def _check_names(data: dict, locations: dict, source: str) -> None:
    """Participant names unique; trial names unique within a participant; problem names unique."""
    seen: dict = {}
    for i, participant in enumerate(data["participants"]):
        if participant["name"] in seen:
            raise ProblemError(f"participant name {participant['name']!r} is used twice (first: participants"
                               f"[{seen[participant['name']]}])", source, where(locations, f"participants[{i}].name"))
        seen[participant["name"]] = i
        trials: dict = {}
        for j, trial in enumerate(participant["trials"]):
            if trial["name"] in trials:
                raise ProblemError(f"trial name {trial['name']!r} is used twice in participant "
                                   f"{participant['name']!r}", source,
                                   where(locations, f"participants[{i}].trials[{j}].name"))
            trials[trial["name"]] = j
    names = [_problem_name(p) for p in data["problems"]]
    for i, name in enumerate(names):
        if names.index(name) != i:
            raise ProblemError(f"two problem files are named {name!r}; rename one (the name labels each job)",
                               source, where(locations, f"problems[{i}]"))
