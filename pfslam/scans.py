"""A log's scans one at a time, outside the filter loop, and the map they make at known poses.

The filter (:func:`pfslam.slam.run`) classifies every scan it uses with the settings of its
:class:`~pfslam.slam.SlamConfig`; these functions give the same points for any scan index, for a
figure, a test, or mapping with known poses (ground truth, or a finished run's estimates):

* :func:`scan_points_at` — scan ``k`` of a log as the filter sees it (:func:`pfslam.slam.scan_points`);
* :func:`valid_hits_in_body` — every valid end point of scan ``k`` in the body frame, floor hits
  included, with its height above the ground (what the ground removal looks at);
* :func:`map_from_poses` — the log-odds map of chosen scans placed at given poses, built as the
  filter builds its own (:class:`pfslam.mapping.LogOddsMap` with the configuration's map settings).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .geometry import body_to_map_xy
from .grid import GridSpec
from .logs.log import ScanLog
from .mapping import LogOddsMap
from .slam import ScanPoints, SlamConfig, scan_points

F64 = NDArray[np.float64]
Snapshot = tuple[int, NDArray[np.float32], GridSpec]


def _joints(log: ScanLog, k: int) -> F64 | None:
    return None if log.joints_rad is None else log.joints_rad[k]


def scan_points_at(log: ScanLog, k: int, config: SlamConfig | None = None) -> ScanPoints:
    """Scan ``k`` of ``log`` reduced to what the filter uses: hits, polygon vertices, lidar origin.

    :func:`pfslam.slam.scan_points` with the log's beams, joints, robot and range limits, and the
    configuration's ``range_min_m`` / ``range_max_m`` (when set), ``ground_height_m`` and
    ``no_return_clear_m``; with ``proposal="scanmatch"`` hits at or beyond ``match_max_range_m``
    are no returns, as in the filter.

    Parameters
    ----------
    log : ScanLog
    k : int
        Scan index (negative counts from the end, as in Python).
    config : SlamConfig, optional
        Defaults to ``SlamConfig()`` (the study's settings).

    Returns
    -------
    ScanPoints
        ``hits_xy_m`` (H, 2), ``vertices_xy_m`` (M, 2) and ``origin_xy_m`` (2,), body frame, metres.
    """
    cfg = SlamConfig() if config is None else config
    rmin = log.range_min_m if cfg.range_min_m is None else cfg.range_min_m
    rmax = log.range_max_m if cfg.range_max_m is None else cfg.range_max_m
    if cfg.proposal == "scanmatch":  # farther hits are no returns for the matcher and its map
        rmax = min(rmax, cfg.match_max_range_m)
    return scan_points(log.ranges_m[k], log.beam_angles(k), _joints(log, k), log.robot, rmin, rmax,
                       cfg.ground_height_m, cfg.no_return_clear_m)  # fmt: skip


def valid_hits_in_body(log: ScanLog, k: int) -> tuple[F64, F64]:
    """Every valid end point of scan ``k`` in the body frame, floor hits included, and its height.

    Valid: a range in the sensor's ``[range_min_m, range_max_m)`` (NaN and no-return beams are not).

    Parameters
    ----------
    log : ScanLog
    k : int
        Scan index.

    Returns
    -------
    points_m : (V, 3) ndarray of float64
        End points ``[x_m, y_m, z_m]`` in the body frame, in beam order.
    height_m : (V,) ndarray of float64
        Their height above the ground, ``z_m + robot.com_height_m`` (floor hits are near 0).
    """
    r = log.ranges_m[k].astype(np.float64)
    ok = (r >= log.range_min_m) & (r < log.range_max_m)
    points = log.robot.scan_to_body(r[ok], log.beam_angles(k)[ok], _joints(log, k))
    return points, points[:, 2] + log.robot.com_height_m


def _empty_map(cfg: SlamConfig) -> LogOddsMap:
    """The filter's initial map for ``cfg`` (placement, log-odds update, clipping, growth)."""
    return LogOddsMap(
        GridSpec.centred(cfg.resolution_m, cfg.map_half_width_m), step=cfg.logodds_step, logodds_min=cfg.logodds_min,
        logodds_max=cfg.logodds_max, occupied_threshold=cfg.occupied_threshold, chunk_m=cfg.map_chunk_m,
        margin_m=cfg.map_margin_m, free_step=cfg.logodds_free_step, sticky=cfg.logodds_sticky,
    )  # fmt: skip


def map_from_poses(
    log: ScanLog,
    poses: ArrayLike,
    scans: Iterable[int],
    config: SlamConfig | None = None,
    snapshot_scans: Iterable[int] | None = None,
) -> tuple[LogOddsMap, list[Snapshot]]:
    """Mapping with known poses: the scans ``scans`` of ``log``, in that order, each placed at its pose.

    Each scan (:func:`scan_points_at`) is brought to the map frame at ``poses[k]``
    (:func:`pfslam.geometry.body_to_map_xy`) and applied with :meth:`LogOddsMap.update`, on a map
    made from the configuration's map settings, as the filter makes its own. Every scan is applied,
    also one with no hit (its no-return beams still clear free space).

    Parameters
    ----------
    log : ScanLog
    poses : (K, 3) array_like of float
        Body pose ``[x_m, y_m, yaw_rad]`` of every scan of the log (``K = len(log)``), map frame:
        the true poses of a simulated log, or a run's ``SlamResult.pose``.
    scans : iterable of int
        The scan indices to apply, in order (e.g. ``range(0, len(log), 2)``).
    config : SlamConfig, optional
        Scan classification and map settings (``resolution_m``, ``map_half_width_m``, ``logodds_*``,
        ``occupied_threshold``, ``map_chunk_m``, ``map_margin_m``); defaults to ``SlamConfig()``.
    snapshot_scans : iterable of int, optional
        Scan indices after whose update to keep a copy of the map.

    Returns
    -------
    grid_map : LogOddsMap
    snapshots : list of (int, (R, C) ndarray of float32, GridSpec)
        ``(scan index, log-odds copy, grid)`` after each requested scan, in the order applied.
    """
    cfg = SlamConfig() if config is None else config
    p = np.asarray(poses, dtype=np.float64)
    if p.shape != (len(log), 3):
        raise ValueError(f"{log.name}: poses must have shape ({len(log)}, 3), one per scan, got {p.shape}")
    wanted = set() if snapshot_scans is None else {int(k) for k in snapshot_scans}
    grid_map = _empty_map(cfg)
    snapshots: list[Snapshot] = []
    for k in scans:
        sp = scan_points_at(log, k, cfg)
        pose = p[k]
        grid_map.update(body_to_map_xy(pose, sp.origin_xy_m), body_to_map_xy(pose, sp.vertices_xy_m),
                        body_to_map_xy(pose, sp.hits_xy_m))  # fmt: skip
        if k in wanted:
            snapshots.append((k, grid_map.logodds.copy(), grid_map.spec))
    return grid_map, snapshots
