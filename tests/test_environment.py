"""The one exact environment: every pin exact, and the conda file generated from the same pins."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = ROOT / "environment"


def _conda_env_module():
    spec = importlib.util.spec_from_file_location("conda_env", ENV / "conda_env.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_requirement_is_pinned_exactly():
    pins = _conda_env_module().pins(ENV / "requirements.txt")
    assert len(pins) > 50
    for line in pins:
        assert re.fullmatch(r"[A-Za-z0-9_.\-\[\]]+==[A-Za-z0-9_.+\-]+( ; .+)?", line), line


def test_direct_dependencies_are_in_the_lock():
    text = (ROOT / "pyproject.toml").read_text()
    locked = {p.split("==")[0].lower() for p in _conda_env_module().pins(ENV / "requirements.txt")}
    for name in ["numpy", "scipy", "numba", "opencv-python-headless", "matplotlib", "tqdm", "rosbags",
                 "jupyter-book", "ipywidgets", "papermill", "pytest", "mypy", "dask", "pyarrow", "bokeh"]:
        assert f'"{name}' in text
        assert name in locked, name


def test_conda_environment_cannot_drift_from_requirements():
    expected = _conda_env_module().render(ENV / "requirements.txt")
    assert (ENV / "environment.yml").read_text() == expected, (
        "environment/environment.yml is stale: run `bash environment/lock.sh`"
    )
