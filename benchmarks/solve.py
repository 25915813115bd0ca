"""Benchmark: the KAM problem (problems/gupta2022_kam_reduction.yaml) on the shared trials with IK and GRF, for
both transcriptions — build seconds, solve seconds, iterations, peak memory per trial and scheme, and medians;
and per trial the KAM and KFM peaks before → after (N·m) and whether they show paper 004's outcome.

    python benchmarks/solve.py [--schemes trapezoidal hermite-simpson] [--trials all|quick] [--json]
                               [--kernels auto|vm|compiled] [--set FIELD=VALUE ...]

Each solve runs in its own process (so peak memory is per solve). The leg is the right one where the trial has
a complete right stance, else the left. Targets (issue 5, this 2-core machine): trapezoidal median solve ≤ 10 s,
Hermite–Simpson ≤ 40 s, build ≤ 5 s, peak memory ≤ 1 GB.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"

#: name -> (model, ik, grf, mapping, mass kg, height m, belt)
TRIALS = {
    "rcnl_knee_oa": ("rcnl_knee_oa/models/Full_Body_Walking_Model-Post_JMP.osim",
                     "rcnl_knee_oa/experimental/Trial12_Gait_IK_results_filtered.mot",
                     "rcnl_knee_oa/experimental/Trial12_Gait_forces_filtered.mot", "2=right,1=left", 72.8, 1.70,
                     "[-1.2, 0, 0]"),
    "gait2392_subject01": ("gait2392_subject01/models/subject01_simbody.osim",
                           "gait2392_subject01/subject01_walk1_ik.mot",
                           "gait2392_subject01/subject01_walk1_grf.mot", "0=right,1=left", 72.6, 1.80, "auto"),
    "rajagopal_walk": ("rajagopal_walk/moco_example3DWalking/subject_walk_scaled.osim",
                       "rajagopal_walk/moco_example3DWalking/coordinates.sto",
                       "rajagopal_walk/moco_example3DWalking/grf_walk.mot", "r=right,l=left", 85.27, 1.80, None),
}
for trial in ("walking1", "walking2", "walking4", "walkingTO1", "walkingTO2", "walkingTO3"):
    TRIALS[f"opencap_subject4_{trial}"] = ("opencap_subject4/Models/optimized_scale_and_markers.osim",
                                           f"opencap_subject4/IK/{trial}_ik.mot",
                                           f"opencap_subject4/ID/{trial}_grf.mot",
                                           "1=right,2=left", 62.6, 1.68, None)
for trial in ("walking2", "walking3", "walking4"):
    TRIALS[f"opencap_unfiltered_{trial}"] = ("opencap_unfiltered/Models/optimized_scale_and_markers.osim",
                                             f"opencap_unfiltered/IK/{trial}_ik.mot",
                                             f"opencap_unfiltered/ID/{trial}_grf.mot",
                                             "1=right,2=left", 92.9, 1.84, None)
QUICK = ["rcnl_knee_oa", "opencap_subject4_walking1", "rajagopal_walk"]


def overrides(name: str, scheme: str) -> list[str]:
    model, ik, grf, mapping, mass, height, belt = TRIALS[name]
    sets = [f"model.path={DATA / model}", f"trial.ik={DATA / ik}", f"trial.grf={DATA / grf}",
            f"participant.mass_kg={mass}", f"participant.height_m={height}", f"transcription={scheme}",
            f"trial.belt_velocity_m_s={belt if belt else 'null'}"]
    if name.startswith("gait2392"):  # IK at 60 Hz: the paper's 10 ms mesh would be finer than the data
        sets.append("mesh.interval_s=0.0167")
    return sets + [f"trial.mapping={mapping}"]


def affected_side(name: str) -> str:
    """'right' when the trial has a complete right stance window, else 'left'."""
    from collocate.data import load_trial

    model, ik, grf, mapping, mass, *_ = TRIALS[name]
    trial = load_trial(DATA / ik, DATA / grf, mapping, mass_kg=mass)
    return "right" if trial.windows("right") else "left"


def _problem(name: str, scheme: str, extra=()):
    from collocate.problem.file import load_problem

    return load_problem(GUPTA, overrides(name, scheme) + [f"participant.affected_side={affected_side(name)}", *extra])


def compile_family(name: str, extra=()) -> None:
    """Fill the kernel cache for this trial's model family and the problem's goals (untimed; nothing when warm)."""
    from collocate.formulations.collocation import build
    from collocate.formulations.transcription import compiled_family_kernels

    built = build(_problem(name, "trapezoidal", extra), compile_kernels="vm")
    compiled_family_kernels(built.ocp.model, built.ocp.goal_types)


def run_one(name: str, scheme: str, kernels: str = "vm", extra=()) -> dict:
    """Solve one trial and scheme in this process; the figures of one benchmark row. ``kernels``: the kernel mode
    (collocate.model.kernels.KERNEL_MODES); ``extra``: further ``--set`` overrides of the problem
    file."""
    from collocate.api import solve

    problem = _problem(name, scheme, extra)
    solution = solve(problem, None, verbose=False, compile_kernels=kernels)
    peaks = solution.peak_summary()
    return {"trial": name, "scheme": scheme, "side": problem.affected_side, "status": solution.status,
            "kernels": solution.transcription.kernels,
            "build_s": solution.build_seconds, "solve_s": solution.solve_seconds,
            "iterations": solution.iterations, "objective": solution.objective,
            "peak_memory_mb": solution.peak_memory_mb,
            "kam_peaks_nm": peaks["kam_peaks_nm"], "kfm_peaks_nm": peaks["kfm_peaks_nm"]}


def meets_paper_result(row: dict) -> bool:
    """Paper 004's outcome on this trial: both KAM peaks below the trial's, neither KFM peak more than 5 % above."""
    from collocate.formulations.solution import paper_outcome

    return paper_outcome(row)["met"]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--schemes", nargs="+", default=["trapezoidal", "hermite-simpson"])
    parser.add_argument("--trials", default="quick", help="'quick' (3 trials), 'all', or comma-separated names")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--kernels", choices=["auto", "vm", "compiled"], default="auto",
                        help="kernel mode (default 'auto', the default path: compiled kernels from the model "
                             "family's cache, filled untimed before the first row of a family; 'vm': the SX VM)")
    parser.add_argument("--compile-kernels", dest="kernels", action="store_const", const="compiled",
                        help="the same as --kernels compiled")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", dest="overrides",
                        help="override a field of the problem file for every trial (as `collocate solve --set`)")
    parser.add_argument("--one", nargs=3, metavar=("TRIAL", "SCHEME", "KERNELS"), help=argparse.SUPPRESS)
    parser.add_argument("--compile-family", metavar="TRIAL", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(run_one(args.one[0], args.one[1], args.one[2], args.overrides)))
        return
    if args.compile_family:
        compile_family(args.compile_family, args.overrides)
        return
    names = QUICK if args.trials == "quick" else list(TRIALS) if args.trials == "all" else args.trials.split(",")
    sets = [f"--set={o}" for o in args.overrides]
    if args.kernels != "vm":
        for name in names:  # untimed: a cold cache compiles each family once (minutes), a warm one loads
            subprocess.run([sys.executable, __file__, "--compile-family", name, *sets], check=True,
                           capture_output=True)
    rows = []
    for scheme in args.schemes:
        for name in names:
            proc = subprocess.run([sys.executable, __file__, "--one", name, scheme, args.kernels, *sets],
                                  capture_output=True, text=True)
            try:
                row = json.loads(proc.stdout.strip().splitlines()[-1])
            except (IndexError, json.JSONDecodeError):
                row = {"trial": name, "scheme": scheme, "status": "error: " + proc.stderr.strip().splitlines()[-1]}
            rows.append(row)
            if not args.json:
                print(_format(row), flush=True)
    medians = {s: {k: statistics.median(r[k] for r in rows if r["scheme"] == s and k in r)
                   for k in ("build_s", "solve_s", "iterations", "peak_memory_mb")}
               for s in args.schemes if any(r["scheme"] == s and "solve_s" in r for r in rows)}
    if args.json:
        print(json.dumps({"rows": rows, "medians": medians}, indent=2))
        return
    for scheme, m in medians.items():
        print(f"median {scheme:<16} build {m['build_s']:5.1f} s  solve {m['solve_s']:6.1f} s  "
              f"iterations {m['iterations']:5.0f}  peak memory {m['peak_memory_mb']:6.0f} MB")
    for scheme in medians:
        solved = [r for r in rows if r["scheme"] == scheme and "kam_peaks_nm" in r]
        print(f"{scheme}: paper 004's outcome (both KAM peaks lower, KFM peaks ≤ +5 %) on "
              f"{sum(map(meets_paper_result, solved))} of {len(solved)} trials")


def _format(row: dict) -> str:
    if "solve_s" not in row:
        return f"{row['trial']:<30} {row['scheme']:<16} {row['status']}"
    peaks = "  ".join(f"{name.upper()} " + "/".join(f"{v:.1f}" for v in row[f"{name}_peaks_nm"]["pre"]) + " → "
                      + "/".join(f"{v:.1f}" for v in row[f"{name}_peaks_nm"]["post"]) for name in ("kam", "kfm"))
    return (f"{row['trial']:<30} {row['scheme']:<16} {row['side']:<5} build {row['build_s']:5.1f} s  "
            f"solve {row['solve_s']:6.1f} s  {row['iterations']:4d} it  {row['peak_memory_mb']:6.0f} MB  "
            f"{row['status']}  {peaks} N·m  {'meets' if meets_paper_result(row) else 'misses'} paper 004's outcome")


if __name__ == "__main__":
    main()
