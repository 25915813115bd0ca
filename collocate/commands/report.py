"""`collocate report RESULTS_DIR ... [-o report.html]`: one self-contained HTML page per participant."""

from __future__ import annotations

from ..reports.report import write_reports


def add_arguments(parser):
    parser.add_argument("results", nargs="+", metavar="RESULTS_DIR",
                        help="output folders of `collocate solve` (several trials of a participant share a page)")
    parser.add_argument("-o", "--output", default="report.html",
                        help="the page to write (default report.html); with several participants, "
                             "<stem>-1.html, <stem>-2.html, ...")
    parser.add_argument("--renderer", choices=("auto", "mujoco", "matplotlib"), default="auto",
                        help="animation renderer: MuJoCo offscreen (falls back to a matplotlib stick figure "
                             "under 'auto' when no OpenGL context can be made)")


def run(args) -> int:
    for page in write_reports(args.results, args.output, args.renderer):
        print(f"report written: {page}")
    return 0
