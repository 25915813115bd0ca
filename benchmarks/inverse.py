"""Benchmark: the inverse-dynamics optimization (paper 002) on the RCNL patient's right gait cycle — solve time,
iterations and result of each solver on the same residuals, and the two paper-002 weight sets.

    python benchmarks/inverse.py [--solvers levenberg-marquardt minpack ipopt] [--no-compile] [--json]

Per solver and weight set it prints the solve seconds (build and the one-time kernel compile excluded), Jacobian
evaluations (LM) or iterations (Ipopt), the cost, the affected knee's KAM peaks nominal → design (N·m) with their
reductions (%), and the RMS changes of the reality terms (mm, deg, N, N·m) — and the time ratio of each solver to
the first one, measured in this process. Target (issue 16, this 2-core machine): ≤ 10 s per optimization (papers:
45 min with finite differences, about 10 min with automatic differentiation).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from collocate.formulations import inverse
from collocate.problem.file import load_problem

ROOT = Path(__file__).resolve().parents[1]
SETS = {"set 1": ROOT / "problems" / "fregly2007_set1.yaml", "set 2": ROOT / "problems" / "fregly2007_set2.yaml"}
PAPER = {"set 1": (32, 34), "set 2": (54, 56)}  # paper 002's KAM reductions (%), first and second peak


def run(path: Path, solver: str, compile_kernels: bool) -> dict:
    built = inverse.build(load_problem(path, [f"inverse.solver={solver}"]), verbose=False,
                          compile_kernels=compile_kernels and solver != "ipopt")
    solution = built.solve(None, verbose=False)
    kam = solution.peaks()["kam"]
    return {"solver": solver, "status": solution.status, "iterations": solution.iterations,
            "evaluations": solution.evaluations, "solve_s": solution.solve_seconds, "build_s": built.build_seconds,
            "cost": solution.objective, "kam_nominal_nm": kam["nominal"], "kam_design_nm": kam["post"],
            "kam_reduction_pct": [100 * (a - b) / a for a, b in zip(kam["nominal"], kam["post"])],
            "reality_rms": solution.reality(), "fit_rms": built.fit_rms}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solvers", nargs="+", default=["levenberg-marquardt", "minpack", "ipopt"])
    parser.add_argument("--no-compile", action="store_true", help="CasADi's virtual machine instead of compiled C")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows = [{"set": name, **run(path, solver, not args.no_compile)}
            for name, path in SETS.items() for solver in args.solvers]
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    first = {r["set"]: r["solve_s"] for r in rows if r["solver"] == args.solvers[0]}
    print(f"fit RMS: {', '.join(f'{k} {v:.3g}' for k, v in rows[0]['fit_rms'].items())}")
    for r in rows:
        pair = lambda values: "/".join(f"{v:.1f}" for v in values)  # noqa: E731
        kam = f"{pair(r['kam_nominal_nm'])} → {pair(r['kam_design_nm'])}"
        reduction = "/".join(f"{v:.0f}" for v in r["kam_reduction_pct"])
        paper = "/".join(str(v) for v in PAPER[r["set"]])
        reality = ", ".join(f"{k} {v:.2f}" for k, v in r["reality_rms"].items() if k != "knee_adduction")
        print(f"{r['set']} {r['solver']:<20} {r['status']:<22} {r['iterations']:>4} it {r['solve_s']:6.1f} s "
              f"(×{r['solve_s'] / first[r['set']]:.2f}) cost {r['cost']:.1f}; KAM {kam} N·m (−{reduction} %, paper "
              f"−{paper} %); reality RMS {reality}")


if __name__ == "__main__":
    main()
