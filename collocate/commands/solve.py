"""`collocate solve PROBLEM.yaml [-o DIR] [--set FIELD=VALUE ...]`: solve a problem file and write its outputs."""

from __future__ import annotations

from pathlib import Path

from ..api import solve
from ..formulations.collocation import DEFAULT_THREADS
from ..problem.file import load_problem

HELP = "solve a problem file (YAML) by direct collocation and write states, controls, GRF, knee moments, summary"


def add_arguments(parser):
    parser.add_argument("problem", help="problem file (YAML); see `collocate schema` and docs/problem-files.md")
    parser.add_argument("-o", "--output", default=None,
                        help="output folder (default: results/<problem name> beside the working directory)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD=VALUE",
                        help="override a field, e.g. --set transcription=hermite-simpson (repeatable)")
    parser.add_argument("--quiet", action="store_true", help="no Ipopt iteration log on the terminal")
    parser.add_argument("--compile-kernels", action="store_true",
                        help="evaluate the per-point derivative kernels as compiled C (built once per model with "
                             "the C compiler, minutes; cached in $COLLOCATE_CACHE or ~/.cache/collocate)")
    parser.add_argument("--profile", action="store_true",
                        help="print where the time went: build stages, function evaluations by kind, linear algebra, "
                             "per iteration (also in summary.json under 'profile')")
    parser.add_argument("--threads", type=int, default=None,
                        help="threads for evaluating the per-point kernels (default: the cores, at most 4)")


def run(args) -> int:
    problem = load_problem(args.problem, args.overrides)
    out = Path(args.output) if args.output else Path("results") / problem.name

    threads = args.threads or DEFAULT_THREADS
    solution = solve(problem, out, verbose=not args.quiet, parallel="thread" if threads > 1 else "serial",
                     threads=threads, compile_kernels=args.compile_kernels, profile=args.profile)
    print(f"outputs in {out}")
    return 0 if solution.success else 1
