"""`collocate trial-info`: sampling, time spans, gait events, analysis windows and peak vertical GRF of a trial.

Body weight: ``--mass-kg`` if given, else the summed body masses of ``--model`` (.osim), else peak forces are
reported in N (``peak_vertical_grf_bw`` is then null and ``peak_vertical_grf_n`` carries the values).
"""

from __future__ import annotations

import json
import warnings

from ..data import DataWarning, load_trial
from ..data.processing import DEFAULT_THRESHOLD_N
from ..errors import display_path


def add_arguments(parser) -> None:
    parser.add_argument("--ik", required=True, help="IK coordinates (.mot/.sto)")
    parser.add_argument("--grf", required=True, help="ground reactions (.mot/.sto or .c3d)")
    parser.add_argument("--mapping", help="channel→foot, e.g. 1=right,2=left (default: ExternalLoads, names, CoP)")
    parser.add_argument("--external-loads", help="OpenSim ExternalLoads XML giving the channel→foot mapping")
    parser.add_argument("--mass-kg", type=float, help="participant mass (kg) for body-weight units")
    parser.add_argument("--model", help=".osim model whose summed body masses give the mass")
    parser.add_argument("--threshold-n", type=float, default=DEFAULT_THRESHOLD_N, help="event threshold (N)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def summary(trial, threshold_n: float) -> dict:
    """The report as a JSON-ready dict (times in s of the files' time base)."""
    bw = trial.body_weight_n
    feet = list(trial.feet)
    detected = {f: trial.events(f, threshold_n) for f in feet}
    events = {f: {"heel_strike": e.heel_strike.tolist(), "toe_off": e.toe_off.tolist()} for f, e in detected.items()}
    peaks = {f: trial.peak_vertical_n(f) for f in feet}
    ik, grf = trial.coordinates.time, trial.foot(feet[0]).time
    swapped = trial.mapping_mismatch()
    return {
        "ik": {"file": trial.sources["ik"], "rate_hz": trial.coordinates.rate_hz, "span_s": [ik[0], ik[-1]],
               "coordinates": len(trial.coordinate_names)},
        "grf": {"file": display_path(trial.sources["grf"]), "rate_hz": 1.0 / float((grf[-1] - grf[0]) / (len(grf) - 1)),
                "span_s": [grf[0], grf[-1]]},
        "span_s": list(trial.span),
        "mapping": trial.mapping,
        "threshold_n": threshold_n,
        "events": events,
        "windows": {f: [list(w) for w in trial.windows(f, threshold_n)] for f in feet},
        "mass_kg": trial.mass_kg,
        "peak_vertical_grf_n": peaks,
        "peak_vertical_grf_bw": {f: (p / bw if bw else None) for f, p in peaks.items()},
        "notes": trial.conversions + ([] if bw else ["no mass given (--mass-kg or --model): peaks in N only"])
        + ([f"warning: {swapped}; the CoP implies --mapping {trial.implied_mapping}"] if swapped else []),
    }


def _text(info: dict) -> str:
    times = lambda ts: ", ".join(f"{t:.3f}" for t in ts) or "none"  # noqa: E731
    lines = [f"IK   {info['ik']['file']}: {info['ik']['rate_hz']:.2f} Hz, {info['ik']['span_s'][0]:g}–"
             f"{info['ik']['span_s'][1]:g} s, {info['ik']['coordinates']} coordinates",
             f"GRF  {info['grf']['file']}: {info['grf']['rate_hz']:.2f} Hz, {info['grf']['span_s'][0]:g}–"
             f"{info['grf']['span_s'][1]:g} s",
             f"common span {info['span_s'][0]:g}–{info['span_s'][1]:g} s; events at {info['threshold_n']:g} N"]
    for foot, ev in info["events"].items():
        peak_n, peak_bw = info["peak_vertical_grf_n"][foot], info["peak_vertical_grf_bw"][foot]
        peak = f"{peak_n:.1f} N" + (f" = {peak_bw:.3f} BW" if peak_bw is not None else "")
        windows = "; ".join(f"{a:.3f}–{b:.3f}" for a, b in info["windows"][foot]) or "none"
        lines += [f"{foot}: heel strikes {times(ev['heel_strike'])} s; toe-offs {times(ev['toe_off'])} s",
                  f"{foot}: windows (s) {windows}; peak vertical GRF {peak}"]
    return "\n".join(lines + [f"note: {n}" for n in info["notes"]])


def run(args) -> int:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        trial = load_trial(args.ik, args.grf, args.mapping, external_loads=args.external_loads,
                           mass_kg=args.mass_kg, model=args.model, threshold_n=args.threshold_n)
    info = summary(trial, args.threshold_n)
    info["notes"] += [f"warning: {w.message}" for w in caught if issubclass(w.category, DataWarning)]
    print(json.dumps(info, indent=1) if args.json else _text(info))
    return 0
