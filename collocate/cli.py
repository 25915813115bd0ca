"""The `collocate` command line. Each subcommand lives in its own module in :mod:`collocate.commands`.

A command module defines ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
Modules are imported only when their command runs, so ``collocate --version`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .errors import CollocateError

# command name -> module in collocate.commands (add one line per new command)
COMMANDS = {
    "model-info": "model_info",
    "solve": "solve",
    "trial-info": "trial_info",
    "schema": "schema",
    "import-osim": "import_osim",
    "demo": "demo",
    "report": "report",
    "baseline": "baseline",
}


def _build_parser(argv: list[str]) -> tuple[argparse.ArgumentParser, dict]:
    parser = argparse.ArgumentParser(prog="collocate", description="Direct-collocation gait optimization.")
    parser.add_argument("--version", action="version", version=f"collocate {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    modules = {}
    wanted = next((a for a in argv if not a.startswith("-")), None)
    for name, module_name in COMMANDS.items():
        if wanted == name:
            module = importlib.import_module(f"collocate.commands.{module_name}")
            modules[name] = module
            p = sub.add_parser(name, help=module.HELP, description=module.HELP)
            module.add_arguments(p)
        else:
            sub.add_parser(name, help=f"see `collocate {name} --help`", add_help=False)
    return parser, modules


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser, modules = _build_parser(argv)
    args = parser.parse_args(argv)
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
