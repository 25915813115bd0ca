"""Benchmark: the same tracking problem solved by collocate and by OpenSim Moco (MocoCasADiSolver), per trial and
scheme — build and solve seconds, iterations, objectives, joint-angle and vertical-GRF RMS differences between
the two solutions, and the ratio of solve times Moco / collocate (issue 7).

    python benchmarks/vs_moco.py [--trials rajagopal_walk,opencap_subject4_walking1]
                                 [--schemes trapezoidal hermite-simpson] [--threads 2] [--json] [--workdir DIR]
                                 [--kernels auto|vm|compiled] [--no-anchor]

collocate solves each row twice: on the default path (``--kernels auto``: the model family's compiled kernels,
compiled untimed before the row when the cache lacks them) and on CasADi's SX virtual machine (``vm``, the path
without a C compiler); both ratios are printed. Moco runs with forward finite differences (as MocoTrack sets
them; its solver's default, central, is 3-4x slower per iteration). The plain MocoTrack anchor
(``../shared/bench/moco_anchor/moco_track.py``, a same-size Rajagopal problem written as a Moco user would) also
runs once per scheme, and its time sits in the table beside collocate's Rajagopal row (``ratio_anchor``).

The problem is problems/gupta2022_kam_reduction.yaml without the knee DOFs (OpenSim has no equivalent of
``--add-knee-dofs``), without effort factors, without data-relative bounds, on the right stance. Both sides read
one *comparison model* written by benchmarks/moco_side.py from the trial's .osim (forces and coupler constraints
removed; collocate's locked joints and the patella welded at the default pose; floor, contact spheres with exactly
the positions and parameters of collocate's import; one CoordinateActuator per collocate motor). collocate imports
it with ``model.contact=model`` and nothing locked. The Moco side gets collocate's reference (6 Hz filtered q and
its spline derivative q̇, on a 1 ms grid), weights, bounds, mesh, tolerances and initial guess. See
docs/benchmarks.md for what still differs.

Solves run one at a time (collocate in this process, Moco in a subprocess: opensim and casadi cannot share one).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
GUPTA = ROOT / "problems" / "gupta2022_kam_reduction.yaml"
MOCO_SIDE = Path(__file__).resolve().parent / "moco_side.py"
RAJ = DATA / "rajagopal_walk" / "moco_example3DWalking"

#: name -> model, ik, grf, mapping, mass kg, height m, contact ("moco": Moco example3DWalking's spheres;
#: "falisse2019": collocate's Falisse set A scaled to the foot)
TRIALS = {
    "rajagopal_walk": ("rajagopal_walk/moco_example3DWalking/subject_walk_scaled.osim",
                       "rajagopal_walk/moco_example3DWalking/coordinates.sto",
                       "rajagopal_walk/moco_example3DWalking/grf_walk.mot", None, 85.27, 1.80, "moco"),
    "opencap_subject4_walking1": ("opencap_subject4/Models/optimized_scale_and_markers.osim",
                                  "opencap_subject4/IK/walking1_ik.mot", "opencap_subject4/ID/walking1_grf.mot",
                                  "1=right,2=left", 62.6, 1.68, "falisse2019"),
}
GRID_S = 0.001  # reference / guess grid handed to Moco (s)


def _run_moco(command: str, cfg: dict, workdir: Path, tag: str, limit_s: float | None = None) -> tuple[dict, str]:
    """Run ``moco_side.py command`` in a subprocess (in ``workdir``, where Moco writes its stop file). After
    ``limit_s`` seconds Moco is asked to stop by deleting its ``delete_this_to_stop_optimization_*.txt`` file: it
    then returns its current iterate, reported as not converged."""
    config, result, log = (workdir / f"{tag}.{k}" for k in ("config.json", "result.json", "log"))
    config.write_text(json.dumps(cfg, default=lambda a: np.asarray(a).tolist()))
    for old in workdir.glob("delete_this_to_stop_optimization*"):
        old.unlink()
    with open(log, "w") as out:
        proc = subprocess.Popen(["stdbuf", "-oL", sys.executable, str(MOCO_SIDE), command, str(config), str(result)],
                                stdout=out, stderr=subprocess.STDOUT, text=True, cwd=workdir)
        try:
            proc.wait(timeout=limit_s)
        except subprocess.TimeoutExpired:
            for stop in workdir.glob("delete_this_to_stop_optimization*"):
                stop.unlink()
            proc.wait()
    text = log.read_text()
    if proc.returncode != 0 or not result.exists():
        raise RuntimeError(f"moco_side {command} failed (rc={proc.returncode}); log {log}:\n{text[-3000:]}")
    return json.loads(result.read_text()), text


def comparison_model(name: str, workdir: Path) -> tuple[Path, dict]:
    """The trial's comparison .osim (written once per trial) and what moco_side reported about it."""
    from collocate import load_model
    from collocate.osim.importer import import_osim

    path, info = workdir / f"{name}.osim", workdir / f"{name}.prepare.json"
    if path.exists() and info.exists():
        return path, json.loads(info.read_text())
    osim_path, *_, contact = TRIALS[name]
    report = import_osim(DATA / osim_path)
    model = load_model(report.mjcf)
    cfg = {"osim": str(DATA / osim_path), "out": str(path), "lock": sorted(report.locked),
           "actuators": [{"name": a.name, "coordinate": a.coordinate, "optimal_force": a.optimal_force}
                         for a in model.actuators]}
    if contact == "moco":
        cfg["geometry_xml"] = str(RAJ / "subject_walk_scaled_ContactGeometrySet.xml")
        cfg["force_xml"] = str(RAJ / "subject_walk_scaled_ContactForceSet.xml")
    else:
        cfg["spheres"] = [{"name": s.name.removeprefix("contact_"), "body": s.body, "location": list(s.position),
                           "radius": s.radius, "stiffness": s.stiffness, "dissipation": s.dissipation,
                           "static_friction": s.static_friction, "dynamic_friction": s.dynamic_friction,
                           "viscous_friction": s.viscous_friction, "transition_velocity": s.transition_velocity}
                          for s in model.contact_spheres]
    result, _ = _run_moco("prepare", cfg, workdir, f"{name}.prepare")
    info.write_text(json.dumps(result))
    return path, result


def affected_side(name: str) -> str:
    """'right' where the trial has a complete right stance window (the issue asks for right stance), else 'left'
    (Rajagopal's coordinates.sto ends before the right toe-off)."""
    from collocate.data import load_trial

    _, ik, grf, mapping, mass, *_ = TRIALS[name]
    trial = load_trial(DATA / ik, DATA / grf, mapping, mass_kg=mass)
    return "right" if trial.windows("right") else "left"


def problem_overrides(name: str, scheme: str, model_path: Path, side: str) -> list[str]:
    _, ik, grf, mapping, mass, height, _ = TRIALS[name]
    return [f"model.path={model_path}", "model.contact=model", "model.lock=[]", "model.add_knee_dofs=false",
            f"trial.ik={DATA / ik}", f"trial.grf={DATA / grf}", *([f"trial.mapping={mapping}"] if mapping else []),
            "trial.belt_velocity_m_s=null", f"participant.mass_kg={mass}", f"participant.height_m={height}",
            f"participant.affected_side={side}", f"transcription={scheme}", "goals.effort.factors={}",
            "bounds={}", "initial_guess.zero_excitations=[]",
            "contact_calibration.enabled=false"]  # Moco gets the model's own spheres


def _problem_file(name: str, workdir: Path) -> Path:
    """GUPTA's problem file, without ``trial.mapping`` when the trial has none (channel names decide)."""
    if TRIALS[name][3]:
        return GUPTA
    import yaml

    data = yaml.safe_load(GUPTA.read_text())
    data["trial"].pop("mapping", None)
    path = workdir / "problem_no_mapping.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _unscaled_bounds(tr):
    """Per point and variable (points × nx, SI), the NLP's boxes; NaN where a point variable is not an NLP
    variable (condensed Hermite–Simpson midpoints)."""
    nx = tr.scale.size
    lo, hi = (np.full(tr.times.size * nx, np.nan) for _ in range(2))
    index = np.arange(lo.size) if tr.keep is None else tr.keep
    lo[index], hi[index] = tr.lbx, tr.ubx
    return lo.reshape(-1, nx) * tr.scale, hi.reshape(-1, nx) * tr.scale


def _ipopt_seconds(log: str) -> float | None:
    found = re.findall(r"Total seconds in IPOPT\s*=\s*([0-9.eE+-]+)", log)
    return float(found[-1]) if found else None


def compare_one(name: str, scheme: str, workdir: Path, threads: int = 2, moco_hessian: str = "limited-memory",
                moco_sparsity: str | None = None, kernels: str = "auto",
                moco_mode: str = "explicit", moco_limit_s: float | None = None, moco_fd: str = "forward") -> dict:
    """Solve one trial and scheme on both sides; one table row."""
    from collocate.gait import mechanics
    from collocate.api import build, solve
    from collocate.conventions import GRAVITY
    from collocate.formulations.transcription import compiled_family_kernels
    from collocate.problem.file import load_problem

    model_path, prep = comparison_model(name, workdir)
    problem = load_problem(_problem_file(name, workdir),
                           problem_overrides(name, scheme, model_path, affected_side(name)))
    if kernels != "vm":  # untimed: fill the kernel cache for this model family (minutes when cold)
        built = build(problem, verbose=False, compile_kernels="vm")
        compiled_family_kernels(built.ocp.model, built.ocp.goal_types)

    # --- collocate: its own pipeline (Hermite–Simpson warm-started from trapezoidal, that time included) ---
    sol = solve(problem, verbose=False, parallel="thread", threads=threads, compile_kernels=kernels,
                simulated_baseline=False)  # the same one problem on both sides
    setup, tr, build_s = sol.setup, sol.transcription, sol.build_seconds
    vm = None
    if kernels != "vm":  # the same solve on CasADi's SX virtual machine, for the ratio without a C compiler
        vm = solve(problem, verbose=False, parallel="thread", threads=threads, compile_kernels="vm",
                   simulated_baseline=False)
    options = {**problem.solver}
    ocp, model = setup.ocp, setup.model
    n = model.n

    # --- the same problem for Moco ---
    grid = np.arange(setup.start, setup.end + GRID_S / 2, GRID_S)
    grid[-1] = setup.end
    q_ref, u_ref, a_ref = ocp.reference(grid)
    lo, hi = _unscaled_bounds(tr)
    constant = all(np.nanmax(np.nanmax(b[:, :2 * n], axis=0) - np.nanmin(b[:, :2 * n], axis=0)) < 1e-12
                   for b in (lo, hi))
    assert constant, "collocate's state bounds vary in time: Moco's cannot"
    a_bounds = [float(np.nanmin(lo[:, 2 * n:3 * n])), float(np.nanmax(hi[:, 2 * n:3 * n]))]
    effort = ocp.goal("effort").parameters(ocp.goal_context)
    weight_q, weight_u = np.split(ocp.goal("tracking").parameters(ocp.goal_context), 2)
    w_e = float(effort.max())
    cfg = {"osim": str(model_path), "start": setup.start, "end": setup.end, "intervals": setup.intervals,
           "scheme": scheme, "coordinates": list(model.coordinate_names),
           "actuator_names": [a.name for a in model.actuators],
           "reference": {"time": grid, "q": q_ref, "u": u_ref},
           "weight_q": weight_q, "weight_u": weight_u, "effort_weight": w_e,
           "effort_factors": {a.name: float(w / w_e) for a, w in zip(model.actuators, effort) if w != w_e},
           "q_bounds": np.column_stack([lo[0, :n], hi[0, :n]]),
           "u_bounds": np.column_stack([lo[0, n:2 * n], hi[0, n:2 * n]]),
           "accel_bounds": a_bounds, "tolerance": problem.solver.get("tolerance", options.get("tol", 1e-4)),
           "constraint_tolerance": options.get("constr_viol_tol", 1e-4),
           "max_iterations": options.get("max_iter", 1000), "threads": threads, "hessian": moco_hessian,
           "sparsity_detection": moco_sparsity, "dynamics_mode": moco_mode, "finite_difference_scheme": moco_fd,
           "guess": {"time": grid, "q": q_ref, "u": u_ref, "a": a_ref,
                     "e": np.clip(ocp.guess_excitation(grid), -1, 1)},
           "force_names": prep["force_names"]}
    moco, log = _run_moco("solve", cfg, workdir, f"{name}.{scheme}", moco_limit_s)
    moco_ipopt = _ipopt_seconds(log)
    moco_solve = moco_ipopt if moco_ipopt is not None else moco["solver_duration_s"]
    moco_build = moco["setup_s"] + moco["solve_wall_s"] - moco_solve

    # --- compare at collocate's collocation points ---
    mt = np.asarray(moco["time"])
    at = lambda values: np.column_stack([np.interp(sol.times, mt, np.asarray(values)[:, i])  # noqa: E731
                                         for i in range(np.asarray(values).shape[1])])
    mq, mu, ma, me = at(moco["q"]), at(moco["u"]), at(moco["a"]), at(moco["e"])
    rot = [i for i, c in enumerate(model.coordinates) if c.kind != "slide"]
    mesh = sol.mesh
    angle_rms = float(np.degrees(np.sqrt(np.mean((mq[mesh][:, rot] - sol.q[mesh][:, rot]) ** 2))))
    body_weight = problem.mass_kg * GRAVITY
    ours = sol.foot_reactions()
    theirs = {side: np.interp(sol.times, np.asarray(moco["grf_time"]), np.asarray(v))
              for side, v in moco["grf_vertical"].items()}
    grf_rms = float(100 * np.sqrt(np.mean([(theirs[s][mesh] - ours[s][0][mesh, 1]) ** 2 for s in ("right", "left")])))
    grf_rms /= body_weight
    # collocate's contact model and cost on Moco's solution: do the two sides compute the same things?
    moco_motion = mechanics.motion_from_states(model, sol.times, mq, mu, problem.affected_side)
    contact_rms = float(100 * np.sqrt(np.mean([(theirs[s][mesh] - moco_motion.feet[s].force[mesh, 1]) ** 2
                                               for s in ("right", "left")])) / body_weight)
    x_moco = tr.reduce(np.hstack([mq, mu, ma, np.clip(me, -1, 1)]) / tr.scale)
    terms_m = {k: float(v) for k, v in tr.cost_terms(x=x_moco).items()}
    tracking_m, effort_m = terms_m["tracking"], terms_m["effort"]
    import casadi as ca

    g = np.array(ca.Function("g", [tr.nlp["x"]], [tr.nlp["g"]])(x_moco)).ravel()
    dyn_rows = np.abs(g[:n * sol.times.size])
    row = {"trial": name, "scheme": scheme, "side": problem.affected_side, "intervals": setup.intervals,
           "window_s": [setup.start, setup.end],
           "collocate": {"status": sol.status, "build_s": build_s, "kernels": tr.kernels,
                         "solve_s": sol.solve_seconds,
                         "iterations": sol.iterations, "objective": sol.objective, "terms": sol.terms,
                         "profile": sol.profile},
           "moco": {"status": moco["status"], "success": moco["success"], "build_s": moco_build, "solve_s": moco_solve,
                    "iterations": moco["iterations"], "objective": moco["objective"], "terms": moco["terms"],
                    "solver_duration_s": moco["solver_duration_s"], "hessian": moco_hessian,
                    "sparsity_detection": moco_sparsity or "none", "dynamics_mode": moco_mode,
                    "finite_difference_scheme": moco_fd},
           "objective_diff_pct": 100 * (moco["objective"] - sol.objective) / sol.objective,
           "joint_angle_rms_deg": angle_rms, "vertical_grf_rms_pct_bw": grf_rms,
           "ratio": moco_solve / sol.solve_seconds,
           "ratio_is_lower_bound": not moco["success"],  # Moco stopped at --moco-limit-s before converging
           **({"collocate_vm": {"status": vm.status, "build_s": vm.build_seconds, "solve_s": vm.solve_seconds,
                                "iterations": vm.iterations, "objective": vm.objective},
               "ratio_vm": moco_solve / vm.solve_seconds} if vm is not None else {}),
           "cross_check": {
               "collocate_cost_of_moco_solution": tracking_m + effort_m,
               "collocate_terms_of_moco_solution": {"tracking": tracking_m, "effort": effort_m},
               "collocate_dynamics_residual_at_moco_solution_max": float(dyn_rows.max()),
               "contact_model_vertical_grf_rms_pct_bw": contact_rms},
           "comparison_model": {"welded": prep["welded"], "pose_change_m": prep["pose_change_m"]}}
    return row


ANCHOR = ROOT.parent / "shared" / "bench" / "moco_anchor" / "moco_track.py"


def run_anchor(scheme: str, workdir: Path, threads: int) -> dict:
    """The plain MocoTrack anchor (its own script, its settings) for ``scheme``: Moco's solve seconds, iterations,
    objective, and the configuration it used."""
    out = workdir / "anchor"
    proc = subprocess.run([sys.executable, "-u", str(ANCHOR), "--scheme", scheme, "--threads", str(threads),
                           "--out", str(out)], capture_output=True, text=True, cwd=workdir)
    found = [line for line in proc.stdout.splitlines() if line.startswith("RESULT ")]
    if not found:
        return {"scheme": scheme, "error": (proc.stderr.strip().splitlines() or ["no RESULT line"])[-1]}
    result = json.loads(found[-1][len("RESULT "):])
    return {"scheme": scheme, "solve_s": result["solve_wall_s"], "iterations": result["iterations"],
            "objective": result["objective"], "success": result["success"],
            "configuration": "MocoTrack (moco_anchor/moco_track.py): explicit dynamics, limited-memory Hessian, "
                             "forward finite differences, default sparsity detection, 19 DOF, 84 x 10 ms"}


def _format(row: dict) -> str:
    if "collocate" not in row:
        return f"{row['trial']:<26} {row['scheme']:<16} {row.get('error', '')}"
    c, m = row["collocate"], row["moco"]
    return (f"{row['trial']:<26} {row['scheme']:<16} "
            f"build {c['build_s']:5.1f} / {m['build_s']:5.1f} s  solve {c['solve_s']:6.1f} / {m['solve_s']:6.1f} s  "
            f"it {c['iterations']:4d} / {m['iterations']:4d}  J {c['objective']:.5g} / {m['objective']:.5g} "
            f"({row['objective_diff_pct']:+.2f} %)  q {row['joint_angle_rms_deg']:.2f} deg  "
            f"vGRF {row['vertical_grf_rms_pct_bw']:.2f} %BW  ratio {'≥ ' if row['ratio_is_lower_bound'] else ''}"
            f"{row['ratio']:.1f}"
            + (f"  (SX VM: solve {row['collocate_vm']['solve_s']:.1f} s, ratio {row['ratio_vm']:.1f})"
               if "ratio_vm" in row else ""))


HEADER = ("trial                      scheme           build collocate / Moco, solve collocate / Moco, iterations, "
          "objective (Moco − collocate), joint-angle RMS, vertical-GRF RMS, solve ratio Moco/collocate")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", default=",".join(TRIALS))
    parser.add_argument("--schemes", nargs="+", default=["trapezoidal", "hermite-simpson"])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--workdir", help="where the comparison models, configs and Moco logs go (default: temp)")
    parser.add_argument("--moco-hessian", default="limited-memory", choices=["limited-memory", "exact"],
                        help="Moco's Hessian (default: Moco's default, limited-memory; 'exact' spends >14 min in "
                             "CasADi's Hessian sparsity colouring of Moco's callbacks before Ipopt starts)")
    parser.add_argument("--moco-sparsity", choices=["none", "random", "initial-guess"],
                        help="Moco's optim_sparsity_detection (default: Moco's default, 'none')")
    parser.add_argument("--moco-dynamics-mode", default="explicit", choices=["explicit", "implicit"],
                        help="Moco's multibody_dynamics_mode (default: Moco's default, explicit; both give the same "
                             "discretized optimum: q̈ = forward dynamics at every point)")
    parser.add_argument("--moco-fd", default="forward", choices=["forward", "central", "backward"],
                        help="Moco's optim_finite_difference_scheme (default: forward, as MocoTrack and MocoInverse "
                             "set it; MocoCasADiSolver's own default, central, is 3-4x slower per iteration)")
    parser.add_argument("--moco-limit-s", type=float, default=None,
                        help="ask Moco to stop after this many seconds (its stop file); the row then says it did "
                             "not converge and its ratio is a lower bound")
    parser.add_argument("--kernels", choices=["auto", "vm", "compiled"], default="auto",
                        help="collocate's kernel mode (default 'auto', the default path; the cache is filled untimed "
                             "first); unless 'vm', every row also has the SX-VM solve (ratio_vm)")
    parser.add_argument("--no-anchor", action="store_true",
                        help="skip the plain MocoTrack anchor (../shared/bench/moco_anchor/moco_track.py)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    workdir = Path(args.workdir or tempfile.mkdtemp(prefix="vs_moco_"))
    workdir.mkdir(parents=True, exist_ok=True)
    rows = []
    if not args.json:
        print(HEADER, flush=True)
    for scheme in args.schemes:
        for name in args.trials.split(","):
            try:
                row = compare_one(name, scheme, workdir, args.threads, args.moco_hessian,
                                  args.moco_sparsity, args.kernels, args.moco_dynamics_mode,
                                  args.moco_limit_s, args.moco_fd)
            except Exception as exc:  # one failed comparison does not hide the others
                row = {"trial": name, "scheme": scheme, "error": f"{type(exc).__name__}: {str(exc)[-500:]}"}
            rows.append(row)
            (workdir / f"{name}.{scheme}.row.json").write_text(json.dumps(row, indent=2))
            if not args.json:
                print(_format(row), flush=True)
    anchors = {}
    if not args.no_anchor and ANCHOR.is_file():
        for scheme in args.schemes:  # one at a time, after collocate's rows: nothing else running
            anchors[scheme] = anchor = run_anchor(scheme, workdir, args.threads)
            raj = next((r for r in rows if r["scheme"] == scheme and r["trial"] == "rajagopal_walk"
                        and "collocate" in r), None)
            if raj is not None and "solve_s" in anchor:
                anchor["ratio_anchor"] = anchor["solve_s"] / raj["collocate"]["solve_s"]
                if "collocate_vm" in raj:
                    anchor["ratio_anchor_vm"] = anchor["solve_s"] / raj["collocate_vm"]["solve_s"]
            if not args.json:
                print(f"anchor (plain MocoTrack, Rajagopal) {scheme:<16} " + (
                    f"solve {anchor['solve_s']:6.1f} s  it {anchor['iterations']}  J {anchor['objective']:.5g}"
                    + (f"  ratio to collocate's Rajagopal row {anchor['ratio_anchor']:.1f}"
                       + (f" (SX VM {anchor['ratio_anchor_vm']:.1f})" if "ratio_anchor_vm" in anchor else "")
                       if "ratio_anchor" in anchor else "") if "solve_s" in anchor else anchor["error"]), flush=True)
    ratios = {s: statistics.median([r["ratio"] for r in rows if r["scheme"] == s and "ratio" in r] or [float("nan")])
              for s in args.schemes}
    ratios_vm = {s: statistics.median([r["ratio_vm"] for r in rows if r["scheme"] == s and "ratio_vm" in r])
                 for s in args.schemes if any("ratio_vm" in r and r["scheme"] == s for r in rows)}
    if args.json:
        print(json.dumps({"trials": rows, "median_ratio": ratios,
                          **({"median_ratio_vm": ratios_vm} if ratios_vm else {}), "anchor": anchors}, indent=2))
    else:
        print("median ratio Moco/collocate: " + ", ".join(f"{s} {v:.1f}" for s, v in ratios.items()))
        if ratios_vm:
            print("  with collocate on the SX VM: " + ", ".join(f"{s} {v:.1f}" for s, v in ratios_vm.items()))
        print(f"(configs, logs and rows in {workdir})")


if __name__ == "__main__":
    main()
