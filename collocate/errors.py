"""Errors that collocate raises for bad input: each names the file, the element or field, and what was expected."""

from __future__ import annotations

import os


def display_path(path: str | os.PathLike | None) -> str:
    """A path as shown to users: relative to the working directory when below it, never a machine-specific prefix."""
    if path is None:
        return "<string>"
    path = os.fspath(path)
    try:
        rel = os.path.relpath(path)
    except ValueError:  # other drive on Windows
        return os.path.basename(path)
    return rel if not rel.startswith("..") else os.path.basename(path) if os.path.isabs(path) else path


class CollocateError(Exception):
    """Base class of every error collocate raises on purpose.

    ``source`` is the file (or ``None`` for in-memory input), ``where`` the element, field, line or column.
    """

    def __init__(self, message: str, source: str | os.PathLike | None = None, where: str | None = None):
        self.source = None if source is None else os.fspath(source)
        self.where = where
        self.detail = message
        prefix = ""
        if source is not None or where is not None:
            parts = [display_path(source)] if source is not None else []
            if where:
                parts.append(where)
            prefix = ": ".join(parts) + ": "
        super().__init__(prefix + message)


class ModelError(CollocateError):
    """A model file (MJCF or .osim) that cannot be loaded or is not supported."""


class DataError(CollocateError):
    """A trial data file (.sto, .mot, .trc, .c3d, ExternalLoads XML) that cannot be read as expected."""


class ProblemError(CollocateError):
    """A problem file (YAML) with a missing, unknown or invalid field."""
