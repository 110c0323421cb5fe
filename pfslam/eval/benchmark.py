"""Score SLAM on the Freiburg benchmark logs: the relation metric of Kümmerle et al. (2009), and odometry alone.

:func:`score_log` runs :func:`pfslam.slam.run` on a log and scores its per-scan poses with
:func:`pfslam.eval.metrics.relation_errors`; :func:`odometry_baseline` scores the odometry pose at each scan
(the ``/odom`` pose linearly interpolated at the scan stamps, yaw unwrapped), the check the data's README
gives for a metric implementation: Intel 7.38 ± 14.35 m, FR079 6.50 ± 13.66 m, MIT CSAIL 1.68 ± 5.29 m.

From the command line (``PFSLAM_DATA_DIR`` set)::

    python -m pfslam.eval.benchmark --profile study --logs intel fr079 mit-csail [--max-scans 2000] [--particles 30]
    python -m pfslam.eval.benchmark --profile benchmark --map mit-killian --out /tmp/killian   # map only

MIT Killian (:data:`MAP_ONLY_LOGS`) has synthetic stamps, so it is mapped, not scored: :func:`map_log`
runs it and writes ``map.png`` (the map with the track) and ``map.json`` (scans, wall time, map size).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..logs.log import ScanLog

#: The scored Freiburg logs: name -> (log file, relations file) under ``<data dir>/freiburg``.
FREIBURG_LOGS: dict[str, tuple[str, str]] = {
    "intel": ("intel.orig.bag", "intel.relations"),
    "fr079": ("fr079.orig.bag", "fr079.relations"),
    "mit-csail": ("mit-csail.orig.bag", "mit-csail.relations"),
}

#: Logs that are mapped only (their stamps are synthetic): name -> (log file, reader options).
#: MIT Killian writes "no return" as about 51.1 m (its stored ``range_max`` is 80 m).
MAP_ONLY_LOGS: dict[str, tuple[str, dict[str, Any]]] = {
    "mit-killian": ("mit-killian.clf2bag.bag", {"range_max_m": 51.0}),
}

#: Translational targets of issue 4 (metres): GMapping as measured on these logs (FR079: published).
TARGETS_M: dict[str, float] = {"intel": 0.057, "mit-csail": 0.054, "fr079": 0.061}


def load_log(path: str | os.PathLike[str], angle_convention: str | None = None, range_max_m: float | None = None) -> ScanLog:
    """A log by its suffix: :func:`pfslam.logs.open_log` (kept under this name for the chapters).

    ``angle_convention`` (``"bag"`` / ``"degree"``) is passed to the reader; ``None`` keeps each reader's
    default (the bag's stored angles; the ``"bag"`` convention for CARMEN FLASER lines). ``range_max_m``
    overrides the stored range maximum.
    """
    from ..logs import open_log

    return open_log(path, angle_convention=angle_convention, range_max_m=range_max_m)


def _scores(log: ScanLog, poses: Any, relations_path: str | os.PathLike[str]) -> dict[str, Any]:
    from .metrics import read_relations, relation_errors

    errors = relation_errors(log.stamps_s, poses, read_relations(Path(relations_path)), mount=log.laser_mount())
    out: dict[str, Any] = dict(errors.summary())
    return out


def odometry_baseline(
    log_path: str | os.PathLike[str], relations_path: str | os.PathLike[str], angle_convention: str | None = None
) -> dict[str, Any]:
    """Relation errors of the odometry alone (``log.odom_pose`` at each scan stamp).

    Returns
    -------
    dict
        :meth:`pfslam.eval.metrics.RelationErrors.summary` keys (``relations_trans_mean_m`` ...), plus
        ``log``, ``scans``, ``data_s``.
    """
    log = load_log(log_path, angle_convention)
    out = {"log": log.name, "scans": len(log), "data_s": log.duration_s}
    out.update(_scores(log, log.odom_pose, relations_path))
    return out


def score_log(
    log_path: str | os.PathLike[str],
    relations_path: str | os.PathLike[str],
    config: Any = None,
    max_scans: int | None = None,
    angle_convention: str | None = None,
) -> dict[str, Any]:
    """Run :func:`pfslam.slam.run` on a log and score it with the benchmark relations.

    Parameters
    ----------
    log_path, relations_path : path-like
    config : pfslam.slam.SlamConfig, optional
        Default ``SlamConfig()``.
    max_scans : int, optional
        Run on the first ``max_scans`` scans only (to gauge the time); relations reaching later scans
        are counted in ``relations_missing``.
    angle_convention : {"bag", "degree"} or None
        Passed to the reader (:func:`load_log`).

    Returns
    -------
    dict
        The relation summary (``relations_trans_mean_m``, ``relations_trans_std_m``,
        ``relations_rot_mean_deg``, ``relations_rot_std_deg``, squared forms, ``relations_used``,
        ``relations_missing``), plus ``log``, ``scans``, ``data_s`` (seconds of data run), ``wall_s``
        (the run alone, without reading the log), ``realtime_factor`` = ``data_s / wall_s``.
    """
    from ..slam import SlamConfig, run

    cfg = SlamConfig() if config is None else config
    log = load_log(log_path, angle_convention)
    if max_scans is not None:
        log = log.slice(0, max_scans)
    t0 = time.perf_counter()
    result = run(log, cfg)
    wall = time.perf_counter() - t0
    out: dict[str, Any] = {"log": log.name, "scans": len(log), "data_s": log.duration_s, "wall_s": wall,
                           "realtime_factor": log.duration_s / max(wall, 1e-12)}
    out.update(_scores(log, result.pose, relations_path))
    return out


def map_log(
    log_path: str | os.PathLike[str],
    config: Any,
    out_dir: str | os.PathLike[str],
    range_max_m: float | None = None,
    max_scans: int | None = None,
) -> dict[str, Any]:
    """Map a log without scoring it: run :func:`pfslam.slam.run`, write ``map.png`` and ``map.json``.

    Returns
    -------
    dict
        ``log``, ``scans``, ``updates``, ``wall_s`` (the run alone), ``map_cells`` (rows, cols),
        ``map_extent_m`` (x_min, x_max, y_min, y_max), ``path_m`` (length of the track), and with loop
        closure ``loop_edges``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..plotting import plot_slam_map
    from ..slam import run

    log = load_log(log_path, range_max_m=range_max_m)
    if max_scans is not None:
        log = log.slice(0, max_scans)
    t0 = time.perf_counter()
    result = run(log, config)
    wall = time.perf_counter() - t0
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig = plot_slam_map(result.logodds, result.grid, track=result.pose, title=f"{log.name}: {len(log)} scans")
    fig.set_size_inches(12, 12)
    fig.savefig(out / "map.png", dpi=150)
    plt.close(fig)
    row: dict[str, Any] = {
        "log": log.name, "scans": len(log), "updates": int(len(result.update_scans)), "wall_s": wall,
        "map_cells": list(result.grid.shape), "map_extent_m": [round(v, 2) for v in result.grid.extent],
        "path_m": float(np.sum(np.hypot(*np.diff(result.pose[:, :2], axis=0).T))),
    }
    if result.graph is not None:
        row["loop_edges"] = int(len(result.graph.loop_edges))
    (out / "map.json").write_text(json.dumps(row, indent=1) + "\n")
    return row


def _freiburg_paths(name: str, data_dir: str | None) -> tuple[Path, Path]:
    from ..data import data_dir as find_data_dir

    root = find_data_dir(data_dir)
    if root is None:
        raise SystemExit("set PFSLAM_DATA_DIR (or pass --data-dir) to the folder holding freiburg/")
    log_file, rel_file = FREIBURG_LOGS[name]
    return root / "freiburg" / log_file, root / "freiburg" / rel_file


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m pfslam.eval.benchmark``: one JSON line per log."""
    p = argparse.ArgumentParser(prog="python -m pfslam.eval.benchmark", description=__doc__.splitlines()[0])
    p.add_argument("--logs", nargs="+", default=list(FREIBURG_LOGS), choices=list(FREIBURG_LOGS))
    p.add_argument("--profile", default=None, help="a pfslam.slam.PROFILES name; omit for odometry alone")
    p.add_argument("--particles", type=int, default=None)
    p.add_argument("--max-scans", type=int, default=None)
    p.add_argument("--angle-convention", choices=["bag", "degree"], default=None)
    p.add_argument("--data-dir", default=None)
    p.add_argument("--map", choices=list(MAP_ONLY_LOGS), default=None,
                   help="map a log that cannot be scored (writes map.png and map.json under --out)")
    p.add_argument("--out", default="benchmark-map", help="output folder of --map")
    args = p.parse_args(argv)
    if args.map is not None:
        from ..data import data_dir as find_data_dir
        from ..profiles import PROFILES

        root = find_data_dir(args.data_dir)
        if root is None:
            raise SystemExit("set PFSLAM_DATA_DIR (or pass --data-dir) to the folder holding freiburg/")
        log_file, options = MAP_ONLY_LOGS[args.map]
        cfg = PROFILES[args.profile or "benchmark"]
        print(json.dumps(map_log(root / "freiburg" / log_file, cfg, args.out, max_scans=args.max_scans, **options)), flush=True)
        return 0
    for name in args.logs:
        log_path, rel_path = _freiburg_paths(name, args.data_dir)
        if args.profile is None:
            row = odometry_baseline(log_path, rel_path, args.angle_convention)
        else:
            from ..profiles import PROFILES

            cfg = PROFILES[args.profile]
            if args.particles is not None:
                cfg = cfg.with_(particles=args.particles)
            row = score_log(log_path, rel_path, cfg, args.max_scans, args.angle_convention)
        row["profile"] = args.profile or "odometry"
        print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
