"""Path bounds as objects: each narrows the box of the coordinates or of the excitations at every collocation
point, on top of the model's ranges and [−1, 1].

* :class:`CoordinateBound` — one coordinate within fixed limits, or within limits around the data
  (paper 004: the affected knee adduction within ±10° of its IK value);
* :class:`KneeFlexionMomentCeiling` — the affected knee's external flexion moment at most a percentage of a
  reference's peak in each half of the stance (the trial's, or the simulated baseline's), as bounds on the
  knee-flexion excitation (not in paper 004).

A bound reads a :class:`BoundContext` and changes the (lower, upper) arrays it is handed, in place.
Units: rad for hinges, m for slides, excitations dimensionless, moments N·m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..conventions import SIDE_SUFFIX
from ..gait.mechanics import coordinate_sign

#: excitation: the KFM ceiling is tightened by this much so that Ipopt's bound relaxation (bound_relax_factor
#: 1e-8) cannot put the moment above the limit (it did by 2e-6 N·m without it)
KFM_BOUND_MARGIN = 1e-7


@dataclass(frozen=True)
class BoundContext:
    """What a bound may read: the model, the affected side, the affected stance (heel strike, toe-off; s), the
    KFM peaks of its two halves (N·m; the trial's, or the simulated baseline's for a ceiling relative to it) and
    ``error(field, message)`` naming the problem file's field."""

    model: object
    side: str
    stance: tuple[float, float]
    kfm_peaks_nm: tuple[float, float]
    error: object = None


class PathBound:
    """Base of every bound: by default it narrows nothing."""

    def coordinate_limits(self, model, q_ref, lower, upper) -> None:
        """Narrow ``lower``/``upper`` (len × n, rad/m) given the reference ``q_ref`` (len × n)."""

    def excitation_limits(self, ctx: BoundContext, times, lower, upper) -> None:
        """Narrow ``lower``/``upper`` (len(times) × na excitations) at ``times`` (s)."""

    def check(self, ctx: BoundContext) -> None:
        """Raise a problem-file error when the bound cannot apply to the model."""


@dataclass(frozen=True)
class CoordinateBound(PathBound):
    """``coordinate`` within [lower, upper] (``relative=False``) or within [q_exp(t) + lower, q_exp(t) + upper]
    (``relative=True``); rad for hinges, m for slides. ``held``: a coordinate the design space holds to the IK."""

    coordinate: str
    lower: float
    upper: float
    relative: bool = False
    held: bool = False  # set by the design space (collocate.problem.design_space), not by bounds.

    def coordinate_limits(self, model, q_ref, lower, upper):
        i = model.coordinate_index(self.coordinate)
        base = q_ref[:, i] if self.relative else 0.0
        lower[:, i] = np.maximum(lower[:, i], base + self.lower)
        upper[:, i] = np.minimum(upper[:, i], base + self.upper)


@dataclass(frozen=True)
class KneeFlexionMomentCeiling(PathBound):
    """The affected knee's external flexion moment −s·F·e (s = the knee_angle coordinate's flexion sign, F = the
    actuator's optimal force, N·m) at most peak + (max_pct − 100) % of |peak| in each half of the stance, with the
    reference's peaks (N·m) of those halves (:attr:`BoundContext.kfm_peaks_nm`); no bound outside the stance.
    ``bounds.knee_flexion_moment_max_pct``; ``reference`` (``bounds.knee_flexion_moment_reference``): ``"trial"``
    (its inverse dynamics) or ``"simulated_baseline"`` (the same OCP without knee penalties, solved first; then
    no KFM peak of the design exceeds the simulated baseline's by more than max_pct − 100 %)."""

    max_pct: float
    reference: str = "trial"

    FIELD = "bounds.knee_flexion_moment_max_pct"

    def _actuator(self, ctx: BoundContext):
        coordinate = f"knee_angle_{SIDE_SUFFIX[ctx.side]}"
        found = [j for j, a in enumerate(ctx.model.actuators) if a.coordinate == coordinate]
        if not found:
            raise ctx.error(self.FIELD, f"the model has no actuator on {coordinate} to bound")
        return coordinate, found[0]

    def check(self, ctx):
        self._actuator(ctx)

    def excitation_limits(self, ctx, times, lower, upper):
        coordinate, j = self._actuator(ctx)
        force = ctx.model.actuators[j].optimal_force
        sign = coordinate_sign(ctx.model, coordinate, ctx.side, "flexion")
        ceilings = [p + (self.max_pct - 100.0) / 100.0 * abs(p) for p in ctx.kfm_peaks_nm]  # N·m
        hs, to = ctx.stance
        mid = 0.5 * (hs + to)
        times = np.asarray(times, float)
        ceiling = np.full(times.size, np.inf)
        ceiling[(times >= hs) & (times <= mid)] = ceilings[0]
        second = (times >= mid) & (times <= to)
        ceiling[second] = np.minimum(ceiling[second], ceilings[1])
        limit = ceiling / force - KFM_BOUND_MARGIN  # excitation of the largest allowed moment
        if sign > 0:  # KFM = −F·e ≤ ceiling  ⇔  e ≥ −ceiling / F
            lower[:, j] = np.maximum(lower[:, j], -limit)
        else:
            upper[:, j] = np.minimum(upper[:, j], limit)
