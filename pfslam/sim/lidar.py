"""3-D ray casting of the THOR head lidar in a world of vertical walls standing on a floor.

Each beam leaves the lidar origin along its direction in space (the scan plane tilts with the head), and
ends at the first of: a wall (the vertical rectangle ``z ∈ [0, height_m]`` above a segment), the floor
(``z = 0``), or the maximum range; with :class:`ObstacleTops` given, also an obstacle's top (the
horizontal polygon of its outline at its height). Without them, as in the default data sets, a beam that
comes down over an obstacle lower than the lidar passes through where its top would be
(:mod:`pfslam.sim.world`). :func:`cast_reference` is a small brute-force NumPy version for tests and
exact cases; :func:`cast_scans` is the fast kernel (numba, parallel over scans) that walks a uniform grid
of segment buckets (:class:`SegmentGrid`) along each beam.

:func:`measure` turns noise-free ranges into sensor readings. The encoding of a reading, following
:class:`~pfslam.logs.log.ScanLog`:

* a hit: the true range plus Gaussian noise (``sigma_m``);
* **no return** (nothing within ``range_max_m``): exactly ``range_max_m`` (30 m; ``>= range_max_m`` means
  "no return, free along the beam");
* **dropout** (a return missed at random, with probability ``dropout``, among beams that hit something) and hits closer than
  ``range_min_m``: ``0.0`` (below ``range_min_m``, hence invalid).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..grid import GridSpec

if TYPE_CHECKING:
    from .world import World

F64 = NDArray[np.float64]

HIT_TOP, HIT_NONE, HIT_FLOOR = -3, -2, -1  # hit codes besides a segment index


def beam_directions(rotation: ArrayLike, angles_rad: ArrayLike) -> F64:
    """Unit beam directions in the world for lidar orientations ``rotation``.

    Parameters
    ----------
    rotation : (..., 3, 3) array_like of float
        ``R_world_lidar``.
    angles_rad : (B,) array_like of float
        Beam angles in the lidar's x–y plane.

    Returns
    -------
    (..., B, 3) ndarray of float64
    """
    r = np.asarray(rotation, dtype=np.float64)
    a = np.asarray(angles_rad, dtype=np.float64)
    local = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=-1)  # (B, 3)
    return np.einsum("...ij,bj->...bi", r, local)


@dataclass(frozen=True, eq=False)
class ObstacleTops:
    """The horizontal tops of solid obstacles: each a convex polygon at the obstacle's height.

    Attributes
    ----------
    xy_m : (T, V, 2) ndarray of float64
        Vertices, counter-clockwise; a top with fewer than ``V`` vertices is padded with zeros.
    n_vertices : (T,) ndarray of int64
    heights_m : (T,) ndarray of float64
    boxes_m : (T, 4) ndarray of float64
        Bounding boxes ``[x_min, y_min, x_max, y_max]`` (the kernel's first, cheap test).
    """

    xy_m: F64
    n_vertices: NDArray[np.int64]
    heights_m: F64
    boxes_m: F64

    @classmethod
    def build(cls, outlines_m: Sequence[ArrayLike], heights_m: ArrayLike) -> ObstacleTops:
        """Tops of the obstacles with these closed outlines (``(M, 2)`` each, either orientation) and heights.

        Raises
        ------
        ValueError
            An outline that is not convex (the kernel tests the inside against each edge), has fewer
            than 3 vertices, or a count of heights that differs from the count of outlines.
        """
        h = np.asarray(heights_m, dtype=np.float64).reshape(-1)
        if len(h) != len(outlines_m):
            raise ValueError(f"ObstacleTops: {len(outlines_m)} outlines but {len(h)} heights")
        polys = [np.asarray(o, dtype=np.float64).reshape(-1, 2) for o in outlines_m]
        v = max((len(p) for p in polys), default=3)
        xy = np.zeros((len(h), v, 2))
        n = np.zeros(len(h), dtype=np.int64)
        boxes = np.zeros((len(h), 4))
        for q, poly in enumerate(polys):
            if len(poly) < 3:
                raise ValueError(f"ObstacleTops: outline {q} has {len(poly)} vertices; a top needs 3 or more")
            edges = np.roll(poly, -1, axis=0) - poly
            turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
            if np.all(turns <= 0):
                poly, turns = poly[::-1].copy(), -turns
            if not np.all(turns >= 0):
                raise ValueError(f"ObstacleTops: outline {q} is not convex")
            xy[q, : len(poly)] = poly
            n[q] = len(poly)
            boxes[q] = [*poly.min(axis=0), *poly.max(axis=0)]
        return cls(xy, n, h, boxes)

    @classmethod
    def of_world(cls, world: World) -> ObstacleTops:
        """The tops of every obstacle of ``world`` (boxes and pillars are convex)."""
        return cls.build(world.solids, world.solid_heights_m)

    @classmethod
    def none(cls) -> ObstacleTops:
        """No tops: obstacles are their vertical faces only (the default data sets)."""
        return cls.build([], [])


@numba.njit(cache=True, inline="always")
def _first_top(ox: float, oy: float, oz: float, dx: float, dy: float, dz: float, t_best: float,
               xy: np.ndarray, n: np.ndarray, h: np.ndarray, boxes: np.ndarray) -> tuple[float, int]:
    """The nearest top crossed downwards before ``t_best``: ``(t, index)``, ``(t_best, -1)`` for none."""
    hit = -1
    if dz >= 0.0:
        return t_best, hit
    for q in range(h.shape[0]):
        if oz <= h[q]:
            continue
        t = (h[q] - oz) / dz
        if t >= t_best:
            continue
        px = ox + t * dx
        py = oy + t * dy
        if px < boxes[q, 0] or px > boxes[q, 2] or py < boxes[q, 1] or py > boxes[q, 3]:
            continue
        inside = True
        m = n[q]
        for v in range(m):
            w = v + 1 if v + 1 < m else 0
            ax, ay = xy[q, v, 0], xy[q, v, 1]
            if (xy[q, w, 0] - ax) * (py - ay) - (xy[q, w, 1] - ay) * (px - ax) < 0.0:
                inside = False
                break
        if inside:
            t_best = t
            hit = q
    return t_best, hit


def cast_reference(origin_m: ArrayLike, directions: ArrayLike, segments_m: ArrayLike, heights_m: ArrayLike,
                   range_max_m: float = 30.0, tops: ObstacleTops | None = None) -> tuple[F64, NDArray[np.int64]]:
    """Brute-force 3-D ray casting (the reference for :func:`cast_scans`).

    Parameters
    ----------
    origin_m : (3,) array_like of float
        Lidar position in the world; ``z`` is the height above the floor.
    directions : (B, 3) array_like of float
        Unit beam directions in the world.
    segments_m : (S, 4) array_like of float
        Wall segments ``[x0, y0, x1, y1]``.
    heights_m : (S,) array_like of float
        Wall heights (walls stand on the floor).
    range_max_m : float
    tops : ObstacleTops, optional
        Obstacle tops a beam can end on (none by default).

    Returns
    -------
    ranges_m : (B,) ndarray of float64
        Distance to the first hit, ``inf`` when nothing is hit within ``range_max_m``.
    hit : (B,) ndarray of int64
        Index of the wall hit, ``-1`` floor, ``-2`` nothing, ``-3`` an obstacle's top.

    Examples
    --------
    A level beam to a wall 2 m ahead, and the same beam over a 1 m wall (the lidar is at 1.41 m):

    >>> seg = [[2.0, -1.0, 2.0, 1.0]]
    >>> cast_reference([0, 0, 1.41], [[1.0, 0.0, 0.0]], seg, [2.5])
    (array([2.]), array([0]))
    >>> cast_reference([0, 0, 1.41], [[1.0, 0.0, 0.0]], seg, [1.0])
    (array([inf]), array([-2]))
    """
    o = np.asarray(origin_m, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    s = np.asarray(segments_m, dtype=np.float64).reshape(-1, 4)
    h = np.asarray(heights_m, dtype=np.float64)
    p0 = s[:, :2]
    e = s[:, 2:] - p0  # (S, 2)
    dx, dy = d[:, 0:1], d[:, 1:2]  # (B, 1)
    denom = dx * e[None, :, 1] - dy * e[None, :, 0]  # cross(d, e), (B, S)
    w = p0 - o[:2]  # (S, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / denom
        u = (w[None, :, 0] * dy - w[None, :, 1] * dx) / denom
        z = o[2] + t * d[:, 2:3]
    ok = (np.abs(denom) > 1e-12) & (t > 1e-9) & (u >= 0) & (u <= 1) & (z >= 0) & (z <= h[None, :])
    t = np.where(ok, t, np.inf)
    best = t.min(axis=1) if s.shape[0] else np.full(len(d), np.inf)
    hit = np.where(np.isfinite(best), t.argmin(axis=1) if s.shape[0] else 0, HIT_NONE).astype(np.int64)
    with np.errstate(divide="ignore"):
        t_floor = np.where(d[:, 2] < 0, -o[2] / np.where(d[:, 2] < 0, d[:, 2], -1.0), np.inf)
    floor = t_floor < best
    best = np.where(floor, t_floor, best)
    hit = np.where(floor, HIT_FLOOR, hit)
    if tops is not None and len(tops.heights_m):  # each top's plane, then inside its polygon (brute force)
        down = np.where(d[:, 2:3] < 0, d[:, 2:3], -1.0)  # upward and level beams are masked out below
        t_top = (tops.heights_m[None, :] - o[2]) / down  # (B, T)
        px = o[0] + t_top * d[:, 0:1]
        py = o[1] + t_top * d[:, 1:2]
        inside = (d[:, 2:3] < 0) & (o[2] > tops.heights_m[None, :]) & (t_top > 0)
        for q in range(len(tops.heights_m)):
            poly = tops.xy_m[q, : tops.n_vertices[q]]
            a, b = poly, np.roll(poly, -1, axis=0)
            cross = ((b[None, :, 0] - a[None, :, 0]) * (py[:, q:q + 1] - a[None, :, 1])
                     - (b[None, :, 1] - a[None, :, 1]) * (px[:, q:q + 1] - a[None, :, 0]))  # (B, V)
            inside[:, q] &= np.all(cross >= 0, axis=1)
        t_top = np.where(inside, t_top, np.inf).min(axis=1) if inside.size else np.full(len(d), np.inf)
        top = t_top < best
        best = np.where(top, t_top, best)
        hit = np.where(top, HIT_TOP, hit)
    far = best > range_max_m
    return np.where(far, np.inf, best), np.where(far, HIT_NONE, hit)


@dataclass(frozen=True, eq=False)
class SegmentGrid:
    """Wall segments bucketed in square cells, for the grid walk of :func:`cast_scans`.

    Attributes
    ----------
    segments_m : (S, 4) float64;  heights_m : (S,) float64
    x0_m, y0_m, cell_m : float — lower-left corner and cell side
    nx, ny : int — cells along x and y
    start : (nx·ny + 1,) int64 — bucket ``c = iy·nx + ix`` holds ``index[start[c]:start[c+1]]``
    index : (M,) int64 — segment indices
    """

    segments_m: F64
    heights_m: F64
    x0_m: float
    y0_m: float
    cell_m: float
    nx: int
    ny: int
    start: NDArray[np.int64]
    index: NDArray[np.int64]

    @classmethod
    def build(cls, segments_m: ArrayLike, heights_m: ArrayLike, cell_m: float = 1.0, margin_m: float = 2.0) -> SegmentGrid:
        """Bucket every segment into each cell its bounding box touches (a conservative cover)."""
        s = np.ascontiguousarray(segments_m, dtype=np.float64).reshape(-1, 4)
        h = np.ascontiguousarray(heights_m, dtype=np.float64)
        lo = np.minimum(s[:, :2], s[:, 2:]).min(axis=0) - margin_m
        hi = np.maximum(s[:, :2], s[:, 2:]).max(axis=0) + margin_m
        nx, ny = (np.ceil((hi - lo) / cell_m).astype(int) + 1).tolist()
        eps = 1e-6
        ix0 = np.floor((np.minimum(s[:, 0], s[:, 2]) - eps - lo[0]) / cell_m).astype(int)
        ix1 = np.floor((np.maximum(s[:, 0], s[:, 2]) + eps - lo[0]) / cell_m).astype(int)
        iy0 = np.floor((np.minimum(s[:, 1], s[:, 3]) - eps - lo[1]) / cell_m).astype(int)
        iy1 = np.floor((np.maximum(s[:, 1], s[:, 3]) + eps - lo[1]) / cell_m).astype(int)
        cells: list[int] = []
        segs: list[int] = []
        for k in range(len(s)):
            for iy in range(iy0[k], iy1[k] + 1):
                for ix in range(ix0[k], ix1[k] + 1):
                    cells.append(iy * nx + ix)
                    segs.append(k)
        c = np.asarray(cells, dtype=np.int64)
        order = np.argsort(c, kind="stable")
        counts = np.bincount(c, minlength=nx * ny)
        start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        return cls(s, h, float(lo[0]), float(lo[1]), float(cell_m), int(nx), int(ny), start,
                   np.asarray(segs, dtype=np.int64)[order])


@numba.njit(cache=True, inline="always")
def _test_cell(c: int, ox: float, oy: float, oz: float, dx: float, dy: float, dz: float,
               seg: np.ndarray, hgt: np.ndarray, start: np.ndarray, index: np.ndarray,
               best: float, best_k: int) -> tuple[float, int]:
    for j in range(start[c], start[c + 1]):
        k = index[j]
        ex = seg[k, 2] - seg[k, 0]
        ey = seg[k, 3] - seg[k, 1]
        den = dx * ey - dy * ex
        if abs(den) <= 1e-12:
            continue
        wx = seg[k, 0] - ox
        wy = seg[k, 1] - oy
        t = (wx * ey - wy * ex) / den
        if t <= 1e-9 or t >= best:
            continue
        u = (wx * dy - wy * dx) / den
        if u < 0.0 or u > 1.0:
            continue
        z = oz + t * dz
        if z < 0.0 or z > hgt[k]:
            continue
        best = t
        best_k = k
    return best, best_k


@numba.njit(cache=True, inline="always")
def walk_ray(ox: float, oy: float, oz: float, dx: float, dy: float, dz: float, t_end: float,
             seg: np.ndarray, hgt: np.ndarray, x0: float, y0: float, cell: float, nx: int, ny: int,
             start: np.ndarray, index: np.ndarray) -> tuple[float, int]:
    """The first wall along one ray: walk the :class:`SegmentGrid` buckets until ``t_end``.

    Returns ``(t, k)``: the distance along the (unit) direction and the segment index, ``(inf, -1)``
    when no wall is hit before the ray leaves the last bucket it can reach within ``t_end`` (a hit
    beyond ``t_end`` may be returned; callers compare). Shared by the lidar and the camera
    (:mod:`pfslam.sim.camera`).
    """
    best = np.inf
    best_k = -1
    ix = int(np.floor((ox - x0) / cell))
    iy = int(np.floor((oy - y0) / cell))
    if 0 <= ix < nx and 0 <= iy < ny:  # always so: cast_scans checks the origins
        step_x = 1 if dx > 0 else -1
        step_y = 1 if dy > 0 else -1
        if dx != 0.0:
            nxb = x0 + (ix + (1 if dx > 0 else 0)) * cell
            t_max_x = (nxb - ox) / dx
            t_dx = cell / abs(dx)
        else:
            t_max_x = np.inf
            t_dx = np.inf
        if dy != 0.0:
            nyb = y0 + (iy + (1 if dy > 0 else 0)) * cell
            t_max_y = (nyb - oy) / dy
            t_dy = cell / abs(dy)
        else:
            t_max_y = np.inf
            t_dy = np.inf
        while True:
            best, best_k = _test_cell(iy * nx + ix, ox, oy, oz, dx, dy, dz, seg, hgt, start, index,
                                      best, best_k)
            t_exit = min(t_max_x, t_max_y)
            if best <= t_exit or t_exit >= t_end:
                break
            if t_max_x < t_max_y:
                ix += step_x
                t_max_x += t_dx
            else:
                iy += step_y
                t_max_y += t_dy
            if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
                break
    return best, best_k


@numba.njit(cache=True, parallel=True)
def _cast_kernel(origins: np.ndarray, rotations: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray,
                 seg: np.ndarray, hgt: np.ndarray, x0: float, y0: float, cell: float, nx: int, ny: int,
                 start: np.ndarray, index: np.ndarray, range_max: float,
                 top_xy: np.ndarray, top_n: np.ndarray, top_h: np.ndarray, top_box: np.ndarray,
                 ranges: np.ndarray, wall: np.ndarray) -> None:
    n_scans = origins.shape[0]
    n_beams = cos_a.shape[0]
    for i in numba.prange(n_scans):
        ox, oy, oz = origins[i, 0], origins[i, 1], origins[i, 2]
        r = rotations[i]
        for b in range(n_beams):
            dx = r[0, 0] * cos_a[b] + r[0, 1] * sin_a[b]
            dy = r[1, 0] * cos_a[b] + r[1, 1] * sin_a[b]
            dz = r[2, 0] * cos_a[b] + r[2, 1] * sin_a[b]
            t_end = range_max
            t_floor = np.inf
            if dz < 0.0:
                t_floor = -oz / dz
                if t_floor < t_end:
                    t_end = t_floor
            best, best_k = walk_ray(ox, oy, oz, dx, dy, dz, t_end, seg, hgt, x0, y0, cell, nx, ny,
                                    start, index)
            if top_h.shape[0] > 0:
                t_top, q = _first_top(ox, oy, oz, dx, dy, dz, min(best, t_end), top_xy, top_n, top_h, top_box)
                if q >= 0:
                    best, best_k = t_top, 0  # an obstacle's top counts as a wall hit (not the floor)
            if best_k >= 0 and best <= t_floor and best <= range_max:
                ranges[i, b] = best
                wall[i, b] = True
            elif t_floor <= range_max:
                ranges[i, b] = t_floor
                wall[i, b] = False
            else:
                ranges[i, b] = np.inf
                wall[i, b] = False


def cast_scans(T_world_lidar: ArrayLike, angles_rad: ArrayLike, grid: SegmentGrid,
               range_max_m: float = 30.0,
               tops: ObstacleTops | None = None) -> tuple[NDArray[np.float32], NDArray[np.bool_]]:
    """Noise-free ranges of many scans (the fast kernel; same answers as :func:`cast_reference`).

    Parameters
    ----------
    T_world_lidar : (K, 4, 4) array_like of float
        Lidar poses in the world frame (floor at ``z = 0``).
    angles_rad : (B,) array_like of float
    grid : SegmentGrid
    range_max_m : float
    tops : ObstacleTops, optional
        Obstacle tops a beam can end on; none by default (the obstacles are their vertical faces).

    Returns
    -------
    ranges_m : (K, B) ndarray of float32
        Distance to the first wall, top or floor hit; ``inf`` when nothing lies within ``range_max_m``.
    wall : (K, B) ndarray of bool
        True where the beam ends on a wall or an obstacle's top (not the floor, not nothing).
    """
    T = np.ascontiguousarray(T_world_lidar, dtype=np.float64).reshape(-1, 4, 4)
    a = np.asarray(angles_rad, dtype=np.float64)
    origins = np.ascontiguousarray(T[:, :3, 3])
    rot = np.ascontiguousarray(T[:, :3, :3])
    k, b = len(T), len(a)
    ranges = np.empty((k, b), dtype=np.float32)
    wall = np.empty((k, b), dtype=np.bool_)
    inside_x = (origins[:, 0] >= grid.x0_m) & (origins[:, 0] < grid.x0_m + grid.nx * grid.cell_m)
    inside_y = (origins[:, 1] >= grid.y0_m) & (origins[:, 1] < grid.y0_m + grid.ny * grid.cell_m)
    if not np.all(inside_x & inside_y):
        raise ValueError("cast_scans: a lidar origin lies outside the world's segment grid")
    tops = ObstacleTops.none() if tops is None else tops
    _cast_kernel(origins, rot, np.cos(a), np.sin(a), grid.segments_m, grid.heights_m, grid.x0_m, grid.y0_m,
                 grid.cell_m, grid.nx, grid.ny, grid.start, grid.index, float(range_max_m),
                 tops.xy_m, tops.n_vertices, tops.heights_m, tops.boxes_m, ranges, wall)
    return ranges, wall


@numba.njit(cache=True)
def _mark_kernel(origins: np.ndarray, rotations: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray,
                 ranges: np.ndarray, wall: np.ndarray, x0: float, y0: float, res: float,
                 out: np.ndarray) -> None:
    rows, cols = out.shape
    for i in range(origins.shape[0]):
        r = rotations[i]
        for b in range(cos_a.shape[0]):
            if not wall[i, b]:
                continue
            t = ranges[i, b]
            x = origins[i, 0] + t * (r[0, 0] * cos_a[b] + r[0, 1] * sin_a[b])
            y = origins[i, 1] + t * (r[1, 0] * cos_a[b] + r[1, 1] * sin_a[b])
            col = int(np.floor((x - x0) / res))
            row = int(np.floor((y - y0) / res))
            if 0 <= row < rows and 0 <= col < cols:
                out[row, col] = True


def mark_wall_hits(T_world_lidar: ArrayLike, angles_rad: ArrayLike, ranges_m: ArrayLike, wall: ArrayLike,
                   spec: GridSpec, out: NDArray[np.bool_] | None = None) -> NDArray[np.bool_]:
    """Grid cells holding the wall hits of noise-free scans (``Truth.observed`` before masking).

    Parameters
    ----------
    T_world_lidar : (K, 4, 4) array_like of float
    angles_rad : (B,) array_like of float
    ranges_m : (K, B) array_like of float
        From :func:`cast_scans`.
    wall : (K, B) array_like of bool
        From :func:`cast_scans`.
    spec : GridSpec
        The grid, in the same frame as ``T_world_lidar``.
    out : (rows, cols) ndarray of bool, optional
        Accumulate into this grid.
    """
    T = np.ascontiguousarray(T_world_lidar, dtype=np.float64).reshape(-1, 4, 4)
    a = np.asarray(angles_rad, dtype=np.float64)
    grid = np.zeros(spec.shape, dtype=np.bool_) if out is None else out
    _mark_kernel(np.ascontiguousarray(T[:, :3, 3]), np.ascontiguousarray(T[:, :3, :3]), np.cos(a), np.sin(a),
                 np.ascontiguousarray(ranges_m), np.ascontiguousarray(wall), spec.x_min_m, spec.y_min_m,
                 spec.resolution_m, grid)
    return grid


@dataclass(frozen=True)
class LidarNoise:
    """Reading model of the simulated Hokuyo UTM-30LX (see the module docstring for the encoding)."""

    sigma_m: float = 0.01
    dropout: float = 0.003
    range_min_m: float = 0.1
    range_max_m: float = 30.0


def measure(ranges_m: NDArray[np.float32], noise: LidarNoise, rng: np.random.Generator) -> NDArray[np.float32]:
    """Sensor readings from noise-free ranges (``inf`` = nothing within range), encoded as documented.

    Parameters
    ----------
    ranges_m : (K, B) ndarray of float32
    noise : LidarNoise
    rng : numpy.random.Generator

    Returns
    -------
    (K, B) ndarray of float32

    Examples
    --------
    >>> r = np.array([[2.0, np.inf, 0.05]], dtype=np.float32)
    >>> measure(r, LidarNoise(sigma_m=0.0, dropout=0.0), np.random.default_rng(0)).tolist()
    [[2.0, 30.0, 0.0]]
    """
    out = ranges_m + rng.standard_normal(ranges_m.shape, dtype=np.float32) * np.float32(noise.sigma_m)
    missing = ~np.isfinite(ranges_m)
    drop = rng.random(ranges_m.shape, dtype=np.float32) < noise.dropout
    out[(drop & ~missing) | (ranges_m < noise.range_min_m)] = 0.0
    out[missing] = noise.range_max_m
    return out.astype(np.float32, copy=False)
