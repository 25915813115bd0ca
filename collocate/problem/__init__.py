"""The problem layer: the :class:`Problem` description, its goals and path bounds, the YAML problem file with its
JSON Schema (docs/problem-files.md)."""

from .description import Problem, Window, problem_hash, problem_to_dict
from .file import load_problem, resolve

__all__ = ["Problem", "Window", "load_problem", "problem_hash", "problem_to_dict", "resolve"]
