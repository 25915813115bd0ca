"""The problem description (Moco-style: a plain description; :mod:`collocate.formulations.transcription`
transcribes it).

A :class:`Problem` is what a YAML problem file resolves to (see ``docs/problem-files.md``). Paths are absolute
after resolution; angles are in rad; times in s; weights are dimensionless multipliers of SI squared errors.
Coordinate groups name OpenSim coordinates of the model after the affected side has been resolved.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass, field, replace

from .bounds import CoordinateBound, KneeFlexionMomentCeiling, PathBound
from ..conventions import other_side
from ..data.processing import FilterSpec
from .design_space import DesignSpace
from .goals import Effort, Goal
from .inverse import InverseSettings

#: ``dynamics.pelvis_loads``: "none", no loads on the pelvis but the contact's (paper 004: no residual actuators);
#: "trial_residuals", the pelvis rows of the trial's own inverse dynamics as known loads (N, N·m)
PELVIS_LOADS = ("none", "trial_residuals")


@dataclass(frozen=True)
class Window:
    """The time window: explicit ``start``/``end`` (s), or the ``stance``-th complete stance of the affected leg
    from ``before_s`` before heel strike to ``after_s`` after toe-off."""

    start: float | None = None
    end: float | None = None
    stance: int = 0
    before_s: float = 0.050
    after_s: float = 0.040


@dataclass(frozen=True)
class Problem:
    """A resolved problem: every field validated, paths absolute, defaults filled in."""

    model: str  # MJCF (.xml) or OpenSim (.osim, imported on the fly) path
    mass_kg: float
    height_m: float
    affected_side: str  # "right" | "left"
    ik: str
    grf: str
    mapping: dict  # channel -> "right" | "left"
    filter: FilterSpec = FilterSpec()  # of the IK coordinates before they are tracked and differentiated
    event_threshold_n: float = 20.0
    belt_velocity: tuple | str | None = None  # walking-surface velocity (m/s, ground frame); "auto"; None = at rest
    window: Window = Window()
    design_space: DesignSpace = DesignSpace()  # which coordinates a design may change (held ones: bounds)
    mesh_interval_s: float = 0.01
    transcription: str = "trapezoidal"
    formulation: str = "collocation"  # "collocation" (paper 004) | "inverse" (papers 002, 001, 003)
    pelvis_loads: str = "none"  # PELVIS_LOADS: known loads on the pelvis coordinates besides the contact's
    inverse: InverseSettings = InverseSettings()  # the inverse formulation's settings
    goals: tuple[Goal, ...] = ()  # the cost terms (collocate.problem.goals), summed in this order
    # contact_calibration: fit the spheres' body-frame positions to the trial (not in paper 004; see
    # collocate.model.contact_calibration); largest moves (m) along/across the foot and normal to the sole
    calibrate_contact: bool = False
    calibration_max_offset_m: tuple[float, float] = (0.03, 0.04)  # (horizontal, vertical)
    calibration_regularization: float = 3e-4  # λ per (offset / 1 cm)², pulling each sphere to its generic place
    calibration_cop_weight: float = 0.0  # per (CoP misfit / 1 cm)², beside the vertical GRF's (misfit / BW)²
    calibration_kinematics_weight: float = 0.0  # per (leg deviation from the IK / 1°)²; 0: the IK fixed
    # CoordinateBound and KneeFlexionMomentCeiling objects (collocate.problem.bounds)
    bounds: tuple[PathBound, ...] = ()
    zero_initial_excitations: tuple[str, ...] = ()  # actuators whose initial-guess excitation is 0
    initial_states: str = "data"  # "data": q from IK, q̇ from a smooth fit; "simulated_baseline": its solution
    initial_excitations: str = "inverse_dynamics"  # "inverse_dynamics": ID torque / optimal force; or "zero"
    # ± (rad for hinges, m for slides) around the data for coordinates without a relative bound of their own;
    # problem_file.resolve() turns it into explicit relative entries of ``bounds``
    around_data_default: tuple[float, float] | None = None
    resolved: bool = False  # True once coordinate/actuator patterns are expanded against a model
    import_options: dict = field(default_factory=dict)  # for an .osim model: add_knee_dofs, contact, lock
    solver: dict = field(default_factory=dict)  # Ipopt options (tol, max_iter, linear_solver, ...)
    source: str | None = None  # the problem file
    name: str = "problem"
    # dotted field path of the problem file ("goals.tracking[1].weight") -> line (int) or "--set FIELD" (str)
    locations: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def unaffected_side(self) -> str:
        return other_side(self.affected_side)

    def goal(self, key: str) -> Goal | None:
        """The goal with YAML key ``key`` (``"tracking"``, ``"effort"``, ...), or None when it is off."""
        return next((g for g in self.goals if g.key == key), None)

    @property
    def coordinate_bounds(self) -> tuple[CoordinateBound, ...]:
        return tuple(b for b in self.bounds if isinstance(b, CoordinateBound))

    @property
    def kfm_ceiling(self) -> KneeFlexionMomentCeiling | None:
        """The knee-flexion-moment ceiling (``bounds.knee_flexion_moment_*``), None when off."""
        return next((b for b in self.bounds if isinstance(b, KneeFlexionMomentCeiling)), None)

    @property
    def kfm_max_pct(self) -> float | None:
        """``bounds.knee_flexion_moment_max_pct`` (%), None when off."""
        return None if self.kfm_ceiling is None else self.kfm_ceiling.max_pct


def without_knee_penalties(goals, bounds) -> tuple[tuple, tuple]:
    """(goals, bounds) of the simulated baseline: every effort factor 1 (no knee-adduction factor, no KFM rule)
    and no knee-flexion-moment ceiling; the rest unchanged."""
    goals = tuple(replace(g, factors={}) if isinstance(g, Effort) and g.factors else g for g in goals)
    return goals, tuple(b for b in bounds if not isinstance(b, KneeFlexionMomentCeiling))


def simulated_baseline_problem(problem: Problem) -> Problem | None:
    """The problem of the simulated baseline (:func:`without_knee_penalties`), or None when ``problem`` has no
    knee penalties (it is its own baseline)."""
    goals, bounds = without_knee_penalties(problem.goals, problem.bounds)
    if goals == problem.goals and bounds == problem.bounds:
        return None
    return replace(problem, goals=goals, bounds=bounds)


PATH_FIELDS = ("model", "ik", "grf")


def _shareable_path(path: str, base: str | None) -> str:
    """``path`` relative to ``base`` (the problem file's folder), with ``/``; a bare name without a base."""
    if base is None:
        return os.path.basename(path) if os.path.isabs(path) else path
    try:
        return os.path.relpath(path, base).replace(os.sep, "/")
    except ValueError:  # another drive on Windows
        return os.path.basename(path)


def problem_to_dict(problem: Problem) -> dict:
    """The problem as JSON-ready data for outputs: paths relative to the problem file (never machine-absolute),
    ``problem_file`` = the file's name, no ``locations``."""
    data = asdict(problem)
    data.pop("locations")
    data["goals"] = {g.key: asdict(g) for g in problem.goals}
    data["bounds"] = [{"kind": type(b).__name__, **asdict(b)} for b in problem.bounds]
    source = data.pop("source")
    base = os.path.dirname(source) if source else None
    for key in PATH_FIELDS:
        data[key] = _shareable_path(data[key], base)
    for goal in data["goals"].values():  # a goal's input files (foot_path.offsets_from: IK, GRF, mapping)
        for key, value in goal.items():
            if key.endswith("_from") and value:
                goal[key] = [_shareable_path(v, base) if i < 2 else v for i, v in enumerate(value)]
    data["problem_file"] = os.path.basename(source) if source else None
    return json.loads(json.dumps(data, allow_nan=False))


def problem_hash(problem: Problem) -> str:
    """sha256 (hex) of the canonical JSON of :func:`problem_to_dict` without the problem file's name."""
    data = problem_to_dict(problem)
    data.pop("problem_file")
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
