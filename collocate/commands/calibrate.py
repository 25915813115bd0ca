"""`collocate calibrate CAL.yaml -o DIR [--workers N] [--weights-from DIR0] [--prediction change]`: calibrate an
inner problem's cost weights on natural → modified pairs and predict the modified KAM peaks of the test pairs
(docs/calibration.md); DIR/calibration.json and DIR/report.html. A rerun resumes (inner solves are cached under
DIR/inner); a folder of another calibration is refused. Exit status 0 when every prediction was solved, 1 when some
inner solve failed, 2 when the calibration file is wrong."""

from __future__ import annotations

from dataclasses import replace

from ..calibration import calibrate, load_calibration
from ..calibration.method import result_entries
from ..calibration.report import write_report
from ..calibration.schema import PREDICTIONS
from ..errors import CollocateError, display_path


def add_arguments(parser) -> None:
    parser.add_argument("calibration", help="calibration file (YAML)")
    parser.add_argument("-o", "--output", required=True, help="output folder (a rerun resumes it)")
    parser.add_argument("--workers", type=int, help="parallel inner solves (default: the file's workers)")
    parser.add_argument("--weights-from", metavar="DIR",
                        help="skip the search: predict the test pairs with the weights of DIR/calibration.json")
    parser.add_argument("--prediction", choices=PREDICTIONS,
                        help="absolute: the inner solution's peaks; change: the natural trial's measured peaks plus "
                             "the inner problem's change from the natural trial's own foot path (default: the "
                             "file's prediction, else absolute)")
    parser.add_argument("--no-report", action="store_true", help="do not write report.html")


def _fmt(entry: dict) -> str:
    measured, predicted = entry["kam_peaks_nm"]["measured"], entry["kam_peaks_nm"]["predicted"]
    if predicted is None:
        return f"{entry['natural']} → {entry['modified']}: inner solve failed ({entry['status']})"
    errors = ", ".join(f"{e:+.1f} %" for e in entry["error_pct"])
    naive = ", ".join(f"{e:+.1f} %" for e in entry["naive"]["error_pct"])
    return (f"{entry['natural']} → {entry['modified']}: KAM peaks measured {measured[0]:.1f} / {measured[1]:.1f} "
            f"N·m, predicted {predicted[0]:.1f} / {predicted[1]:.1f} N·m ({errors}; naive {naive})")


def run(args) -> int:
    if args.workers is not None and args.workers < 1:
        raise CollocateError(f"--workers {args.workers}: expected an integer ≥ 1")
    cal = load_calibration(args.calibration)
    if args.prediction is not None:
        cal = replace(cal, prediction=args.prediction)
    result = calibrate(cal, args.output, workers=args.workers, weights_from=args.weights_from)
    report = None if args.no_report else write_report(result, args.output)
    weights = ", ".join(f"{k}={v:.4g}" for k, v in result["weights"].items())
    print(f"calibration {cal.name} ({cal.prediction} prediction): {result['inner_solves']} inner solve(s) "
          f"({result['inner_solves_run']} run, "
          f"the rest cached) in {result['seconds']:.1f} s with {result['workers']} worker(s); weights {weights}")
    entries = result_entries(result)
    for role, _, entry in entries:
        print(f"{role} {_fmt(entry)}")
        for warning in entry.get("warnings", []):
            print(f"  warning: {warning}")
    print(f"{display_path(args.output)}/calibration.json" + (f", {display_path(report)}" if report else ""))
    return 0 if all(e["kam_peaks_nm"]["predicted"] is not None for _, _, e in entries) else 1
