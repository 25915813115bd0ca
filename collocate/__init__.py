"""collocate: direct-collocation gait optimization on MuJoCo models (CasADi + Ipopt).

Public API: :func:`load_model` and the :class:`Model` it returns; errors in :mod:`collocate.errors`.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import CollocateError, DataError, ModelError, ProblemError  # noqa: E402


def __getattr__(name):
    # Lazy imports keep `collocate --version` fast (no casadi / mujoco import).
    if name in ("load_model", "Model"):
        from . import model

        return getattr(model, name)
    if name == "solve":
        from .solve import solve_problem

        return solve_problem
    if name == "load_problem":
        from .problem_file import load_problem

        return load_problem
    raise AttributeError(name)


__all__ = ["__version__", "load_model", "Model", "load_problem", "solve", "CollocateError", "DataError", "ModelError", "ProblemError"]
