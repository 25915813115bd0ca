"""collocate: direct-collocation gait optimization on MuJoCo models (CasADi + Ipopt).

Public API: :func:`load_model` and the :class:`Model` it returns, :func:`load_problem`, :func:`build` (a problem
resolved and transcribed, inspectable before its ``.solve(output_dir)``), :func:`solve` (both in one call); errors
in :mod:`collocate.errors`.
"""

from __future__ import annotations

__version__ = "0.2.0"

import importlib

from .errors import CollocateError, DataError, ModelError, ProblemError

#: public name -> the module that defines it; imported on first use, so that `collocate --version` and the
#: command line's help do not import casadi and mujoco
_LAZY = {"load_model": "model", "Model": "model", "load_problem": "problem", "build": "api", "solve": "api"}


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(name)


__all__ = ["__version__", "load_model", "Model", "load_problem", "build", "solve", "CollocateError", "DataError",
           "ModelError", "ProblemError"]
