"""Scans as the filter sees them: the one beam classifier, and the map that scans make at known poses.

Classification (:func:`classify_beams`, settings in :class:`pfslam.config.ScanConfig`): beams with a
NaN range or below the minimum range are invalid; beams at or beyond the range limit are "no return"
(they clear free space up to ``no_return_clear_m``, or to where the beam comes down to
``ground_height_m``, but are not end points); end points lower than ``ground_height_m`` above the
ground (``z_body + robot.com_height_m``) are floor hits. Invalid beams and floor hits are dropped from
both the weights and the map; no-return beams only clear.

* :class:`ScanClassifier` — the component of :class:`pfslam.slam.ParticleSlam`: one robot, one set of
  beam angles, one configuration; ``classify(ranges_m, joints_rad)`` per scan;
* :func:`scan_points` — the same for one scan given everything explicitly;
* :func:`scan_points_at` — scan ``k`` of a log as the filter sees it;
* :func:`valid_hits_in_body` — every valid end point of scan ``k`` in the body frame, floor hits
  included, with its height above the ground (what the ground removal looks at);
* :func:`map_from_poses` — the log-odds map of chosen scans placed at given poses, built as the
  filter builds its own.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .config import ScanConfig, SlamConfig
from .geometry import body_to_map_xy
from .grid import GridSpec
from .logs.log import ScanLog
from .mapping import LogOddsMap
from .robot import Robot, ThorHead

F64 = NDArray[np.float64]
Snapshot = tuple[int, NDArray[np.float32], GridSpec]


@dataclass(frozen=True)
class ScanPoints:
    """One scan reduced to what the filter needs (body frame, metres).

    Attributes
    ----------
    hits_xy_m : (H, 2) ndarray of float64
        End points of valid hits, beam order.
    vertices_xy_m : (M, 2) ndarray of float64
        Polygon vertices: hits and no-return clearing points, beam order.
    origin_xy_m : (2,) ndarray of float64
        Lidar position.
    hits_height_m, vertices_height_m : (H,) and (M,) ndarray of float64, optional
        Heights above the ground of the end points and of the vertices (a clearing point of a no-return
        beam that came down to the ground height is at that height).
    origin_height_m : float, optional
        The lidar's height above the ground.
    """

    hits_xy_m: F64
    vertices_xy_m: F64
    origin_xy_m: F64
    hits_height_m: F64 | None = None
    vertices_height_m: F64 | None = None
    origin_height_m: float | None = None

    def heights(self) -> tuple[float, F64, F64]:
        """``(origin, hits, vertices)`` heights, as :meth:`pfslam.rbpf.Rbpf.update` takes them."""
        if self.origin_height_m is None or self.hits_height_m is None or self.vertices_height_m is None:
            raise ValueError("ScanPoints: these scan points carry no heights")
        return self.origin_height_m, self.hits_height_m, self.vertices_height_m


def sensor_frame(robot: Robot, joints_rad: ArrayLike | None) -> tuple[F64, F64]:
    """``(D, t)``: the sensor plane in the body frame, so that a beam of range ``r`` at angle ``a``
    ends at ``t + r·(D[:, 0] cos a + D[:, 1] sin a)``.

    The THOR head's comes from its chain (:meth:`~pfslam.robot.ThorHead.T_body_lidar`); any other
    robot's is derived from ``robot.scan_to_body`` (any robot whose scan is planar in its sensor frame).

    Returns
    -------
    D : (3, 2) ndarray of float64
        Body-frame images of the sensor's x and y axes.
    t : (3,) ndarray of float64
        Sensor origin in the body frame.
    """
    if isinstance(robot, ThorHead):
        if joints_rad is None:
            raise ValueError("the THOR head's sensor frame needs the joint angles [neck_yaw_rad, head_pitch_rad]")
        j = np.asarray(joints_rad, dtype=np.float64)
        T = robot.T_body_lidar(j[0], j[1])
        return np.ascontiguousarray(T[:3, :2]), np.ascontiguousarray(T[:3, 3])
    p = robot.scan_to_body(np.array([0.0, 1.0, 1.0]), np.array([0.0, 0.0, np.pi / 2]), joints_rad)
    return np.stack([p[1] - p[0], p[2] - p[0]], axis=-1), p[0]


def classify_beams(
    ranges_m: NDArray[np.floating],
    cos_a: F64,
    sin_a: F64,
    frame_d: F64,
    frame_t: F64,
    com_height_m: float,
    range_min_m: float,
    range_max_m: float,
    ground_height_m: float,
    no_return_clear_m: float,
) -> ScanPoints:
    """Classify the beams of one scan and bring them to the body frame (see the module docstring).

    Parameters
    ----------
    ranges_m : (B,) ndarray of float
    cos_a, sin_a : (B,) ndarray of float64
        Cosine and sine of the beam angles.
    frame_d, frame_t : (3, 2) and (3,) ndarray of float64
        The sensor frame (:func:`sensor_frame`).
    com_height_m : float
        Height of the body frame above the ground.
    range_min_m, range_max_m, ground_height_m, no_return_clear_m : float

    Returns
    -------
    ScanPoints
    """
    r = np.asarray(ranges_m, dtype=np.float64)
    finite = np.isfinite(r)
    rr = np.where(finite, r, 0.0)
    hit = finite & (rr >= range_min_m) & (rr < range_max_m)
    no_ret = finite & (rr >= range_max_m) & (no_return_clear_m > 0)
    use = hit | no_ret
    rr = np.where(no_ret, no_return_clear_m, rr)[use]
    ca, sa = cos_a[use], sin_a[use]
    x = frame_t[0] + rr * (frame_d[0, 0] * ca + frame_d[0, 1] * sa)
    y = frame_t[1] + rr * (frame_d[1, 0] * ca + frame_d[1, 1] * sa)
    dz = frame_d[2, 0] * ca + frame_d[2, 1] * sa
    h0 = frame_t[2] + com_height_m
    height = h0 + rr * dz
    is_hit = hit[use]
    low = height < ground_height_m
    # a no-return beam tilted down clears free space only until it comes down to the ground height
    clip = low & ~is_hit
    if clip.any():
        f = (h0 - ground_height_m) / (h0 - height[clip])
        x[clip] = frame_t[0] + f * (x[clip] - frame_t[0])
        y[clip] = frame_t[1] + f * (y[clip] - frame_t[1])
        height[clip] = ground_height_m
    keep = ~low | clip
    good = ~low & is_hit
    verts = np.stack([x[keep], y[keep]], axis=-1)
    hits = np.stack([x[good], y[good]], axis=-1)
    return ScanPoints(hits, verts, np.array(frame_t[:2], dtype=np.float64), height[good], height[keep], float(h0))


class ScanClassifier:
    """The scan classification of one sensor: ``classify(ranges_m, joints_rad) -> ScanPoints``.

    Parameters
    ----------
    config : ScanConfig
    robot : ThorHead or PlanarLaser
        How the sensor sits on the body.
    angles_rad : (B,) array_like of float
        Beam angles in the sensor frame.
    sensor_range_m : (float, float)
        The sensor's own ``[range_min_m, range_max_m)``, used where the configuration leaves them unset.
    """

    def __init__(self, config: ScanConfig, robot: Robot, angles_rad: ArrayLike,
                 sensor_range_m: tuple[float, float] = (0.0, math.inf)) -> None:  # fmt: skip
        self.config = config
        self.robot = robot
        a = np.asarray(angles_rad, dtype=np.float64)
        if a.ndim != 1:
            raise ValueError(f"angles_rad must have shape (B,), got {a.shape}")
        self.cos_a, self.sin_a = np.cos(a), np.sin(a)
        self.range_min_m, self.range_max_m = config.limits(*sensor_range_m)
        self._fixed = None if robot.has_joints else sensor_frame(robot, None)

    def classify(self, ranges_m: ArrayLike, joints_rad: ArrayLike | None = None,
                 angles_rad: ArrayLike | None = None) -> ScanPoints:  # fmt: skip
        """One scan: ``(B,)`` ranges (and the joints of a robot that has them) to :class:`ScanPoints`.

        ``angles_rad`` gives this scan's own beam angles when the geometry varies per scan (an
        interlaced laser); ``NaN`` angles pad a shorter scan and go with ``NaN`` ranges.
        """
        r = np.asarray(ranges_m)
        cos_a, sin_a = self.cos_a, self.sin_a
        if angles_rad is not None:
            a = np.asarray(angles_rad, dtype=np.float64)
            cos_a, sin_a = np.cos(a), np.sin(a)
        if r.shape != cos_a.shape:
            raise ValueError(f"a scan of {r.shape} ranges, expected {cos_a.shape} (one per beam angle)")
        d, t = self._fixed if self._fixed is not None else sensor_frame(self.robot, joints_rad)
        c = self.config
        return classify_beams(r, cos_a, sin_a, d, t, self.robot.com_height_m, self.range_min_m,
                              self.range_max_m, c.ground_height_m, c.no_return_clear_m)  # fmt: skip


def scan_points(
    ranges_m: NDArray[np.floating],
    angles_rad: F64,
    joints_rad: F64 | None,
    robot: Robot,
    range_min_m: float,
    range_max_m: float,
    ground_height_m: float,
    no_return_clear_m: float,
) -> ScanPoints:
    """Classify the beams of one scan and bring them to the body frame (see the module docstring).

    Parameters
    ----------
    ranges_m : (B,) ndarray of float
    angles_rad : (B,) ndarray of float64
    joints_rad : (2,) ndarray of float64 or None
        ``[neck_yaw_rad, head_pitch_rad]`` for a :class:`~pfslam.robot.ThorHead`.
    robot : ThorHead or PlanarLaser
    range_min_m, range_max_m, ground_height_m, no_return_clear_m : float

    Returns
    -------
    ScanPoints
        End points of hits, polygon vertices (hits and cleared no-return beams, in beam order) and the
        lidar origin, all ``[x_m, y_m]`` in the body frame.
    """
    cfg = ScanConfig(range_min_m=range_min_m, range_max_m=range_max_m, ground_height_m=ground_height_m,
                     no_return_clear_m=no_return_clear_m)  # fmt: skip
    return ScanClassifier(cfg, robot, angles_rad).classify(ranges_m, joints_rad)


def _joints(log: ScanLog, k: int) -> F64 | None:
    return None if log.joints_rad is None else log.joints_rad[k]


def scan_points_at(log: ScanLog, k: int, config: SlamConfig | None = None) -> ScanPoints:
    """Scan ``k`` of ``log`` reduced to what the filter uses: hits, polygon vertices, lidar origin.

    :class:`ScanClassifier` with the log's beams, joints, robot and range limits and the
    configuration's ``scan`` section, as in the filter.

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
    return classifier_for(log, cfg.scan).classify(log.ranges_m[k], _joints(log, k), _angles(log, k))


def classifier_for(log: ScanLog, config: ScanConfig) -> ScanClassifier:
    """The :class:`ScanClassifier` of a log's sensor (its robot, beams and range limits)."""
    return ScanClassifier(config, log.robot, log.beam_angles(0), (log.range_min_m, log.range_max_m))


def _angles(log: ScanLog, k: int) -> F64 | None:
    """Scan ``k``'s own beam angles when the geometry varies per scan, else ``None`` (the log's)."""
    return log.beam_angles(k) if log.per_scan_angles else None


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


def map_from_poses(
    log: ScanLog,
    poses: ArrayLike,
    scans: Iterable[int],
    config: SlamConfig | None = None,
    snapshot_scans: Iterable[int] | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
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
        Scan classification and map settings (its ``scan`` and ``map`` sections); defaults to
        ``SlamConfig()``.
    snapshot_scans : iterable of int, optional
        Scan indices after whose update to keep a copy of the map.
    cache_dir : path-like, optional
        Keep the map in this folder, under a key of everything it depends on (the log's ranges, joints,
        angles and robot, the poses, the scans, the ``scan`` and ``map`` settings, and the source of the
        package), and read it from there when asked again: the report's chapter 7 asks for the same
        map from true poses in several runs of a data set. Not with ``snapshot_scans``.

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
    if cache_dir is not None:
        if snapshot_scans is not None:
            raise ValueError("map_from_poses: cache_dir keeps the final map only, not snapshots")
        order = np.fromiter((int(k) for k in scans), dtype=np.int64)
        path = Path(cache_dir) / f"map-from-poses-{_map_key(log, p, order, cfg)}.npz"
        if path.exists():
            return _load_map(path, cfg), []
        grid_map, _ = map_from_poses(log, p, order, cfg)
        _save_map(path, grid_map)
        return grid_map, []
    wanted = set() if snapshot_scans is None else {int(k) for k in snapshot_scans}
    grid_map = LogOddsMap.from_config(cfg.map)
    classifier = classifier_for(log, cfg.scan)
    snapshots: list[Snapshot] = []
    for k in scans:
        sp = classifier.classify(log.ranges_m[k], _joints(log, k), _angles(log, k))
        pose = p[k]
        grid_map.update(body_to_map_xy(pose, sp.origin_xy_m), body_to_map_xy(pose, sp.vertices_xy_m),
                        body_to_map_xy(pose, sp.hits_xy_m))  # fmt: skip
        if k in wanted:
            snapshots.append((k, grid_map.logodds.copy(), grid_map.spec))
    return grid_map, snapshots


def _package_source_sha256() -> str:
    """Hex sha256 of every ``.py`` file of the package (a cached map is stale after any code change)."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parent
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def _map_key(log: ScanLog, poses: F64, scans: NDArray[np.int64], cfg: SlamConfig) -> str:
    """Hex sha256 of everything :func:`map_from_poses` reads."""
    h = hashlib.sha256()
    for a in (log.ranges_m, log.angles_rad, log.joints_rad, poses, scans):
        h.update(b"-" if a is None else np.ascontiguousarray(a).tobytes())
    doc = {"robot": repr(log.robot), "range_m": [log.range_min_m, log.range_max_m], "shape": list(log.ranges_m.shape),
           "settings": {k: v for k, v in cfg.to_dict().items() if k in ("scan", "map")},
           "code": _package_source_sha256()}
    h.update(json.dumps(doc, sort_keys=True, default=str).encode())
    return h.hexdigest()


def _save_map(path: Path, grid_map: LogOddsMap) -> None:
    """Write the map's log-odds and grid; atomically (another process may be writing the same key)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    s = grid_map.spec
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, logodds=grid_map.logodds, grid=np.array([s.resolution_m, s.x_min_m, s.y_min_m, s.rows, s.cols]),
                     grow_count=grid_map.grow_count)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _load_map(path: Path, cfg: SlamConfig) -> LogOddsMap:
    with np.load(path) as z:
        res, x0, y0, rows, cols = z["grid"].tolist()
        spec = GridSpec(res, x0, y0, int(rows), int(cols))
        grid_map = LogOddsMap.from_config(cfg.map, spec)
        grid_map.logodds[:] = z["logodds"]
        grid_map.grow_count = int(z["grow_count"])
    np.greater(grid_map.logodds, np.float32(grid_map.occupied_threshold), out=grid_map.occupied.view(bool))
    return grid_map
