"""SE(2) and SE(3) helpers on arrays, and angles on the circle.

Poses in the plane are ``(..., 3)`` float64 arrays ``[x_m, y_m, yaw_rad]``; every function here
broadcasts over leading axes. Homogeneous transforms in space are ``(..., 4, 4)`` arrays named
``T_parent_child``, so that ``T_world_lidar = T_world_body @ T_body_head @ T_head_lidar`` maps lidar
coordinates to world coordinates.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]


def wrap_angle(angle_rad: ArrayLike) -> F64:
    """Wrap angles to the half-open interval ``[-pi, pi)``.

    Parameters
    ----------
    angle_rad : array_like of float
        Angles in radians, any shape.

    Returns
    -------
    ndarray of float64, same shape

    Examples
    --------
    >>> wrap_angle([0.0, np.pi, -np.pi, 3 * np.pi / 2]).round(4).tolist()
    [0.0, -3.1416, -3.1416, -1.5708]
    """
    a = np.asarray(angle_rad, dtype=np.float64)
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def circular_mean(angle_rad: ArrayLike, weights: ArrayLike | None = None) -> float:
    """Weighted mean of angles on the circle: ``atan2(sum w sin, sum w cos)``.

    Parameters
    ----------
    angle_rad : (N,) array_like of float
        Angles in radians.
    weights : (N,) array_like of float, optional
        Non-negative weights; uniform when omitted.

    Examples
    --------
    >>> round(circular_mean([np.pi - 0.1, -np.pi + 0.1]), 6)  # not 0, as a linear mean would say
    3.141593
    """
    a = np.asarray(angle_rad, dtype=np.float64)
    w = np.ones_like(a) if weights is None else np.asarray(weights, dtype=np.float64)
    return float(np.arctan2(np.sum(w * np.sin(a)), np.sum(w * np.cos(a))))


def se2_compose(a: ArrayLike, b: ArrayLike) -> F64:
    """Compose planar poses, ``a ⊕ b``: pose ``b`` expressed in frame ``a``, mapped to ``a``'s parent.

    Parameters
    ----------
    a, b : (..., 3) array_like of float
        ``[x_m, y_m, yaw_rad]``; broadcast against each other.

    Returns
    -------
    (..., 3) ndarray of float64, yaw wrapped to ``[-pi, pi)``.

    Examples
    --------
    >>> se2_compose([1.0, 0.0, np.pi / 2], [1.0, 0.0, 0.0]).round(6).tolist()
    [1.0, 1.0, 1.570796]
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    return np.stack([x, y, wrap_angle(a[..., 2] + b[..., 2])], axis=-1)


def se2_inverse(a: ArrayLike) -> F64:
    """Inverse of planar poses: ``se2_compose(a, se2_inverse(a)) == [0, 0, 0]``.

    Parameters
    ----------
    a : (..., 3) array_like of float

    Returns
    -------
    (..., 3) ndarray of float64
    """
    a = np.asarray(a, dtype=np.float64)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -c * a[..., 0] - s * a[..., 1]
    y = s * a[..., 0] - c * a[..., 1]
    return np.stack([x, y, wrap_angle(-a[..., 2])], axis=-1)


def se2_relative(a: ArrayLike, b: ArrayLike) -> F64:
    """Motion from pose ``a`` to pose ``b`` expressed in the frame of ``a``: ``a⁻¹ ⊕ b``.

    Parameters
    ----------
    a, b : (..., 3) array_like of float

    Returns
    -------
    (..., 3) ndarray of float64

    Examples
    --------
    >>> se2_relative([1.0, 1.0, np.pi / 2], [1.0, 2.0, np.pi / 2]).round(6).tolist()
    [1.0, 0.0, 0.0]
    """
    return se2_compose(se2_inverse(a), b)


def body_to_map_xy(pose: ArrayLike, xy_m: ArrayLike) -> F64:
    """Points ``[x_m, y_m]`` of the body frame at one body pose, in the map frame: ``pose ⊕ [x, y, 0]``.

    Parameters
    ----------
    pose : (3,) array_like of float
        Body pose ``[x_m, y_m, yaw_rad]`` in the map frame.
    xy_m : (..., 2) array_like of float
        Points in the body frame, e.g. ``(M, 2)`` scan end points or one ``(2,)`` lidar origin.

    Returns
    -------
    (..., 2) ndarray of float64
        The same points in the map frame (the same numbers as :func:`se2_compose` of the points
        with a zero heading).

    Examples
    --------
    >>> body_to_map_xy([1.0, 0.0, np.pi / 2], [[1.0, 0.0], [0.0, 2.0]]).round(6).tolist()
    [[1.0, 1.0], [-1.0, 0.0]]
    >>> body_to_map_xy([1.0, 0.0, np.pi / 2], [1.0, 0.0]).round(6).tolist()
    [1.0, 1.0]
    """
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (3,):
        raise ValueError(f"pose must have shape (3,) [x_m, y_m, yaw_rad], got {p.shape}")
    xy = np.asarray(xy_m, dtype=np.float64)
    if xy.ndim == 0 or xy.shape[-1] != 2:
        raise ValueError(f"xy_m must have shape (..., 2), got {xy.shape}")
    c, s = math.cos(p[2]), math.sin(p[2])
    out = np.empty_like(xy)
    out[..., 0] = p[0] + c * xy[..., 0] - s * xy[..., 1]
    out[..., 1] = p[1] + s * xy[..., 0] + c * xy[..., 1]
    return out


def se2_to_matrix(pose: ArrayLike) -> F64:
    """Planar poses as ``(..., 3, 3)`` homogeneous matrices."""
    p = np.asarray(pose, dtype=np.float64)
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    m = np.zeros(p.shape[:-1] + (3, 3))
    m[..., 0, 0], m[..., 0, 1], m[..., 0, 2] = c, -s, p[..., 0]
    m[..., 1, 0], m[..., 1, 1], m[..., 1, 2] = s, c, p[..., 1]
    m[..., 2, 2] = 1.0
    return m


def rot_z(yaw_rad: ArrayLike) -> F64:
    """Rotations about z as ``(..., 3, 3)`` matrices (positive turns x towards y)."""
    a = np.asarray(yaw_rad, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(a.shape + (3, 3))
    m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1], m[..., 2, 2] = c, -s, s, c, 1.0
    return m


def rot_y(pitch_rad: ArrayLike) -> F64:
    """Rotations about y as ``(..., 3, 3)`` matrices (positive turns x towards -z: looks down)."""
    a = np.asarray(pitch_rad, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(a.shape + (3, 3))
    m[..., 0, 0], m[..., 0, 2], m[..., 2, 0], m[..., 2, 2], m[..., 1, 1] = c, s, -s, c, 1.0
    return m


def transform(rotation: ArrayLike, translation_m: ArrayLike) -> F64:
    """Build ``(..., 4, 4)`` homogeneous transforms from ``(..., 3, 3)`` rotations and ``(..., 3)`` shifts."""
    r = np.asarray(rotation, dtype=np.float64)
    t = np.asarray(translation_m, dtype=np.float64)
    shape = np.broadcast_shapes(r.shape[:-2], t.shape[:-1])
    m = np.zeros(shape + (4, 4))
    m[..., :3, :3] = r
    m[..., :3, 3] = t
    m[..., 3, 3] = 1.0
    return m


def transform_inverse(T: ArrayLike) -> F64:
    """Inverse of ``(..., 4, 4)`` rigid transforms."""
    T = np.asarray(T, dtype=np.float64)
    rt = np.swapaxes(T[..., :3, :3], -1, -2)
    return transform(rt, -np.einsum("...ij,...j->...i", rt, T[..., :3, 3]))


def apply_transform(T: ArrayLike, points: ArrayLike) -> F64:
    """Map ``(..., M, 3)`` points by ``(..., 4, 4)`` transforms ``T`` (child frame → parent frame)."""
    T = np.asarray(T, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    return np.einsum("...ij,...mj->...mi", T[..., :3, :3], p) + T[..., None, :3, 3]
