"""Benchmark: a study's wall time with one and with two workers (the same study, fresh output folders, run back to
back in this process), and a variant sweep with and without warm starts.

    python benchmarks/study.py [--study studies/shared_trials.yaml] [--workers 1 2] [--set FIELD=VALUE ...]
    python benchmarks/study.py --sweep [--values 10 30 100 300]

The first prints per run the wall time and the ratio to the first run (target, issue 17, this 2-core machine:
2 workers ≤ 0.6 × 1 worker). The sweep runs the knee-adduction effort factor over ``--values`` on RCNL right
stance 0 (paper 004's problem, simulated baseline on) with ``warm_start`` false and true and prints per variant the
iterations and solve seconds, and the totals.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import yaml

from collocate.study import load_study, run_study

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "shared_trials.yaml"
FACTOR = "goals.effort.factors.knee_adduction_{affected}"


def timed_run(study_file: Path, workers: int, overrides, out: Path) -> tuple[float, list]:
    t0 = time.perf_counter()
    run = run_study(load_study(study_file, overrides), out, workers=workers, progress=False, report=False)
    return time.perf_counter() - t0, run.records


def sweep_study(folder: Path, values, warm: bool) -> Path:
    """RCNL stance 0 of studies/shared_trials.yaml with the knee-adduction factor swept."""
    data = yaml.safe_load(STUDY.read_text())
    rcnl = data["participants"][0]
    rcnl["model"] = str((STUDY.parent / rcnl["model"]).resolve())
    trial = dict(rcnl["trials"][0])
    for key in ("ik", "grf"):
        trial[key] = str((STUDY.parent / trial[key]).resolve())
    rcnl["trials"] = [trial]
    study = {"name": f"sweep_{'warm' if warm else 'cold'}",
             "problems": [str(ROOT / "problems" / "gupta2022_kam_reduction.yaml")],
             "participants": [rcnl], "variants": {FACTOR: list(values)}, "warm_start": warm}
    path = folder / f"{study['name']}.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


def _outcome(out: Path, record: dict) -> dict:
    """The job's objective and KAM peaks after (N·m), from its summary.json."""
    if not record.get("result_dir"):
        return {}
    summary = json.loads((out / record["result_dir"] / "summary.json").read_text())
    return {"objective": summary["objective"], "kam_post_nm": summary["kam_peaks_nm"]["post"]}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=STUDY)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--set", action="append", default=[], dest="overrides", metavar="FIELD=VALUE")
    parser.add_argument("--sweep", action="store_true", help="the warm-start sweep instead")
    parser.add_argument("--values", type=float, nargs="+", default=[10, 30, 100, 300])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        if args.sweep:
            for warm in (False, True):
                seconds, records = timed_run(sweep_study(scratch, args.values, warm), 1, args.overrides,
                                             scratch / f"out_{warm}")
                rows.append({"warm_start": warm, "wall_s": seconds, "jobs": [
                    {"variant": r["variant"][FACTOR], "status": r["status"], "iterations": r.get("iterations"),
                     "solve_s": r.get("solve_seconds"), "warm_started": r.get("warm_started"),
                     "baseline_reused": r.get("baseline_reused"), "job_s": r.get("seconds"),
                     **_outcome(scratch / f"out_{warm}", r)} for r in records]})
        else:
            for workers in args.workers:
                seconds, records = timed_run(args.study, workers, args.overrides, scratch / f"out_{workers}")
                rows.append({"workers": workers, "wall_s": seconds, "jobs": len(records),
                             "failed": [r["trial"] for r in records if r["status"] != "success"],
                             "job_seconds_sum": sum(r.get("seconds", 0.0) for r in records)})
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    for row in rows:
        if args.sweep:
            print(f"warm_start={row['warm_start']}: wall {row['wall_s']:.1f} s")
            for j in row["jobs"]:
                print(f"  factor {j['variant']:>6g}: {j['status']:<8} {j['iterations']} it, solve "
                      f"{j['solve_s']:.2f} s, job {j['job_s']:.1f} s (warm {j['warm_started']}, baseline reused "
                      f"{j['baseline_reused']}); objective {j.get('objective', float('nan')):.6g}, KAM after "
                      f"{j.get('kam_post_nm')} N·m")
            print(f"  total: {sum(j['iterations'] for j in row['jobs'])} iterations, "
                  f"{sum(j['solve_s'] for j in row['jobs']):.1f} s solve, "
                  f"{sum(j['job_s'] for j in row['jobs']):.1f} s jobs")
        else:
            print(f"workers {row['workers']}: wall {row['wall_s']:.1f} s for {row['jobs']} jobs "
                  f"(ratio to the first run {row['wall_s'] / rows[0]['wall_s']:.2f}); failed: "
                  f"{row['failed'] or 'none'}")


if __name__ == "__main__":
    main()
