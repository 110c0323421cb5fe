"""Lidar odometry with realistic drift, in the course's ``delta_pose`` convention.

The true motion between consecutive scans, taken in the body frame of the earlier scan, is corrupted by

* a **scale error** of the travelled distance (``1 + scale_error``),
* a **turn scale error** (``1 + turn_scale_error``) and a **yaw bias** per metre walked
  (``yaw_bias_rad_per_m``): headings go wrong with every turn and slowly on straight legs,
* zero-mean Gaussian **noise growing with motion**: standard deviations proportional to the step length
  and to the step rotation, plus a small floor.

The corrupted steps are chained into the odometry pose (starting at ``[0, 0, 0]``, the map frame), and
``delta_pose`` is the difference of consecutive odometry poses in the odometry frame (the study's
``Δμ``, so that the odometry pose is the cumulative sum of ``delta_pose``; yaw differences wrapped).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import se2_relative, wrap_angle

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class OdometryErrors:
    """Magnitudes of the odometry errors (a world file's ``odometry`` entry overrides them by name).

    The systematic errors are drawn per data set from the seed by :func:`draw_drift`. Real lidar odometry
    drifts by a few per cent of the distance and a few degrees per turn.
    """

    scale_error: float = 0.03
    turn_scale_error: float = 0.025
    yaw_bias_rad_per_m: float = 0.0015
    noise_per_m: float = 0.03
    noise_yaw_per_rad: float = 0.03
    noise_yaw_per_m: float = 0.003
    noise_floor_m: float = 1e-5
    noise_floor_rad: float = 1e-5

    @classmethod
    def from_dict(cls, d: dict, where: str = "odometry") -> OdometryErrors:
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"{where}: unknown odometry parameter(s) {sorted(unknown)}; known: {sorted(known)}")
        return cls(**{k: float(v) for k, v in d.items()})


@dataclass(frozen=True)
class DriftDraw:
    """The systematic errors of one data set, as drawn."""

    scale: float
    turn_scale: float
    yaw_bias_rad_per_m: float


def draw_drift(errors: OdometryErrors, rng: np.random.Generator, net_turn_rad: float = 0.0) -> DriftDraw:
    """Draw signs and sizes of the systematic errors.

    The sizes are uniform in ``[0.6, 1] ×`` the given magnitudes, the signs of the scale and turn-scale
    errors are random. The yaw bias takes the sign that makes its heading error add to that of the turn
    scale error over a walk whose turns sum to ``net_turn_rad`` (so the two never cancel: the data set
    drifts by the amount its magnitudes promise).
    """
    s = rng.choice([-1.0, 1.0], size=2)
    u = rng.uniform(0.6, 1.0, size=3)
    bias_sign = s[1] * (1.0 if net_turn_rad >= 0 else -1.0)
    return DriftDraw(
        scale=1.0 + float(s[0] * u[0] * errors.scale_error),
        turn_scale=1.0 + float(s[1] * u[1] * errors.turn_scale_error),
        yaw_bias_rad_per_m=float(bias_sign * u[2] * errors.yaw_bias_rad_per_m),
    )


def chain_steps(steps: ArrayLike) -> F64:
    """Poses from body-frame steps, starting at ``[0, 0, 0]``; yaw continuous (not wrapped).

    Parameters
    ----------
    steps : (K, 3) array_like of float
        Row ``k`` is the motion from pose ``k - 1`` to pose ``k`` in the frame of pose ``k - 1``; row 0
        is ignored.

    Returns
    -------
    (K, 3) ndarray of float64

    Examples
    --------
    >>> chain_steps([[0, 0, 0], [1, 0, np.pi / 2], [1, 0, 0]]).round(6).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 1.570796], [1.0, 1.0, 1.570796]]
    """
    d = np.asarray(steps, dtype=np.float64)
    yaw = np.concatenate([[0.0], np.cumsum(d[1:, 2])])
    c, s = np.cos(yaw[:-1]), np.sin(yaw[:-1])
    dx = c * d[1:, 0] - s * d[1:, 1]
    dy = s * d[1:, 0] + c * d[1:, 1]
    x = np.concatenate([[0.0], np.cumsum(dx)])
    y = np.concatenate([[0.0], np.cumsum(dy)])
    return np.stack([x, y, yaw], axis=1)


def simulate_odometry(true_pose: ArrayLike, errors: OdometryErrors, rng: np.random.Generator) -> tuple[F64, DriftDraw]:
    """Drifting odometry of a true path.

    Parameters
    ----------
    true_pose : (K, 3) array_like of float
        True body poses ``[x_m, y_m, yaw_rad]`` at the scans (map frame).
    errors : OdometryErrors
    rng : numpy.random.Generator

    Returns
    -------
    delta_pose : (K, 3) ndarray of float64
        ``[Δx_m, Δy_m, Δyaw_rad]`` since the previous scan in the odometry frame; row 0 is zero.
        ``np.cumsum(delta_pose, axis=0)`` is the odometry pose, which starts at ``[0, 0, 0]``.
    drift : DriftDraw
        The systematic errors drawn.
    """
    p = np.asarray(true_pose, dtype=np.float64)
    step = np.zeros_like(p)
    step[1:] = se2_relative(p[:-1], p[1:])
    drift = draw_drift(errors, rng, net_turn_rad=float(np.sum(step[:, 2])))
    length = np.hypot(step[:, 0], step[:, 1])
    turn = np.abs(step[:, 2])
    k = len(p)
    sig_xy = errors.noise_per_m * length + errors.noise_floor_m
    sig_yaw = errors.noise_yaw_per_rad * turn + errors.noise_yaw_per_m * length + errors.noise_floor_rad
    noise = rng.standard_normal((k, 3))
    meas = np.empty_like(step)
    meas[:, 0] = step[:, 0] * drift.scale + sig_xy * noise[:, 0]
    meas[:, 1] = step[:, 1] * drift.scale + sig_xy * noise[:, 1]
    meas[:, 2] = step[:, 2] * drift.turn_scale + drift.yaw_bias_rad_per_m * length + sig_yaw * noise[:, 2]
    meas[0] = 0.0
    odom = chain_steps(meas)
    delta = np.zeros_like(odom)
    delta[1:] = np.diff(odom, axis=0)
    delta[1:, 2] = wrap_angle(delta[1:, 2])
    return delta, drift


def integrate_delta_pose(delta_pose: ArrayLike) -> F64:
    """Dead reckoning: the cumulative sum of ``delta_pose`` from ``[0, 0, 0]`` (row 0 ignored), yaw wrapped."""
    d = np.asarray(delta_pose, dtype=np.float64).copy()
    d[0] = 0.0
    out = np.cumsum(d, axis=0)
    out[:, 2] = wrap_angle(out[:, 2])
    return out
