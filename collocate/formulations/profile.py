"""Where a solve's time went: build (problem and data, transcription, solver setup), function evaluations by
kind, linear algebra and the rest of Ipopt, per iteration — ``collocate solve --profile`` and
``summary.json["profile"]``.

Sources: the build stages timed by :func:`collocate.solve`; CasADi's ``nlpsol`` statistics (wall time and
calls of each NLP function: objective, gradient, constraints, Jacobian, Hessian of the Lagrangian); Ipopt's own
``print_timing_statistics`` table, read back from its log (linear-system factorization, back-solves, …).
All times are wall-clock seconds.
"""

from __future__ import annotations

import re
from pathlib import Path

#: CasADi nlpsol function name → what it evaluates
FUNCTIONS = {
    "nlp_hess_l": "Hessian of the Lagrangian",
    "nlp_jac_g": "constraint Jacobian (dynamics + defects)",
    "nlp_g": "constraints",
    "nlp_grad_f": "objective gradient",
    "nlp_f": "objective",
}
#: Ipopt's timing row of every solve with the augmented (KKT) system, wherever it is called from (search
#: directions, the adaptive barrier update's probing, multiplier initialization): the linear algebra. With MUMPS
#: the numeric factorization happens inside it (Ipopt's own LinearSystemFactorization row stays 0).
LINEAR_ALGEBRA = "StdAugSystemSolverMultiSolve"
#: its parts that Ipopt times separately
LINEAR_ALGEBRA_PARTS = ("LinearSystemSymbolicFactorization", "LinearSystemFactorization", "LinearSystemBackSolve",
                        "LinearSystemScaling", "LinearSystemStructureConverter")
_ROW = re.compile(r"^\s*(\w+)\.*:\s+[0-9.eE+-]+ \(sys:\s+[0-9.eE+-]+ wall:\s+([0-9.eE+-]+)\)")


def ipopt_timing(log: str | Path) -> dict[str, float]:
    """Ipopt's timing-statistics rows (name → wall s) from a log written with ``print_timing_statistics yes``;
    empty when the log has none (the last table wins: a Hermite–Simpson log holds one solve)."""
    path = Path(log)
    if not path.is_file():
        return {}
    rows: dict[str, float] = {}
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith("Timing Statistics"):
            rows = {}
        match = _ROW.match(line)
        if match:
            rows[match.group(1)] = float(match.group(2))
    return rows


def build_profile(stages: dict[str, float], stats: dict, solve_seconds: float, iterations: int,
                  timing: dict[str, float], warm_start_seconds: float = 0.0) -> dict:
    """The profile as a JSON-ready dict. ``stages``: build stage → s; ``stats``: ``nlpsol.stats()``;
    ``solve_seconds``: Ipopt's wall time for the final solve (without a warm start);
    ``timing``: :func:`ipopt_timing`."""
    evaluations = {}
    for name, label in FUNCTIONS.items():
        seconds = float(stats.get(f"t_wall_{name}", 0.0))
        calls = int(stats.get(f"n_call_{name}", 0))
        if calls:
            evaluations[name] = {"what": label, "seconds": seconds, "calls": calls,
                                 "ms_per_call": 1e3 * seconds / calls}
    eval_total = sum(e["seconds"] for e in evaluations.values())
    linear = {name: timing[name] for name in LINEAR_ALGEBRA_PARTS if name in timing}
    linear_total = timing.get(LINEAR_ALGEBRA)
    other = solve_seconds - eval_total - (linear_total or 0.0)
    return {
        "build": {"seconds": sum(stages.values()), "stages": stages},
        "solve": {"seconds": solve_seconds, "iterations": iterations,
                  "seconds_per_iteration": solve_seconds / iterations if iterations > 0 else None,
                  "function_evaluations": {"seconds": eval_total, "by_function": evaluations},
                  "linear_algebra": {"seconds": linear_total, "by_step": linear},
                  "other_ipopt": other},
        "warm_start_seconds": warm_start_seconds,
    }


def format_profile(profile: dict) -> str:
    """A readable table of :func:`build_profile`'s dict."""
    build, solve = profile["build"], profile["solve"]
    total = solve["seconds"] or float("nan")
    pct = lambda s: f"{100 * s / total:5.1f} %" if s is not None else "   n/a"  # noqa: E731
    lines = ["where the time went (wall s)",
             f"  build {build['seconds']:8.2f}   " + ", ".join(f"{k} {v:.2f}" for k, v in build["stages"].items())]
    if profile.get("warm_start_seconds"):
        lines.append(f"  warm start {profile['warm_start_seconds']:6.2f}   (trapezoidal solve for the "
                     "Hermite–Simpson guess, included in solve_seconds)")
    per = solve["seconds_per_iteration"]
    lines.append(f"  solve {solve['seconds']:8.2f}   {solve['iterations']} iterations"
                 + (f", {1e3 * per:.0f} ms each" if per else ""))
    fe = solve["function_evaluations"]
    lines.append(f"    function evaluations {fe['seconds']:7.2f}  {pct(fe['seconds'])}")
    for e in sorted(fe["by_function"].values(), key=lambda e: -e["seconds"]):
        lines.append(f"      {e['what']:<42} {e['seconds']:7.2f}  {pct(e['seconds'])}  "
                     f"{e['calls']:4d} calls, {e['ms_per_call']:7.1f} ms each")
    la = solve["linear_algebra"]
    if la["seconds"] is None:
        lines.append("    linear algebra           n/a      (no Ipopt timing statistics in the log)")
    else:
        parts = ", ".join(f"{k.removeprefix('LinearSystem')} {v:.2f}" for k, v in la["by_step"].items() if v >= 0.005)
        lines.append(f"    linear algebra (MUMPS) {la['seconds']:7.2f}  {pct(la['seconds'])}  "
                     f"(KKT solves incl. factorization{'; of which ' + parts if parts else ''})")
    lines.append(f"    other Ipopt            {solve['other_ipopt']:7.2f}  {pct(solve['other_ipopt'])}  "
                 "(line search, iterate updates, residuals, printing)")
    return "\n".join(lines)
