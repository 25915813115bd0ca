"""Studies: every participant and trial of a study file under one or more problem files and a grid of variants,
run in parallel (process pool or Dask), cached and resumable (``collocate study``, ``docs/studies.md``)."""

from .file import Job, Study, load_study
from .runner import StudyRun, run_study

__all__ = ["Job", "Study", "StudyRun", "load_study", "run_study"]
