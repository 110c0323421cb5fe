"""Hits and misses per cell: what the scan matcher's map keeps when moving objects must fade from it.

The hit-count map (:class:`HitCounts`) remembers every cell that any end point ever fell
in, so a person walking down a corridor leaves a trail of "walls" that the likelihood field then pulls
scans towards. Counting, beside the hits, the scans whose beams passed *through* a cell (misses, traced
cell by cell along each beam: :func:`trace_misses`) lets the map keep only cells hit in at least a
fraction of the scans that observed them (:meth:`HitMissCounts.occupied`), like the hit/miss
probability grids of Cartographer. Unlike the study's polygon fill, a beam only clears the cells it
crosses, so walls seen at a grazing angle are not eroded by the polygon's straight edges.

Each scan counts a cell at most once: as a hit if any of its end points falls in it, else as a miss if
any of its beams crosses it (the end cell of a beam is not crossed).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..grid import GridSpec

F64 = NDArray[np.float64]
U16 = NDArray[np.uint16]
I32 = NDArray[np.int32]

_U16_MAX = np.iinfo(np.uint16).max


@numba.njit(cache=True)
def _trace(misses, stamp, scan_id, r0, c0, rr, cc, margin):  # pragma: no cover - compiled
    rows, cols = misses.shape
    for v in range(rr.shape[0]):
        r1 = rr[v]
        c1 = cc[v]
        dr = abs(r1 - r0)
        dc = abs(c1 - c0)
        sr = 1 if r1 > r0 else -1
        sc = 1 if c1 > c0 else -1
        err = dc - dr
        r = r0
        c = c0
        while r != r1 or c != c1:
            near = abs(r - r1) <= margin and abs(c - c1) <= margin
            if not near and 0 <= r < rows and 0 <= c < cols and stamp[r, c] != scan_id:
                stamp[r, c] = scan_id
                if misses[r, c] < 65535:
                    misses[r, c] += 1
            e2 = 2 * err
            if e2 > -dr:
                err -= dr
                c += sc
            if e2 < dc:
                err += dc
                r += sr


def trace_misses(spec: GridSpec, origin_xy_m: ArrayLike, ends_xy_m: ArrayLike, end_margin_cells: int = 0) -> NDArray[np.int64]:
    """Cells ``(n, 2)`` ``[row, col]`` crossed by the beams from an origin to end points (ends excluded).

    Each cell once, in no particular order; cells off the grid are left out, and so are cells within
    ``end_margin_cells`` (in rows and in columns) of a beam's end cell. (Bresenham lines between cell
    indices: the kernel of :meth:`HitMissCounts.add_scan`, returned for tests.)

    >>> spec = GridSpec(1.0, 0.0, 0.0, 3, 5)
    >>> sorted(map(tuple, trace_misses(spec, [0.5, 1.5], [[4.5, 1.5]]).tolist()))
    [(1, 0), (1, 1), (1, 2), (1, 3)]
    """
    misses = np.zeros(spec.shape, dtype=np.uint16)
    stamp = np.full(spec.shape, -1, dtype=np.int32)
    o = spec.world_to_cell(np.asarray(origin_xy_m, dtype=np.float64).reshape(2))
    e = spec.world_to_cell(np.asarray(ends_xy_m, dtype=np.float64).reshape(-1, 2))
    _trace(misses, stamp, 0, int(o[0]), int(o[1]), np.ascontiguousarray(e[:, 0]), np.ascontiguousarray(e[:, 1]),
           int(end_margin_cells))
    return np.argwhere(misses > 0).astype(np.int64)


class HitCounts:
    """End points seen per cell (uint16, saturating), on the same (growing) grid as a :class:`~pfslam.mapping.LogOddsMap`."""

    def __init__(self, spec: GridSpec) -> None:
        self.spec = spec
        self.counts = np.zeros(spec.shape, dtype=np.uint16)

    def follow(self, spec: GridSpec) -> None:
        """Re-embed the counts in ``spec``, a grown copy of the current grid (whole cells)."""
        if spec == self.spec:
            return
        r0 = int(round((self.spec.y_min_m - spec.y_min_m) / spec.resolution_m))
        c0 = int(round((self.spec.x_min_m - spec.x_min_m) / spec.resolution_m))
        new = np.zeros(spec.shape, dtype=np.uint16)
        new[r0 : r0 + self.spec.rows, c0 : c0 + self.spec.cols] = self.counts
        self.spec, self.counts = spec, new

    def add(self, hits_xy_m: F64) -> None:
        """Count the end points ``(H, 2)`` (world frame); points off the grid are ignored."""
        cells = self.spec.world_to_cell(np.asarray(hits_xy_m, dtype=np.float64).reshape(-1, 2))
        cells = cells[self.spec.contains(cells)]
        flat = cells[:, 0] * self.spec.cols + cells[:, 1]
        u, n = np.unique(flat, return_counts=True)
        view = self.counts.reshape(-1)
        view[u] = np.minimum(view[u].astype(np.int64) + n, _U16_MAX).astype(np.uint16)


class HitMissCounts:
    """Hits and misses per cell (uint16, saturating) on a grid that grows with the log-odds map.

    Parameters
    ----------
    spec : GridSpec
    end_margin_cells : int
        Beams do not count misses within this many cells of their end (a wall seen at a grazing angle
        is not crossed by the beams that end on it).
    """

    def __init__(self, spec: GridSpec, end_margin_cells: int = 0) -> None:
        if end_margin_cells < 0:
            raise ValueError(f"end_margin_cells must be >= 0, got {end_margin_cells}")
        self.end_margin_cells = int(end_margin_cells)
        self.spec = spec
        self.hits: U16 = np.zeros(spec.shape, dtype=np.uint16)
        self.misses: U16 = np.zeros(spec.shape, dtype=np.uint16)
        self.stamp: I32 = np.full(spec.shape, -1, dtype=np.int32)
        self.scans = 0

    def follow(self, spec: GridSpec) -> None:
        """Re-embed the counts in ``spec``, a grown copy of the current grid (whole cells)."""
        if spec == self.spec:
            return
        r0 = int(round((self.spec.y_min_m - spec.y_min_m) / spec.resolution_m))
        c0 = int(round((self.spec.x_min_m - spec.x_min_m) / spec.resolution_m))
        rows, cols = self.spec.shape
        for name, fill, dtype in (("hits", 0, np.uint16), ("misses", 0, np.uint16), ("stamp", -1, np.int32)):
            new = np.full(spec.shape, fill, dtype=dtype)
            new[r0 : r0 + rows, c0 : c0 + cols] = getattr(self, name)
            setattr(self, name, new)
        self.spec = spec

    def add_scan(self, origin_xy_m: ArrayLike, ends_xy_m: ArrayLike, hits_xy_m: ArrayLike) -> None:
        """Count one scan (world frame): misses along the beams to ``ends_xy_m`` ``(V, 2)``, then the hits ``(H, 2)``.

        ``ends_xy_m`` are the beams' end points (hits and the clearing points of no-return beams);
        ``hits_xy_m`` the end points that hit something. A cell both hit and crossed in this scan counts
        as a hit only.
        """
        spec = self.spec
        scan_id = self.scans
        self.scans += 1
        h = spec.world_to_cell(np.asarray(hits_xy_m, dtype=np.float64).reshape(-1, 2))
        h = h[spec.contains(h)]
        # hits first, stamped, so that the beams crossing them this scan do not count a miss
        flat = np.unique(h[:, 0] * spec.cols + h[:, 1])
        hv = self.hits.reshape(-1)
        hv[flat] = np.minimum(hv[flat].astype(np.int64) + 1, _U16_MAX).astype(np.uint16)
        self.stamp.reshape(-1)[flat] = scan_id
        o = spec.world_to_cell(np.asarray(origin_xy_m, dtype=np.float64).reshape(2))
        e = spec.world_to_cell(np.asarray(ends_xy_m, dtype=np.float64).reshape(-1, 2))
        _trace(self.misses, self.stamp, scan_id, int(o[0]), int(o[1]), np.ascontiguousarray(e[:, 0]),
               np.ascontiguousarray(e[:, 1]), self.end_margin_cells)

    def occupied(
        self, min_hit_ratio: float, keep_hits: int | None = None, window: tuple[slice, slice] | None = None
    ) -> NDArray[np.bool_]:
        """``(R, C)`` cells hit at least once and in at least ``min_hit_ratio`` of the scans that saw them
        (or, with ``keep_hits``, hit at least ``keep_hits`` times, whatever the misses); with ``window``
        (``(rows, cols)`` slices), only those cells.

        >>> c = HitMissCounts(GridSpec(1.0, 0.0, 0.0, 1, 4))
        >>> c.add_scan([0.5, 0.5], [[3.5, 0.5]], [[3.5, 0.5]])   # a wall at column 3
        >>> c.add_scan([0.5, 0.5], [[2.5, 0.5]], [[2.5, 0.5]])   # something at column 2, once
        >>> c.add_scan([0.5, 0.5], [[3.5, 0.5]], [[3.5, 0.5]])   # gone: the beam crosses column 2 again
        >>> c.hits.tolist(), c.misses.tolist(), c.occupied(0.6).tolist()
        ([[0, 0, 1, 2]], [[3, 3, 2, 0]], [[False, False, False, True]])
        """
        h = self.hits if window is None else self.hits[window]
        m = self.misses if window is None else self.misses[window]
        hits = h.astype(np.float32)
        seen = hits + m.astype(np.float32)
        out: NDArray[np.bool_] = (h >= 1) & (hits >= np.float32(min_hit_ratio) * seen)
        if keep_hits is not None:
            out |= h >= keep_hits
        return out
