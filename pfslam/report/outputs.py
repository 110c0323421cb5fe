"""What a chapter records while it runs: its figures and its figures of merit.

Inside a chapter::

    from pfslam.report import save_figure, record_metric
    save_figure(fig, "cumulative_weights")      # PNG at a fixed DPI, into $PFSLAM_REPORT_DIR/figures/
    record_metric("neff_skewed", n_eff)         # into $PFSLAM_REPORT_DIR/metrics.json

Both do nothing when ``$PFSLAM_REPORT_DIR`` is unset (a person exploring the notebook in Jupyter).
:mod:`pfslam.report.driver` sets it for each execution and compares what was recorded with
``tests/references/``.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path
from typing import Any

REPORT_DIR_ENV = "PFSLAM_REPORT_DIR"
"""Environment variable naming the folder where :func:`save_figure` and :func:`record_metric` write."""

FIGURE_DPI = 72
"""Fixed resolution of saved figures, so that the same figure gives the same pixels everywhere."""

_NAME = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")


def output_dir() -> Path | None:
    """The folder given by ``$PFSLAM_REPORT_DIR``, or ``None`` when unset (nothing is recorded)."""
    value = os.environ.get(REPORT_DIR_ENV)
    return Path(value) if value else None


def _check_name(name: str) -> str:
    if not _NAME.match(name):
        raise ValueError(f"figure and metric names are lower-case [a-z0-9_-], got {name!r}")
    return name


def _output_file(name: str, out_dir: str | os.PathLike[str] | None, folder: str, suffix: str) -> Path | None:
    """``<out_dir or $PFSLAM_REPORT_DIR>/<folder>/<name><suffix>``, its folder made; ``None`` without a folder."""
    _check_name(name)
    root = Path(out_dir) if out_dir is not None else output_dir()
    if root is None:
        return None
    path = root / folder / f"{name}{suffix}"
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def save_figure(fig: Any, name: str, out_dir: str | os.PathLike[str] | None = None) -> Path | None:
    """Save a matplotlib figure as ``<out>/figures/<name>.png`` at :data:`FIGURE_DPI`.

    A figure that holds an occupancy map (:func:`pfslam.plotting.plot_slam_map`) is saved at its own,
    higher, resolution: at least :data:`pfslam.plotting.MAP_MIN_WIDTH_PX` pixels wide.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    name : str
        Lower-case ``[a-z0-9_-]``; unique within a chapter (the reference image is ``<name>.png``).
    out_dir : path, optional
        Folder to write into; default ``$PFSLAM_REPORT_DIR``. When neither is set nothing is written.

    Returns
    -------
    Path or None
        The PNG written, or ``None`` when there is no output folder.
    """
    path = _output_file(name, out_dir, "figures", ".png")
    if path is None:
        return None
    # a figure holding an occupancy map keeps the resolution plot_slam_map gave it (walls visible)
    from ..plotting import holds_map

    dpi = max(FIGURE_DPI, float(fig.dpi)) if holds_map(fig) else FIGURE_DPI
    # no Software/date metadata: the same figure gives the same bytes
    fig.savefig(path, dpi=dpi, format="png", metadata={"Software": None})
    return path


def record_metric(name: str, value: float, out_dir: str | os.PathLike[str] | None = None, reproducible: bool = True) -> Path | None:
    """Record one finite number as ``metrics.json[name]`` in ``<out>`` (default ``$PFSLAM_REPORT_DIR``).

    ``reproducible=False`` (wall time, real-time factor) records into ``measurements.json`` instead:
    shown in the report's tables, never compared with references.
    Returns the JSON file written, or ``None`` when there is no output folder.

    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> _ = record_metric("neff", 12.5, d); _ = record_metric("n", 3, d)
    >>> load_metrics(d)
    {'n': 3.0, 'neff': 12.5}
    """
    _check_name(name)
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"metric {name!r} must be finite, got {value!r}")
    root = Path(out_dir) if out_dir is not None else output_dir()
    if root is None:
        return None
    root.mkdir(parents=True, exist_ok=True)
    file_name = "metrics.json" if reproducible else "measurements.json"
    metrics = load_metrics(root, file_name)
    metrics[name] = v
    path = root / file_name
    path.write_text(json.dumps(dict(sorted(metrics.items())), indent=2) + "\n")
    return path


def load_metrics(out_dir: str | os.PathLike[str], file_name: str = "metrics.json") -> dict[str, float]:
    """The metrics recorded in ``<out_dir>/metrics.json`` (empty when there is none).

    ``file_name="measurements.json"`` gives the ones recorded with ``reproducible=False``.
    """
    path = Path(out_dir) / file_name
    if not path.exists():
        return {}
    doc = json.loads(path.read_text())
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: expected a JSON object of name: number")
    return {str(k): float(v) for k, v in sorted(doc.items())}


def save_arrays(name: str, out_dir: str | os.PathLike[str] | None = None, **arrays: Any) -> Path | None:
    """Save a result that another report execution reads, as ``<out>/arrays/<name>.npz`` (no pickles).

    Chapter 7 saves its trajectory this way so that chapter 10's report runs read it instead of running
    the same filter again (``metadata.pfslam.report_reads``). Not compared with references. Returns
    the file written, or ``None`` when there is no output folder.

    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> _ = save_arrays("trajectory", d, pose=[[0.0, 1.0, 2.0]], note="x")
    >>> a = load_arrays(d, "trajectory"); a["pose"].shape, str(a["note"])
    ((1, 3), 'x')
    """
    import numpy as np

    path = _output_file(name, out_dir, "arrays", ".npz")
    if path is None:
        return None
    contents: dict[str, Any] = {k: np.asarray(v) for k, v in arrays.items()}
    np.savez(path, **contents)
    return path


def load_arrays(run_dir: str | os.PathLike[str], name: str) -> dict[str, Any]:
    """The arrays :func:`save_arrays` wrote as ``name`` in ``run_dir``; a clear error when absent."""
    import numpy as np

    path = Path(run_dir) / "arrays" / f"{name}.npz"
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: the run that saves {name!r} was not executed there")
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}
