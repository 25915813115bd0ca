"""Levenberg–Marquardt for a residual vector with an exact Jacobian, on the normal equations.

SciPy's ``least_squares(method="lm")`` (MINPACK) factors the m × n Jacobian by an unblocked QR at every
iteration; on the inverse formulation's 3838 × 620 Jacobians that took ~1 s an iteration here, 90 % of its time
(docs/benchmarks.md). This solver forms JᵀJ with BLAS (~0.02 s), solves (JᵀJ + μ·D) h = −Jᵀr by Cholesky with
Marquardt's scaling D = the largest diag(JᵀJ) seen, and updates μ by Nielsen's rule (Madsen, Nielsen &
Tingleff 2004, *Methods for non-linear least squares problems*, §3.2). For these well-determined problems the
normal equations' squared condition number is harmless (the Jacobian is checked against finite differences in the
tests).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import LinAlgError, cho_solve


#: ½|r|² below which a point where no step decreases the cost is a zero-residual optimum, not a stall: the
#: residual is round-off (the inverse formulation started at its own nominal motion: 3e-26 with |Jᵀr|∞ 7e-10)
ZERO_COST = 1e-20


def levenberg_marquardt(residual_and_jacobian, residual, x0, max_iterations: int = 200, tolerance: float = 1e-8,
                        gradient_tolerance: float = 1e-10) -> dict:
    """Minimize ½|r(x)|². ``residual_and_jacobian(x) -> (r, J)``, ``residual(x) -> r``. Stops when the relative
    decrease of the cost or the relative step falls below ``tolerance``, or |Jᵀr|∞ below ``gradient_tolerance``
    × (1 + cost), or (success too) when no step decreases a cost already below :data:`ZERO_COST`. Returns ``x``,
    ``cost`` (½|r|²), ``success``, ``status``, ``iterations`` (Jacobian evaluations) and ``evaluations``
    (residual evaluations)."""
    x = np.asarray(x0, float).copy()
    r, J = residual_and_jacobian(x)
    cost = 0.5 * float(r @ r)
    A, g = J.T @ J, J.T @ r
    scale = np.maximum(np.diag(A).copy(), 1e-12)
    mu, nu = 1e-3, 2.0
    iterations, evaluations, status = 1, 1, "maximum iterations"
    while iterations < max_iterations:
        if np.max(np.abs(g)) <= gradient_tolerance * (1.0 + cost):
            status = "success: gradient"
            break
        try:
            h = cho_solve((np.linalg.cholesky(A + mu * np.diag(scale)), True), -g, check_finite=False)
        except (LinAlgError, np.linalg.LinAlgError):
            mu, nu = mu * nu, nu * 2
            continue
        trial = x + h
        r_trial = residual(trial)
        evaluations += 1
        cost_trial = 0.5 * float(r_trial @ r_trial)
        predicted = 0.5 * float(h @ (mu * scale * h - g))
        rho = (cost - cost_trial) / predicted if predicted > 0 else -1.0
        if rho > 0:
            decrease = cost - cost_trial
            x = trial
            r, J = residual_and_jacobian(x)
            iterations += 1
            evaluations += 1
            cost = 0.5 * float(r @ r)
            A, g = J.T @ J, J.T @ r
            scale = np.maximum(scale, np.diag(A))
            mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
            if decrease <= tolerance * cost:
                status = "success: cost"
                break
            if np.linalg.norm(h) <= tolerance * (np.linalg.norm(x) + tolerance):
                status = "success: step"
                break
        else:
            mu, nu = mu * nu, nu * 2
            if mu > 1e20:
                status = "success: zero residual" if cost <= ZERO_COST else "stalled: no decrease"
                break
    return {"x": x, "cost": cost, "success": status.startswith("success"), "status": status,
            "iterations": iterations, "evaluations": evaluations}
