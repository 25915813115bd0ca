"""The `collocate` command line. Each subcommand lives in its own module in :mod:`collocate.commands`.

A command module defines ``add_arguments(parser)`` and ``run(args) -> int``; its one-line description lives in
:data:`COMMANDS` here, so that ``collocate --help`` lists every command with it without importing any command
module (they import casadi and mujoco): only the module of the command that runs is imported.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time

from . import __version__
from .errors import CollocateError

# command name -> (module in collocate.commands, one-line description); one line per command
COMMANDS = {
    "demo": ("demo", "build a synthetic participant from collocate's own normative gait curves, solve the "
                     "KAM-reduction problem on it and print the KAM/KFM peaks before → after"),
    "solve": ("solve", "solve a problem file (YAML) by direct collocation; write states, controls, GRF, knee "
                       "moments and summary.json"),
    "study": ("study", "solve every participant, trial, problem and variant of a study file (YAML) in parallel; "
                       "resumable; study.json and report.html"),
    "calibrate": ("calibrate", "calibrate an inner problem's cost weights on a natural → modified gait pair "
                               "(Latin hypercube, Gaussian-process surrogate) and predict other pairs' KAM peaks; "
                               "calibration.json, report.html"),
    "compare": ("compare", "solve one trial with several formulations (one problem file each: collocation, inverse) "
                           "and compare them over the affected stance; compare.json, compare.html"),
    "report": ("report", "write a self-contained HTML report (peaks, steps, lever arms, figures, animation) of "
                         "solve output folders"),
    "baseline": ("baseline", "inverse dynamics of a trial with its measured GRF: id.sto, knee_moments.sto "
                             "(KAM/KFM) and their peaks"),
    "trial-info": ("trial_info", "summarise a trial: rates, spans, gait events, stance windows per leg, peak "
                                 "vertical GRF"),
    "model-info": ("model_info", "describe a model: coordinates, actuators with optimal forces, contact spheres, "
                                 "total mass"),
    "import-osim": ("import_osim", "convert an OpenSim .osim model to a collocate MJCF (same kinematics and inertia, "
                                   "torque actuators)"),
    "schema": ("schema", "print the JSON Schema of problem files (YAML), for editors and validators"),
}


_IMPORTED = time.perf_counter()


def process_start() -> float:
    """``time.perf_counter()`` at this process's start (Linux: from /proc; elsewhere: when this module was
    imported), so that a command can give its whole time."""
    try:
        ticks = int(open("/proc/self/stat").read().rsplit(")", 1)[1].split()[19])
        uptime = float(open("/proc/uptime").read().split()[0])
        return min(_IMPORTED, time.perf_counter() - (uptime - ticks / os.sysconf("SC_CLK_TCK")))
    except (OSError, ValueError, IndexError, AttributeError):
        return _IMPORTED


def _build_parser(argv: list[str]) -> tuple[argparse.ArgumentParser, dict]:
    parser = argparse.ArgumentParser(prog="collocate", description="Direct-collocation gait optimization.")
    parser.add_argument("--version", action="version", version=f"collocate {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    modules = {}
    wanted = next((a for a in argv if not a.startswith("-")), None)
    for name, (module_name, description) in COMMANDS.items():
        if wanted == name:
            module = importlib.import_module(f"collocate.commands.{module_name}")
            modules[name] = module
            module.add_arguments(sub.add_parser(name, help=description, description=description))
        else:
            sub.add_parser(name, help=description, add_help=False)
    return parser, modules


def main(argv: list[str] | None = None) -> int:
    # the command's clock: from the process's start on the command line, from this call when called with argv
    started = process_start() if argv is None else time.perf_counter()
    argv = list(sys.argv[1:] if argv is None else argv)
    parser, modules = _build_parser(argv)
    args = parser.parse_args(argv)
    args.started = started
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(modules[args.command].run(args) or 0)
    except CollocateError as exc:
        print(f"collocate {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and the like
        return 0


if __name__ == "__main__":
    sys.exit(main())
