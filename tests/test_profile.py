"""collocate.formulations.profile: Ipopt's timing table read back from a real Ipopt log, and the formatted profile."""

from __future__ import annotations

import casadi as ca
import pytest

from collocate.formulations.profile import build_profile, format_profile, ipopt_timing


def _rosenbrock(log):
    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2, "g": x[0] + x[1]}
    solver = ca.nlpsol("s", "ipopt", nlp, {"print_time": False, "ipopt": {
        "print_level": 0, "sb": "yes", "output_file": str(log), "file_print_level": 5,
        "print_timing_statistics": "yes"}})
    solver(x0=[-1.2, 1.0], lbg=-10, ubg=10)
    return solver.stats()


@pytest.mark.solve
def test_timing_table_and_profile_from_a_real_ipopt_log(tmp_path):
    log = tmp_path / "ipopt.log"
    stats = _rosenbrock(log)
    timing = ipopt_timing(log)
    assert {"OverallAlgorithm", "StdAugSystemSolverMultiSolve", "LinearSystemBackSolve"} <= set(timing)
    assert all(v >= 0 for v in timing.values())
    profile = build_profile({"transcription": 0.5}, stats, timing["OverallAlgorithm"], stats["iter_count"], timing)
    fe = profile["solve"]["function_evaluations"]["by_function"]
    assert fe["nlp_hess_l"]["calls"] == stats["n_call_nlp_hess_l"] > 0
    text = format_profile(profile)
    assert "Hessian of the Lagrangian" in text and "linear algebra (MUMPS)" in text and "iterations" in text


def test_missing_log_gives_no_linear_algebra_figure(tmp_path):
    assert ipopt_timing(tmp_path / "none.log") == {}
    profile = build_profile({}, {}, 1.0, 3, {})
    assert profile["solve"]["linear_algebra"]["seconds"] is None
    assert "n/a" in format_profile(profile)
