"""Formulations: a problem resolved against its model and trial, then solved — paper 004's direct collocation
(:mod:`.collocation`) and the inverse-dynamics optimization of papers 002, 001 and 003 (:mod:`.inverse`)."""

from . import collocation, inverse

#: ``formulation:`` of a problem file → the module whose ``build(problem, **options)`` resolves it
FORMULATIONS = {"collocation": collocation, "inverse": inverse}


def build(problem, **options):
    """The problem resolved by its formulation: a ``CollocationProblem`` or an ``InverseProblem``, each with
    ``describe()`` and ``solve(output_dir)``."""
    return FORMULATIONS[problem.formulation].build(problem, **options)
