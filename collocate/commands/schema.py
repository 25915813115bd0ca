"""`collocate schema`: print the JSON Schema (draft 2020-12) of problem files, for editors and other tools."""

from __future__ import annotations

import json

from ..problem.schema import SCHEMA


def add_arguments(parser) -> None:
    parser.add_argument("--indent", type=int, default=2, help="JSON indentation (default 2; 0: one line)")


def run(args) -> int:
    print(json.dumps(SCHEMA, indent=args.indent or None, ensure_ascii=False))
    return 0
