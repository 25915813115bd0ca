"""A problem file's ``solver.ipopt`` options, checked by Ipopt itself when the file is read.

An unknown name, a value of the wrong type or a setting Ipopt does not offer would otherwise surface after the
build (and the contact calibration) as a traceback from inside CasADi.
"""

from __future__ import annotations

import casadi as ca


def ipopt_value(value):
    """``value`` as Ipopt takes it: YAML's booleans (``yes``, ``true``, ``on``, ...) as Ipopt's strings "yes" / "no";
    every other value as given."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    return value


def ipopt_option_problem(name: str, value) -> str | None:
    """What Ipopt says is wrong with the option ``name`` = ``value`` (None when it accepts it), found by building
    an Ipopt solver of min (x − 1)² with that option alone; Ipopt prints its own list of valid settings for a
    rejected one. Whether this machine can use a setting (``linear_solver: ma57`` needs HSL) is for the solve to
    say: a problem file may be written here and solved elsewhere."""
    x = ca.SX.sym("x")
    try:
        ca.nlpsol("ipopt_option_check", "ipopt", {"x": x, "f": (x - 1) ** 2},
                  {"ipopt": {"print_level": 0, "sb": "yes", name: value}, "print_time": False})
    except RuntimeError as error:
        text = str(error)
        if "No such IPOPT option" in text:
            return f"Ipopt has no option {name!r} (Ipopt's options: coin-or.github.io/Ipopt/OPTIONS.html)"
        if "type mismatch" in text:
            return (f"Ipopt's {name} does not take {value!r} ({type(value).__name__}): a number where it takes a "
                    "string, or a string where it takes a number")
        return f"Ipopt rejects {name} = {value!r} (its valid settings are printed above)"
    return None
