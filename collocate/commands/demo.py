"""`collocate demo [-o DIR] [--transcription trapezoidal|hermite-simpson] [--quiet] [--reuse]`: the KAM-reduction
problem on a synthetic participant built from collocate's own normative gait curves (no external data)."""

from __future__ import annotations

from ..demo import headline, run_demo


def add_arguments(parser):
    parser.add_argument("-o", "--output", default="collocate-demo",
                        help="output folder (default: collocate-demo in the working directory)")
    parser.add_argument("--transcription", choices=("trapezoidal", "hermite-simpson"), default="trapezoidal",
                        help="collocation scheme of the KAM solve (default trapezoidal)")
    parser.add_argument("--quiet", action="store_true", help="no Ipopt iteration logs on the terminal")
    parser.add_argument("--reuse", action="store_true",
                        help="reuse the synthetic participant already in the output folder")


def run(args) -> int:
    result = run_demo(args.output, args.transcription, verbose=not args.quiet, reuse=args.reuse)
    print(headline(result))
    print(f"outputs in {args.output}")
    return 0 if result.solution.success else 1
