"""`collocate study STUDY.yaml -o DIR [--workers N] [--scheduler ADDRESS] [--set FIELD=VALUE ...] [--problem P.yaml]`:
every job of a study file; a rerun skips finished jobs (docs/studies.md). Exit status 0 when every job succeeded, 1
when some failed (they are in DIR/study.json with their errors), 2 when the study file is wrong."""

from __future__ import annotations

from ..errors import CollocateError, display_path
from ..study import load_study, run_study


def add_arguments(parser) -> None:
    parser.add_argument("study", help="study file (YAML)")
    parser.add_argument("-o", "--output", required=True, help="output folder (a rerun resumes it)")
    parser.add_argument("--workers", type=int, help="parallel jobs (default: the study file's workers)")
    parser.add_argument("--scheduler", help="address of a Dask scheduler (e.g. tcp://host:8786; implies the dask "
                                            "executor)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", dest="overrides",
                        help="override a problem field for every job (as `collocate solve --set`), e.g. "
                             "mesh.interval_s=0.02")
    parser.add_argument("--problem", action="append", dest="problems", metavar="PROBLEM.yaml",
                        help="solve this problem file instead of the study's problems (repeatable)")
    parser.add_argument("--progress", action="store_true", default=None,
                        help="a live progress bar even when stderr is not a terminal")
    parser.add_argument("--no-report", action="store_true", help="do not write report.html")


def run(args) -> int:
    if args.workers is not None and args.workers < 1:
        raise CollocateError(f"--workers {args.workers}: expected an integer ≥ 1")
    study = load_study(args.study, args.overrides, args.problems)
    result = run_study(study, args.output, workers=args.workers, scheduler=args.scheduler, progress=args.progress,
                       report=not args.no_report)
    done = len(result.records) - len(result.failed)
    print(f"study {study.name}: {done} of {len(result.records)} job(s) succeeded "
          f"({sum(bool(r.get('cached')) for r in result.records)} reused) in {result.seconds:.1f} s; "
          f"{display_path(result.study_json)}" + (f", {display_path(result.report)}" if result.report else ""))
    for record in result.failed:
        print(f"failed: {record['participant']}/{record['trial']}/{record['problem']}: {record['status']}")
    return 1 if result.failed else 0
