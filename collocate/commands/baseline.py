"""`collocate baseline --model MODEL --ik FILE --grf FILE -o DIR`: inverse dynamics of the experimental trial with
its measured ground reactions; generalized forces, external knee moments and their stance peaks (docs/baseline.md)."""

from __future__ import annotations

import warnings

from ..gait.baseline import (FilterSpec, baseline_inverse_dynamics, load_baseline_model, parse_belt_velocity,
                                 stance_lines, write_outputs)
from ..data import DataWarning, load_trial
from ..data.processing import DEFAULT_CUTOFF_HZ, DEFAULT_ORDER
from ..errors import CollocateError, display_path
from ..gait.mass import mass_mismatch


def _cutoff(text: str):
    if text.strip().lower() in ("none", "off"):
        return None
    value = float(text)
    return None if value <= 0 else value


def add_arguments(parser) -> None:
    parser.add_argument("--model", required=True,
                        help="MJCF model, or an .osim imported on the fly (with --add-knee-dofs)")
    parser.add_argument("--ik", required=True, help="IK coordinates (.mot/.sto)")
    parser.add_argument("--grf", required=True, help="ground reactions (.mot/.sto or .c3d)")
    parser.add_argument("--mapping", help="channel→foot, e.g. 2=right,1=left (default: channel names, else CoP)")
    parser.add_argument("--external-loads", help="OpenSim ExternalLoads XML giving the channel→foot mapping")
    parser.add_argument("-o", "--output", required=True, help="output folder")
    parser.add_argument("--mass-kg", type=float,
                        help="participant mass (kg); default: the model's total mass. More than 15 %% from the "
                             "plates' mean vertical force over whole gait cycles, or more than 30 %% from the "
                             "model's total mass, is an error")
    parser.add_argument("--height-m", type=float, help="participant height (m), for the %%BW·Ht columns")
    parser.add_argument("--cutoff-hz", type=_cutoff, default=DEFAULT_CUTOFF_HZ,
                        help=f"low-pass cutoff of the coordinates (Hz; default {DEFAULT_CUTOFF_HZ:g}, as a problem "
                             "file's trial.filter.cutoff_hz; 0 or none: no filter)")
    parser.add_argument("--filter-order", type=int, default=DEFAULT_ORDER,
                        help=f"Butterworth order of each pass (default {DEFAULT_ORDER}, as a problem file's "
                             "trial.filter.order; the opensim filter is always 3rd order)")
    parser.add_argument("--filter", choices=("solver", "opensim"), default="solver",
                        help="solver: 4th-order Butterworth forward-backward (the solver's); opensim: as OpenSim's "
                             "ID tool (half-length padding, 3rd order forward-backward)")
    parser.add_argument("--belt-velocity", default=None,
                        help="treadmill belt velocity vx,vy,vz (m/s, ground frame) or auto; recorded only: inverse "
                             "dynamics with measured ground reactions does not depend on it")
    parser.add_argument("--threshold-n", type=float, default=20.0,
                        help="vertical GRF (N) that defines heel strike and toe-off of a stance (default 20)")
    parser.add_argument("--load-threshold-n", type=float, default=20.0,
                        help="vertical GRF (N) above which the measured load is applied at its CoP; below it the "
                             "foot is unloaded (default 20; OpenSim applies every sample, ~1 N reproduces it)")


def run(args) -> int:
    belt = parse_belt_velocity(args.belt_velocity)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        trial = load_trial(args.ik, args.grf, args.mapping, external_loads=args.external_loads,
                           mass_kg=args.mass_kg, height_m=args.height_m, threshold_n=args.load_threshold_n)
    swapped = trial.mapping_mismatch()
    if swapped:
        raise CollocateError(f"{swapped}; the CoP implies --mapping {trial.implied_mapping}", where="--mapping")
    model, mjcf = load_baseline_model(args.model)
    if args.mass_kg is not None:
        mismatch = mass_mismatch(args.mass_kg, trial, model.total_mass, args.threshold_n, display_path(args.model))
        if mismatch:
            raise CollocateError(mismatch, where="--mass-kg")
    settings = FilterSpec(args.cutoff_hz, args.filter_order, args.filter)
    result = baseline_inverse_dynamics(model, trial, settings, args.mass_kg, args.height_m, args.threshold_n)
    paths = write_outputs(result, mjcf, args.output)
    print(f"inverse dynamics of {len(result.time)} samples {result.time[0]:g}–{result.time[-1]:g} s, "
          f"{len(result.coordinate_names)} coordinates; mass {result.mass_kg:.4g} kg")
    for line in stance_lines(result):
        print(line)
    print("wrote " + ", ".join(display_path(p) for p in paths.values()))
    notes = result.notes + [f"warning: {w.message}" for w in caught if issubclass(w.category, DataWarning)]
    if args.height_m is None:
        notes.append("no --height-m: knee_moments.sto has no _pct_bwht columns")
    if args.belt_velocity is not None:
        notes.append("belt velocity " + ("auto" if belt is None else ",".join(f"{v:g}" for v in belt) + " m/s")
                     + ": not used (inverse dynamics with measured ground reactions does not depend on it)")
    for note in notes:
        print(f"note: {note}")
    return 0
