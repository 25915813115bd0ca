"""Ipopt on a transcribed NLP: collocate's default options, one call, and what came back.

Any formulation whose NLP is a :class:`~collocate.formulations.transcription.Transcription`-like object (``nlp``,
``derivatives``, ``x0``, bounds) is solved here.
"""

from __future__ import annotations

import os
import resource
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from .profile import ipopt_timing

#: Ipopt defaults (Moco's: convergence and constraint tolerance 1e-4); MUMPS without its own scaling/permuting
#: halved linear-solver time in the feasibility prototype (performance-notes.md). No NLP rescaling by Ipopt: the
#: transcription scales every variable and row itself, and Ipopt's gradient-based rescaling on top of it made
#: OpenCap unfiltered walking4 wander (91 iterations, objective up to 400; 27 without), leaving the other eleven
#: shared trials as they were (benchmarks/solve.py --trials all, docs/benchmarks.md).
IPOPT_DEFAULTS = {"tol": 1e-4, "constr_viol_tol": 1e-4, "max_iter": 1000, "mu_strategy": "adaptive",
                  "linear_solver": "mumps", "mumps_permuting_scaling": 0, "mumps_scaling": 0,
                  "nlp_scaling_method": "none", "hessian_approximation": "exact", "print_level": 5}


@dataclass
class IpoptResult:
    """What Ipopt returned: scaled solution vector, status text, success flag, iterations, timings (s)."""

    x: np.ndarray
    status: str
    success: bool
    iterations: int
    solve_seconds: float
    objective: float
    stats: dict
    setup_seconds: float = 0.0  # building the nlpsol (Ipopt interface, derivative functions)
    # Ipopt's timing statistics (collocate.formulations.profile.ipopt_timing)
    timing: dict = field(default_factory=dict)
    lam_g: np.ndarray | None = None  # constraint multipliers (of the scaled rows)
    lam_x: np.ndarray | None = None  # bound multipliers (of the scaled variables)
    message: str = ""  # Ipopt's own last words (its log's EXIT line and exception message; "" without a log)


class IterationCallback(ca.Callback):
    """Ipopt's per-iteration callback: calls ``report(iteration, objective, infeasibility, elapsed_s)`` with the
    largest constraint violation max(lbg − g, g − ubg, 0) of the (scaled) NLP."""

    def __init__(self, nx: int, lbg, ubg, report):
        ca.Callback.__init__(self)
        self.nx, self.lbg, self.ubg = nx, np.asarray(lbg, float), np.asarray(ubg, float)
        self.report, self.iteration, self.start = report, 0, time.perf_counter()
        self.construct("iteration_callback", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = {"x": self.nx, "lam_x": self.nx, "g": self.lbg.size, "lam_g": self.lbg.size, "f": 1}.get(ca.nlpsol_out(i))
        return ca.Sparsity.dense(n, 1) if n is not None else ca.Sparsity(0, 0)

    def eval(self, arg):
        g = np.asarray(arg[2], float).ravel()
        violation = float(np.max(np.maximum(np.maximum(self.lbg - g, g - self.ubg), 0.0), initial=0.0))
        self.report(self.iteration, float(arg[1]), violation, time.perf_counter() - self.start)
        self.iteration += 1
        return [0]


def progress_line(label: str, stream=None):
    """A ``report`` for :class:`IterationCallback` that rewrites one line in place on a terminal: iteration,
    objective, infeasibility, elapsed seconds. ``finish()`` on the returned function ends the line."""
    stream = stream or sys.stdout

    def report(iteration, objective, infeasibility, elapsed_s):
        stream.write(f"\r{label}: iteration {iteration:4d}  objective {objective:11.6g}  infeasibility "
                     f"{infeasibility:8.2e}  {elapsed_s:6.1f} s ")
        stream.flush()

    report.finish = lambda: (stream.write("\n"), stream.flush())
    return report


def run_ipopt(tr, options: dict | None = None, log_file: str | os.PathLike | None = None,
              print_time: bool = False, progress=None) -> IpoptResult:
    """Solve the transcribed NLP ``tr`` with Ipopt (exact Hessian by default; :data:`IPOPT_DEFAULTS`, then the
    transcription's own ``ipopt_options`` if it has any, then ``options``). With a ``log_file`` the full Ipopt
    log, timing statistics included, is written there and read back into ``IpoptResult.timing``. ``progress``:
    ``report(iteration, objective, infeasibility, elapsed_s)`` called after every iteration (e.g.
    :func:`progress_line`)."""
    # MUMPS's BLAS (CasADi's OpenBLAS, loaded with the Ipopt plugin) threads spin on this machine's 2 cores: one
    # BLAS thread made the RCNL trapezoidal solve 1.40 s instead of 1.62-1.87 s. Set before the first Ipopt of
    # the process (OpenBLAS reads it when it loads); an explicit OPENBLAS_NUM_THREADS wins.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    ipopt = {**IPOPT_DEFAULTS, **getattr(tr, "ipopt_options", {}), **(options or {})}
    if ipopt.get("print_level") == 0:
        ipopt.setdefault("sb", "yes")  # no Ipopt banner on a quiet terminal (the log file keeps its header)
    if log_file is not None:
        ipopt["output_file"] = os.fspath(log_file)
        ipopt["file_print_level"] = 5
        ipopt.setdefault("print_timing_statistics", "yes")
    t_setup = time.perf_counter()
    extra = {}
    if progress is not None:
        extra["iteration_callback"] = IterationCallback(tr.x0.size, tr.lbg, tr.ubg, progress)
    solver = ca.nlpsol("solver", "ipopt", tr.nlp, {**tr.derivatives, "ipopt": ipopt, "print_time": print_time,
                                                   **extra})
    t0 = time.perf_counter()
    multipliers = {name: value for name, value in (("lam_g0", getattr(tr, "lam_g0", None)),
                                                    ("lam_x0", getattr(tr, "lam_x0", None))) if value is not None}
    sol = solver(x0=tr.x0, lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg, **multipliers)
    elapsed = time.perf_counter() - t0
    if hasattr(progress, "finish"):
        progress.finish()
    stats = solver.stats()
    return IpoptResult(np.array(sol["x"]).ravel(), stats.get("return_status", "unknown"),
                       bool(stats.get("success", False)), int(stats.get("iter_count", -1)), elapsed,
                       float(sol["f"]), stats, t0 - t_setup, ipopt_timing(log_file) if log_file else {},
                       np.array(sol["lam_g"]).ravel(), np.array(sol["lam_x"]).ravel(),
                       ipopt_exit_message(log_file) if log_file else "")


def ipopt_exit_message(log_file: str | os.PathLike) -> str:
    """Ipopt's last words in its log: the EXIT line's text, after the message of the exception that ended the
    run if one did (e.g. "Library loading failure: libhsl.so: cannot open shared object file: ...")."""
    try:
        lines = Path(log_file).read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return ""
    exit_line = next((line.removeprefix("EXIT:").strip().rstrip(".") for line in reversed(lines)
                      if line.startswith("EXIT:")), "")
    cause = next((line.split(":", 1)[1].strip() for line in lines if line.strip().startswith("Exception message:")),
                 "")
    return f"{exit_line}: {cause}" if exit_line and cause else exit_line or cause


def peak_memory_mb() -> float:
    """Peak resident memory of this process (MB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
