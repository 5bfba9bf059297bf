"""Test-wide settings.

With CI=true the shared data folder (../shared beside the checkout, or $ORIGAMI_SHARED) must be
there: tests that read real files would otherwise skip, and CI must never pass by skipping.
"""
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("ORIGAMI_SHARED", ROOT.parent / "shared"))


def pytest_configure(config):
    if os.environ.get("CI", "").lower() in ("1", "true", "yes") and \
            not (SHARED / "data" / "external").is_dir():
        raise pytest.UsageError(
            f"CI=true but the shared data folder {SHARED}/data/external is missing "
            f"(set ORIGAMI_SHARED)")
