"""Run OpenSim (test extra) as an oracle in a subprocess.

The `opensim` wheel bundles its own libcasadi, which clashes with the `casadi` package in one process, so
oracle code runs in a fresh interpreter: a script that reads JSON ``inputs`` on stdin, and calls
``emit(obj)`` to hand a JSON-serialisable result back.
"""

from __future__ import annotations

import functools
import json
import subprocess
import sys
import textwrap

import pytest

_PRELUDE = """
import json, sys
import numpy as np
import opensim
inputs = json.loads(sys.stdin.read())
def emit(obj):
    sys.stdout.write("\\n@@ORACLE@@" + json.dumps(obj, default=lambda a: np.asarray(a).tolist()))
"""


@functools.lru_cache(maxsize=1)
def opensim_available() -> bool:
    probe = subprocess.run([sys.executable, "-c", "import opensim"], capture_output=True)
    return probe.returncode == 0


requires_opensim = pytest.mark.skipif(not opensim_available(), reason="opensim (test extra) is not installed")


def run_opensim(script: str, inputs: dict | None = None, timeout: float = 600.0):
    """Run ``script`` with ``import opensim`` done and ``inputs`` bound; return what it passed to ``emit``."""
    code = _PRELUDE + textwrap.dedent(script)
    proc = subprocess.run(
        [sys.executable, "-c", code],
        input=json.dumps(inputs or {}),
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if proc.returncode != 0 or "@@ORACLE@@" not in proc.stdout:
        raise RuntimeError(f"OpenSim oracle failed (rc={proc.returncode}):\n{proc.stderr[-4000:]}")
    return json.loads(proc.stdout.rsplit("@@ORACLE@@", 1)[1])
