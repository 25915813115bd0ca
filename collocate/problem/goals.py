"""Cost terms as objects (as Moco's ``MocoGoal`` or bioptim's objectives): each goal has one job.

A goal is a frozen description with a YAML key under ``goals:`` (its JSON Schema entry is :attr:`Goal.schema`),
a weight, the per-point quantities it reads (:attr:`Goal.needs`), and three pieces the transcription asks for:

* :meth:`Goal.integrand` — its integrand at one collocation point as a CasADi SX expression of the point's
  quantities (:class:`Point`), the goal's reference values at that point and its parameters. It reads the model
  and those inputs only, never the goal's own fields, so that one per-point kernel (and its exact, hand-assembled
  derivatives, compiled or not) serves every problem with the same goal types on the same model;
* :meth:`Goal.parameters` — the numbers behind it (weights per coordinate or actuator, ...), from a
  :class:`GoalContext`;
* :meth:`Goal.reference` — its per-point reference data (the trial's coordinates, forces, ...).

The cost is Σ_goals ∫ integrand dt over the window (the scheme's quadrature). Adding a goal: docs/architecture.md.
Units: SI inside (rad, m, N); every weight multiplies the squared error in the unit its docstring names.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from typing import ClassVar

import casadi as ca
import numpy as np

from ..conventions import COP_MIN_LOAD_N, DEFAULT_EVENT_THRESHOLD_N, FOOT_BODY, GRAVITY, VERTICAL_AXIS
from ..data import load_trial, parse_mapping
from ..data.processing import FilterSpec
from ..gait.cues import trunk_lean_deg
from ..gait.mechanics import lateral_direction
from ..gait.reference import trial_excitations
from ..gait.foot_path import FootOffsets, direction_of, fit_offsets, foot_frames, loaded_side, shifted_path, stance_in


@dataclass(frozen=True)
class Point:
    """The quantities of one collocation point (CasADi SX, unscaled, ground frame): ``q`` (n, rad/m), ``u`` (n,
    per s), ``a`` (n, per s²), ``e`` (na, excitations); per foot (columns in ``Model.feet`` order) the contact
    ``foot_force`` (3 x nfeet, N) and its ``foot_moment`` about the ground origin (3 x nfeet, N·m); ``body_weight``
    (N)."""

    q: object
    u: object
    a: object
    e: object
    foot_force: object
    foot_moment: object
    body_weight: object


@dataclass(frozen=True)
class GoalContext:
    """What a goal may read when it turns into numbers: the model, the reference motion ``reference(times) ->
    (q, u, a)`` (each len(times) × n), the trial (None for a synthetic reference), the body weight (N), the trial's
    peak external knee flexion moment (N·m, None when not computed), ``error(field, message)`` that makes an
    error naming the problem file's field, the problem's event threshold (N of vertical force: a foot is loaded
    above it, ``trial.event_threshold_n``) and its IK filter (``trial.filter``, for a goal that reads another
    trial's kinematics)."""

    model: object
    reference: object
    body_weight_n: float
    trial: object = None
    kfm_peak_nm: float | None = None
    error: object = None
    event_threshold_n: float = DEFAULT_EVENT_THRESHOLD_N
    filter: FilterSpec = FilterSpec()


class Goal:
    """Base of every goal (see the module docstring). Subclasses are frozen dataclasses with a ``weight``."""

    key: ClassVar[str] = ""  # YAML key under goals: and the name of its cost term in summary.json
    needs: ClassVar[tuple[str, ...]] = ()  # Point fields the integrand reads; "trial" when the reference needs one
    schema: ClassVar[dict] = {}
    #: the formulations that serve it (``formulation:`` values); a goal given to another one is an error naming it
    formulations: ClassVar[tuple[str, ...]] = ("collocation",)
    #: formulation -> the field of that formulation's own term for the same quantity (for the error above)
    counterparts: ClassVar[dict] = {}
    weight: float

    @classmethod
    def parameter_count(cls, model) -> int:
        return 0

    @classmethod
    def reference_count(cls, model) -> int:
        return 0

    @classmethod
    def integrand(cls, model, point: Point, ref, par):
        raise NotImplementedError

    def parameters(self, ctx: GoalContext) -> np.ndarray:
        return np.zeros(0)

    def reference(self, ctx: GoalContext, times) -> np.ndarray:
        return np.zeros((len(times), 0))

    @classmethod
    def from_spec(cls, spec: dict, build) -> Goal | None:
        """The goal from its validated, default-filled YAML entry (``build``: the problem-file builder, for
        patterns and errors); None when the entry turns it off."""
        raise NotImplementedError

    def resolve(self, coordinates, actuators) -> Goal:
        """The goal with coordinate / actuator patterns expanded (``coordinates``, ``actuators``: the resolver's
        name expanders, see :mod:`collocate.problem.file`)."""
        return self

    def describe(self) -> str:
        return f"{self.key} (weight {self.weight:g})"


# ---- coordinate tracking ----------------------------------------------------------------------------------------
def _pattern_schema(description: str) -> dict:
    return {"type": "array", "description": description, "minItems": 1, "items": {
        "type": "string", "minLength": 1,
        "description": "a coordinate name, a glob pattern (*, ?, [...]) or a group (pelvis, trunk, leg_r, leg_l); "
                       "{affected} and {unaffected} become the OpenSim side suffix r or l"}}


@dataclass(frozen=True)
class TrackingGroup:
    """Track the data of ``coordinates``: ``weight·(q_exp − q)²`` and ``weight·velocity_factor·(q̇_exp − q̇)²``
    (rad² or m², per s²)."""

    name: str
    coordinates: tuple[str, ...]
    weight: float
    velocity_factor: float = 0.2


@dataclass(frozen=True)
class CoordinateTracking(Goal):
    """Σ_groups Σ_coordinates w·(q_exp − q)² + w·f_v·(q̇_exp − q̇)² (paper 004 Eq. 1; rad², m²)."""

    groups: tuple[TrackingGroup, ...] = ()
    weight: float = 1.0  # the groups carry their own weights

    counterparts: ClassVar[dict] = {"inverse": "inverse.weights.joint_angles"}
    key: ClassVar[str] = "tracking"
    needs: ClassVar[tuple[str, ...]] = ("q", "u")
    schema: ClassVar[dict] = {
        "type": "array", "default": [], "description": "coordinate-tracking groups",
        "items": {"type": "object", "additionalProperties": False, "required": ["coordinates", "weight"],
                  "description": "track the data of some coordinates: weight·(q_exp − q)² + "
                                 "weight·velocity_factor·(q̇_exp − q̇)²",
                  "properties": {
                      "name": {"type": "string", "description": "group name used in reports (default group_<index>)"},
                      "coordinates": _pattern_schema("the tracked coordinates; groups must not overlap"),
                      "weight": {"type": "number", "minimum": 0, "description": "weight of the squared coordinate "
                                 "error (rad² or m², integrated over the window in s)"},
                      "velocity_factor": {"type": "number", "minimum": 0, "default": 0.2,
                                          "description": "velocity weight = weight × velocity_factor (paper 004: "
                                                         "1/5)"}}}}

    @classmethod
    def parameter_count(cls, model):
        return 2 * model.n

    @classmethod
    def reference_count(cls, model):
        return 2 * model.n

    @classmethod
    def integrand(cls, model, point, ref, par):
        n = model.n
        return ca.dot(par[:n], (point.q - ref[:n]) ** 2) + ca.dot(par[n:], (point.u - ref[n:]) ** 2)

    def parameters(self, ctx):
        model = ctx.model
        wq, wu = np.zeros(model.n), np.zeros(model.n)
        for group in self.groups:
            for name in group.coordinates:
                i = model.coordinate_index(name)
                wq[i], wu[i] = group.weight, group.weight * group.velocity_factor
        return np.concatenate([wq, wu])

    def reference(self, ctx, times):
        q, u, _ = ctx.reference(times)
        return np.hstack([q, u])

    @classmethod
    def from_spec(cls, spec, build):
        groups = tuple(TrackingGroup(name=g.get("name", f"group_{i}"), weight=float(g["weight"]),
                                     coordinates=build.patterns(f"goals.tracking[{i}].coordinates", g["coordinates"]),
                                     velocity_factor=float(g["velocity_factor"])) for i, g in enumerate(spec))
        return cls(groups) if groups else None

    def resolve(self, coordinates, actuators):
        groups = tuple(replace(g, coordinates=coordinates.expand_all(g.coordinates, f"goals.tracking[{i}].coordinates"))
                       for i, g in enumerate(self.groups))
        owner = {}
        for i, group in enumerate(groups):
            for name in group.coordinates:
                if name in owner:
                    raise coordinates.error(f"goals.tracking[{i}].coordinates",
                                            f"coordinate {name} is in tracking groups {owner[name]!r} and "
                                            f"{group.name!r}; groups must not overlap")
                owner[name] = group.name
        return replace(self, groups=groups)

    def describe(self):
        return "tracking: " + ", ".join(f"{g.name} (weight {g.weight:g}, velocity × {g.velocity_factor:g}, "
                                        f"{len(g.coordinates)} coordinates)" for g in self.groups)


# ---- ground reactions ---------------------------------------------------------------------------------------
def weight_schema(description: str, unit: str) -> dict:
    """The YAML entry of a goal whose only setting is its weight (default 0 = off)."""
    return {"type": "object", "additionalProperties": False, "default": {}, "description": description,
            "properties": {"weight": {"type": "number", "minimum": 0, "default": 0.0,
                                      "description": f"weight per {unit} (0 = off)"}}}


class WeightedGoal(Goal):
    """A goal whose one parameter is its weight (``par[0]``); off when the weight is 0."""

    @classmethod
    def parameter_count(cls, model):
        return 1

    def parameters(self, ctx):
        return np.array([self.weight])

    @classmethod
    def from_spec(cls, spec, build):
        return cls(float(spec["weight"])) if spec["weight"] else None


GRF_PHASES = ("stance", "double_support")  # where goals.grf_tracking applies (GrfTracking.phase)


@dataclass(frozen=True)
class GrfTracking(WeightedGoal):
    """weight·m(t)·Σ_feet |D·(F_sim − F_measured)|² / (body weight)²: each foot's measured ground reaction force (N,
    ground frame, dimensionless after division by the body weight), D = diag(1, √vertical_factor, 1) (the
    vertical component's squared error × ``vertical_factor``; 0 tracks the shear forces alone); m(t) = 1 over the
    whole window (``phase: stance``) or only where the plates load both feet (``double_support``: each foot's
    vertical force above the problem's event threshold, ``trial.event_threshold_n``), where the weight passes from
    one foot to the other. Not part of paper 004."""

    weight: float = 0.0
    vertical_factor: float = 1.0
    phase: str = "stance"

    key: ClassVar[str] = "grf_tracking"
    needs: ClassVar[tuple[str, ...]] = ("foot_force", "trial")
    schema: ClassVar[dict] = {
        **weight_schema("weight·Σ_feet |F_sim − F_measured|² / (body weight)²: track each foot's measured ground "
                        "reaction force (N, ground frame); not part of paper 004 (default off)",
                        "(force / body weight)²"),
        "properties": {
            **weight_schema("", "(force / body weight)²")["properties"],
            "vertical_factor": {"type": "number", "minimum": 0, "default": 1.0,
                                "description": "factor on the vertical component's squared error (0: the "
                                               "horizontal, shear forces alone; 1: the whole force)"},
            "phase": {"enum": list(GRF_PHASES), "default": "stance",
                      "description": "where the forces are tracked: stance (the whole window) or double_support "
                                     "(only where the plates load both feet: each foot's vertical force above "
                                     "trial.event_threshold_n)"}}}

    @classmethod
    def parameter_count(cls, model):
        return 2

    def parameters(self, ctx):
        return np.array([self.weight, self.vertical_factor])

    @classmethod
    def from_spec(cls, spec, build):
        if not spec["weight"]:
            return None
        return cls(float(spec["weight"]), float(spec["vertical_factor"]), spec["phase"])

    @classmethod
    def reference_count(cls, model):
        return 3 * len(model.feet) + 1

    @classmethod
    def integrand(cls, model, point, ref, par):
        error = (ca.vec(point.foot_force) - ref[:-1]) / point.body_weight
        factor = ca.vertcat(*[par[1] if i % 3 == VERTICAL_AXIS else 1 for i in range(error.numel())])
        return ref[-1] * par[0] * ca.sum1(factor * error ** 2)

    def reference(self, ctx, times):
        reactions = [ctx.trial.ground_reaction(side, times) for side in ctx.model.feet]
        forces = np.stack([r.force for r in reactions], axis=2).reshape(len(times), -1, order="F")
        if self.phase == "double_support":
            loaded = np.all([r.force[:, VERTICAL_AXIS] > ctx.event_threshold_n for r in reactions], axis=0)
        else:
            loaded = np.ones(len(times), bool)
        return np.column_stack([forces, loaded.astype(float)])

    def describe(self):
        extra = ([] if self.vertical_factor == 1.0 else [f"vertical × {self.vertical_factor:g}"]) + \
                ([] if self.phase == "stance" else [f"{self.phase.replace('_', ' ')} only"])
        if not extra:
            return super().describe()
        return f"{self.key} (weight {self.weight:g}; {'; '.join(extra)})"


def _loaded_cop_misfit(point: Point, k: int, cx, cz):
    """|F_y·(c_sim − c)|² (N²·m²) of foot ``k`` against the floor point (cx, cz) (m, ground frame), from the
    foot's moment about the ground origin: F_y·c_sim = (M_z, 0, −M_x) on the floor y = 0."""
    moment, fy = point.foot_moment[:, k], point.foot_force[VERTICAL_AXIS, k]
    return (moment[2] - fy * cx) ** 2 + (-moment[0] - fy * cz) ** 2


def _measured_cop(trial, side: str, times) -> tuple[np.ndarray, np.ndarray]:
    """(CoP (N, 3) m, ground frame, 0 where unloaded; ρ (N,) = 1/F_y² in 1/N² where the plate under ``side``
    carries more than :data:`COP_MIN_LOAD_N` and the CoP is defined, else 0) of the trial at ``times`` (s). A time
    between an unloaded sample (CoP nan) and a loaded one has a resampled force but no CoP: unloaded here."""
    measured = trial.ground_reaction(side, times)
    fy = measured.force[:, VERTICAL_AXIS]
    loaded = (fy > COP_MIN_LOAD_N) & np.isfinite(measured.cop).all(axis=1)
    cop = np.where(loaded[:, None], measured.cop, 0.0)
    return cop, np.where(loaded, 1.0 / np.where(loaded, fy, 1.0) ** 2, 0.0)


@dataclass(frozen=True)
class CopTracking(WeightedGoal):
    """weight·Σ_feet ρ·|F_y,sim·(c_sim − c_meas)|² (m²): each foot's centre of pressure on the floor, simulated
    against the plates', with ρ = 1/F_y,meas² where the measured vertical force exceeds :data:`COP_MIN_LOAD_N` (else
    0). Multiplying by the simulated load keeps it smooth where a foot unloads (F_y·c follows from the foot's
    moment: F_y·c = (M_z, 0, −M_x) on the floor y = 0); where the simulated load matches the measured one it is the
    squared horizontal CoP distance in m², the same in the foot's frame as in the ground frame (a rotation keeps
    lengths). Not part of paper 004 (Moco users ask for it: opensim-core #3688, #3900)."""

    weight: float = 0.0

    key: ClassVar[str] = "cop_tracking"
    needs: ClassVar[tuple[str, ...]] = ("foot_force", "foot_moment", "trial")
    schema: ClassVar[dict] = weight_schema("weight·Σ_feet |CoP_sim − CoP_measured|² (m², horizontal) where the "
                                           f"measured vertical force exceeds {COP_MIN_LOAD_N:g} N: track each foot's "
                                           "measured centre of pressure; not part of paper 004 (default off)", "m²")

    @classmethod
    def reference_count(cls, model):
        return 3 * len(model.feet)  # per foot: the measured CoP's x and z (m, ground frame), ρ (1/N²)

    @classmethod
    def integrand(cls, model, point, ref, par):
        total = 0
        for k in range(len(model.feet)):
            cx, cz, rho = ref[3 * k], ref[3 * k + 1], ref[3 * k + 2]
            total = total + rho * _loaded_cop_misfit(point, k, cx, cz)
        return par[0] * total

    def reference(self, ctx, times):
        columns = []
        for side in ctx.model.feet:
            cop, rho = _measured_cop(ctx.trial, side, times)
            columns += [cop[:, [0, 2]], rho[:, None]]
        return np.hstack(columns)


@dataclass(frozen=True)
class CopInFootTracking(WeightedGoal):
    """weight·Σ_feet ρ·|F_y,sim·(c_sim − c*)|² (m²): as :class:`CopTracking`, but the target c* is the plates'
    centre of pressure carried with the simulated foot: the measured CoP is expressed in the frame of the trial's
    own foot segment (``calcn``, at the reference coordinates) and moved back to the ground frame with the
    simulated foot, c* = p_sim + R_sim·R_refᵀ·(c_meas − p_ref) (its horizontal x, z). The knee moments depend on
    where the force acts relative to the leg; a ground-frame CoP goal can be met by shifting the whole body over a
    foot whose pressure sits in the wrong place, this one only by putting the pressure where the plates saw it
    under the foot. Not part of paper 004."""

    weight: float = 0.0

    counterparts: ClassVar[dict] = {"inverse": "inverse.weights.center_of_pressure"}
    key: ClassVar[str] = "cop_in_foot_tracking"
    needs: ClassVar[tuple[str, ...]] = ("q", "foot_force", "foot_moment", "trial")
    schema: ClassVar[dict] = weight_schema("weight·Σ_feet |CoP_sim − CoP*|² (m², horizontal) where the measured "
                                           f"vertical force exceeds {COP_MIN_LOAD_N:g} N, CoP* the measured centre "
                                           "of pressure carried with the simulated foot segment (its place under "
                                           "the foot, not on the floor); not part of paper 004 (default off)", "m²")

    @classmethod
    def reference_count(cls, model):
        return 4 * len(model.feet)  # per foot: the measured CoP in the reference foot's frame (m, 3), ρ (1/N²)

    @classmethod
    def integrand(cls, model, point, ref, par):
        origins, rotations, _ = model.kinematics(point.q)
        total = 0
        for k, side in enumerate(model.feet):
            b = model.body_id(FOOT_BODY[side])
            rotation = ca.reshape(rotations[:, b], 3, 3).T  # ground←foot (the kinematics are row-major)
            target = origins[:, b] + ca.mtimes(rotation, ref[4 * k:4 * k + 3])
            total = total + ref[4 * k + 3] * _loaded_cop_misfit(point, k, target[0], target[2])
        return par[0] * total

    def reference(self, ctx, times):
        q = ctx.reference(times)[0]
        columns = []
        for side in ctx.model.feet:
            cop, rho = _measured_cop(ctx.trial, side, times)
            origins, rotations = foot_frames(ctx.model, q, side)
            in_foot = np.einsum("nji,nj->ni", rotations, cop - origins)  # R_refᵀ (c − p_ref), foot frame
            columns += [np.where(rho[:, None] > 0, in_foot, 0.0), rho[:, None]]
        return np.hstack(columns)


# ---- effort -------------------------------------------------------------------------------------------------
KFM_RULE = "kfm_rule"
KFM_RULE_REFERENCE_NM = 100.0  # N·m: paper 004's f_fe = (100 N·m / peak KFM)²


@dataclass(frozen=True)
class Effort(Goal):
    """``weight·factor_a·e_a²`` for every actuator a (excitation e, dimensionless). ``factors`` maps actuator name
    → a number or ``"kfm_rule"``: ``(100 N·m / peak KFM)²`` with the trial's peak external knee flexion moment
    (N·m, paper 004)."""

    weight: float = 10.0
    factors: dict = field(default_factory=dict)

    key: ClassVar[str] = "effort"
    needs: ClassVar[tuple[str, ...]] = ("e",)
    schema: ClassVar[dict] = {
        "type": "object", "additionalProperties": False, "default": {},
        "description": "weight·factor_a·e_a² for every actuator a (excitation e in [−1, 1])",
        "properties": {
            "weight": {"type": "number", "minimum": 0, "default": 10.0, "description": "effort weight for every "
                       "actuator"},
            "factors": {"type": "object", "default": {}, "propertyNames": {"minLength": 1},
                        "description": "actuator pattern → factor multiplying the weight (default 1); "
                                       "\"kfm_rule\" = (100 N·m / peak external knee flexion moment in N·m)²",
                        "additionalProperties": {"anyOf": [
                            {"type": "number", "minimum": 0, "description": "factor"},
                            {"const": KFM_RULE, "description": "(100 N·m / peak KFM in N·m)², paper 004"}]}}}}

    @property
    def uses_kfm_rule(self) -> bool:
        return KFM_RULE in self.factors.values()

    @classmethod
    def parameter_count(cls, model):
        return len(model.actuators)

    @classmethod
    def integrand(cls, model, point, ref, par):
        return ca.dot(par, point.e ** 2)

    def parameters(self, ctx):
        if self.uses_kfm_rule and not (ctx.kfm_peak_nm is not None and ctx.kfm_peak_nm > 0):
            raise ctx.error("goals.effort.factors", f"the trial's peak external knee flexion moment is "
                            f"{ctx.kfm_peak_nm:.3g} N·m; the kfm_rule needs a positive peak")
        weights = []
        for a in ctx.model.actuators:
            factor = self.factors.get(a.name, 1.0)
            if factor == KFM_RULE:
                factor = (KFM_RULE_REFERENCE_NM / ctx.kfm_peak_nm) ** 2
            weights.append(self.weight * float(factor))
        return np.asarray(weights)

    @classmethod
    def from_spec(cls, spec, build):
        factors = {build.placeholders(f"goals.effort.factors.{k}", k): (v if v == KFM_RULE else float(v))
                   for k, v in spec["factors"].items()}
        return cls(weight=float(spec["weight"]), factors=factors)

    def resolve(self, coordinates, actuators):
        return replace(self, factors=actuators.expand_map(self.factors, "goals.effort.factors"))

    def describe(self):
        factors = ", ".join(f"{k} × {v if isinstance(v, str) else format(v, 'g')}" for k, v in self.factors.items())
        return f"effort (weight {self.weight:g}{'; ' + factors if factors else ''})"


@dataclass(frozen=True)
class TorqueTracking(Goal):
    """``weight·Σ_a (e_a − e_a,trial)²`` over the tracked actuators a (excitations, dimensionless): each actuator's
    excitation toward the trial's own, e_trial = the trial's inverse-dynamics generalized force at the actuator's
    coordinate (its filtered IK with its measured ground reactions, N·m or N) / the actuator's optimal force. Paper
    002's "change of control torques from nominal" (hip, knee flexion and ankle torques) as a collocation goal:
    where the feet share the load (double support) the split of the body's weight between them is statically
    indeterminate, and without it the effort goal decides the split. ``actuators`` minus ``exclude`` (patterns) are
    tracked. Not part of paper 004 (default off)."""

    weight: float = 0.0
    actuators: tuple[str, ...] = ("*",)
    exclude: tuple[str, ...] = ()

    counterparts: ClassVar[dict] = {"inverse": "inverse.weights.control_torques"}
    key: ClassVar[str] = "torque_tracking"
    needs: ClassVar[tuple[str, ...]] = ("e", "trial")
    schema: ClassVar[dict] = {
        "type": "object", "additionalProperties": False, "default": {},
        "description": "weight·Σ_a (e_a − e_a,trial)²: track the trial's inverse-dynamics torques (/ optimal force) "
                       "with the actuators' excitations; not part of paper 004 (default off)",
        "properties": {
            "weight": {"type": "number", "minimum": 0, "default": 0.0,
                       "description": "weight per excitation² (torque error / optimal force, squared); 0 = off"},
            "actuators": {"type": "array", "minItems": 1, "default": ["*"],
                          "description": "the tracked actuators: names or glob patterns; {affected} and "
                                         "{unaffected} become the OpenSim side suffix r or l (default: all)",
                          "items": {"type": "string", "minLength": 1}},
            "exclude": {"type": "array", "default": [],
                        "description": "actuators left out of the tracked ones (names or patterns, as actuators): "
                                       "e.g. the knee adduction a design lowers",
                        "items": {"type": "string", "minLength": 1}}}}

    @classmethod
    def parameter_count(cls, model):
        return len(model.actuators)

    @classmethod
    def reference_count(cls, model):
        return len(model.actuators)

    @classmethod
    def integrand(cls, model, point, ref, par):
        return ca.dot(par, (point.e - ref) ** 2)

    def parameters(self, ctx):
        return np.array([self.weight if a.name in self.actuators else 0.0 for a in ctx.model.actuators])

    def reference(self, ctx, times):
        return trial_excitations(ctx.model, ctx.trial, times, ctx.filter)

    @classmethod
    def from_spec(cls, spec, build):
        if not spec["weight"]:
            return None
        patterns = {key: tuple(build.placeholders(f"goals.torque_tracking.{key}[{i}]", a)
                               for i, a in enumerate(spec[key])) for key in ("actuators", "exclude")}
        return cls(float(spec["weight"]), **patterns)

    def resolve(self, coordinates, actuators):
        left_out = set(actuators.expand_all(self.exclude, "goals.torque_tracking.exclude"))
        tracked = tuple(a for a in actuators.expand_all(self.actuators, "goals.torque_tracking.actuators")
                        if a not in left_out)
        if not tracked:
            raise actuators.error("goals.torque_tracking.exclude", "it leaves no actuator to track")
        return replace(self, actuators=tracked, exclude=())

    def describe(self):
        tracked = ", ".join(self.actuators) if len(self.actuators) <= 4 else f"{len(self.actuators)} actuators"
        left_out = f", not {', '.join(self.exclude)}" if self.exclude else ""
        return f"torque_tracking (weight {self.weight:g}; {tracked}{left_out})"


# ---- foot path ----------------------------------------------------------------------------------------------
#: the foot path's constant offsets as goals.foot_path keys (deg, m, m)
FOOT_PATH_OFFSET_KEYS = ("heading_deg", "mediolateral_m", "anteroposterior_m")
FOOT_PATH_VALUES = 13  # per foot: target origin (3, m), target rotation (9, row-major ground←foot), loaded (1)


@dataclass(frozen=True)
class FootPath(Goal):
    """weight·Σ_feet ρ·(|p − p*|² + ½‖R − R*‖²_F) (m² + rad²): each foot segment's (``calcn``) origin p and
    orientation R in the ground frame, from the model's forward kinematics, toward the trial's own foot path moved
    by constant offsets (:mod:`collocate.gait.foot_path`), where the trial's foot is loaded (ρ = 1 where its
    measured vertical force exceeds the event threshold, ``trial.event_threshold_n``, else 0).
    ½‖R − R*‖²_F = 2(1 − cos θ) ≈ θ² for a rotation θ between them. The offsets are given (``offsets``) or fitted
    to another trial (``offsets_from``: its IK, GRF and channel mapping; least squares over the affected stance, the
    foot loaded through the window's middle)."""

    weight: float = 0.0
    offsets: FootOffsets = FootOffsets()
    offsets_from: tuple | None = None  # (IK path, GRF path, mapping text or None) of the trial the offsets fit

    formulations: ClassVar[tuple[str, ...]] = ("collocation", "inverse")  # inverse: its offsets move the target
    key: ClassVar[str] = "foot_path"
    needs: ClassVar[tuple[str, ...]] = ("q", "trial")
    schema: ClassVar[dict] = {
        "type": "object", "additionalProperties": False, "default": {},
        "description": "weight·Σ_feet (|p − p*|² + ½‖R − R*‖²_F) where the trial's foot is loaded: track each foot "
                       "segment's position p (m) and orientation R (lab frame) toward the trial's own foot path "
                       "moved by constant offsets (paper 000; default off)",
        "properties": {
            "weight": {"type": "number", "minimum": 0, "default": 0.0,
                       "description": "weight per m² (position) and rad² (orientation); 0 = off"},
            "heading_deg": {"type": "number", "default": 0.0, "description": "rotation of each footfall about "
                            "the vertical through its own mean position, deg; + = toe-out (toes lateral)"},
            "mediolateral_m": {"type": "number", "default": 0.0,
                               "description": "translation of each foot path, m; + = lateral (wider stance)"},
            "anteroposterior_m": {"type": "number", "default": 0.0,
                                  "description": "translation of each foot path, m; + = forward"},
            "offsets_from": {
                "type": "object", "additionalProperties": False, "required": ["ik", "grf"],
                "description": "fit the three offsets by least squares to this trial's foot path (instead of "
                               "giving them); paths relative to the problem file",
                "properties": {"ik": {"type": "string", "minLength": 1, "description": "its IK (.mot/.sto)"},
                               "grf": {"type": "string", "minLength": 1, "description": "its GRF (.mot/.sto/.c3d)"},
                               "mapping": {"type": "string", "minLength": 1, "description": "its force channel → "
                                           "foot mapping (default: the trial section's)"}}}}}

    @classmethod
    def parameter_count(cls, model):
        return 1

    @classmethod
    def reference_count(cls, model):
        return FOOT_PATH_VALUES * len(model.feet)

    @classmethod
    def integrand(cls, model, point, ref, par):
        origins, rotations, _ = model.kinematics(point.q)
        total = 0
        for k, side in enumerate(model.feet):
            b, r = model.body_id(FOOT_BODY[side]), ref[FOOT_PATH_VALUES * k:FOOT_PATH_VALUES * (k + 1)]
            total = total + r[12] * (ca.sumsqr(origins[:, b] - r[0:3]) + 0.5 * ca.sumsqr(rotations[:, b] - r[3:12]))
        return par[0] * total

    def parameters(self, ctx):
        return np.array([self.weight])

    def offsets_for(self, model, trial, body_weight_n: float, times, *, threshold_n: float,
                    spec: FilterSpec) -> FootOffsets:
        """The offsets on ``trial`` over ``times`` (s): given, or fitted to ``offsets_from`` over the stance inside
        ``times`` of the foot loaded through their middle (stances: vertical force above ``threshold_n``, N, the
        problem's ``trial.event_threshold_n``; both trials' IK filtered by ``spec``, its ``trial.filter``)."""
        if self.offsets_from is None:
            return self.offsets
        ik, grf, mapping = self.offsets_from
        other = load_trial(ik, grf, parse_mapping(mapping) if mapping else dict(trial.mapping),
                           mass_kg=body_weight_n / GRAVITY)
        side = loaded_side(trial, times, threshold_n)
        return fit_offsets(model, trial, other, side, stance_in(trial, side, times[0], times[-1], threshold_n),
                           threshold_n, spec)

    def target(self, ctx: GoalContext, times, q) -> dict:
        """Per foot of the model: (origins (N, 3) m, rotations (N, 3, 3), loaded (N,) bool) of the target path over
        ``times``: the foot path of the configurations ``q`` (N × n) moved by the offsets; a foot is loaded where
        its measured vertical force exceeds ``ctx.event_threshold_n`` (N)."""
        model, trial, times = ctx.model, ctx.trial, np.asarray(times, float)
        threshold = ctx.event_threshold_n
        offsets = self.offsets_for(model, trial, ctx.body_weight_n, times, threshold_n=threshold, spec=ctx.filter)
        direction = direction_of(model, times, q, trial, loaded_side(trial, times, threshold))
        out = {}
        for side in model.feet:
            loaded = trial.ground_reaction(side, times).force[:, VERTICAL_AXIS] > threshold
            out[side] = (*shifted_path(*foot_frames(model, q, side), loaded, offsets, side, direction), loaded)
        return out

    def reference(self, ctx, times):
        target = self.target(ctx, times, ctx.reference(times)[0])
        return np.hstack([np.hstack([o, r.reshape(len(times), 9), loaded[:, None].astype(float)])
                          for o, r, loaded in target.values()])

    @classmethod
    def from_spec(cls, spec, build):
        if not spec["weight"]:
            return None
        offsets = FootOffsets(*(float(spec[k]) for k in FOOT_PATH_OFFSET_KEYS))
        source = spec.get("offsets_from")
        if source is None:
            return cls(float(spec["weight"]), offsets)
        given = [k for k in FOOT_PATH_OFFSET_KEYS if f"goals.foot_path.{k}" in build.locations]
        if given:
            raise build.error(f"goals.foot_path.{given[0]}", "give the offsets or offsets_from, not both")
        field = "goals.foot_path.offsets_from"
        return cls(float(spec["weight"]), offsets, (build.path(source["ik"], f"{field}.ik"),
                                                    build.path(source["grf"], f"{field}.grf"), source.get("mapping")))

    def describe(self):
        if self.offsets_from is not None:
            return f"foot_path (weight {self.weight:g}; offsets fitted to {os.path.basename(self.offsets_from[0])})"
        o = self.offsets
        return (f"foot_path (weight {self.weight:g}; heading {o.heading_deg:+g}°, medio-lateral "
                f"{o.mediolateral_m:+g} m, antero-posterior {o.anteroposterior_m:+g} m)")



# ---- trunk lean ------------------------------------------------------------------------------------------------

TRUNK_LEAN_VALUES = 5  # per point: target lean (rad), the stance leg's lateral unit vector (3), loaded (1)


@dataclass(frozen=True)
class TrunkLean(Goal):
    """weight·ρ·(λ − λ*)² (rad²): the trunk's frontal lean λ toward the stance leg (the torso's long axis, body y,
    from the ground's vertical in the plane across the direction of progression, + toward the leg loaded through
    the window's middle; :func:`collocate.gait.cues.trunk_lean_deg`) toward the trial's own lean plus
    ``change_deg``, where that leg is loaded (ρ = 1 above ``trial.event_threshold_n``, else 0). A cue of gait
    retraining (papers 001–004: trunk lean toward the stance leg lowers the KAM)."""

    weight: float = 0.0
    change_deg: float = 0.0

    key: ClassVar[str] = "trunk_lean"
    needs: ClassVar[tuple[str, ...]] = ("q", "trial")
    schema: ClassVar[dict] = {
        "type": "object", "additionalProperties": False, "default": {},
        "description": "weight·(λ − λ_trial − change)² over the stance: the trunk's frontal lean toward the stance "
                       "leg toward the trial's own lean plus a change (a gait-retraining cue; default off)",
        "properties": {
            "weight": {"type": "number", "minimum": 0, "default": 0.0, "description": "weight per rad²; 0 = off"},
            "change_deg": {"type": "number", "minimum": -30, "maximum": 30, "default": 0.0,
                           "description": "the lean asked for, deg, added to the trial's at every point; + = "
                                          "toward the stance leg"}}}

    @classmethod
    def parameter_count(cls, model):
        return 1

    @classmethod
    def reference_count(cls, model):
        return TRUNK_LEAN_VALUES

    @classmethod
    def integrand(cls, model, point, ref, par):
        _, rotations, _ = model.kinematics(point.q)
        axis = rotations[[1, 4, 7], model.body_id("torso")]  # the torso's y axis in the ground frame (row-major R)
        lean = ca.atan2(ca.dot(axis, ref[1:4]), axis[VERTICAL_AXIS])
        return par[0] * ref[4] * (lean - ref[0]) ** 2

    def parameters(self, ctx):
        return np.array([self.weight])

    def reference(self, ctx, times):
        model, trial, times = ctx.model, ctx.trial, np.asarray(times, float)
        q = ctx.reference(times)[0]
        side = loaded_side(trial, times, ctx.event_threshold_n)
        direction = direction_of(model, times, q, trial, side)
        lean = np.radians(trunk_lean_deg(model, q, side, direction) + self.change_deg)
        loaded = trial.ground_reaction(side, times).force[:, VERTICAL_AXIS] > ctx.event_threshold_n
        lateral = np.tile(lateral_direction(direction, side), (times.size, 1))
        return np.column_stack([lean, lateral, loaded.astype(float)])

    @classmethod
    def from_spec(cls, spec, build):
        return cls(float(spec["weight"]), float(spec["change_deg"])) if spec["weight"] else None

    def describe(self):
        return f"trunk_lean (weight {self.weight:g}; {self.change_deg:+g}° toward the stance leg)"


#: every goal, in the order their integrands are summed (the YAML schema's ``goals`` section lists them)
GOALS: tuple[type[Goal], ...] = (CoordinateTracking, GrfTracking, CopTracking, CopInFootTracking, Effort,
                                 TorqueTracking, FootPath, TrunkLean)


def goals_schema() -> dict:
    """The ``goals`` section of the problem-file schema, assembled from :data:`GOALS`."""
    return {"type": "object", "description": "the cost terms, integrated over the window", "default": {},
            "additionalProperties": False, "properties": {g.key: g.schema for g in GOALS}}


def unserved_goal(keys, formulation: str) -> type[Goal] | None:
    """The first goal class among the YAML ``keys`` that ``formulation`` does not serve (None: all served)."""
    return next((g for g in GOALS if g.key in keys and formulation not in g.formulations), None)


def goals_from_spec(spec: dict, build) -> tuple[Goal, ...]:
    """The goals of a validated, default-filled ``goals`` section, in :data:`GOALS` order (goals turned off left
    out)."""
    found = (g.from_spec(spec[g.key], build) for g in GOALS)
    return tuple(g for g in found if g is not None)


def integrand_sizes(model, goal_types) -> tuple[list[int], list[int]]:
    """(reference sizes, parameter sizes) per goal type on ``model``."""
    return [g.reference_count(model) for g in goal_types], [g.parameter_count(model) for g in goal_types]


def split(vector, sizes):
    """``vector`` (SX) cut into consecutive pieces of ``sizes``."""
    return ca.vertsplit(vector, np.cumsum([0, *sizes]).tolist()) if sizes else []


__all__ = ["Point", "GoalContext", "Goal", "TrackingGroup", "CoordinateTracking", "GrfTracking", "CopTracking",
           "CopInFootTracking", "Effort", "TorqueTracking", "FootPath", "TrunkLean", "GOALS", "goals_schema",
           "goals_from_spec", "unserved_goal",
           "COP_MIN_LOAD_N"]
