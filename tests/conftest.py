"""Shared test fixtures: paths to the project's models and to the shared walking data."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# the tests solve many small problems on many models: no background kernel builds (tests/test_family_kernels.py
# checks that mode with its own cache folder)
os.environ.setdefault("COLLOCATE_KERNELS", "vm")

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
SHARED_DATA = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The read-only ../shared/data folder (present on developer machines and in CI)."""
    if not SHARED_DATA.is_dir():
        pytest.skip("../shared/data is not present")
    return SHARED_DATA


def pytest_collection_modifyitems(config, items):
    """A test that requests the ``shared_data`` fixture is marked ``shared_data`` (``-m "not shared_data"`` runs
    what needs no ../shared/data)."""
    for item in items:
        if "shared_data" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.shared_data)
