"""Scan matching against the map: a smooth likelihood field and a bounded hill climb (GMapping's proposal).

The improved proposal of Grisetti et al. (GMapping) moves each particle, after the motion step and before
weighting, to the pose where its scan fits the map best, and weights it by how well it fits there. This
module holds the pure functions for that; the loop that calls them is :func:`pfslam.run`.

* :func:`likelihood_field` — the per-point log-likelihood on the grid: ``−½ (min(d, d_max) / σ)²``, with
  ``d`` the distance (m) from a cell centre to the nearest occupied cell centre (``cv2.distanceTransform``
  with its 5 × 5 mask: within 2 % of the Euclidean distance, 5× faster than the exact transform). Capping ``d`` at ``d_max`` is the "random measurement" floor: one stray point costs at
  most ``−½ (d_max / σ)²``, never ``−∞``.
* :func:`scan_log_likelihood` (numba, parallel over poses) and :func:`scan_log_likelihood_reference`
  (NumPy) — the sum of the field over the scan's end points placed at each pose, the field read by bilinear
  interpolation between cell centres (smooth in the pose, so that a hill climb converges below a cell).
  A point with fewer than 4 cell centres around it (off the map, or in its outermost half cell) reads the
  floor ``−½ (d_max / σ)²``.
* :func:`refine_poses` (numba, parallel over particles) and :func:`refine_poses_reference` (pure Python +
  NumPy) — GMapping's hill climb: from each pose try the six moves ``±step`` in x, y (map frame) and yaw;
  take the best strict improvement (ties keep the first move in the order +x, −x, +y, −y, +yaw, −yaw);
  when none improves, halve both steps; stop after ``n_halvings`` halvings or ``max_iters`` moves.
  Deterministic. A pose moves at most ``max_iters · xy_step_m`` in each of x and y and
  ``max_iters · yaw_step_rad`` in yaw.
* :func:`match_scan` — one pose: an optional exhaustive (correlative) search on a window of offsets, then
  the hill climb; for scan-to-map correction of the odometry.

Numba kernels are compiled without fast-math, so that they round like the NumPy references (the tests
compare them).
"""

from __future__ import annotations

import math

import cv2
import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..grid import GridSpec
from ..robot import Robot

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]

# Move order of the hill climb: +x, -x, +y, -y, +yaw, -yaw.
_MOVES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)


def likelihood_field(occupied: ArrayLike, resolution_m: float, sigma_m: float = 0.05, max_dist_m: float = 0.3) -> F32:
    """Per-point log-likelihood of a scan end point in each cell: ``−½ (min(d, max_dist_m) / sigma_m)²``.

    Parameters
    ----------
    occupied : (R, C) array_like of bool
        Occupied cells (any :class:`~pfslam.grid.GridSpec` placement; only the cell size matters here).
    resolution_m : float
        Cell side, metres.
    sigma_m : float
        Standard deviation of an end point around the nearest obstacle, metres.
    max_dist_m : float
        Distance beyond which a point counts as a random measurement (the floor), metres.

    Returns
    -------
    (R, C) ndarray of float32
        ``0`` on occupied cells, down to ``−½ (max_dist_m / sigma_m)²``. With no occupied cell at all,
        every cell holds the floor.

    Examples
    --------
    >>> occ = np.zeros((1, 5), bool); occ[0, 0] = True
    >>> likelihood_field(occ, resolution_m=1.0, sigma_m=1.0, max_dist_m=3.0).tolist()
    [[0.0, -0.5, -2.0, -4.5, -4.5]]
    """
    occ = np.asarray(occupied, dtype=bool)
    if occ.ndim != 2:
        raise ValueError(f"occupied must be a 2-D grid, got shape {occ.shape}")
    if not (resolution_m > 0 and sigma_m > 0 and max_dist_m > 0):
        raise ValueError("likelihood_field: resolution_m, sigma_m and max_dist_m must be positive")
    floor = -0.5 * (max_dist_m / sigma_m) ** 2
    if not occ.any():
        return np.full(occ.shape, floor, dtype=np.float32)
    # distanceTransform: distance (cells) of every non-zero pixel to the nearest zero pixel (occupied).
    src = np.logical_not(occ).view(np.uint8)
    d = cv2.distanceTransform(src, cv2.DIST_L2, cv2.DIST_MASK_5)  # float32, in place from here
    np.minimum(d, np.float32(max_dist_m / resolution_m), out=d)
    np.multiply(d, d, out=d)
    np.multiply(d, np.float32(-0.5 * (resolution_m / sigma_m) ** 2), out=d)
    np.add(d, np.float32(0.0), out=d)  # no -0.0 on occupied cells
    return d


def field_floor(sigma_m: float, max_dist_m: float) -> float:
    """The lowest value of :func:`likelihood_field`, read by points off the map."""
    return -0.5 * (max_dist_m / sigma_m) ** 2


def hit_points_body(
    ranges_m: ArrayLike,
    angles_rad: ArrayLike,
    robot: Robot,
    range_min_m: float,
    range_max_m: float,
    max_usable_range_m: float | None = None,
    stride: int = 1,
) -> F64:
    """End points ``(B', 2)`` ``[x_m, y_m]`` in the body frame of the beams that hit something.

    A beam counts when its range is finite, ``>= range_min_m`` and ``< range_max_m`` (and
    ``< max_usable_range_m`` if given); every ``stride``-th beam is kept. ``robot`` is a planar
    description (:class:`~pfslam.robot.PlanarLaser`); joints are not used.

    >>> from pfslam.robot import PlanarLaser
    >>> hit_points_body([1.0, 90.0, 2.0], [0.0, 0.0, np.pi / 2], PlanarLaser(0.5), 0.1, 80.0).round(6).tolist()
    [[1.5, 0.0], [0.5, 2.0]]
    """
    r = np.asarray(ranges_m, dtype=np.float64)
    a = np.asarray(angles_rad, dtype=np.float64)
    ok = np.isfinite(r) & (r >= range_min_m) & (r < range_max_m)
    if max_usable_range_m is not None:
        ok &= r < max_usable_range_m
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    keep = np.zeros_like(ok)
    keep[::stride] = True
    ok &= keep
    return robot.scan_to_body(r[ok], a[ok], None)[:, :2]


def _checked(poses: ArrayLike, points_body: ArrayLike, field: ArrayLike, grid: GridSpec) -> tuple[F64, F64, F64, F32]:
    p = np.ascontiguousarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3), got {p.shape}")
    pts = np.asarray(points_body, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] < 2:
        raise ValueError(f"points_body must have shape (B, 2), got {pts.shape}")
    f = np.ascontiguousarray(field, dtype=np.float32)
    if f.shape != grid.shape:
        raise ValueError(f"field has shape {f.shape}, but the grid is {grid.shape}")
    return p, np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), f


# --- the score ------------------------------------------------------------------------------------


def scan_log_likelihood_reference(
    poses: ArrayLike, points_body: ArrayLike, field: ArrayLike, grid: GridSpec, floor: float
) -> F64:
    """Sum of the field over the scan placed at each pose (NumPy; the same numbers as the kernel).

    Parameters
    ----------
    poses : (N, 3) array_like of float
        ``[x_m, y_m, yaw_rad]`` in the map frame.
    points_body : (B, 2) array_like of float
        End points in the body frame (:func:`hit_points_body`).
    field : (R, C) array_like of float32
        :func:`likelihood_field` of the map placed by ``grid``.
    grid : GridSpec
    floor : float
        The value read by points without 4 cell centres around them (:func:`field_floor`).

    Returns
    -------
    (N,) ndarray of float64
        Log-likelihood of the scan at each pose (points independent).
    """
    p, bx, by, f = _checked(poses, points_body, field, grid)
    c, s = np.cos(p[:, 2])[:, None], np.sin(p[:, 2])[:, None]
    wx = p[:, 0:1] + (c * bx - s * by)
    wy = p[:, 1:2] + (s * bx + c * by)
    inv = 1.0 / grid.resolution_m
    fc = (wx - grid.x_min_m) * inv - 0.5
    fr = (wy - grid.y_min_m) * inv - 0.5
    c0 = np.floor(fc)
    r0 = np.floor(fr)
    inside = (c0 >= 0) & (r0 >= 0) & (c0 + 1 < grid.cols) & (r0 + 1 < grid.rows)
    ci = np.where(inside, c0, 0).astype(np.int64)
    ri = np.where(inside, r0, 0).astype(np.int64)
    ac = fc - c0
    ar = fr - r0
    f64 = f.astype(np.float64)
    top = (1.0 - ac) * f64[ri, ci] + ac * f64[ri, ci + 1]
    bot = (1.0 - ac) * f64[ri + 1, ci] + ac * f64[ri + 1, ci + 1]
    v = np.where(inside, (1.0 - ar) * top + ar * bot, floor)
    out: F64 = v.sum(axis=1)
    return out


@numba.njit(cache=True, inline="always")
def _score(x, y, yaw, bx, by, f, x0, y0, inv, floor):  # pragma: no cover - compiled
    rows, cols = f.shape
    c = math.cos(yaw)
    s = math.sin(yaw)
    total = 0.0
    for j in range(bx.shape[0]):
        wx = x + (c * bx[j] - s * by[j])
        wy = y + (s * bx[j] + c * by[j])
        fc = (wx - x0) * inv - 0.5
        fr = (wy - y0) * inv - 0.5
        c0 = math.floor(fc)
        r0 = math.floor(fr)
        if c0 >= 0 and r0 >= 0 and c0 + 1 < cols and r0 + 1 < rows:
            ci = int(c0)
            ri = int(r0)
            ac = fc - c0
            ar = fr - r0
            top = (1.0 - ac) * np.float64(f[ri, ci]) + ac * np.float64(f[ri, ci + 1])
            bot = (1.0 - ac) * np.float64(f[ri + 1, ci]) + ac * np.float64(f[ri + 1, ci + 1])
            total += (1.0 - ar) * top + ar * bot
        else:
            total += floor
    return total


def _score_many_py(p, bx, by, f, x0, y0, inv, floor, out):  # pragma: no cover - compiled
    for i in numba.prange(p.shape[0]):
        out[i] = _score(p[i, 0], p[i, 1], p[i, 2], bx, by, f, x0, y0, inv, floor)


_score_many = numba.njit(cache=True, parallel=True)(_score_many_py)
_score_many_serial = numba.njit(cache=True)(_score_many_py)

#: Below this many poses the kernels run on one thread: a parallel region costs a scheduler time
#: slice (10–20 ms measured) whenever another process holds the second core.
PARALLEL_MIN_POSES = 64


def scan_log_likelihood(poses: ArrayLike, points_body: ArrayLike, field: ArrayLike, grid: GridSpec, floor: float) -> F64:
    """:func:`scan_log_likelihood_reference` with the numba kernel, parallel over poses.

    Examples
    --------
    >>> spec = GridSpec(1.0, 0.0, 0.0, 1, 5)
    >>> occ = np.zeros((1, 5), bool); occ[0, 4] = True
    >>> f = likelihood_field(occ, 1.0, sigma_m=1.0, max_dist_m=3.0)
    >>> f = np.vstack([f, f]); spec = GridSpec(1.0, 0.0, 0.0, 2, 5)  # two identical rows
    >>> scan_log_likelihood([[0.0, 1.0, 0.0]], [[4.0, 0.0]], f, spec, floor=-4.5).tolist()  # half-way, centres 3 -> 4
    [-0.25]
    """
    p, bx, by, f = _checked(poses, points_body, field, grid)
    out = np.empty(len(p), dtype=np.float64)
    kernel = _score_many if len(p) >= PARALLEL_MIN_POSES else _score_many_serial
    kernel(p, bx, by, f, grid.x_min_m, grid.y_min_m, 1.0 / grid.resolution_m, float(floor), out)
    return out


# --- the hill climb -------------------------------------------------------------------------------


@numba.njit(cache=True, inline="always")
def _penalty(x, y, yaw, px, py, pa, wxy, wa):  # pragma: no cover - compiled
    dx = x - px
    dy = y - py
    da = yaw - pa
    return -0.5 * (wxy * (dx * dx + dy * dy) + wa * da * da)


@numba.njit(cache=True)
def _climb(x, y, yaw, bx, by, f, x0, y0, inv, floor, xy_step, yaw_step, n_halvings, max_iters,
           px=0.0, py=0.0, pa=0.0, wxy=0.0, wa=0.0):  # pragma: no cover
    # maximises the scan log-likelihood plus the motion prior −½ (wxy |t − p|² + wa (yaw − pa)²);
    # with wxy = wa = 0 the prior adds exactly −0.0, and the climb is the plain one bit for bit
    best = _score(x, y, yaw, bx, by, f, x0, y0, inv, floor) + _penalty(x, y, yaw, px, py, pa, wxy, wa)
    sxy = xy_step
    syaw = yaw_step
    halvings = 0
    iters = 0
    while iters < max_iters:
        k_best = -1
        s_best = best
        for k in range(6):
            dx = sxy if k == 0 else (-sxy if k == 1 else 0.0)
            dy = sxy if k == 2 else (-sxy if k == 3 else 0.0)
            da = syaw if k == 4 else (-syaw if k == 5 else 0.0)
            s = _score(x + dx, y + dy, yaw + da, bx, by, f, x0, y0, inv, floor) + _penalty(
                x + dx, y + dy, yaw + da, px, py, pa, wxy, wa)
            if s > s_best:
                s_best = s
                k_best = k
        if k_best < 0:
            if halvings >= n_halvings:
                break
            halvings += 1
            sxy = sxy * 0.5
            syaw = syaw * 0.5
            continue
        iters += 1
        if k_best == 0:
            x = x + sxy
        elif k_best == 1:
            x = x - sxy
        elif k_best == 2:
            y = y + sxy
        elif k_best == 3:
            y = y - sxy
        elif k_best == 4:
            yaw = yaw + syaw
        else:
            yaw = yaw - syaw
        best = s_best
    return x, y, yaw, best


def _climb_many_py(p, bx, by, f, x0, y0, inv, floor, xy_step, yaw_step, n_halvings, max_iters, out, ll):  # pragma: no cover
    for i in numba.prange(p.shape[0]):
        x, y, a, s = _climb(p[i, 0], p[i, 1], p[i, 2], bx, by, f, x0, y0, inv, floor, xy_step, yaw_step, n_halvings, max_iters,
                            0.0, 0.0, 0.0, 0.0, 0.0)
        out[i, 0] = x
        out[i, 1] = y
        out[i, 2] = a
        ll[i] = s


_climb_many = numba.njit(cache=True, parallel=True)(_climb_many_py)
_climb_many_serial = numba.njit(cache=True)(_climb_many_py)


def _check_climb(xy_step_m: float, yaw_step_rad: float, n_halvings: int, max_iters: int) -> None:
    if not (xy_step_m > 0 and yaw_step_rad > 0):
        raise ValueError(f"hill-climb steps must be positive, got xy_step_m={xy_step_m}, yaw_step_rad={yaw_step_rad}")
    if n_halvings < 0 or max_iters < 0:
        raise ValueError(f"n_halvings and max_iters must be >= 0, got {n_halvings}, {max_iters}")


def refine_poses(
    poses: ArrayLike,
    points_body: ArrayLike,
    field: ArrayLike,
    grid: GridSpec,
    floor: float,
    xy_step_m: float = 0.05,
    yaw_step_rad: float = 0.02,
    n_halvings: int = 4,
    max_iters: int = 40,
) -> tuple[F64, F64]:
    """Move every particle uphill on the scan log-likelihood (GMapping's proposal refinement).

    Parameters
    ----------
    poses : (N, 3) array_like of float
        Particles ``[x_m, y_m, yaw_rad]`` in the map frame (after the motion step).
    points_body : (B, 2) array_like of float
        The scan's end points in the body frame (:func:`hit_points_body`).
    field : (R, C) array_like of float32
        :func:`likelihood_field` of the map placed by ``grid``.
    grid : GridSpec
    floor : float
        :func:`field_floor` of the field.
    xy_step_m, yaw_step_rad : float
        First step sizes (metres, radians); halved when no move improves.
    n_halvings : int
        How many times the steps are halved before stopping (the last step is ``step / 2**n_halvings``).
    max_iters : int
        Most moves per particle; a particle moves at most ``max_iters · step`` per axis.

    Returns
    -------
    refined : (N, 3) ndarray of float64
        The refined poses (yaw not wrapped: it stays near the input yaw).
    log_likelihood : (N,) ndarray of float64
        The scan log-likelihood at each refined pose (:func:`scan_log_likelihood`).
    """
    _check_climb(xy_step_m, yaw_step_rad, n_halvings, max_iters)
    p, bx, by, f = _checked(poses, points_body, field, grid)
    out = np.empty_like(p)
    ll = np.empty(len(p), dtype=np.float64)
    kernel = _climb_many if len(p) >= PARALLEL_MIN_POSES else _climb_many_serial
    kernel(p, bx, by, f, grid.x_min_m, grid.y_min_m, 1.0 / grid.resolution_m, float(floor),
                float(xy_step_m), float(yaw_step_rad), int(n_halvings), int(max_iters), out, ll)
    return out, ll


def refine_poses_reference(
    poses: ArrayLike,
    points_body: ArrayLike,
    field: ArrayLike,
    grid: GridSpec,
    floor: float,
    xy_step_m: float = 0.05,
    yaw_step_rad: float = 0.02,
    n_halvings: int = 4,
    max_iters: int = 40,
) -> tuple[F64, F64]:
    """:func:`refine_poses` in plain Python over :func:`scan_log_likelihood_reference` (for tests)."""
    _check_climb(xy_step_m, yaw_step_rad, n_halvings, max_iters)
    p = np.array(poses, dtype=np.float64)
    ll = np.empty(len(p))
    for i in range(len(p)):
        cur = p[i].copy()
        best = float(scan_log_likelihood_reference(cur[None], points_body, field, grid, floor)[0])
        step = np.array([xy_step_m, xy_step_m, yaw_step_rad])
        halvings = iters = 0
        while iters < max_iters:
            cand = cur + _MOVES * step
            s = scan_log_likelihood_reference(cand, points_body, field, grid, floor)
            k = int(np.argmax(s))
            if not s[k] > best:
                if halvings >= n_halvings:
                    break
                halvings += 1
                step = step * 0.5
                continue
            iters += 1
            cur, best = cand[k], float(s[k])
        p[i], ll[i] = cur, best
    return p, ll


def match_scan(
    pose: ArrayLike,
    points_body: ArrayLike,
    field: ArrayLike,
    grid: GridSpec,
    floor: float,
    search_xy_m: float = 0.0,
    search_yaw_rad: float = 0.0,
    search_xy_step_m: float = 0.05,
    search_yaw_step_rad: float = 0.01,
    xy_step_m: float = 0.05,
    yaw_step_rad: float = 0.02,
    n_halvings: int = 4,
    max_iters: int = 40,
    prior_xy_m: float | None = None,
    prior_yaw_rad: float | None = None,
) -> tuple[F64, float]:
    """Best pose of one scan against the map: a correlative window search, then the hill climb.

    Parameters
    ----------
    pose : (3,) array_like of float
        Initial guess ``[x_m, y_m, yaw_rad]`` in the map frame (e.g. the odometry prediction).
    points_body : (B, 2) array_like of float
    field, grid, floor
        As :func:`refine_poses`.
    search_xy_m, search_yaw_rad : float
        Half-widths of the exhaustive search window around ``pose`` (0 = no search, climb only).
    search_xy_step_m, search_yaw_step_rad : float
        Spacing of the search window.
    xy_step_m, yaw_step_rad, n_halvings, max_iters
        The hill climb, as :func:`refine_poses`.
    prior_xy_m, prior_yaw_rad : float or None
        A motion prior: standard deviations (m, rad) of the correction from ``pose`` (the odometry
        prediction). When either is set, the search and the climb maximise the scan log-likelihood
        plus ``−½ (|t − t₀|² / prior_xy_m² + (yaw − yaw₀)² / prior_yaw_rad²)`` (an unset one weighs 0);
        ``None`` for both: no prior (the plain match, bit for bit).

    Returns
    -------
    pose : (3,) ndarray of float64
    log_likelihood : float
        The scan log-likelihood at ``pose`` (without the prior).
    """
    for name, v in (("prior_xy_m", prior_xy_m), ("prior_yaw_rad", prior_yaw_rad)):
        if v is not None and not (v > 0):
            raise ValueError(f"match_scan: {name} must be positive or None, got {v}")
    p0 = np.asarray(pose, dtype=np.float64).reshape(3)
    if prior_xy_m is not None or prior_yaw_rad is not None:
        return _match_with_prior(p0, points_body, field, grid, floor, search_xy_m, search_yaw_rad, search_xy_step_m,
                                 search_yaw_step_rad, xy_step_m, yaw_step_rad, n_halvings, max_iters,
                                 0.0 if prior_xy_m is None else prior_xy_m**-2,
                                 0.0 if prior_yaw_rad is None else prior_yaw_rad**-2)
    g = _search_offsets(search_xy_m, search_yaw_rad, search_xy_step_m, search_yaw_step_rad)
    if g is not None:
        s = scan_log_likelihood(p0 + g, points_body, field, grid, floor)
        p0 = p0 + g[int(np.argmax(s))]
    out, ll = refine_poses(p0[None], points_body, field, grid, floor, xy_step_m, yaw_step_rad, n_halvings, max_iters)
    return out[0], float(ll[0])


def _search_offsets(search_xy_m: float, search_yaw_rad: float, search_xy_step_m: float,
                    search_yaw_step_rad: float) -> F64 | None:
    """``(M, 3)`` offsets of the exhaustive window, nearest first (``None``: no window).

    Nearest first, so that among equal scores the one closest to the guess wins.
    """
    nx = int(round(search_xy_m / search_xy_step_m)) if search_xy_m > 0 else 0
    na = int(round(search_yaw_rad / search_yaw_step_rad)) if search_yaw_rad > 0 else 0
    if not (nx or na):
        return None
    k = np.arange(-nx, nx + 1) * search_xy_step_m
    a = np.arange(-na, na + 1) * search_yaw_step_rad
    g = np.stack(np.meshgrid(k, k, a, indexing="ij"), axis=-1).reshape(-1, 3)
    return g[np.lexsort((np.abs(g[:, 2]), np.hypot(g[:, 0], g[:, 1])))]


def _match_with_prior(
    p0: F64, points_body: ArrayLike, field: ArrayLike, grid: GridSpec, floor: float, search_xy_m: float,
    search_yaw_rad: float, search_xy_step_m: float, search_yaw_step_rad: float, xy_step_m: float,
    yaw_step_rad: float, n_halvings: int, max_iters: int, w_xy: float, w_yaw: float,
) -> tuple[F64, float]:
    """:func:`match_scan` maximising the log-likelihood plus the motion prior around ``p0``."""
    _check_climb(xy_step_m, yaw_step_rad, n_halvings, max_iters)
    start = p0.copy()
    g = _search_offsets(search_xy_m, search_yaw_rad, search_xy_step_m, search_yaw_step_rad)
    if g is not None:
        s = scan_log_likelihood(p0 + g, points_body, field, grid, floor)
        s = s - 0.5 * (w_xy * (g[:, 0] ** 2 + g[:, 1] ** 2) + w_yaw * g[:, 2] ** 2)
        start = p0 + g[int(np.argmax(s))]
    p, bx, by, f = _checked(start[None], points_body, field, grid)
    x, y, yaw, _ = _climb(p[0, 0], p[0, 1], p[0, 2], bx, by, f, grid.x_min_m, grid.y_min_m, 1.0 / grid.resolution_m,
                          float(floor), float(xy_step_m), float(yaw_step_rad), int(n_halvings), int(max_iters),
                          float(p0[0]), float(p0[1]), float(p0[2]), float(w_xy), float(w_yaw))
    out = np.array([x, y, yaw])
    return out, float(scan_log_likelihood(out[None], points_body, field, grid, floor)[0])


def local_field(
    occupied: ArrayLike,
    grid: GridSpec,
    centre_xy_m: ArrayLike,
    half_width_m: float,
    sigma_m: float = 0.05,
    max_dist_m: float = 0.3,
) -> tuple[F32, GridSpec]:
    """:func:`likelihood_field` of the square window of the map around a point, and the window's grid.

    The distance transform costs time in proportion to the cells it covers; matching a scan of usable
    range ``r`` only needs the window of half-width ``r`` plus the largest expected pose error. The window
    is clipped to the map; cells within ``max_dist_m`` of an occupied cell outside the window read a
    lower value than on the full map (the window edge is farther than any point of the scan).

    Parameters
    ----------
    occupied : (R, C) array_like of bool
        Occupied cells of the map placed by ``grid``.
    grid : GridSpec
    centre_xy_m : (2,) array_like of float
        Window centre (e.g. the predicted robot position), metres, map frame.
    half_width_m : float

    Returns
    -------
    field : (r, c) ndarray of float32
    window : GridSpec
        The window's placement (whole cells of ``grid``).

    Examples
    --------
    >>> spec = GridSpec(1.0, 0.0, 0.0, 10, 10)
    >>> f, w = local_field(np.zeros((10, 10), bool), spec, [1.5, 8.5], 2.0)
    >>> (w.x_min_m, w.y_min_m, w.rows, w.cols), f.shape
    ((0.0, 6.0, 4, 4), (4, 4))
    """
    occ = np.asarray(occupied, dtype=bool)
    (rows, cols), window = local_window(grid, centre_xy_m, half_width_m)
    return likelihood_field(occ[rows, cols], grid.resolution_m, sigma_m, max_dist_m), window


def local_window(grid: GridSpec, centre_xy_m: ArrayLike, half_width_m: float) -> tuple[tuple[slice, slice], GridSpec]:
    """The cells of :func:`local_field`'s window: ``((rows, cols) slices of grid, the window's GridSpec)``.

    >>> (r, c), w = local_window(GridSpec(1.0, 0.0, 0.0, 10, 10), [1.5, 8.5], 2.0)
    >>> (r.start, r.stop, c.start, c.stop), w.shape
    ((6, 10, 0, 4), (4, 4))
    """
    centre = np.asarray(centre_xy_m, dtype=np.float64).reshape(2)
    rc = grid.world_to_cell(centre)
    h = int(np.ceil(half_width_m / grid.resolution_m))
    r0, r1 = max(int(rc[0]) - h, 0), min(int(rc[0]) + h + 1, grid.rows)
    c0, c1 = max(int(rc[1]) - h, 0), min(int(rc[1]) + h + 1, grid.cols)
    if r0 >= r1 or c0 >= c1:
        raise ValueError(f"local_field: the window around {centre.tolist()} lies outside the map")
    window = GridSpec(grid.resolution_m, grid.x_min_m + c0 * grid.resolution_m, grid.y_min_m + r0 * grid.resolution_m,
                      r1 - r0, c1 - c0)
    return (slice(r0, r1), slice(c0, c1)), window
