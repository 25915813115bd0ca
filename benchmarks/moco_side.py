"""The OpenSim Moco side of benchmarks/vs_moco.py. Runs in its own interpreter (``opensim`` and ``casadi`` cannot
share a process: the opensim wheel bundles a clashing libcasadi).

    python benchmarks/moco_side.py prepare CONFIG.json RESULT.json
    python benchmarks/moco_side.py solve CONFIG.json RESULT.json

``prepare`` writes the *comparison model*, one ``.osim`` that both sides then read: the original model with every
force removed, the CoordinateCouplerConstraints removed, the locked joints (collocate's default locks) and the
patellofemoral joints replaced by WeldJoints at the model's default (assembled) pose (Moco does not accept locked
coordinates), a ContactHalfSpace ``floor`` (ground, location 0, orientation (0, 0, −π/2)) with the given
ContactSpheres and SmoothSphereHalfSpaceForces, and one CoordinateActuator per actuated coordinate (optimal force
as collocate's motor gear, control in [−1, 1]). It reports the largest change of any body's default pose (m).

``solve`` builds a MocoStudy (MocoStateTrackingGoal + MocoControlGoal, implicit multibody dynamics, the given
mesh, scheme, tolerances, bounds and initial guess), solves it with MocoCasADiSolver and writes the states,
controls, vertical ground reactions and timings.
"""

from __future__ import annotations

import json
import math
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import opensim as osim


def _body_poses(model, state) -> dict:
    model.realizePosition(state)
    out = {}
    for body in model.getBodySet():
        T = body.getTransformInGround(state)
        p = T.p()
        out[body.getName()] = np.array([p.get(0), p.get(1), p.get(2)])
    return out


def moco_xml_spheres(geometry_xml: str, force_xml: str) -> list[dict]:
    """Spheres (name, body, location, radius, parameters) of Moco's example3DWalking contact XML files."""
    forces = {}
    for f in ET.parse(force_xml).getroot().iter("SmoothSphereHalfSpaceForce"):
        sphere = f.findtext("socket_sphere").split("/")[-1]
        forces[sphere] = {k: float(f.findtext(k)) for k in (
            "stiffness", "dissipation", "static_friction", "dynamic_friction", "viscous_friction",
            "transition_velocity", "hertz_smoothing", "hunt_crossley_smoothing")}
    spheres = []
    for g in ET.parse(geometry_xml).getroot().iter("ContactSphere"):
        name = g.get("name")
        spheres.append({"name": name, "body": g.findtext("socket_frame").split("/")[-1],
                        "location": [float(v) for v in g.findtext("location").split()],
                        "radius": float(g.findtext("radius")), **forces[name]})
    return spheres


def prepare(cfg: dict) -> dict:
    model = osim.Model(cfg["osim"])
    state = model.initSystem()
    before = _body_poses(model, state)
    model.updForceSet().clearAndDestroy()
    model.updConstraintSet().clearAndDestroy()
    welded = []
    for joint in model.getJointSet():
        coords = [joint.get_coordinates(i).getName() for i in range(joint.numCoordinates())]
        if coords and (all(c in cfg["lock"] for c in coords) or joint.getName().startswith("patellofemoral")):
            welded.append(joint.getName())
    for name in welded:
        osim.ModelFactory.replaceJointWithWeldJoint(model, name)
    model.finalizeConnections()
    state = model.initSystem()
    after = _body_poses(model, state)
    changes = {b: float(np.linalg.norm(after[b] - before[b])) for b in after}
    pose_change = max(changes.values())

    spheres = cfg["spheres"] if "spheres" in cfg else moco_xml_spheres(cfg["geometry_xml"], cfg["force_xml"])
    floor = osim.ContactHalfSpace(osim.Vec3(0, 0, 0), osim.Vec3(0, 0, -math.pi / 2), model.getGround(), "floor")
    model.addContactGeometry(floor)
    force_names = {"right": [], "left": []}
    for s in spheres:
        sphere = osim.ContactSphere(s["radius"], osim.Vec3(*s["location"]), model.getBodySet().get(s["body"]),
                                    s["name"])
        model.addContactGeometry(sphere)
        force = osim.SmoothSphereHalfSpaceForce("force_" + s["name"], sphere, floor)
        force.set_stiffness(s["stiffness"])
        force.set_dissipation(s["dissipation"])
        force.set_static_friction(s["static_friction"])
        force.set_dynamic_friction(s["dynamic_friction"])
        force.set_viscous_friction(s["viscous_friction"])
        force.set_transition_velocity(s["transition_velocity"])
        force.set_hertz_smoothing(s.get("hertz_smoothing", 300.0))
        force.set_hunt_crossley_smoothing(s.get("hunt_crossley_smoothing", 50.0))
        model.addForce(force)
        force_names["right" if s["body"].endswith("_r") else "left"].append("/forceset/force_" + s["name"])
    for a in cfg["actuators"]:
        act = osim.CoordinateActuator(a["coordinate"])
        act.setName(a["name"])
        act.setOptimalForce(a["optimal_force"])
        act.setMinControl(-1.0)
        act.setMaxControl(1.0)
        model.addForce(act)
    model.finalizeConnections()
    model.initSystem()
    model.printToXML(cfg["out"])
    return {"welded": welded, "pose_change_m": pose_change,
            "pose_changes_m": {b: v for b, v in changes.items() if v > 1e-9}, "force_names": force_names,
            "coordinates": [c.getName() for c in model.getCoordinateSet()]}


def _table(times, columns: dict) -> osim.TimeSeriesTable:
    names = list(columns)
    table = osim.TimeSeriesTable()
    table.setColumnLabels(names)
    table.addTableMetaDataString("inDegrees", "no")
    data = np.column_stack([np.asarray(columns[n], float) for n in names])
    for k, t in enumerate(times):
        table.appendRow(float(t), osim.RowVector(data[k].tolist()))
    return table


def solve(cfg: dict) -> dict:
    t_setup = time.perf_counter()
    model = osim.Model(cfg["osim"])
    model.initSystem()
    path = {c.getName(): c.getAbsolutePathString() for c in model.getCoordinateSet()}
    coords = cfg["coordinates"]
    ref_t = np.asarray(cfg["reference"]["time"])
    ref_cols = {}
    for i, c in enumerate(coords):
        ref_cols[path[c] + "/value"] = np.asarray(cfg["reference"]["q"])[:, i]
        ref_cols[path[c] + "/speed"] = np.asarray(cfg["reference"]["u"])[:, i]

    study = osim.MocoStudy()
    study.setName("vs_collocate")
    problem = study.updProblem()
    problem.setModelAsCopy(model)
    problem.setTimeBounds(cfg["start"], cfg["end"])
    for i, c in enumerate(coords):
        problem.setStateInfo(path[c] + "/value", cfg["q_bounds"][i])
        problem.setStateInfo(path[c] + "/speed", cfg["u_bounds"][i])
    tracking = osim.MocoStateTrackingGoal("tracking", 1.0)
    tracking.setReference(osim.TableProcessor(_table(ref_t, ref_cols)))
    for i, c in enumerate(coords):
        tracking.setWeightForState(path[c] + "/value", cfg["weight_q"][i])
        tracking.setWeightForState(path[c] + "/speed", cfg["weight_u"][i])
    problem.addGoal(tracking)
    effort = osim.MocoControlGoal("effort", cfg["effort_weight"])
    for name, w in cfg.get("effort_factors", {}).items():
        effort.setWeightForControl("/forceset/" + name, w)
    problem.addGoal(effort)

    solver = study.initCasADiSolver()
    solver.set_num_mesh_intervals(cfg["intervals"])
    solver.set_transcription_scheme(cfg["scheme"])
    mode = cfg.get("dynamics_mode", "implicit")
    solver.set_multibody_dynamics_mode(mode)
    if mode == "implicit":
        solver.set_implicit_multibody_acceleration_bounds(osim.MocoBounds(*cfg["accel_bounds"]))
    solver.set_optim_convergence_tolerance(cfg["tolerance"])
    solver.set_optim_constraint_tolerance(cfg["constraint_tolerance"])
    solver.set_optim_hessian_approximation(cfg.get("hessian", "limited-memory"))
    if cfg.get("sparsity_detection"):
        solver.set_optim_sparsity_detection(cfg["sparsity_detection"])
    # MocoCasADiSolver's default is "central" (CasADi: 4 callback evaluations per finite-difference direction);
    # MocoTrack and MocoInverse set "forward" (1 per direction): the same NLP, 3-4x cheaper Jacobians per iteration
    # (measured on Rajagopal trapezoidal: 205 s / 56 iterations central, 54 s / 61 iterations forward, same optimum)
    solver.set_optim_finite_difference_scheme(cfg.get("finite_difference_scheme", "forward"))
    solver.set_optim_max_iterations(cfg.get("max_iterations", 1000))
    solver.set_parallel(cfg.get("threads", 2))

    guess = solver.createGuess("bounds")
    gt = guess.getTime().to_numpy()
    g = cfg["guess"]
    gtime = np.asarray(g["time"])
    interp = lambda values: osim.Vector([float(v) for v in np.interp(gt, gtime, values)])  # noqa: E731
    q, u, a, e = (np.asarray(g[k]) for k in ("q", "u", "a", "e"))
    for i, c in enumerate(coords):
        guess.setState(path[c] + "/value", interp(q[:, i]))
        guess.setState(path[c] + "/speed", interp(u[:, i]))
    by_path = {path[c]: i for i, c in enumerate(coords)}
    for name in guess.getDerivativeNames():
        i = by_path.get(name.rsplit("/", 1)[0])
        if i is not None:
            guess.setDerivative(name, interp(a[:, i]))
    for j, name in enumerate(cfg["actuator_names"]):
        guess.setControl("/forceset/" + name, interp(e[:, j]))
    solver.setGuess(guess)
    setup_s = time.perf_counter() - t_setup

    t0 = time.perf_counter()
    solution = study.solve()
    wall = time.perf_counter() - t0
    success = bool(solution.success())
    status = solution.getStatus()
    if not success:
        solution.unseal()
    times = solution.getTimeMat()
    names = list(solution.getStateNames())
    states = solution.getStatesTrajectoryMat()
    q_sol = np.column_stack([states[:, names.index(path[c] + "/value")] for c in coords])
    u_sol = np.column_stack([states[:, names.index(path[c] + "/speed")] for c in coords])
    cnames = list(solution.getControlNames())
    controls = solution.getControlsTrajectoryMat()
    e_sol = np.column_stack([controls[:, cnames.index("/forceset/" + n)] for n in cfg["actuator_names"]])
    dnames = list(solution.getDerivativeNames())
    derivs = solution.getDerivativesTrajectoryMat() if dnames else np.zeros((len(times), 0))
    a_sol = np.column_stack([derivs[:, [d.rsplit("/", 1)[0] for d in dnames].index(path[c])] for c in coords]) \
        if dnames else np.gradient(u_sol, np.asarray(times).ravel(), axis=0)  # explicit mode: no q̈ variables
    vec = lambda names: osim.StdVectorString(names)  # noqa: E731
    grf = osim.createExternalLoadsTableForGait(model, solution, vec(cfg["force_names"]["right"]),
                                               vec(cfg["force_names"]["left"]))
    labels = list(grf.getColumnLabels())
    grf_mat = grf.getMatrix().to_numpy()
    vertical = {side: grf_mat[:, labels.index(f"ground_force_{s}_vy")] for side, s in (("right", "r"), ("left", "l"))}
    terms = {solution.getObjectiveTermNames()[i]: solution.getObjectiveTermByIndex(i)
             for i in range(solution.getNumObjectiveTerms())}
    return {"success": success, "status": status, "iterations": int(solution.getNumIterations()),
            "objective": float(solution.getObjective()), "terms": terms,
            "solver_duration_s": float(solution.getSolverDuration()), "solve_wall_s": wall, "setup_s": setup_s,
            "time": times, "q": q_sol, "u": u_sol, "a": a_sol, "e": e_sol,
            "grf_time": grf.getIndependentColumn(), "grf_vertical": vertical}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    command, config, result = argv
    with open(config) as f:
        cfg = json.load(f)
    out = {"prepare": prepare, "solve": solve}[command](cfg)
    with open(result, "w") as f:
        json.dump(out, f, default=lambda a: np.asarray(a).tolist())


if __name__ == "__main__":
    main()
