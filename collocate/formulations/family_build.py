"""``python -m collocate.formulations.family_build SPEC.json``: build a model family's compiled per-point kernels.

Started in the background, at the lowest CPU priority, by the transcription's 'auto' kernel mode when the cache
lacks them (:func:`collocate.formulations.transcription.start_family_build`). ``SPEC.json``: ``model`` (an MJCF
path) and ``goals`` (the goal keys, in the kernel's order). Removes its lock file (``$COLLOCATE_BUILD_LOCK``) when
it ends, built or not, and marks a failure (``$COLLOCATE_BUILD_FAILED``) so that it is not tried again; its log
is beside the lock in the cache folder.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from ..model.kernels import lower_priority
from ..model.model import load_model
from ..problem.goals import GOALS
from .transcription import compiled_family_kernels


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    lower_priority()
    t0 = time.perf_counter()
    try:
        spec = json.loads(Path(argv[0]).read_text())
        by_key = {g.key: g for g in GOALS}
        compiled_family_kernels(load_model(spec["model"]), tuple(by_key[k] for k in spec["goals"]))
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
