"""The log-odds occupancy map of the study, and the occupied-cell buffer the correlation reads.

The study's update (Section III-D), for one scan placed at the estimated pose:

* the scan polygon — the lidar origin followed by the beam end points in beam order, in world cells —
  is filled with OpenCV (:func:`pfslam.grid.fill_polygon`, the study's ``cv2.drawContours``); every
  cell inside it (border included) is free: ``lambda -= step`` (``step = log 4``);
* every end-point cell of a beam that hit something is occupied: its net change in that scan is
  ``+step`` (each cell once per scan, however many end points fall on it);
* beams with no return (range at or beyond the sensor maximum) add a polygon vertex at a clearing range
  along the beam, so they clear free space, but mark nothing occupied; invalid beams and floor hits
  are left out of the polygon altogether (the caller drops them);
* log-odds are clipped to ``[logodds_min, logodds_max]`` (default ``±10·log 4``: a cell free for a
  long time becomes occupied again after at most 11 hits, and a wall survives 10 clearing scans);
* a cell counts as occupied for the correlation when its log-odds exceed ``occupied_threshold`` (0).

:class:`LogOddsMap` keeps the float32 log-odds and, beside them, the padded uint8 occupied buffer of
:func:`pfslam.likelihood.padded_map`, refreshed only inside the bounding box of each update. It grows
by whole chunks (10 m by default) when the robot or the scan comes within a margin of an edge,
keeping every old cell where it was in the world (:meth:`GridSpec.grown`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .grid import GridSpec, fill_polygon

if TYPE_CHECKING:
    from .config import MapConfig

F32 = NDArray[np.float32]
F64 = NDArray[np.float64]
U8 = NDArray[np.uint8]

LOG4 = math.log(4.0)


def polygon_cells(spec: GridSpec, origin_xy_m: ArrayLike, vertices_xy_m: ArrayLike) -> NDArray[np.int64]:
    """``(M + 1, 2)`` cells ``[row, col]`` of the scan polygon: the origin, then the vertices in order.

    Parameters
    ----------
    spec : GridSpec
    origin_xy_m : (2,) array_like of float
        Lidar position ``[x_m, y_m]`` in the world (map) frame.
    vertices_xy_m : (M, 2) array_like of float
        Beam end points (or clearing points) in the world frame, in beam order.
    """
    o = np.asarray(origin_xy_m, dtype=np.float64).reshape(1, 2)
    v = np.asarray(vertices_xy_m, dtype=np.float64).reshape(-1, 2)
    return spec.world_to_cell(np.concatenate([o, v]))


def update_logodds(
    logodds: F32,
    spec: GridSpec,
    origin_xy_m: ArrayLike,
    vertices_xy_m: ArrayLike,
    hits_xy_m: ArrayLike,
    step: float = LOG4,
    logodds_min: float = -10 * LOG4,
    logodds_max: float = 10 * LOG4,
    free_step: float | None = None,
    sticky: float | None = None,
) -> tuple[slice, slice] | None:
    """Apply one scan to a log-odds grid, in place (the study's update, see the module docstring).

    Parameters
    ----------
    logodds : (R, C) ndarray of float32
        The map, changed in place.
    spec : GridSpec
        Its placement.
    origin_xy_m : (2,) array_like of float
        Lidar position in the world frame (apex of the polygon).
    vertices_xy_m : (M, 2) array_like of float
        Polygon vertices in beam order: end points of hits and clearing points of no-return beams.
    hits_xy_m : (H, 2) array_like of float
        End points that are occupied (hits only).
    step, logodds_min, logodds_max : float
        Log-odds increment and clipping bounds.
    free_step : float, optional
        Decrement of free cells (``None``: ``step``, the study's symmetric update).
    sticky : float, optional
        Cells at or above this log-odds are not cleared by free space (``None``: all are, as in the study).

    Returns
    -------
    (slice, slice) or None
        The ``(rows, cols)`` box that changed, or ``None`` when the polygon misses the grid.

    Examples
    --------
    A scan from the centre of a 5 × 5 grid (1 m cells) with one hit two cells to the right and one
    no-return beam cleared up to the top right:

    >>> spec = GridSpec(1.0, 0.0, 0.0, 5, 5)
    >>> lo = np.zeros((5, 5), np.float32)
    >>> box = update_logodds(lo, spec, [2.5, 2.5], [[4.5, 2.5], [4.5, 4.5]], [[4.5, 2.5]], step=1.0)
    >>> lo.astype(int)
    array([[ 0,  0,  0,  0,  0],
           [ 0,  0,  0,  0,  0],
           [ 0,  0, -1, -1,  1],
           [ 0,  0,  0, -1, -1],
           [ 0,  0,  0,  0, -1]])
    """
    cells = polygon_cells(spec, origin_xy_m, vertices_xy_m)
    box = _box(spec, cells)
    if box is None:
        return None
    (r0, r1), (c0, c1) = box
    sub = logodds[r0:r1, c0:c1]
    free = fill_polygon((r1 - r0, c1 - c0), cells - np.array([r0, c0]))
    hr, hc = _hit_cells(spec, hits_xy_m)
    inside = (hr >= r0) & (hr < r1) & (hc >= c0) & (hc < c1)
    free[hr[inside] - r0, hc[inside] - c0] = False  # hit cells get +step net, not -step
    if sticky is not None:
        free &= sub < np.float32(sticky)
    np.subtract(sub, np.float32(step if free_step is None else free_step), out=sub, where=free)
    np.maximum(sub, np.float32(logodds_min), out=sub, where=free)
    v = logodds[hr, hc] + np.float32(step)
    logodds[hr, hc] = np.minimum(v, np.float32(logodds_max))
    if len(hr):
        r0, r1 = min(r0, int(hr.min())), max(r1, int(hr.max()) + 1)
        c0, c1 = min(c0, int(hc.min())), max(c1, int(hc.max()) + 1)
    return (slice(r0, r1), slice(c0, c1))


def _box(spec: GridSpec, cells: NDArray[np.int64]) -> tuple[tuple[int, int], tuple[int, int]] | None:
    r0 = max(int(cells[:, 0].min()), 0)
    r1 = min(int(cells[:, 0].max()) + 1, spec.rows)
    c0 = max(int(cells[:, 1].min()), 0)
    c1 = min(int(cells[:, 1].max()) + 1, spec.cols)
    if r0 >= r1 or c0 >= c1:
        return None
    return (r0, r1), (c0, c1)


def _hit_cells(spec: GridSpec, hits_xy_m: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Distinct hit cells on the grid, as ``(rows, cols)``."""
    hits = spec.world_to_cell(np.asarray(hits_xy_m, dtype=np.float64).reshape(-1, 2))
    hits = hits[spec.contains(hits)]
    flat = np.unique(hits[:, 0] * spec.cols + hits[:, 1])
    hr, hc = np.divmod(flat, spec.cols)
    return hr, hc


@numba.njit(cache=True)
def _apply_scan_kernel(lo, occ, free, hr, hc, step, free_step, sticky, lo_min, lo_max, thr):  # pragma: no cover
    # hits first (net +step each, once), marking them in `free` so the free pass skips them
    h, w = free.shape
    for k in range(hr.shape[0]):
        i = hr[k]
        j = hc[k]
        if not (0 <= i < h and 0 <= j < w) or free[i, j] == 2:
            continue  # off the box (never, for hits among the vertices) or already counted
        free[i, j] = 2
        v = lo[i, j] + step
        if v > lo_max:
            v = lo_max
        lo[i, j] = v
        occ[i, j] = v > thr
    # branch-free (vectorises): cells not free this scan lose 0 and are already >= lo_min
    zero = np.float32(0.0)
    for i in range(h):
        for j in range(w):
            x = lo[i, j]
            v = x - (free_step if (free[i, j] == 1 and x < sticky) else zero)
            v = max(v, lo_min)
            lo[i, j] = v
            occ[i, j] = v > thr


def chunks_needed(spec: GridSpec, xy_min_m: ArrayLike, xy_max_m: ArrayLike, margin_m: float, chunk_cells: int) -> tuple[int, int, int, int]:
    """Cells to add ``(rows_before, rows_after, cols_before, cols_after)``, whole chunks, so that
    the box ``[xy_min_m, xy_max_m]`` plus ``margin_m`` lies inside the grid.

    >>> chunks_needed(GridSpec(1.0, 0.0, 0.0, 10, 10), [-0.5, 1.0], [5.0, 9.5], 1.0, 4)
    (0, 4, 4, 0)
    """
    lo = np.asarray(xy_min_m, dtype=np.float64) - margin_m
    hi = np.asarray(xy_max_m, dtype=np.float64) + margin_m
    res = spec.resolution_m
    x_max = spec.x_min_m + spec.cols * res
    y_max = spec.y_min_m + spec.rows * res

    def whole(deficit_m: float) -> int:
        if deficit_m <= 0:
            return 0
        return int(math.ceil(deficit_m / res / chunk_cells - 1e-9)) * chunk_cells

    return (
        whole(spec.y_min_m - lo[1]),
        whole(hi[1] - y_max),
        whole(spec.x_min_m - lo[0]),
        whole(hi[0] - x_max),
    )


class LogOddsMap:
    """A growing log-odds grid with its occupied-cell buffer (thin state over the functions above).

    Parameters
    ----------
    spec : GridSpec
        Initial placement (e.g. ``GridSpec.centred(0.05, 20.0)``, 801 × 801).
    step, logodds_min, logodds_max : float
        Log-odds increment and clipping bounds.
    occupied_threshold : float
        Log-odds above which a cell is occupied for the correlation.
    chunk_m, margin_m : float
        Growth: whole chunks of ``chunk_m`` when anything comes within ``margin_m`` of an edge.
    max_cells : int
        Refuse to grow past this many cells (a runaway pose would otherwise eat the memory).
    free_step, sticky : float, optional
        As in :func:`update_logodds` (``None``: the study's symmetric update).

    Attributes
    ----------
    logodds : (R, C) ndarray of float32
    spec : GridSpec
    occupied_flat : (R·C + 1,) ndarray of uint8
        The padded occupied buffer (:func:`pfslam.likelihood.padded_map`), always up to date.
    """

    def __init__(
        self,
        spec: GridSpec,
        step: float = LOG4,
        logodds_min: float = -10 * LOG4,
        logodds_max: float = 10 * LOG4,
        occupied_threshold: float = 0.0,
        chunk_m: float = 10.0,
        margin_m: float = 1.0,
        max_cells: int = 100_000_000,
        free_step: float | None = None,
        sticky: float | None = None,
    ) -> None:
        if not (step > 0) or not (logodds_min < 0 < logodds_max):
            raise ValueError(f"need step > 0 and logodds_min < 0 < logodds_max, got {step}, {logodds_min}, {logodds_max}")
        if not (logodds_min <= occupied_threshold < logodds_max):
            raise ValueError(f"occupied_threshold {occupied_threshold} must lie in [{logodds_min}, {logodds_max})")
        self.spec = spec
        self.step = float(step)
        self.free_step = float(step if free_step is None else free_step)
        if not (self.free_step >= 0):
            raise ValueError(f"free_step must be non-negative, got {free_step}")
        self.sticky = None if sticky is None else float(sticky)
        self.logodds_min = float(logodds_min)
        self.logodds_max = float(logodds_max)
        self.occupied_threshold = float(occupied_threshold)
        self.chunk_cells = max(1, int(round(chunk_m / spec.resolution_m)))
        self.margin_m = float(margin_m)
        self.max_cells = int(max_cells)
        self.logodds = np.zeros(spec.shape, dtype=np.float32)
        self.occupied_flat = np.zeros(spec.rows * spec.cols + 1, dtype=np.uint8)
        self.grow_count = 0

    @classmethod
    def from_config(cls, config: MapConfig, spec: GridSpec | None = None) -> LogOddsMap:
        """The filter's initial map: ``GridSpec.centred(resolution_m, half_width_m)`` (or ``spec``) with
        the section's log-odds update, clipping and growth (the one place a map is made from settings)."""
        c = config
        spec = GridSpec.centred(c.resolution_m, c.half_width_m) if spec is None else spec
        return cls(spec, step=c.logodds_step, logodds_min=c.logodds_min,
                   logodds_max=c.logodds_max, occupied_threshold=c.occupied_threshold, chunk_m=c.chunk_m,
                   margin_m=c.margin_m, free_step=c.free_step, sticky=c.sticky)  # fmt: skip

    @property
    def occupied(self) -> U8:
        """``(R, C)`` uint8 view of the occupied cells (0/1)."""
        return self.occupied_flat[:-1].reshape(self.spec.shape)

    def ensure_contains(self, xy_m: ArrayLike) -> bool:
        """Grow (whole chunks) so that the points ``(P, 2)`` plus the margin lie inside. True if grown."""
        p = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
        if len(p) == 0:
            return False
        need = chunks_needed(self.spec, p.min(axis=0), p.max(axis=0), self.margin_m, self.chunk_cells)
        if not any(need):
            return False
        rb, ra, cb, ca = need
        new = self.spec.grown(rb, ra, cb, ca)
        if new.rows * new.cols > self.max_cells:
            raise RuntimeError(
                f"the map would grow to {new.shape} cells (> max_cells={self.max_cells}); "
                f"points reach {p.min(axis=0).tolist()} .. {p.max(axis=0).tolist()} m"
            )
        lo = np.zeros(new.shape, dtype=np.float32)
        lo[rb : rb + self.spec.rows, cb : cb + self.spec.cols] = self.logodds
        self.logodds = lo
        self.spec = new
        self.occupied_flat = np.zeros(new.rows * new.cols + 1, dtype=np.uint8)
        np.greater(lo, self.occupied_threshold, out=self.occupied.view(bool))
        self.grow_count += 1
        return True

    def update(self, origin_xy_m: ArrayLike, vertices_xy_m: ArrayLike, hits_xy_m: ArrayLike) -> None:
        """Apply one scan (world frame), growing first if needed, and refresh the occupied buffer.

        Same result as :func:`update_logodds` (bit for bit) when the hits are among the vertices (as
        the loop passes them), in one compiled pass over the polygon's box that also refreshes the
        occupied cells.
        """
        v = np.asarray(vertices_xy_m, dtype=np.float64).reshape(-1, 2)
        o = np.asarray(origin_xy_m, dtype=np.float64).reshape(1, 2)
        self.ensure_contains(np.concatenate([o, v]))
        spec = self.spec
        cells = polygon_cells(spec, o[0], v)
        box = _box(spec, cells)
        if box is None:
            return
        (r0, r1), (c0, c1) = box
        free = fill_polygon((r1 - r0, c1 - c0), cells - np.array([r0, c0])).view(np.uint8)
        hits = spec.world_to_cell(np.asarray(hits_xy_m, dtype=np.float64).reshape(-1, 2))
        hr, hc = hits[:, 0], hits[:, 1]  # duplicates and cells off the box are skipped by the kernel
        # the hits are among the polygon's vertices, so they all fall in its box
        _apply_scan_kernel(
            self.logodds[r0:r1, c0:c1], self.occupied[r0:r1, c0:c1], free,
            hr - r0, hc - c0, np.float32(self.step), np.float32(self.free_step),
            np.float32(np.inf if self.sticky is None else self.sticky), np.float32(self.logodds_min),
            np.float32(self.logodds_max), np.float32(self.occupied_threshold),
        )  # fmt: skip
