"""The problem description (Moco-style: a plain description; :mod:`collocate.transcription` transcribes it).

A :class:`Problem` is what a YAML problem file resolves to (see ``docs/problem-files.md``). Paths are absolute
after resolution; angles are in rad; times in s; weights are dimensionless multipliers of SI squared errors.
Coordinate groups name OpenSim coordinates of the model after the affected side has been resolved.
"""

from __future__ import annotations

from dataclasses import dataclass, field

TRANSCRIPTIONS = ("trapezoidal", "hermite-simpson")
SIDES = ("right", "left")


@dataclass(frozen=True)
class TrackingGroup:
    """Track the data of ``coordinates``: ``weight·(q_exp − q)²`` and ``weight·velocity_factor·(q̇_exp − q̇)²``."""

    name: str
    coordinates: tuple[str, ...]
    weight: float
    velocity_factor: float = 0.2


@dataclass(frozen=True)
class EffortGoal:
    """``weight·factor_a·e_a²`` for every actuator a (excitation e, dimensionless).

    ``factors`` maps actuator name → a number or the string ``"kfm_rule"``: ``(100 N·m / peak KFM)²`` with the
    peak external knee flexion moment (N·m) of the experimental trial (paper 004).
    """

    weight: float = 10.0
    factors: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Bound:
    """Bounds on a coordinate over the window: absolute (``relative=False``: lower ≤ q ≤ upper) or relative to
    the data (``lower ≤ q − q_exp(t) ≤ upper``); in rad for hinges, m for slides."""

    coordinate: str
    lower: float
    upper: float
    relative: bool = False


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
    filter_cutoff_hz: float | None = 6.0  # None: no filtering
    filter_order: int = 4
    event_threshold_n: float = 20.0
    window: Window = Window()
    mesh_interval_s: float = 0.01
    transcription: str = "trapezoidal"
    tracking: tuple[TrackingGroup, ...] = ()
    effort: EffortGoal = EffortGoal()
    bounds: tuple[Bound, ...] = ()
    default_bound_around_data: float | None = None  # ± (rad / m) around the data for unbounded coordinates
    zero_initial_excitations: tuple[str, ...] = ()  # actuators whose initial-guess excitation is 0
    import_options: dict = field(default_factory=dict)  # for an .osim model: add_knee_dofs, contact, lock
    solver: dict = field(default_factory=dict)  # Ipopt options (tol, max_iter, linear_solver, ...)
    source: str | None = None  # the problem file
    name: str = "problem"

    @property
    def unaffected_side(self) -> str:
        return "left" if self.affected_side == "right" else "right"
