"""A synthetic planar-laser log: a room with pillars, drifting odometry and exact truth.

For tests, doctests and ``pfslam bench``: seconds to make, no files, the true pose of every scan known.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..geometry import se2_compose, se2_relative
from ..logs.log import ScanLog
from ..robot import PlanarLaser

F64 = NDArray[np.float64]

# A 16 m × 10 m room with two pillars and a wall stub: segments [x0, y0, x1, y1] in metres.
ROOM_SEGMENTS = np.array(
    [
        [-8.0, -5.0, 8.0, -5.0],
        [8.0, -5.0, 8.0, 5.0],
        [8.0, 5.0, -8.0, 5.0],
        [-8.0, 5.0, -8.0, -5.0],
        # pillar 1: 1 m square at (-3, 1.5)
        [-3.5, 1.0, -2.5, 1.0],
        [-2.5, 1.0, -2.5, 2.0],
        [-2.5, 2.0, -3.5, 2.0],
        [-3.5, 2.0, -3.5, 1.0],
        # pillar 2: 0.6 m square at (3, -3.5)
        [2.7, -3.8, 3.3, -3.8],
        [3.3, -3.8, 3.3, -3.2],
        [3.3, -3.2, 2.7, -3.2],
        [2.7, -3.2, 2.7, -3.8],
        # a wall stub from the top wall
        [0.5, 5.0, 0.5, 3.8],
    ]
)


def ray_cast_segments(origin_xy_m: F64, angles_world_rad: F64, segments: F64, range_max_m: float) -> F64:
    """Exact ranges ``(B,)`` from one origin along world angles to the nearest segment (``inf``: none).

    Parameters
    ----------
    origin_xy_m : (2,) ndarray of float
    angles_world_rad : (B,) ndarray of float
    segments : (S, 4) ndarray of float ``[x0, y0, x1, y1]``
    range_max_m : float
        Hits at or beyond this distance count as no return (``inf``).

    Examples
    --------
    >>> ray_cast_segments(np.zeros(2), np.array([0.0, np.pi]), np.array([[2.0, -1, 2.0, 1]]), 30.0).tolist()
    [2.0, inf]
    """
    d = np.stack([np.cos(angles_world_rad), np.sin(angles_world_rad)], axis=-1)[:, None, :]  # (B,1,2)
    a = segments[None, :, :2] - origin_xy_m
    e = segments[None, :, 2:] - segments[None, :, :2]  # (1,S,2)
    den = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]  # (B,S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[..., 0] * e[..., 1] - a[..., 1] * e[..., 0]) / den
        u = (a[..., 0] * d[..., 1] - a[..., 1] * d[..., 0]) / den
    ok = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    t = np.where(ok, t, np.inf).min(axis=1)
    return np.where(t < range_max_m, t, np.inf)


def _room_path(scans: int, dt_s: float) -> F64:
    """A smooth loop round the room, ``(K, 3)`` true poses starting at the origin facing +x."""
    s = np.arange(scans) * dt_s
    period = max(scans * dt_s, 1e-9)
    ph = 2 * np.pi * s / period
    x = 5.0 * np.sin(ph)
    y = 2.5 * (1 - np.cos(ph)) - 0.0
    yaw = np.unwrap(np.arctan2(np.gradient(y), np.gradient(x)))
    yaw[0] = yaw[1] if scans > 1 else 0.0
    return np.stack([x, y - 2.0, yaw], axis=-1)


def synthetic_log(
    scans: int = 400,
    seed: int | None = 0,
    beams: int = 1081,
    rate_hz: float = 40.0,
    range_noise_m: float = 0.01,
    odom_scale: float = 1.03,
    odom_yaw_bias_rad_per_s: float = 0.01,
    odom_noise: float = 0.002,
) -> tuple[ScanLog, F64]:
    """A short planar-laser log in a room with pillars, with exact truth (for tests and the benchmark).

    The true path is one smooth loop of the room over the whole log; the odometry has a scale error,
    a yaw bias and per-scan noise, so that dead reckoning drifts.

    Returns
    -------
    log : ScanLog
        ``PlanarLaser`` robot, ``range_max_m = 30``; odometry starts at the true first pose's frame.
    true_pose : (K, 3) ndarray of float64
        True body poses in the map frame (the frame of the first true pose).
    """
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate_hz
    world_pose = _room_path(scans, dt)
    angles = np.linspace(-3 * np.pi / 4, 3 * np.pi / 4, beams)
    rmax = 30.0
    ranges = np.empty((scans, beams), dtype=np.float32)
    for k in range(scans):
        r = ray_cast_segments(world_pose[k, :2], angles + world_pose[k, 2], ROOM_SEGMENTS, rmax)
        r = r + rng.normal(0.0, range_noise_m, beams)
        ranges[k] = np.where(np.isfinite(r), r, rmax).astype(np.float32)
    # truth in the map frame = frame of the first true pose
    first_inv = se2_relative(world_pose[0], world_pose)
    true_pose = first_inv
    inc = se2_relative(true_pose[:-1], true_pose[1:])
    inc[:, :2] *= odom_scale
    inc[:, 2] += odom_yaw_bias_rad_per_s * dt
    inc += rng.normal(0.0, odom_noise, inc.shape) * np.array([1.0, 1.0, 0.5])
    odom = np.zeros((scans, 3))
    for k in range(1, scans):
        odom[k] = se2_compose(odom[k - 1], inc[k - 1])
    odom[:, 2] = np.unwrap(odom[:, 2])
    log = ScanLog(
        stamps_s=(np.arange(scans) * dt).astype(np.float64),
        ranges_m=ranges,
        angles_rad=angles,
        odom_pose=odom,
        range_min_m=0.1,
        range_max_m=rmax,
        robot=PlanarLaser(),
        name="synthetic-room",
    )
    return log, true_pose
