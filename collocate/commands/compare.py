"""`collocate compare PROBLEM.yaml PROBLEM.yaml ... -o DIR [--set FIELD=VALUE ...] [--reference DIR]
[--reference-offset-s S] [--compile-kernels] [--overwrite]`: one trial solved by several formulations, side by side
(docs/formulations.md)."""

from __future__ import annotations

from ..compare import compare
from ..formulations.collocation import DEFAULT_THREADS
from .kernel_option import add_kernel_option


def add_arguments(parser):
    parser.add_argument("problems", nargs="+", metavar="PROBLEM.yaml",
                        help="one problem file per formulation (formulation: collocation / inverse), all on the same "
                             "participant, trial and model")
    parser.add_argument("-o", "--output", required=True,
                        help="output folder: <formulation>/ per solve, inverse_realized/, compare.json, compare.html")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD=VALUE",
                        help="override a field of every problem file, e.g. --set window.stance=2 (repeatable)")
    parser.add_argument("--reference", default=None, metavar="DIR",
                        help="an existing solution as OpenSim files (IKData/, IDData/ with knee_adduction_<s>_moment "
                             "and knee_angle_<s>_moment, GRFData/) added as a column")
    parser.add_argument("--reference-offset-s", type=float, default=None, metavar="S",
                        help="seconds added to the reference's time to put it on the trial's (default: the compared "
                             "cycle's heel strike when its files start at 0, else 0)")
    parser.add_argument("--no-realized", action="store_true",
                        help="skip inverse_realized (tracking the inverse design with the collocation formulation)")
    add_kernel_option(parser)
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the outputs of an earlier compare in the output folder (default: refuse)")
    parser.add_argument("--threads", type=int, default=None,
                        help=f"threads for the kernels (default: the cores, at most 4; here {DEFAULT_THREADS})")
    parser.add_argument("--quiet", action="store_true", help="print only the table")


def run(args) -> int:
    result = compare(args.problems, args.output, args.overrides, reference=args.reference,
                     reference_offset_s=args.reference_offset_s, compile_kernels=args.kernels,
                     overwrite=args.overwrite, threads=args.threads, realized=not args.no_realized,
                     verbose=not args.quiet)
    print(result.table)
    print(f"outputs in {result.folder} (compare.json, compare.html)")
    return 0 if result.success else 1
