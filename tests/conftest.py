"""Shared fixtures: where the real data is, and how its absence is treated.

Real data is found through ``$PFSLAM_DATA_DIR`` (``make`` sets it). Without it a test that needs it
is skipped with the reason, except under CI (``CI=true``), where missing data is a failure.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

from pfslam.data import data_dir  # noqa: E402


def _under_ci() -> bool:
    return os.environ.get("CI", "").lower() in {"1", "true", "yes"}


def need_data(relative: str) -> Path:
    """Path of a file or folder under the real-data folder; skip (or fail under CI) if absent."""
    root = data_dir()
    path = None if root is None else root / relative
    if path is None or not path.exists():
        why = f"real data {relative!r} not found (set PFSLAM_DATA_DIR or make DATA_DIR=...)"
        if _under_ci():
            pytest.fail(why + " — CI must have ../shared/data")
        pytest.skip(why)
    return path


@pytest.fixture
def thor_joint_dir() -> Path:
    """``<data>/thor-joint``, holding the real ``train_joint0.mat`` … ``train_joint4.mat``."""
    return need_data("thor-joint")


@pytest.fixture
def freiburg_dir() -> Path:
    """``<data>/freiburg``, holding the Freiburg benchmark logs and relations."""
    return need_data("freiburg")
