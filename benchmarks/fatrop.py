"""Benchmark: FATROP (the structure-exploiting OCP interior-point solver in CasADi's wheel) against Ipopt + MUMPS
on the same trapezoidal KAM problem (issue 7, lever 2).

    python benchmarks/fatrop.py [--trials rcnl_knee_oa,opencap_subject4_walking1,rajagopal_walk] [--compile-kernels]

FATROP needs a stage-wise OCP: x_{k+1} = F(x_k, w_k) as the only constraints that couple stages, path
constraints on (x_k, w_k). collocate's trapezoidal NLP has per-point blocks x_k = [q, q̇, q̈, e]/scale and
defects that couple x_k and x_{k+1} both ways, so it is rewritten, exactly, with controls w_k = [q̈_{k+1}, e_{k+1}]:

    q_{k+1} = q_k + h q̇_k + h²/4 (q̈_k + q̈_{k+1}),   q̇_{k+1} = q̇_k + h/2 (q̈_k + q̈_{k+1}),
    q̈_{k+1} = w_q̈,   e_{k+1} = w_e       (linear),    path: the dynamics rows at x_k,

which is the trapezoidal rule solved for stage k+1. Cost, dynamics rows, bounds and guess are collocate's (the
same mapped per-point kernel). FATROP's ``nlpsol`` takes no user derivative functions (``grad_f``, ``jac_g``,
``hess_lag`` are options of the Ipopt interface only), so CasADi differentiates the MX graph for it, while Ipopt
gets collocate's hand-assembled block-diagonal Jacobian and Hessian.
Prints, per trial: solve seconds, iterations, objective and status of each solver, the largest joint-angle
difference between the two solutions, and the ratio Ipopt/FATROP.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from solve import GUPTA, QUICK, affected_side, overrides  # noqa: E402


def stagewise(tr):
    """The FATROP form of a trapezoidal :class:`~collocate.formulations.transcription.Transcription`: nlp dict, bounds,
    guess, ``to_x(z)`` mapping a solution back to collocate's layout, and the number of constraints."""
    n, na = tr.n, tr.na
    nx, nw = 3 * n + na, n + na
    M = tr.times.size
    nz = M * nx + (M - 1) * nw
    start = np.arange(M) * (nx + nw)
    x_idx = (start[:, None] + np.arange(nx)[None]).ravel()
    w_idx = (start[:-1, None] + nx + np.arange(nw)[None]).ravel()
    S_x = ca.DM(ca.Sparsity.triplet(nx * M, nz, list(range(nx * M)), x_idx.tolist()), 1.0)
    S_w = ca.DM(ca.Sparsity.triplet(nw * (M - 1), nz, list(range(nw * (M - 1))), w_idx.tolist()), 1.0)

    z = ca.MX.sym("z", nz)
    x = ca.mtimes(S_x, z)
    X, W = ca.reshape(x, nx, M), ca.reshape(ca.mtimes(S_w, z), nw, M - 1)
    s = ca.DM(tr.scale)
    Xu = X * ca.repmat(s, 1, M)
    s_w = ca.vertcat(s[2 * n:3 * n], s[3 * n:])
    Wu = W * ca.repmat(s_w, 1, M - 1)
    h = ca.repmat(ca.DM(np.diff(tr.times)).T, n, 1)
    q, u, a = Xu[:n, :-1], Xu[n:2 * n, :-1], Xu[2 * n:3 * n, :-1]
    a_next, e_next = Wu[:n, :], Wu[n:, :]
    nxt = ca.vertcat(q + h * u + h**2 / 4 * (a + a_next), u + h / 2 * (a + a_next), a_next, e_next)
    gaps = X[:, 1:] - nxt / ca.repmat(s, 1, M - 1)  # (nx, M-1), scaled, +I on x_{k+1}

    # rows, stage by stage: gap_k (nx) then dynamics_k (n); the last stage has dynamics only
    order = []
    for k in range(M):
        if k < M - 1:
            order += list(n * M + k * nx + np.arange(nx))
        order += list(k * n + np.arange(n))
    P = ca.DM(ca.Sparsity.triplet(len(order), len(order), list(range(len(order))), order), 1.0)
    # FATROP's nlpsol takes no user derivative functions (grad_f/jac_g/hess_lag are Ipopt-interface options), so
    # its NLP is the plain MX graph and CasADi differentiates the mapped per-point kernel itself
    g_of_x = ca.Function("g_of_x", [tr.nlp["x"]], [tr.nlp["g"]])
    f_of_x = ca.Function("f_of_x", [tr.nlp["x"]], [tr.nlp["f"]])
    g_plain = ca.mtimes(P, ca.vertcat(g_of_x(x)[:n * M], ca.vec(gaps)))
    nlp = {"x": z, "f": f_of_x(x), "g": g_plain}

    def place(x_values, w_values):
        out = np.empty(nz)
        out[x_idx], out[w_idx] = x_values, w_values
        return out

    def w_of(xv):
        blocks = np.asarray(xv).reshape(M, nx)[1:]
        return np.hstack([blocks[:, 2 * n:3 * n], blocks[:, 3 * n:]]).ravel()

    lb, ub = np.asarray(tr.lbx), np.asarray(tr.ubx)
    bounds = (place(lb, w_of(lb)), place(ub, w_of(ub)))
    guess = place(tr.x0, w_of(tr.x0))
    return nlp, bounds, guess, (lambda zv: np.asarray(zv).ravel()[x_idx]), len(order)


def run(name: str, compile_kernels: bool, threads: int) -> dict:
    from collocate.formulations.collocation import build
    from collocate.formulations.ipopt import IPOPT_DEFAULTS, run_ipopt
    from collocate.problem.file import load_problem

    problem = load_problem(GUPTA, overrides(name, "trapezoidal") + [f"participant.affected_side={affected_side(name)}"])
    setup = build(problem, parallel="thread", threads=threads, compile_kernels=compile_kernels)
    tr = setup.transcription
    ipopt = run_ipopt(tr, {**problem.solver, "print_level": 0})

    nlp, (lbz, ubz), z0, to_x, ng = stagewise(tr)
    tol = {**IPOPT_DEFAULTS, **problem.solver}.get("tol", 1e-4)
    opts = {"structure_detection": "auto", "equality": [True] * ng, "print_time": False,
            "fatrop": {"print_level": 0, "tol": tol, "max_iter": 1000}}
    t_setup = time.perf_counter()
    solver = ca.nlpsol("fatrop", "fatrop", nlp, opts)
    setup_s = time.perf_counter() - t_setup
    t0 = time.perf_counter()
    sol = solver(x0=z0, lbx=lbz, ubx=ubz, lbg=0, ubg=0)
    fatrop_s = time.perf_counter() - t0
    stats = solver.stats()
    x_fatrop = to_x(sol["x"])
    # Ipopt on the very NLP FATROP got (CasADi's derivatives too): separates the solver from the derivatives
    same = ca.nlpsol("ipopt_stagewise", "ipopt", nlp, {"print_time": False, "ipopt": {
        **IPOPT_DEFAULTS, **problem.solver, "print_level": 0}})
    t1 = time.perf_counter()
    same_sol = same(x0=z0, lbx=lbz, ubx=ubz, lbg=0, ubg=0)
    same_s = time.perf_counter() - t1
    q_ipopt, q_fatrop = tr.unpack(ipopt.x)["q"], tr.unpack(x_fatrop)["q"]
    rot = [i for i, c in enumerate(setup.model.coordinates) if c.kind != "slide"]
    g_fatrop = np.array(ca.Function("g", [tr.nlp["x"]], [tr.nlp["g"]])(x_fatrop)).ravel()
    return {"trial": name, "ipopt": {"status": ipopt.status, "solve_s": ipopt.solve_seconds,
                                     "iterations": ipopt.iterations, "objective": ipopt.objective},
            "fatrop": {"status": stats.get("return_status", "?"), "success": bool(stats.get("success")),
                       "solve_s": fatrop_s, "setup_s": setup_s, "iterations": int(stats.get("iter_count", -1)),
                       "objective": float(sol["f"]),
                       "max_constraint_violation_in_collocate_nlp": float(np.abs(g_fatrop).max())},
            "ipopt_on_fatrop_nlp": {"solve_s": same_s, "iterations": int(same.stats().get("iter_count", -1)),
                                    "objective": float(same_sol["f"]), "status": same.stats().get("return_status")},
            "max_joint_angle_diff_deg": float(np.degrees(np.abs(q_ipopt[:, rot] - q_fatrop[:, rot]).max())),
            "ratio_ipopt_over_fatrop": ipopt.solve_seconds / fatrop_s}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", default=",".join(QUICK))
    parser.add_argument("--compile-kernels", action="store_true")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args(argv)
    print("trial                      Ipopt (collocate's derivatives): solve s, iterations, objective | FATROP: "
          "solve s, iterations, objective, status | Ipopt on FATROP's NLP (CasADi's derivatives): solve s, "
          "iterations | max joint-angle diff | ratio Ipopt/FATROP", flush=True)
    for name in args.trials.split(","):
        try:
            r = run(name, args.compile_kernels, args.threads)
        except Exception as exc:  # one failure does not hide the other trials
            print(f"{name:<26} failed: {type(exc).__name__}: {str(exc)[:400]}", flush=True)
            continue
        i, f = r["ipopt"], r["fatrop"]
        print(f"{name:<26} {i['solve_s']:6.2f} {i['iterations']:4d} {i['objective']:.6g} | "
              f"{f['solve_s']:6.2f} {f['iterations']:4d} {f['objective']:.6g} {f['status']} "
              f"(viol {f['max_constraint_violation_in_collocate_nlp']:.1e}) | "
              f"{r['ipopt_on_fatrop_nlp']['solve_s']:6.2f} {r['ipopt_on_fatrop_nlp']['iterations']:4d} | "
              f"{r['max_joint_angle_diff_deg']:.3f} deg | "
              f"{r['ratio_ipopt_over_fatrop']:.2f}", flush=True)


if __name__ == "__main__":
    main()
