"""The public entry points that take a problem file or a :class:`~collocate.problem.Problem`: :func:`build` and
:func:`solve` (``collocate.build``, ``collocate.solve``)."""

from __future__ import annotations

import os

from . import formulations
from .problem.description import Problem
from .problem.file import load_problem


def _problem(problem, overrides) -> Problem:
    return problem if isinstance(problem, Problem) else load_problem(problem, overrides)


def build(problem, overrides=(), **options):
    """``collocate.build``: a :class:`Problem` or a problem file (path, with optional ``--set``-style
    ``overrides``) resolved against its model and trial by its formulation (``formulations.FORMULATIONS``): a
    ``CollocationProblem`` (transcribed) or an ``InverseProblem``; print it, then ``.solve(output_dir)``.
    ``options``: those of the formulation's ``build`` (:func:`collocate.formulations.collocation.build`)."""
    return formulations.build(_problem(problem, overrides), **options)


def solve(problem, output_dir: str | os.PathLike | None = None, overrides=(), *, verbose: bool = False,
          ipopt_output: bool = False, overwrite: bool = False, warm_start: bool = True, profile: bool = False,
          simulated_baseline: bool = True, **options):
    """``collocate.solve``: :func:`build`, then solve; outputs go to ``output_dir`` when given (refused when it holds
    earlier outputs, unless ``overwrite``; without it nothing is written: ``Solution.write(dir)``). ``verbose``:
    print the built problem and the result line (default: print nothing);
    ``ipopt_output``: Ipopt's own log on the terminal. Returns the
    :class:`~collocate.formulations.solution.Solution`."""
    built = build(problem, overrides, verbose=verbose, **options)
    return built.solve(output_dir, verbose=verbose, ipopt_output=ipopt_output, overwrite=overwrite,
                       warm_start=warm_start, profile=profile, simulated_baseline=simulated_baseline)
