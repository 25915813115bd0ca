"""``python -m collocate.formulations.family_build SPEC.json``: build a model family's compiled per-point kernels.

Started in the background, at the lowest CPU priority, by the transcription's 'auto' kernel mode when the cache
lacks them (:func:`collocate.formulations.transcription.start_family_build`). ``SPEC.json``: ``model`` (an MJCF
path or text) and ``goals`` (each goal class as ``module:qualname``, in the kernel's order: goals defined outside
:data:`~collocate.problem.goals.GOALS`, such as the demo's, are found too). Removes its lock file
(``$COLLOCATE_BUILD_LOCK``) when it ends, built or not, and marks a failure (``$COLLOCATE_BUILD_FAILED``) so that it
is not tried again; its log is beside the lock in the cache folder.
"""

from __future__ import annotations

import importlib
import json
import os
import sys
import time
from pathlib import Path

from ..model.kernels import lower_priority
from ..model.model import load_model
from .transcription import compiled_family_kernels


def goal_class(name: str) -> type:
    """The goal class named ``module:qualname``."""
    module, qualname = name.split(":")
    found = importlib.import_module(module)
    for part in qualname.split("."):
        found = getattr(found, part)
    return found


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    lower_priority()
    t0 = time.perf_counter()
    try:
        spec = json.loads(Path(argv[0]).read_text())
        compiled_family_kernels(load_model(spec["model"]), tuple(goal_class(g) for g in spec["goals"]))
        print(f"built in {time.perf_counter() - t0:.1f} s")
        return 0
    except Exception:
        failed = os.environ.get("COLLOCATE_BUILD_FAILED")
        if failed:
            Path(failed).write_text("see the .log beside this file\n")
        raise
    finally:
        lock = os.environ.get("COLLOCATE_BUILD_LOCK")
        if lock:
            Path(lock).unlink(missing_ok=True)


if __name__ == "__main__":
    sys.exit(main())
