"""`collocate model-info MODEL.xml`: coordinates, couplings, actuators, contact spheres and total mass."""

from __future__ import annotations

import json
import math

from .. import load_model


def add_arguments(parser):
    parser.add_argument("model", help="MJCF model file (an OpenSim .osim: import it first with collocate "
                                      "import-osim)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of tables")


def describe(model) -> dict:
    """A JSON-ready description of a :class:`collocate.Model` (ranges in the coordinate's unit: rad or m)."""
    return {
        "coordinates": [{"name": c.name, "type": c.kind, "unit": "rad" if c.kind == "hinge" else "m",
                         "range": list(c.range) if c.range else None, "index": i}
                        for i, c in enumerate(model.coordinates)],
        "couplings": [{"dependent": c.dependent, "independent": c.independent, "polycoef": list(c.polycoef)}
                      for c in model.couplings],
        "actuators": [{"name": a.name, "coordinate": a.coordinate, "optimal_force": a.optimal_force}
                      for a in model.actuators],
        "contact_spheres": [{"name": s.name, "body": s.body, "position_m": list(s.position), "radius_m": s.radius,
                             "stiffness_n_per_m": s.stiffness, "dissipation_s_per_m": s.dissipation,
                             "static_friction": s.static_friction, "dynamic_friction": s.dynamic_friction,
                             "viscous_friction": s.viscous_friction,
                             "transition_velocity_m_per_s": s.transition_velocity}
                            for s in model.contact_spheres],
        "total_mass_kg": model.total_mass,
    }


def _range_text(c) -> str:
    if not c["range"]:
        return "unlimited"
    lo, hi = c["range"]
    if c["unit"] == "rad":
        return f"[{math.degrees(lo):7.1f}, {math.degrees(hi):7.1f}] deg"
    return f"[{lo:7.3f}, {hi:7.3f}] m"


def run(args) -> int:
    model = load_model(args.model)
    info = describe(model)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"{model!r}")
    print(f"\nCoordinates ({len(info['coordinates'])}):")
    for c in info["coordinates"]:
        print(f"  {c['index']:3d}  {c['name']:<24} {c['type']:<6} {_range_text(c)}")
    if info["couplings"]:
        print(f"\nCoupled joints ({len(info['couplings'])}), quartic in the independent coordinate:")
        for c in info["couplings"]:
            print(f"  {c['dependent']:<24} <- {c['independent']}")
    print(f"\nActuators ({len(info['actuators'])}), torque = excitation x optimal force:")
    for a in info["actuators"]:
        unit = "N" if any(c["name"] == a["coordinate"] and c["unit"] == "m" for c in info["coordinates"]) else "N·m"
        print(f"  {a['name']:<24} on {a['coordinate']:<24} {a['optimal_force']:8.1f} {unit}")
    print(f"\nContact spheres ({len(info['contact_spheres'])}):")
    for s in info["contact_spheres"]:
        x, y, z = s["position_m"]
        print(f"  {s['name']:<16} on {s['body']:<10} at ({x:+.4f}, {y:+.4f}, {z:+.4f}) m, r = {s['radius_m']:.3f} m, "
              f"k = {s['stiffness_n_per_m']:.3g} N/m")
    print(f"\nTotal mass: {info['total_mass_kg']:.3f} kg")
    return 0
