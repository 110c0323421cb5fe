"""Where a path comes back to a place it has been: the candidates for a loop closure.

A loop closes when the robot returns, after a long detour, to a place it has mapped; whether the
filter then recognises the place is another matter (the map and the scan matcher decide). This module
finds the returns from a path alone, in metres, with nothing fitted to a log:
:func:`path_length` is the distance travelled up to each pose, :func:`first_revisit` the first pose
within ``radius_m`` of an earlier one from which the path has travelled at least ``min_travel_m``, and
:func:`returns` the first pose of every such return.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]


def path_length(xy_m: ArrayLike) -> F64:
    """Distance travelled along a path up to each of its points.

    Parameters
    ----------
    xy_m : (K, 2+) array_like of float
        Positions ``[x_m, y_m, ...]`` in order (further columns, e.g. the yaw, are ignored).

    Returns
    -------
    (K,) ndarray of float64
        ``0`` at the first point, non-decreasing.

    Examples
    --------
    >>> path_length([[0, 0], [3, 4], [3, 5]]).tolist()
    [0.0, 5.0, 6.0]
    """
    p = _positions(xy_m)
    out: F64 = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))]) if len(p) else np.zeros(0)
    return out


def first_revisit(xy_m: ArrayLike, radius_m: float, min_travel_m: float) -> tuple[int, int] | None:
    """The first return of a path to a place it left at least ``min_travel_m`` of travel earlier.

    Parameters
    ----------
    xy_m : (K, 2+) array_like of float
        Positions in order.
    radius_m : float
        How close the return must come, metres (> 0).
    min_travel_m : float
        How far the path must have travelled since the earlier point, metres (> 0): a robot standing
        still or turning in place does not revisit anything.

    Returns
    -------
    (k, j) or None
        The first index ``k`` with an earlier ``j`` such that ``|xy[k] - xy[j]| < radius_m`` and the
        path length from ``j`` to ``k`` is at least ``min_travel_m``; ``j`` is the nearest such earlier
        point. ``None`` when the path never comes back.

    Examples
    --------
    A square of side 4 m, driven once and a quarter round:

    >>> side = np.linspace(0, 4, 9)[:-1]
    >>> square = np.concatenate([np.c_[side, 0 * side], np.c_[4 + 0 * side, side],
    ...                          np.c_[4 - side, 4 + 0 * side], np.c_[0 * side, 4 - side], np.c_[side, 0 * side]])
    >>> first_revisit(square, radius_m=0.1, min_travel_m=10.0)
    (32, 0)
    >>> first_revisit(square[:30], radius_m=0.1, min_travel_m=10.0) is None
    True
    """
    for k, j in _revisits(xy_m, radius_m, min_travel_m):
        return k, j
    return None


def returns(xy_m: ArrayLike, radius_m: float, min_travel_m: float) -> list[tuple[int, int]]:
    """Every return of a path: the first index of each run of revisits (as :func:`first_revisit`).

    Parameters and the test for one index are those of :func:`first_revisit`; a return starts at an
    index that revisits while the index before it did not.

    Returns
    -------
    list of (k, j)
        In order of ``k``; ``j`` the nearest earlier point of the place revisited.

    Examples
    --------
    A circle of 2π·5 ≈ 31 m driven two and a half times is one return (from then on it revisits all the time):

    >>> a = np.linspace(0, 5 * np.pi, 251)
    >>> returns(np.c_[5 * np.cos(a), 5 * np.sin(a)], radius_m=0.5, min_travel_m=20.0)
    [(99, 0)]
    """
    out: list[tuple[int, int]] = []
    prev = -2
    for k, j in _revisits(xy_m, radius_m, min_travel_m):
        if k != prev + 1:
            out.append((k, j))
        prev = k
    return out


def _revisits(xy_m: ArrayLike, radius_m: float, min_travel_m: float) -> Iterator[tuple[int, int]]:
    """``(k, j)`` for every revisiting index ``k``, in order."""
    if not (radius_m > 0 and min_travel_m > 0):
        raise ValueError(f"revisits: radius_m and min_travel_m must be positive, got {radius_m}, {min_travel_m}")
    p = _positions(xy_m)
    s = path_length(p)
    for k in range(len(p)):
        last = int(np.searchsorted(s, s[k] - min_travel_m, side="right"))  # j < last: travelled enough since
        if last == 0:
            continue
        d = np.hypot(*(p[:last] - p[k]).T)
        j = int(np.argmin(d))
        if d[j] < radius_m:
            yield k, j


def _positions(xy_m: ArrayLike) -> F64:
    p = np.asarray(xy_m, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] < 2:
        raise ValueError(f"positions must have shape (K, 2) or (K, 3), got {p.shape}")
    if not np.isfinite(p[:, :2]).all():
        raise ValueError("positions contain NaN or infinite values")
    out: F64 = np.ascontiguousarray(p[:, :2])
    return out
