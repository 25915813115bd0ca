"""A model family: the models that share one topology and differ only in the numbers scaling changes.

OpenSim's scale tool, and every participant model made from one generic model, changes body frame offsets,
joint positions, masses, centres of mass, inertias, coupling curves (the knee's translation splines), reference
joint values and contact sphere radii; it keeps the tree, the joint types and axes, the body orientations, the
actuators, the contact material and the ground frame. :func:`family_constants` lists the first kind as one
vector and :func:`symbolic_twin` gives a :class:`~collocate.model.model.Model` in which they are CasADi symbols,
so that per-point kernels built from the twin take them as a parameter and one compiled kernel serves every
member of the family (:mod:`collocate.formulations.transcription`, :mod:`collocate.model.kernels`).

An entry that is zero (below 1e-10, round-off) stays a structural zero and is part of the topology: SX then drops
its terms, as for a numeric model. Units as MuJoCo's: m, kg, kg·m², rad.
"""

from __future__ import annotations

import copy
import functools
from dataclasses import replace

import casadi as ca
import numpy as np

from .model import Model

_TINY = 1e-10


class _Slots:
    """Hands out the family constants in a fixed order: their values (``symbols`` None) or the symbols that
    stand for them; exact zeros stay 0.0 and take no slot."""

    def __init__(self, symbols: ca.SX | None = None):
        self.symbols, self.values = symbols, []

    def take(self, value):
        value = float(value)
        if abs(value) < _TINY:
            return 0.0
        self.values.append(value)
        return value if self.symbols is None else self.symbols[len(self.values) - 1]

    def column(self, values) -> ca.SX:
        return ca.vertcat(*(ca.SX(self.take(v)) for v in np.ravel(values)))


class _SymbolicMj:
    """A compiled MuJoCo model whose family arrays are replaced by SX values (lists indexed like the arrays);
    every other attribute is the numeric model's."""

    def __init__(self, mj, arrays: dict):
        self._mj, self._arrays = mj, arrays

    def __getattr__(self, name):
        arrays = self.__dict__.get("_arrays", {})
        return arrays[name] if name in arrays else getattr(self.__dict__["_mj"], name)


def _fill(model: Model, slots: _Slots):
    """The family arrays, couplings and contact spheres of ``model`` with their numbers taken from ``slots``."""
    mj = model.mjmodel
    arrays = {
        "body_pos": [slots.column(mj.body_pos[b]) for b in range(mj.nbody)],
        "jnt_pos": [slots.column(mj.jnt_pos[j]) for j in range(mj.njnt)],
        "qpos0": [slots.take(v) for v in mj.qpos0],
        "body_mass": [slots.take(v) for v in mj.body_mass],
        "body_ipos": [slots.column(mj.body_ipos[b]) for b in range(mj.nbody)],
        "body_inertia": [slots.column(mj.body_inertia[b]) for b in range(mj.nbody)],
    }
    couplings = []
    for c in model.couplings:
        spline = c.spline
        if spline is not None:
            spline = replace(spline, x0=slots.take(spline.x0), base=tuple(map(slots.take, spline.base)),
                             knots=tuple(map(slots.take, spline.knots)),
                             jumps=tuple(tuple(map(slots.take, j)) for j in spline.jumps))
        couplings.append(replace(c, polycoef=tuple(map(slots.take, c.polycoef)),
                                 dependent_ref=slots.take(c.dependent_ref),
                                 independent_ref=slots.take(c.independent_ref), spline=spline))
    spheres = tuple(replace(s, radius=slots.take(s.radius)) for s in model.contact_spheres)
    return arrays, tuple(couplings), spheres


def family_constants(model: Model) -> np.ndarray:
    """The numbers in which members of ``model``'s family differ (1-D, SI; the order of :func:`symbolic_twin`)."""
    slots = _Slots()
    _fill(model, slots)
    return np.asarray(slots.values, float)


def symbolic_twin(model: Model, constants: ca.SX) -> Model:
    """``model`` with its family constants replaced by ``constants`` (SX, the size of
    :func:`family_constants`): its symbolic building blocks (``expand``, ``tree``, ``point_dynamics``, …) then
    depend on them; its cached CasADi functions are rebuilt on first use (and then take them as free symbols,
    so use the expression methods)."""
    slots = _Slots(constants)
    arrays, couplings, spheres = _fill(model, slots)
    if len(slots.values) != constants.numel():
        raise ValueError(f"expected {len(slots.values)} family constants, got {constants.numel()}")
    twin = copy.copy(model)
    for name in [k for k, v in vars(type(model)).items() if isinstance(v, functools.cached_property)]:
        twin.__dict__.pop(name, None)
    twin._mj = _SymbolicMj(model.mjmodel, arrays)
    twin.couplings, twin.contact_spheres = couplings, spheres
    return twin
