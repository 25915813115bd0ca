"""Benchmark: the per-node dynamics residual (inverse dynamics + 12 contact spheres) of a model, its Jacobian and
its Hessian-of-Lagrangian block — CasADi SX instruction counts and evaluation time per node.

    python benchmarks/dynamics.py [--model models/gait3d.xml] [--nodes 200] [--repeats 20]

Times are for CasADi's SX virtual machine, evaluated over ``--nodes`` nodes with ``Function.map`` (serial),
best of ``--repeats``; divided by the node count.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import casadi as ca
import numpy as np

import collocate

ROOT = Path(__file__).resolve().parents[1]


def kernels(model):
    """The residual r(x) with x = (q, q̇, q̈), its Jacobian dr/dx and the Hessian of λᵀr, as SX Functions."""
    n = model.n
    x = ca.SX.sym("x", 3 * n)
    lam = ca.SX.sym("lam", n)
    r = model.dynamics_residual_function(x[:n], x[n:2 * n], x[2 * n:], ca.DM.zeros(3))
    jac = ca.jacobian(r, x)
    hess = ca.hessian(ca.dot(lam, r), x)[0]
    return {
        "residual": ca.Function("residual", [x, lam], [r]),
        "jacobian": ca.Function("jacobian", [x, lam], [jac]),
        "hessian": ca.Function("hessian", [x, lam], [ca.tril(hess)]),
    }


def time_per_node(fn, nodes, repeats, rng, n):
    mapped = fn.map(nodes)
    x = rng.normal(scale=0.1, size=(3 * n, nodes))
    lam = rng.normal(size=(n, nodes))
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        mapped(x, lam)
        best = min(best, time.perf_counter() - t0)
    return best / nodes


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default=str(ROOT / "models" / "gait3d.xml"))
    parser.add_argument("--nodes", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args(argv)
    model = collocate.load_model(args.model)
    t0 = time.perf_counter()
    fns = kernels(model)
    build = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    print(f"{model!r}")
    print(f"symbolic build of the three kernels: {build:.2f} s (casadi {ca.__version__})")
    print(f"{'kernel':<10} {'SX instructions':>16} {'nonzeros out':>13} {'µs per node':>12}")
    for name, fn in fns.items():
        us = 1e6 * time_per_node(fn, args.nodes, args.repeats, rng, model.n)
        print(f"{name:<10} {fn.n_instructions():>16,d} {fn.sparsity_out(0).nnz():>13,d} {us:>12.1f}")


if __name__ == "__main__":
    main()
