"""`collocate import-osim MODEL.osim -o MODEL.xml`: an OpenSim model as a torque-driven MJCF (docs/osim-import.md)."""

from __future__ import annotations

from ..errors import display_path
from ..osim.importer import import_osim, write_mjcf


def add_arguments(parser) -> None:
    parser.add_argument("model", help="the OpenSim model (.osim, OpenSim 4 format)")
    parser.add_argument("-o", "--output", required=True, help="the MJCF file to write")
    parser.add_argument("--add-knee-dofs", action="store_true",
                        help="add knee_adduction_{r,l} and knee_rotation_{r,l} hinges at the knee centre")
    parser.add_argument("--contact", choices=("falisse2019", "model"), default="falisse2019",
                        help="contact spheres: Falisse et al. 2019 set A scaled to the foot (default) or the "
                             "model's ContactGeometrySet")
    parser.add_argument("--free-toes", action="store_true",
                        help="leave the mtp joints free, with a passive spring (25 N·m/rad) and damper (2 N·m·s/rad)")
    parser.add_argument("--lock", nargs="*", metavar="COORD", default=None,
                        help="coordinates to fix at their default value, replacing the default set (the "
                             "model's locked coordinates + arms, wrists, mtp); `--lock` alone locks nothing")


def run(args) -> int:
    report = import_osim(args.model, add_knee_dofs=args.add_knee_dofs, contact=args.contact, lock=args.lock,
                         free_toes=args.free_toes)
    write_mjcf(report, args.output)
    print(f"wrote {display_path(args.output)}: {len(report.coordinates)} coordinates "
          f"({', '.join(report.coordinates)})")
    if report.locked:
        print("locked: " + ", ".join(f"{n}={v:.4g}" for n, v in report.locked.items()))
    shown = lambda error, unit: f"{error * 1e3:.3g} mm" if unit == "m" else f"{error:.3g} rad"  # noqa: E731
    for dependent, (independent, error, unit) in report.fit_errors.items():
        if dependent in report.quartic_errors:
            print(f"coupled {dependent} = spline({independent}): exact piecewise cubic "
                  f"(max error {shown(error, unit)}; "
                  f"MuJoCo's own quartic polycoef: {shown(report.quartic_errors[dependent], unit)})")
        else:
            print(f"coupled {dependent} = quartic({independent}): max fit error {shown(error, unit)}")
    for notice in report.notices:
        print(f"notice: {notice}")
    return 0
