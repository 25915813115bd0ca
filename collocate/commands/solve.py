"""`collocate solve PROBLEM.yaml [-o DIR] [--set FIELD=VALUE ...] [--overwrite] [--quiet | --verbose]`: solve a
problem file and write its outputs."""

from __future__ import annotations

import json
import time
from pathlib import Path

from ..api import build
from ..formulations.collocation import DEFAULT_THREADS
from .kernel_option import add_kernel_option
from ..formulations.solution import check_output_folder
from ..problem.file import load_problem


def add_arguments(parser):
    parser.add_argument("problem", help="problem file (YAML); see `collocate schema` and docs/problem-files.md")
    parser.add_argument("-o", "--output", default=None,
                        help="output folder (default: results/<problem name> in the working directory)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD=VALUE",
                        help="override a field, e.g. --set transcription=hermite-simpson (repeatable)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the outputs of an earlier solve in the output folder (default: refuse)")
    talk = parser.add_mutually_exclusive_group()
    talk.add_argument("--quiet", action="store_true",
                      help="print only the result line (no problem summary, no progress line)")
    talk.add_argument("--verbose", action="store_true",
                      help="show Ipopt's own iteration log (always written to ipopt.log in the output folder)")
    parser.add_argument("--no-simulated-baseline", action="store_true",
                        help="skip the simulated baseline (the same problem without the design's knee penalties, "
                             "solved by default so that changes are also reported against the same model and mesh)")
    add_kernel_option(parser)
    parser.add_argument("--profile", action="store_true",
                        help="print where the time went: build stages, function evaluations by kind, linear algebra, "
                             "per iteration (also in summary.json under 'profile')")
    parser.add_argument("--threads", type=int, default=None,
                        help=f"threads for evaluating the per-point kernels (default: the cores, at most 4; here "
                             f"{DEFAULT_THREADS})")


def run(args) -> int:
    problem = load_problem(args.problem, args.overrides)
    out = Path(args.output) if args.output else Path("results") / problem.name
    check_output_folder(out, args.overwrite)  # before the build: refuse at once
    threads = args.threads or DEFAULT_THREADS
    built = build(problem, parallel="thread" if threads > 1 else "serial", threads=threads,
                  compile_kernels=args.kernels, verbose=not args.quiet)
    shown = set() if args.quiet else set(built.warnings)  # the build's description printed these already
    solution = built.solve(out, verbose=False, ipopt_output=args.verbose, progress=None if not args.quiet else False,
                           overwrite=args.overwrite, profile=args.profile,
                           simulated_baseline=not args.no_simulated_baseline)
    for warning in solution.warnings:
        if warning not in shown:
            print(f"warning: {warning}")
    started = getattr(args, "started", None)
    in_all = None
    if started is not None:  # the whole command, from its start to its outputs written, also in summary.json
        summary_file = out / "summary.json"
        summary = json.loads(summary_file.read_text())
        summary.setdefault("seconds", {})["command"] = in_all = time.perf_counter() - started
        summary_file.write_text(json.dumps(summary, indent=2, default=float))
    print(solution.headline(in_all_s=in_all))
    print(f"outputs in {out}")
    return 0 if solution.success else 1
