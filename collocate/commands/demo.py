"""`collocate demo [-o DIR] [--transcription trapezoidal|hermite-simpson] [--problem recommended|gupta2022]
[--quiet | --verbose] [--reuse]`: the
KAM-reduction problem on a synthetic participant built from collocate's own normative gait curves (no external data).
It prints as `collocate solve` does: the built problem and a progress line per solve on a terminal, Ipopt's own
logs only with --verbose, only the result with --quiet."""

from __future__ import annotations

from ..demo import headline, run_demo


def add_arguments(parser):
    parser.add_argument("-o", "--output", default="collocate-demo",
                        help="output folder (default: collocate-demo in the working directory)")
    parser.add_argument("--transcription", choices=("trapezoidal", "hermite-simpson"), default="trapezoidal",
                        help="collocation scheme of the KAM solve (default trapezoidal)")
    talk = parser.add_mutually_exclusive_group()  # collocate solve's rules
    talk.add_argument("--quiet", action="store_true",
                      help="print only the result (no problem summary, no progress lines)")
    talk.add_argument("--verbose", action="store_true",
                      help="show Ipopt's own iteration logs (the KAM solve's is always in kam/ipopt.log)")
    parser.add_argument("--problem", choices=("recommended", "gupta2022"), default="recommended",
                        help="the problem posed on the synthetic participant: the recommended one "
                             "(problems/kam_reduction.yaml, default) or paper 004's "
                             "(problems/gupta2022_kam_reduction.yaml)")
    parser.add_argument("--reuse", action="store_true",
                        help="reuse the synthetic participant already in the output folder")


def run(args) -> int:
    result = run_demo(args.output, args.transcription, verbose=args.verbose, reuse=args.reuse,
                      progress=False if args.quiet else None, describe=not args.quiet, problem=args.problem)
    print(headline(result))
    print(f"outputs in {args.output}")
    return 0 if result.solution.success else 1
