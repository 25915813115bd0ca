"""Cost-weight calibration (paper 000): calibration files (``file``, ``schema``), the surrogate search and the
predictions (``method``) and the report page (``report``); ``collocate calibrate``, ``docs/calibration.md``."""

from .file import Calibration, Pair, load_calibration
from .method import calibrate

__all__ = ["Calibration", "Pair", "calibrate", "load_calibration"]
