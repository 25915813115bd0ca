"""The model layer: an MJCF compiled by MuJoCo read into an immutable :class:`Model`, and the algorithms on it
(recursive Newton–Euler, contact, couplings, spatial helpers, compiled kernels, participant-specific contact)."""

from .model import Actuator, Coordinate, Model, load_model, point_load

__all__ = ["Actuator", "Coordinate", "Model", "load_model", "point_load"]
