"""Ipopt on a transcribed NLP: collocate's default options, one call, and what came back.

Any formulation whose NLP is a :class:`~collocate.formulations.transcription.Transcription`-like object (``nlp``,
``derivatives``, ``x0``, bounds) is solved here.
"""

from __future__ import annotations

import os
import resource
import time
from dataclasses import dataclass, field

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


def run_ipopt(tr, options: dict | None = None, log_file: str | os.PathLike | None = None,
              print_time: bool = False) -> IpoptResult:
    """Solve the transcribed NLP ``tr`` with Ipopt (exact Hessian by default). With a ``log_file`` the full Ipopt
    log, timing statistics included, is written there and read back into ``IpoptResult.timing``."""
    # MUMPS's BLAS (CasADi's OpenBLAS, loaded with the Ipopt plugin) threads spin on this machine's 2 cores: one
    # BLAS thread made the RCNL trapezoidal solve 1.40 s instead of 1.62-1.87 s. Set before the first Ipopt of
    # the process (OpenBLAS reads it when it loads); an explicit OPENBLAS_NUM_THREADS wins.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    ipopt = {**IPOPT_DEFAULTS, **(options or {})}
    if log_file is not None:
        ipopt["output_file"] = os.fspath(log_file)
        ipopt["file_print_level"] = 5
        ipopt.setdefault("print_timing_statistics", "yes")
    t_setup = time.perf_counter()
    solver = ca.nlpsol("solver", "ipopt", tr.nlp, {**tr.derivatives, "ipopt": ipopt, "print_time": print_time})
    t0 = time.perf_counter()
    sol = solver(x0=tr.x0, lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
    elapsed = time.perf_counter() - t0
    stats = solver.stats()
    return IpoptResult(np.array(sol["x"]).ravel(), stats.get("return_status", "unknown"),
                       bool(stats.get("success", False)), int(stats.get("iter_count", -1)), elapsed,
                       float(sol["f"]), stats, t0 - t_setup, ipopt_timing(log_file) if log_file else {})


def peak_memory_mb() -> float:
    """Peak resident memory of this process (MB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
