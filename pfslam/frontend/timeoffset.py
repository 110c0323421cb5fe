"""The time offset between a log's odometry and its scans: shifting the odometry, and estimating the shift.

In the Freiburg logs the odometry pose written for a scan is not always the pose at the scan's stamp:
matching the scans shows the odometry about 0.1 s ahead of the scans on FR079 and MIT CSAIL (the pose
of about 0.1 s earlier fits them best) and on time on Intel (measured with :func:`estimate_time_offset`).
An odometry ahead of the scans puts part of each rotation in the wrong scan, so the poses between
updates (which follow the odometry) and the predictions the matcher starts from are off in heading.

* :func:`shift_odometry` — the odometry poses at ``stamp + offset_s`` (linear interpolation of the
  log's per-scan odometry, yaw continuous; clamped at the ends).
* :func:`estimate_time_offset` — the offset, on a grid, that best explains the heading changes between
  scan-matched poses by the odometry's (least squares).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]


def shift_odometry(stamps_s: ArrayLike, odom_pose: ArrayLike, offset_s: float) -> F64:
    """Odometry poses at ``stamps_s + offset_s``, interpolated in the per-scan odometry.

    Parameters
    ----------
    stamps_s : (K,) array_like of float
        Scan stamps, seconds, increasing.
    odom_pose : (K, 3) array_like of float
        ``[x_m, y_m, yaw_rad]`` odometry at each scan stamp, yaw continuous (as :class:`~pfslam.logs.log.ScanLog`).
    offset_s : float
        Where to read the odometry, relative to each scan stamp (negative: earlier).

    Returns
    -------
    (K, 3) ndarray of float64
        Shifted poses (``offset_s = 0`` gives ``odom_pose`` exactly); stamps beyond the ends take the
        first or last pose.

    >>> shift_odometry([0.0, 1.0, 2.0], [[0, 0, 0], [1, 0, 0.5], [2, 0, 1.0]], -0.5).tolist()
    [[0.0, 0.0, 0.0], [0.5, 0.0, 0.25], [1.5, 0.0, 0.75]]
    """
    t = np.asarray(stamps_s, dtype=np.float64)
    p = np.asarray(odom_pose, dtype=np.float64)
    if p.shape != (len(t), 3):
        raise ValueError(f"odom_pose has shape {p.shape}, expected ({len(t)}, 3)")
    if offset_s == 0.0:
        return p.copy()
    q = t + float(offset_s)
    return np.stack([np.interp(q, t, p[:, a]) for a in range(3)], axis=-1)


def estimate_time_offset(
    stamps_s: ArrayLike,
    odom_pose: ArrayLike,
    matched_scans: ArrayLike,
    matched_yaw_rad: ArrayLike,
    candidates_s: ArrayLike,
) -> tuple[float, F64]:
    """The odometry time offset that best explains the heading changes of scan-matched poses.

    For each candidate offset ``τ``, the odometry's heading change between consecutive matched scans
    (read at their stamps ``+ τ``) is compared with the matched heading change; the offset with the
    smallest sum of squared differences wins (ties: the first candidate).

    Parameters
    ----------
    stamps_s : (K,) array_like of float
    odom_pose : (K, 3) array_like of float
        Per-scan odometry (yaw continuous).
    matched_scans : (U,) array_like of int
        Scan indices of the matched poses, increasing (e.g. ``SlamResult.update_scans``).
    matched_yaw_rad : (U,) array_like of float
        Their headings (map frame, any wrapping).
    candidates_s : (C,) array_like of float
        Offsets to try, seconds.

    Returns
    -------
    offset_s : float
    rms_rad : (C,) ndarray of float64
        RMS heading-change difference per candidate.

    Examples
    --------
    Odometry that reports each heading 0.2 s late:

    >>> t = np.arange(0.0, 20.0, 0.1)
    >>> yaw_true = np.sin(t)
    >>> odom = np.stack([t, 0 * t, np.sin(t - 0.2)], axis=-1)
    >>> k = np.arange(0, 200, 3)
    >>> tau, rms = estimate_time_offset(t, odom, k, yaw_true[k], np.round(np.arange(-0.3, 0.31, 0.1), 2))
    >>> round(tau, 2), int(np.argmin(rms))
    (0.2, 5)
    """
    t = np.asarray(stamps_s, dtype=np.float64)
    p = np.asarray(odom_pose, dtype=np.float64)
    k = np.asarray(matched_scans, dtype=np.int64)
    yaw = np.unwrap(np.asarray(matched_yaw_rad, dtype=np.float64))
    cand = np.asarray(candidates_s, dtype=np.float64).reshape(-1)
    if len(k) != len(yaw) or len(k) < 3:
        raise ValueError(f"estimate_time_offset needs at least 3 matched poses with one yaw each, got {len(k)} and {len(yaw)}")
    if len(cand) == 0:
        raise ValueError("estimate_time_offset: no candidate offsets")
    d_match = np.diff(yaw)
    rms = np.empty(len(cand))
    for c, tau in enumerate(cand):
        d_odom = np.diff(np.interp(t[k] + tau, t, p[:, 2]))
        rms[c] = float(np.sqrt(np.mean((d_match - d_odom) ** 2)))
    return float(cand[int(np.argmin(rms))]), rms
