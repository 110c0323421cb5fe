"""``N`` occupancy maps on shared copy-on-write tiles: one pool, one tile table per particle.

A Rao-Blackwellized particle filter carries one map per particle. Most of those maps are the same
almost everywhere (the particles descend from few ancestors), so they are stored as fixed square
tiles of ``T × T`` cells (``T`` a power of two) in one pool, and each particle has a table of tile
ids::

    tables : (N, TR, TC) int32     tile id of tile row tr, tile column tc of particle i; -1 = unknown
    pool   : (P, T, T) per layer   hits (uint16), misses (uint16), field (float32), stamp (int32),
                                   low (uint16, with heights)
    refcount : (P,) int32          how many table entries hold each tile (0 = free, recycled)

Cell ``(row, col)`` of the table grid (:attr:`TiledMaps.grid`, a :class:`~pfslam.grid.GridSpec`: the
one grid convention) lives in tile ``(row >> s, col >> s)`` at ``(row & (T-1), col & (T-1))``,
``T = 2**s``. Resampling (:meth:`TiledMaps.resample`) copies table rows and recounts references: no
cell moves. A write (:meth:`TiledMaps.write`) goes through the tile table: an unknown tile is
allocated fresh, a tile held by more than one table is first copied (it "detaches"), a tile held by
one table is written in place (copy-on-write, as IRIS LaMa's ``cow_ptr``; GMapping copies every
touched patch instead). The map grows by re-embedding the tables in larger ones (whole tiles; the
pool does not move), so a tile keeps its place in every table that holds it.

Layers of a tile (what the RBPF's matcher and its output need):

* ``hits`` — end points that fell in the cell (as :class:`pfslam.frontend.hitmiss.HitCounts`);
* ``misses`` — beams that crossed the cell (Bresenham between cell indices, the end cell excluded,
  as :func:`pfslam.frontend.hitmiss.trace_misses`). Per beam (the default), a cell crossed by two
  beams of one scan counts two misses; with ``per_scan`` a write (one scan) counts a cell at most one
  hit or one miss, and no miss where it hit (as :class:`pfslam.frontend.hitmiss.HitMissCounts`),
  remembered in a fourth layer, ``stamp`` (int32: the last write that counted the cell);
* ``low`` (only with ``heights``) — the lowest height above the ground, in mm (uint16; 65535: none), at
  which a beam crossed the cell, the beam's height taken linearly from the lidar to its end. A tilted
  lidar's beam that passes over an obstacle crosses its cells high; an end point later found on the
  obstacle's top, lower, is not contradicted by it (:meth:`TiledMaps.probe` with ``heights_m``);
* ``field`` — the likelihood field of the occupied cells: ``−½ (min(d, d_max) / σ)²``, ``d`` the exact
  Euclidean distance between cell centres to the nearest occupied cell. A cell is occupied once hit,
  and, with ``min_hit_ratio`` set, while ``hits ≥ min_hit_ratio · (hits + misses)``: a person walking
  by is hit a few times, then seen through by the beams that reach the wall behind, and leaves the
  field (as :meth:`pfslam.frontend.hitmiss.HitMissCounts.occupied`; per scan with ``per_scan``). The field is kept up to date by the write: when a cell becomes occupied,
  the disc of radius ``d_max`` around it takes the maximum of its value and the new point's
  (:func:`splat_offsets`); when a cell stops being occupied, the cells of its disc whose value it set
  take their nearest occupied cell's (the disc's offsets are sorted nearest first, so the search stops
  at the first occupied cell it finds). Unknown tiles read the floor
  ``−½ (d_max / σ)²``. Reading it with bilinear interpolation between cell centres gives the same
  numbers as :func:`pfslam.frontend.scanmatch.scan_log_likelihood` on the dense field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..grid import GridSpec

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]
I32 = NDArray[np.int32]
I64 = NDArray[np.int64]
U16 = NDArray[np.uint16]

_U16_MAX = 65535  # counts saturate here
_NO_CROSSING = _U16_MAX  # the low layer of a cell no beam crossed (heights in mm below it)


def splat_offsets(resolution_m: float, sigma_m: float, max_dist_m: float) -> tuple[I64, I64, F32]:
    """Cell offsets within ``max_dist_m`` of a cell centre and their field values ``−½ (d / σ)²``.

    Returns
    -------
    dr, dc : (S,) ndarray of int64
        Row and column offsets (the cell itself first), ``d = res·√(dr² + dc²) < max_dist_m``.
    value : (S,) ndarray of float32

    Examples
    --------
    >>> dr, dc, v = splat_offsets(1.0, 1.0, 1.5)
    >>> len(dr), float(v[0]), sorted(set(v.tolist()))
    (9, 0.0, [-1.0, -0.5, 0.0])
    """
    h = int(math.ceil(max_dist_m / resolution_m))
    r, c = np.meshgrid(np.arange(-h, h + 1), np.arange(-h, h + 1), indexing="ij")
    d = resolution_m * np.hypot(r, c).ravel()
    keep = d < max_dist_m
    order = np.argsort(d[keep], kind="stable")
    dr, dc = r.ravel()[keep][order], c.ravel()[keep][order]
    value = (-0.5 * (d[keep][order] / sigma_m) ** 2).astype(np.float32) + np.float32(0.0)
    return dr.astype(np.int64), dc.astype(np.int64), value


# --- kernels: allocation and copy-on-write ---------------------------------------------------------


@numba.njit(cache=True)
def _alloc(refcount, free, state):  # pragma: no cover - compiled
    # state = [n_free, high, copies, fresh]: pop a recycled tile, else take the next never-used slot.
    # A parallel write gives each map its own slots instead (state[1] = -1: no never-used slot to take);
    # past them it marks the overflow (-2) and returns the sentinel after its slots, which nobody reads
    if state[0] > 0:
        state[0] -= 1
        t = free[state[0]]
    elif state[1] >= 0:
        t = state[1]
        state[1] += 1
    else:
        state[1] = -2
        return free[free.shape[0] - 1]
    refcount[t] = 1
    return t


@numba.njit(cache=True)
def _writable(tables, i, tr, tc, field, hits, misses, stamp, low, refcount, free, state, floor):  # pragma: no cover
    # low: the lowest crossing height layer, or an empty pool (shape (0, T, T)) when heights are not kept
    t = tables[i, tr, tc]
    if t < 0:
        t = _alloc(refcount, free, state)
        state[3] += 1  # a fresh (unknown) tile
        field[t, :, :] = floor
        hits[t, :, :] = 0
        misses[t, :, :] = 0
        stamp[t, :, :] = -1
        if low.shape[0] > 0:
            low[t, :, :] = _NO_CROSSING
        tables[i, tr, tc] = t
    elif refcount[t] > 1:  # shared: detach a private copy
        n = _alloc(refcount, free, state)
        state[2] += 1  # a copy-on-write detach
        field[n, :, :] = field[t, :, :]
        hits[n, :, :] = hits[t, :, :]
        misses[n, :, :] = misses[t, :, :]
        stamp[n, :, :] = stamp[t, :, :]
        if low.shape[0] > 0:
            low[n, :, :] = low[t, :, :]
        if state[1] >= 0:  # serial: the source loses a holder now
            refcount[t] -= 1
        else:  # parallel: the popped place in the map's own slots remembers the source, lowered after
            free[state[0]] = -(t + 2)
        tables[i, tr, tc] = n
        t = n
    return t


@numba.njit(cache=True, inline="always")
def _occupied(h, m, ratio):  # pragma: no cover - compiled
    # hit at least once and in at least `ratio` of the beams that reached the cell (ratio 0: hit once)
    return h >= 1 and h >= ratio * (h + m)


@numba.njit(cache=True)
def _refield(tables, i, field, hits, misses, stamp, low, refcount, free, state, floor, shift, r, c, sp_dr, sp_dc,
             sp_val, ratio):  # pragma: no cover - compiled
    # cell (r, c) stopped being occupied: every cell of its disc whose value came from it takes the value
    # of its nearest occupied cell (the offsets are sorted nearest first: the first found is the max)
    _, n_tr, n_tc = tables.shape
    mask = (1 << shift) - 1
    rows = n_tr << shift
    cols = n_tc << shift
    for s in range(sp_dr.shape[0]):
        qr = r + sp_dr[s]
        qc = c + sp_dc[s]
        if not (0 <= qr < rows and 0 <= qc < cols):
            continue
        tq = tables[i, qr >> shift, qc >> shift]
        if tq < 0 or field[tq, qr & mask, qc & mask] > sp_val[s]:
            continue  # a nearer occupied cell sets this value: unchanged
        v = floor
        for s2 in range(sp_dr.shape[0]):
            orr = qr + sp_dr[s2]
            oc = qc + sp_dc[s2]
            if 0 <= orr < rows and 0 <= oc < cols:
                to = tables[i, orr >> shift, oc >> shift]
                if to >= 0 and _occupied(np.int64(hits[to, orr & mask, oc & mask]),
                                         np.int64(misses[to, orr & mask, oc & mask]), ratio):
                    v = sp_val[s2]
                    break
        if field[tq, qr & mask, qc & mask] != v:
            tq = _writable(tables, i, qr >> shift, qc >> shift, field, hits, misses, stamp, low, refcount, free, state,
                           floor)
            field[tq, qr & mask, qc & mask] = v


@numba.njit(cache=True)
def _write_hits(tables, field, hits, misses, stamp, low, refcount, free, state, floor, shift, i, hr, hc, sp_dr, sp_dc,
                sp_val, ratio, scan):  # pragma: no cover - compiled
    # the hits of map i; scan >= 0: a cell counts one hit per scan (stamped with the scan)
    _, n_tr, n_tc = tables.shape
    mask = (1 << shift) - 1
    rows = n_tr << shift
    cols = n_tc << shift
    for h in range(hr.shape[0]):
        r = hr[h]
        c = hc[h]
        if not (0 <= r < rows and 0 <= c < cols):
            continue
        t = _writable(tables, i, r >> shift, c >> shift, field, hits, misses, stamp, low, refcount, free, state,
                      floor)
        if scan >= 0:
            if stamp[t, r & mask, c & mask] == scan:
                continue
            stamp[t, r & mask, c & mask] = scan
        hv = hits[t, r & mask, c & mask]
        if hv < _U16_MAX:
            hits[t, r & mask, c & mask] = hv + 1
        mv = np.int64(misses[t, r & mask, c & mask])
        if not _occupied(np.int64(hv), mv, ratio) and _occupied(np.int64(hv) + 1, mv, ratio):
            # a newly occupied cell: the field takes the max with its disc
            ltr = -1
            ltc = -1
            lt = -1
            for s in range(sp_dr.shape[0]):
                rr = r + sp_dr[s]
                cc = c + sp_dc[s]
                if 0 <= rr < rows and 0 <= cc < cols:
                    tr = rr >> shift
                    tc = cc >> shift
                    if tr != ltr or tc != ltc:
                        lt = _writable(tables, i, tr, tc, field, hits, misses, stamp, low, refcount, free, state, floor)
                        ltr = tr
                        ltc = tc
                    if field[lt, rr & mask, cc & mask] < sp_val[s]:
                        field[lt, rr & mask, cc & mask] = sp_val[s]


@numba.njit(cache=True)
def _write_one(tables, field, hits, misses, stamp, low, refcount, free, state, floor, shift, i, r0, c0, end_r, end_c,
               hit_r, hit_c, sp_dr, sp_dc, sp_val, ratio, margin, scan, z0_mm, end_z_mm):  # pragma: no cover - compiled
    # one scan into map i from the lidar's cell (r0, c0). scan >= 0 (per scan): the hits first, stamped,
    # then the misses, a cell at most one per scan and none where it was hit in this scan (as
    # HitMissCounts); scan < 0 (per beam): misses, then hits. With the low layer (low.shape[0] > 0), each
    # crossed cell keeps the lowest height (mm) at which a beam crossed it, the beam's height taken
    # linearly from z0_mm at the lidar to end_z_mm[v] at its end, by the Bresenham step
    _, n_tr, n_tc = tables.shape
    mask = (1 << shift) - 1
    rows = n_tr << shift
    cols = n_tc << shift
    if scan >= 0:
        _write_hits(tables, field, hits, misses, stamp, low, refcount, free, state, floor, shift, i, hit_r, hit_c, sp_dr,
                    sp_dc, sp_val, ratio, scan)
    ltr = -1
    ltc = -1
    lt = -1
    for v in range(end_r.shape[0]):  # misses along each beam, its end cell excluded (Bresenham)
        r1 = end_r[v]
        c1 = end_c[v]
        dr = abs(r1 - r0)
        dc = abs(c1 - c0)
        sr = 1 if r1 > r0 else -1
        sc = 1 if c1 > c0 else -1
        err = dc - dr
        r = r0
        c = c0
        n_steps = max(dr, dc)
        step = 0
        while r != r1 or c != c1:
            near = abs(r - r1) <= margin and abs(c - c1) <= margin
            if not near and 0 <= r < rows and 0 <= c < cols:
                tr = r >> shift
                tc = c >> shift
                if tr != ltr or tc != ltc:
                    lt = _writable(tables, i, tr, tc, field, hits, misses, stamp, low, refcount, free, state, floor)
                    ltr = tr
                    ltc = tc
                m = misses[lt, r & mask, c & mask]
                fresh = True
                if scan >= 0:
                    fresh = stamp[lt, r & mask, c & mask] != scan
                    stamp[lt, r & mask, c & mask] = scan
                if low.shape[0] > 0:
                    z = z0_mm + (end_z_mm[v] - z0_mm) * (step / n_steps)
                    zq = _NO_CROSSING - 1 if z >= _NO_CROSSING - 1 else (0 if z <= 0.0 else int(z + 0.5))
                    if zq < low[lt, r & mask, c & mask]:
                        low[lt, r & mask, c & mask] = zq
                if fresh and m < _U16_MAX:
                    misses[lt, r & mask, c & mask] = m + 1
                    h0 = np.int64(hits[lt, r & mask, c & mask])
                    if ratio > 0 and h0 > 0 and _occupied(h0, np.int64(m), ratio) and not _occupied(
                            h0, np.int64(m) + 1, ratio):  # seen through often enough: forgotten
                        _refield(tables, i, field, hits, misses, stamp, low, refcount, free, state, floor, shift, r, c,
                                 sp_dr, sp_dc, sp_val, ratio)
            e2 = 2 * err
            if e2 > -dr:
                err -= dr
                c += sc
            if e2 < dc:
                err += dc
                r += sr
            step += 1
    if scan < 0:
        _write_hits(tables, field, hits, misses, stamp, low, refcount, free, state, floor, shift, i, hit_r, hit_c, sp_dr,
                    sp_dc, sp_val, ratio, scan)


@numba.njit(cache=True)
def _write(tables, field, hits, misses, stamp, low, refcount, free, state, floor, shift, owner, origin_rc, end_r, end_c,
           hit_r, hit_c, sp_dr, sp_dc, sp_val, ratio, margin, scan, z0_mm, end_z_mm):  # pragma: no cover - compiled
    # map owner[k] at pose k, one after the other, allocating from the shared pool
    for k in range(owner.shape[0]):
        _write_one(tables, field, hits, misses, stamp, low, refcount, free, state, floor, shift, owner[k],
                   origin_rc[k, 0], origin_rc[k, 1], end_r[k], end_c[k], hit_r[k], hit_c[k], sp_dr, sp_dc, sp_val, ratio,
                   margin, scan, z0_mm, end_z_mm)


@numba.njit(cache=True, parallel=True)
def _write_parallel(tables, field, hits, misses, stamp, low, refcount, slots, bounds, pstate, floor, shift, owner,
                    origin_rc, end_r, end_c, hit_r, hit_c, sp_dr, sp_dc, sp_val, ratio, margin, scan, z0_mm,
                    end_z_mm):  # pragma: no cover
    # the maps at once: map owner[k] allocates only from its own slots, slots[bounds[k]:bounds[k + 1]] (the
    # last one a sentinel), with its own state pstate[k]; a shared tile is copied by every map that
    # writes it and never written in place, and no reference count is lowered here (after, from the sources
    # each copy leaves in its popped place)
    for k in numba.prange(owner.shape[0]):
        _write_one(tables, field, hits, misses, stamp, low, refcount, slots[bounds[k] : bounds[k + 1]], pstate[k],
                   floor, shift, owner[k], origin_rc[k, 0], origin_rc[k, 1], end_r[k], end_c[k], hit_r[k], hit_c[k],
                   sp_dr, sp_dc, sp_val, ratio, margin, scan, z0_mm, end_z_mm)


@numba.njit(cache=True, parallel=True)
def _quota(tables, owner, refcount, mark, quota):  # pragma: no cover - compiled
    # quota[k]: the marked tiles of map owner[k] that a write would allocate (unknown) or copy (shared)
    for k in numba.prange(owner.shape[0]):
        q = 0
        for tr in range(mark.shape[1]):
            for tc in range(mark.shape[2]):
                if mark[k, tr, tc]:
                    t = tables[owner[k], tr, tc]
                    if t < 0 or refcount[t] > 1:
                        q += 1
        quota[k] = q


@numba.njit(cache=True, parallel=True)
def _mark_tiles(origin_rc, end_r, end_c, hit_r, hit_c, shift, n_tr, n_tc, step, reach, mark):  # pragma: no cover
    # mark[k, tr, tc] = 1 for every tile that writing pose k may touch: each beam sampled every `step`
    # cells from the lidar's cell to its end, each hit, each with a box of `reach` cells about it (which
    # covers the Bresenham cells between samples and the field's discs about them)
    rows = n_tr << shift
    cols = n_tc << shift
    for k in numba.prange(origin_rc.shape[0]):
        r0 = origin_rc[k, 0]
        c0 = origin_rc[k, 1]
        for v in range(end_r.shape[1] + hit_r.shape[1]):
            if v < end_r.shape[1]:
                r1 = end_r[k, v]
                c1 = end_c[k, v]
                n = max(abs(r1 - r0), abs(c1 - c0)) // step + 1
                ra = r0
                ca = c0
            else:
                r1 = hit_r[k, v - end_r.shape[1]]
                c1 = hit_c[k, v - end_r.shape[1]]
                n = 0
                ra = r1
                ca = c1
            for j in range(n + 1):
                r = ra + ((r1 - ra) * j) // max(n, 1)
                c = ca + ((c1 - ca) * j) // max(n, 1)
                lo_r = max(0, r - reach)
                hi_r = min(rows - 1, r + reach)
                lo_c = max(0, c - reach)
                hi_c = min(cols - 1, c + reach)
                if lo_r > hi_r or lo_c > hi_c:
                    continue
                for tr in range(lo_r >> shift, (hi_r >> shift) + 1):
                    for tc in range(lo_c >> shift, (hi_c >> shift) + 1):
                        mark[k, tr, tc] = 1


# --- kernels: the gather (scan likelihood and hill climb through the table) -------------------------


@numba.njit(cache=True, inline="always")
def _cell(tables, i, field, r, c, shift, mask, rows, cols, floor):  # pragma: no cover - compiled
    if r < 0 or c < 0 or r >= rows or c >= cols:
        return floor
    t = tables[i, r >> shift, c >> shift]
    if t < 0:
        return floor
    return np.float64(field[t, r & mask, c & mask])


@numba.njit(cache=True)
def _score(x, y, yaw, bx, by, tables, i, field, x0, y0, inv, floor, shift):  # pragma: no cover - compiled
    mask = (1 << shift) - 1
    rows = tables.shape[1] << shift
    cols = tables.shape[2] << shift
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
        ci = int(c0)
        ri = int(r0)
        ac = fc - c0
        ar = fr - r0
        lr = ri & mask
        lc = ci & mask
        if lr < mask and lc < mask and 0 <= ri and ri + 1 < rows and 0 <= ci and ci + 1 < cols:
            # the four cells in one tile (31 points in 32 with 32-cell tiles): one table read
            t = tables[i, ri >> shift, ci >> shift]
            if t < 0:
                total += floor
                continue
            f00 = np.float64(field[t, lr, lc])
            f01 = np.float64(field[t, lr, lc + 1])
            f10 = np.float64(field[t, lr + 1, lc])
            f11 = np.float64(field[t, lr + 1, lc + 1])
        else:
            f00 = _cell(tables, i, field, ri, ci, shift, mask, rows, cols, floor)
            f01 = _cell(tables, i, field, ri, ci + 1, shift, mask, rows, cols, floor)
            f10 = _cell(tables, i, field, ri + 1, ci, shift, mask, rows, cols, floor)
            f11 = _cell(tables, i, field, ri + 1, ci + 1, shift, mask, rows, cols, floor)
        top = (1.0 - ac) * f00 + ac * f01
        bot = (1.0 - ac) * f10 + ac * f11
        total += (1.0 - ar) * top + ar * bot
    return total


@numba.njit(cache=True, parallel=True)
def _score_particles(poses, owner, bx, by, tables, field, x0, y0, inv, floor, shift, out):  # pragma: no cover
    # each pose on its own: the same numbers on any number of threads (NUMBA_NUM_THREADS)
    for k in numba.prange(poses.shape[0]):
        out[k] = _score(poses[k, 0], poses[k, 1], poses[k, 2], bx, by, tables, owner[k], field, x0, y0, inv, floor,
                        shift)


def robust_prior_log_terms(sigma: ArrayLike, outlier_rate: float, volume: float) -> tuple[float, float]:
    """``(log(1 − ε), log(ε · c))`` of the robust motion prior (:func:`pfslam.rbpf.robust_motion_log_prior`):
    ``c = (2π)^{3/2} σ_x σ_y σ_yaw / volume``, the uniform density relative to the Gaussian's peak; ``σ``
    floored at 1e-9."""
    sg = np.maximum(np.asarray(sigma, dtype=np.float64).reshape(3), 1e-9)
    log_c = 1.5 * math.log(2 * math.pi) + float(np.sum(np.log(sg))) - math.log(volume)
    return math.log1p(-outlier_rate), math.log(outlier_rate) + log_c


@numba.njit(cache=True)
def _log_prior(x, y, yaw, prior, i, inv_sigma, weight, log_eps_c, log_1m_eps):  # pragma: no cover - compiled
    # weight * the robust motion prior of pose (x, y, yaw) about prior[i] (pfslam.rbpf.robust_motion_log_prior)
    dx = x - prior[i, 0]
    dy = y - prior[i, 1]
    c = math.cos(prior[i, 2])
    s = math.sin(prior[i, 2])
    ex = (c * dx + s * dy) * inv_sigma[0]
    ey = (-s * dx + c * dy) * inv_sigma[1]
    ea = yaw - prior[i, 2]
    ea = (ea - 2.0 * math.pi * math.floor((ea + math.pi) / (2.0 * math.pi))) * inv_sigma[2]
    g = log_1m_eps - 0.5 * (ex * ex + ey * ey + ea * ea)
    hi = max(g, log_eps_c)
    return weight * (hi + math.log(math.exp(g - hi) + math.exp(log_eps_c - hi)))


@numba.njit(cache=True, parallel=True)
def _climb_particles(poses, bx, by, tables, field, x0, y0, inv, floor, shift, xy_step, yaw_step, n_halvings,
                     max_iters, prior, inv_sigma, weight, log_eps_c, log_1m_eps, box_xy, box_yaw, out,
                     ll):  # pragma: no cover - compiled
    # GMapping's hill climb (as pfslam.frontend.scanmatch.refine_poses), particle i on its own map; the
    # particles in parallel (reads only), each on its own, so any thread count gives the same numbers.
    # With weight > 0 it climbs the score plus weight * the robust motion prior about prior[i] (a posterior
    # mode); ll is the score alone either way. box_xy, box_yaw > 0: no step leaves that far from the start.
    for i in numba.prange(poses.shape[0]):
        x = poses[i, 0]
        y = poses[i, 1]
        yaw = poses[i, 2]
        sx = x
        sy = y
        syw = yaw
        sc = _score(x, y, yaw, bx, by, tables, i, field, x0, y0, inv, floor, shift)
        best = sc
        if weight > 0.0:
            best = sc + _log_prior(x, y, yaw, prior, i, inv_sigma, weight, log_eps_c, log_1m_eps)
        sxy = xy_step
        syaw = yaw_step
        halvings = 0
        iters = 0
        while iters < max_iters:
            k_best = -1
            s_best = best
            sc_best = sc
            for k in range(6):
                dx = sxy if k == 0 else (-sxy if k == 1 else 0.0)
                dy = sxy if k == 2 else (-sxy if k == 3 else 0.0)
                da = syaw if k == 4 else (-syaw if k == 5 else 0.0)
                if box_xy > 0.0 and (abs(x + dx - sx) > box_xy or abs(y + dy - sy) > box_xy):
                    continue
                if box_yaw > 0.0 and abs(yaw + da - syw) > box_yaw:
                    continue
                s_k = _score(x + dx, y + dy, yaw + da, bx, by, tables, i, field, x0, y0, inv, floor, shift)
                o = s_k
                if weight > 0.0:
                    o = s_k + _log_prior(x + dx, y + dy, yaw + da, prior, i, inv_sigma, weight, log_eps_c, log_1m_eps)
                if o > s_best:
                    s_best = o
                    sc_best = s_k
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
            sc = sc_best
        out[i, 0] = x
        out[i, 1] = y
        out[i, 2] = yaw
        ll[i] = sc


@numba.njit(cache=True)
def _probe_points(x, y, yaw, bx, by, tables, i, hits, misses, low, bz_mm, field, x0, y0, inv, floor, shift, margin, known,
                  fld):  # pragma: no cover
    # for each end point at (x, y, yaw) on map i: known[j], whether it falls within `margin` cells
    # ((2 margin + 1)^2) of a cell that a beam reached, and fld[j], the field in its own cell (nearest cell).
    # With heights (bz_mm of length > 0), a crossed cell counts only if a beam crossed it at or below the
    # point's height bz_mm[j]; a hit cell always
    mask = (1 << shift) - 1
    rows = tables.shape[1] << shift
    cols = tables.shape[2] << shift
    c = math.cos(yaw)
    s = math.sin(yaw)
    for j in range(bx.shape[0]):
        ci = int(math.floor((x + (c * bx[j] - s * by[j]) - x0) * inv))
        ri = int(math.floor((y + (s * bx[j] + c * by[j]) - y0) * inv))
        fld[j] = _cell(tables, i, field, ri, ci, shift, mask, rows, cols, floor)
        found = False
        for r in range(ri - margin, ri + margin + 1):
            for cc in range(ci - margin, ci + margin + 1):
                if found or r < 0 or cc < 0 or r >= rows or cc >= cols:
                    continue
                t = tables[i, r >> shift, cc >> shift]
                if t < 0:
                    continue
                if hits[t, r & mask, cc & mask] > 0:
                    found = True
                elif misses[t, r & mask, cc & mask] > 0:
                    found = bz_mm.shape[0] == 0 or low[t, r & mask, cc & mask] <= bz_mm[j]
        known[j] = found


# --- the object --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TileStats:
    """Memory and sharing of a :class:`TiledMaps` at one moment.

    Attributes
    ----------
    tiles_live : int
        Tiles held by at least one table.
    tiles_shared : int
        Tiles held by more than one table.
    tiles_free : int
        Recycled slots waiting for reuse (below the high-water mark).
    tiles_high : int
        Pool slots ever used (resident memory is about ``tiles_high · tile_bytes``).
    tile_bytes : int
        Bytes of one tile (all layers).
    table_bytes : int
        Bytes of all the tile tables.
    bytes_per_particle : float
        ``(tiles_live · tile_bytes + table_bytes) / N``.
    entries_per_particle : float
        Known tiles per particle (table entries other than -1), on average.
    tiles_copied : int
        Copy-on-write detaches so far (a write to a shared tile copies it: ``tile_bytes`` each).
    tiles_fresh : int
        Tiles allocated unknown so far (a write to where the map had no tile).
    """

    tiles_live: int
    tiles_shared: int
    tiles_free: int
    tiles_high: int
    tile_bytes: int
    table_bytes: int
    bytes_per_particle: float
    entries_per_particle: float
    tiles_copied: int = 0
    tiles_fresh: int = 0


class TiledMaps:
    """``n_maps`` hit / miss / likelihood-field maps on shared copy-on-write tiles (see the module docstring).

    Parameters
    ----------
    n_maps : int
        Number of maps (particles) ``N``.
    resolution_m : float
        Cell side.
    tile_cells : int
        Tile side ``T`` in cells, a power of two (e.g. 32: 1.6 m at 5 cm).
    sigma_m, max_dist_m : float
        The likelihood field: end-point standard deviation and the distance where it floors.
    half_width_m : float
        The first table covers at least ``±half_width_m`` around the origin (it grows as needed).
    grow_m : float
        Growth adds at least this much (whole tiles) on the side that needs it.
    min_hit_ratio : float or None
        The field's cells: those hit at least once and, when set, in at least this fraction of the
        beams that reached them (hits / (hits + misses)); a cell that falls below is forgotten (its
        disc's field recomputed from the nearest occupied cells), one that rises again is put back.
        ``None``: every cell ever hit. Misses count only where the writes trace them (``ends_body_m``).
    miss_margin_cells : int
        A beam counts no miss within this many cells (in rows and in columns) of its end cell (as
        :class:`pfslam.frontend.hitmiss.HitMissCounts`): a wall seen at a grazing angle is not seen
        through by the beams that end on it a cell or two farther.
    per_scan : bool
        Count hits and misses per scan, as :class:`pfslam.frontend.hitmiss.HitMissCounts`: a write
        counts a cell at most one hit or one miss, and no miss where one of its end points fell
        (the hits are written first). ``False``: per end point and per beam (a cell crossed by two
        beams of one scan counts two misses). A stamp layer (int32, the write's number) remembers
        which cells the current write has counted.
    parallel_writes : bool
        Write the maps of one scan at once, on numba's threads (:meth:`_write_in_parallel`): the same
        cells as one after the other, in other tile ids. ``False``: one after the other.
    heights : bool
        Keep the ``low`` layer (module docstring): each write then needs the heights of the lidar and of
        the beam ends, and :meth:`probe` can take the points' heights. Two more bytes per cell.

    Examples
    --------
    >>> maps = TiledMaps(2, resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.2, half_width_m=1.0)
    >>> maps.write(np.zeros((2, 3)), [0.05, 0.05], [[0.35, 0.35]], [[0.35, 0.35]])  # one tile each
    >>> st = maps.stats(); (st.tiles_live, st.tiles_shared)
    (2, 0)
    >>> maps.resample(np.array([1, 1])); maps.stats().tiles_shared
    1
    """

    def __init__(self, n_maps: int, resolution_m: float = 0.05, tile_cells: int = 32, sigma_m: float = 0.05,
                 max_dist_m: float = 0.3, half_width_m: float = 20.0, grow_m: float = 20.0,
                 min_hit_ratio: float | None = None, miss_margin_cells: int = 0, per_scan: bool = False,
                 parallel_writes: bool = True, heights: bool = False) -> None:
        if n_maps < 1:
            raise ValueError(f"TiledMaps: n_maps must be at least 1, got {n_maps}")
        if tile_cells < 2 or tile_cells & (tile_cells - 1):
            raise ValueError(f"TiledMaps: tile_cells must be a power of two >= 2, got {tile_cells}")
        if not (resolution_m > 0 and sigma_m > 0 and max_dist_m > 0 and half_width_m > 0 and grow_m > 0):
            raise ValueError("TiledMaps: resolution_m, sigma_m, max_dist_m, half_width_m and grow_m must be positive")
        if min_hit_ratio is not None and not (0.0 < min_hit_ratio <= 1.0):
            raise ValueError(f"TiledMaps: min_hit_ratio must be in (0, 1] or None, got {min_hit_ratio}")
        if miss_margin_cells < 0:
            raise ValueError(f"TiledMaps: miss_margin_cells must be >= 0, got {miss_margin_cells}")
        self.min_hit_ratio = min_hit_ratio
        self.miss_margin_cells = int(miss_margin_cells)
        self.per_scan = bool(per_scan)
        self.heights = bool(heights)
        self.parallel_writes = bool(parallel_writes)
        self._writes = 0  # writes so far: the stamp of the next (per_scan)
        self._ratio = 0.0 if min_hit_ratio is None else float(min_hit_ratio)
        self.n = int(n_maps)
        self.resolution_m = float(resolution_m)
        self.tile_cells = int(tile_cells)
        self.shift = int(tile_cells).bit_length() - 1
        self.sigma_m = float(sigma_m)
        self.max_dist_m = float(max_dist_m)
        self.floor = -0.5 * (max_dist_m / sigma_m) ** 2
        self.grow_tiles = max(1, int(math.ceil(grow_m / self.tile_m)))
        self._sp_dr, self._sp_dc, self._sp_val = splat_offsets(resolution_m, sigma_m, max_dist_m)
        self._splat_cells = int(math.ceil(max_dist_m / resolution_m))
        k = max(1, int(math.ceil(half_width_m / self.tile_m)))
        self.x0_m = -k * self.tile_m  # corner of table cell (0, 0)
        self.y0_m = -k * self.tile_m
        self.tables: I32 = np.full((self.n, 2 * k, 2 * k), -1, dtype=np.int32)
        t = self.tile_cells
        cap = 64
        self.field: F32 = np.empty((cap, t, t), dtype=np.float32)
        self.hits: U16 = np.empty((cap, t, t), dtype=np.uint16)
        self.misses: U16 = np.empty((cap, t, t), dtype=np.uint16)
        self.stamp: I32 = np.empty((cap, t, t), dtype=np.int32)  # the last write that counted the cell (per_scan)
        self.low: U16 = np.empty((cap if self.heights else 0, t, t), dtype=np.uint16)  # lowest crossing (mm)
        self.refcount: I32 = np.zeros(cap, dtype=np.int32)
        self.free: I32 = np.zeros(cap, dtype=np.int32)
        self._state = np.zeros(4, dtype=np.int64)  # [n_free, high, tiles copied, tiles allocated fresh]

    # -- placement ------------------------------------------------------------------------------------

    @property
    def tile_m(self) -> float:
        """Side of one tile in metres."""
        return self.tile_cells * self.resolution_m

    @property
    def grid(self) -> GridSpec:
        """The table grid: ``TR·T × TC·T`` cells whose corner cell ``(0, 0)`` starts at ``(x0_m, y0_m)``."""
        _, tr, tc = self.tables.shape
        return GridSpec(self.resolution_m, self.x0_m, self.y0_m, tr * self.tile_cells, tc * self.tile_cells)

    def ensure_contains(self, xy_min_m: ArrayLike, xy_max_m: ArrayLike) -> bool:
        """Grow the tables (whole tiles, at least ``grow_m`` on a side that needs it) to hold a box.

        Returns whether they grew. Every map keeps its tiles; only the tables are re-embedded.
        """
        lo = np.asarray(xy_min_m, dtype=np.float64).reshape(2)
        hi = np.asarray(xy_max_m, dtype=np.float64).reshape(2)
        _, n_tr, n_tc = self.tables.shape
        tm = self.tile_m
        need_left = int(math.ceil((self.x0_m - lo[0]) / tm)) if lo[0] < self.x0_m else 0
        need_down = int(math.ceil((self.y0_m - lo[1]) / tm)) if lo[1] < self.y0_m else 0
        right_edge = self.x0_m + n_tc * tm
        top_edge = self.y0_m + n_tr * tm
        need_right = int(math.floor((hi[0] - right_edge) / tm)) + 1 if hi[0] >= right_edge else 0
        need_up = int(math.floor((hi[1] - top_edge) / tm)) + 1 if hi[1] >= top_edge else 0
        if not (need_left or need_down or need_right or need_up):
            return False
        g = self.grow_tiles
        left, down = (max(need_left, g) if need_left else 0), (max(need_down, g) if need_down else 0)
        right, up = (max(need_right, g) if need_right else 0), (max(need_up, g) if need_up else 0)
        new = np.full((self.n, n_tr + down + up, n_tc + left + right), -1, dtype=np.int32)
        new[:, down : down + n_tr, left : left + n_tc] = self.tables
        self.tables = new
        self.x0_m -= left * tm
        self.y0_m -= down * tm
        return True

    def _reserve(self, extra: int) -> None:
        """Make room in the pool for ``extra`` more tiles (capacity doubles; only used slots are copied)."""
        n_free, high = int(self._state[0]), int(self._state[1])
        cap = len(self.refcount)
        if cap - high + n_free >= extra:
            return
        new_cap = max(2 * cap, high + extra + 64)
        t = self.tile_cells
        layers = [("field", np.float32), ("hits", np.uint16), ("misses", np.uint16), ("stamp", np.int32)]
        for name, dtype in layers + ([("low", np.uint16)] if self.heights else []):
            arr = np.empty((new_cap, t, t), dtype=dtype)
            arr[:high] = getattr(self, name)[:high]
            setattr(self, name, arr)
        rc = np.zeros(new_cap, dtype=np.int32)
        rc[:high] = self.refcount[:high]
        fr = np.zeros(new_cap, dtype=np.int32)
        fr[:n_free] = self.free[:n_free]
        self.refcount, self.free = rc, fr

    # -- write ----------------------------------------------------------------------------------------

    def write(self, poses: ArrayLike, origin_body_m: ArrayLike, ends_body_m: ArrayLike, hits_body_m: ArrayLike,
              owner: ArrayLike | None = None, origin_height_m: float | None = None,
              ends_height_m: ArrayLike | None = None) -> None:
        """Write one scan into every map, map ``i`` at ``poses[i]``: misses along the beams, then the hits.

        Parameters
        ----------
        poses : (M, 3) array_like of float
            Body poses ``[x_m, y_m, yaw_rad]`` in the map frame, one per map written.
        origin_body_m : (2,) array_like of float
            The lidar position in the body frame.
        ends_body_m : (V, 2) array_like of float
            Beam ends in the body frame: hits, and the clearing points of no-return beams.
        hits_body_m : (H, 2) array_like of float
            The end points that hit something, body frame.
        owner : (M,) array_like of int, optional
            The maps written (distinct), pose ``k`` into map ``owner[k]``; default every map (``M = N``).
        origin_height_m : float, optional
            The lidar's height above the ground; needed, with ``ends_height_m``, by maps that keep heights.
        ends_height_m : (V,) array_like of float, optional
            The height above the ground of each beam end. Each crossed cell keeps the lowest height at which
            a beam crossed it (the beam's height linear from the lidar to its end, in mm).
        """
        own = np.arange(self.n, dtype=np.int64) if owner is None else np.asarray(owner, dtype=np.int64).reshape(-1)
        if len(np.unique(own)) != len(own) or (len(own) and (own.min() < 0 or own.max() >= self.n)):
            raise ValueError(f"TiledMaps.write: owner must hold distinct maps in [0, {self.n}), got {own.tolist()}")
        p = np.asarray(poses, dtype=np.float64).reshape(len(own), 3)
        o = np.asarray(origin_body_m, dtype=np.float64).reshape(1, 2)
        ends = np.asarray(ends_body_m, dtype=np.float64).reshape(-1, 2)
        hits = np.asarray(hits_body_m, dtype=np.float64).reshape(-1, 2)
        if self.heights:
            if origin_height_m is None or ends_height_m is None:
                raise ValueError("TiledMaps.write: maps that keep heights need origin_height_m and ends_height_m")
            z0_mm = 1000.0 * float(origin_height_m)
            end_z_mm = 1000.0 * np.asarray(ends_height_m, dtype=np.float64).reshape(-1)
            if len(end_z_mm) != len(ends) or not (np.isfinite(z0_mm) and np.isfinite(end_z_mm).all()):
                raise ValueError(f"TiledMaps.write: ends_height_m must hold {len(ends)} finite heights, one per end")
        else:
            z0_mm, end_z_mm = 0.0, np.zeros(0)
        c, s = np.cos(p[:, 2])[:, None], np.sin(p[:, 2])[:, None]

        def world(b: F64) -> F64:
            return np.stack([p[:, 0:1] + c * b[:, 0] - s * b[:, 1], p[:, 1:2] + s * b[:, 0] + c * b[:, 1]], axis=-1)

        w_o, w_e, w_h = world(o), world(ends), world(hits)  # (N, 1|V|H, 2)
        allpts = np.concatenate([w_o, w_e, w_h], axis=1)
        pad = (self._splat_cells + 1) * self.resolution_m  # the discs of new hit cells
        flat = np.concatenate([w_o.reshape(-1, 2), w_e.reshape(-1, 2), w_h.reshape(-1, 2) - pad, w_h.reshape(-1, 2) + pad])
        self.ensure_contains(flat.min(axis=0), flat.max(axis=0))
        grid = self.grid
        cells = grid.world_to_cell(allpts)  # (N, 1 + V + H, 2)
        v = len(ends)
        args = (own, np.ascontiguousarray(cells[:, 0, :]), np.ascontiguousarray(cells[:, 1 : 1 + v, 0]),
                np.ascontiguousarray(cells[:, 1 : 1 + v, 1]), np.ascontiguousarray(cells[:, 1 + v :, 0]),
                np.ascontiguousarray(cells[:, 1 + v :, 1]), self._sp_dr, self._sp_dc, self._sp_val, self._ratio,
                self.miss_margin_cells, np.int32(self._writes if self.per_scan else -1), z0_mm,
                np.ascontiguousarray(end_z_mm))
        if self.parallel_writes and len(own) > 1:
            self._write_in_parallel(*args)
        else:
            lo = (cells.min(axis=1) - self._splat_cells) >> self.shift
            hi = (cells.max(axis=1) + self._splat_cells) >> self.shift
            self._reserve(int(np.prod(hi - lo + 1, axis=1).sum()))  # a bound on the tiles this write allocates
            _write(self.tables, self.field, self.hits, self.misses, self.stamp, self.low, self.refcount, self.free, self._state,
                   np.float32(self.floor), self.shift, *args)
        self._writes += 1

    def _write_in_parallel(self, own: I64, origin_rc: I64, end_r: I64, end_c: I64, hit_r: I64, hit_c: I64,
                           *rest: object) -> None:
        """:meth:`write` with the maps written at once (numba threads), each allocating from its own slots.

        First the tiles each write may touch are marked (:func:`_mark_tiles`, a superset); those that it
        would have to allocate (unknown) or copy (shared) are counted, and each map gets that many slots
        of the pool. The maps are then written in parallel: none writes a shared tile in place (each
        copies it), none lowers a reference count. After, the counts of the tiles that tables left are
        lowered, and the slots left unused, the orphaned sources and the sentinel go back on the free
        list (each copy leaves its source's id in the place it popped its slot from). The cells are the
        same as :func:`_write`'s one map after the other; only tile ids differ.
        """
        m = len(own)
        _, n_tr, n_tc = self.tables.shape
        step = 8
        reach = self._splat_cells + step // 2 + 2  # the samples' gaps, rounding, and the field's discs
        mark = np.zeros((m, n_tr, n_tc), dtype=np.uint8)
        _mark_tiles(origin_rc, end_r, end_c, hit_r, hit_c, self.shift, n_tr, n_tc, step, reach, mark)
        quota = np.zeros(m, dtype=np.int64)
        _quota(self.tables, own, self.refcount, mark, quota)
        total = int(quota.sum())
        self._reserve(total + 1)
        n_free, high = int(self._state[0]), int(self._state[1])
        take = min(n_free, total + 1)  # recycled slots first, as _alloc takes them; one more: the sentinel
        ids = np.concatenate([self.free[n_free - take : n_free][::-1], np.arange(high, high + total + 1 - take)])
        sentinel = int(ids[-1])
        self._state[0] = n_free - take
        # the j-th tile each map allocates gets the (j·M + k)-th id: the ids used stay the lowest, so that
        # the pool's high-water mark grows by what the writes use, not by what they might have
        who = np.repeat(np.arange(m), quota)
        nth = np.arange(total) - np.repeat(np.cumsum(quota) - quota, quota)
        pair_id = np.empty(total, dtype=np.int64)
        pair_id[np.lexsort((who, nth))] = ids[:total]
        bounds = np.zeros(m + 1, dtype=np.int64)
        bounds[1:] = np.cumsum(quota + 1)
        slots = np.empty(int(bounds[-1]), dtype=np.int32)
        slots[bounds[1:] - 1] = sentinel
        pos = bounds[who] + quota[who] - 1 - nth  # _alloc pops a map's slots from the end
        slots[pos] = pair_id
        pstate = np.zeros((m, 4), dtype=np.int64)
        pstate[:, 0] = quota
        pstate[:, 1] = -1
        _write_parallel(self.tables, self.field, self.hits, self.misses, self.stamp, self.low, self.refcount, slots, bounds, pstate,
                        np.float32(self.floor), self.shift, own, origin_rc, end_r, end_c, hit_r, hit_c, *rest)
        if (pstate[:, 1] == -2).any():
            raise RuntimeError("TiledMaps.write: a parallel write needed more tiles than were marked (a bug)")
        self._state[2] += int(pstate[:, 2].sum())
        self._state[3] += int(pstate[:, 3].sum())
        used = nth < (quota - pstate[:, 0])[who]
        marks = slots[pos[used]]  # where each used slot was popped: -(source + 2) for a copy, the id if fresh
        left = (-marks[marks <= -2] - 2).astype(np.int64)  # the tiles the writes copied away from
        np.subtract.at(self.refcount, left, 1)
        orphans = np.unique(left[self.refcount[left] == 0])
        top = int(pair_id[used].max()) + 1 if used.any() else 0
        new_high = max(high, top)  # never-used slots above the last one used are simply not taken
        unused = np.concatenate([pair_id[~used], [sentinel]])
        back = np.concatenate([unused[unused < new_high].astype(np.int32), orphans.astype(np.int32)])
        self._state[1] = new_high
        n_free = int(self._state[0])
        self.free[n_free : n_free + len(back)] = back  # distinct slots under high: they fit
        self._state[0] = n_free + len(back)

    # -- resample -------------------------------------------------------------------------------------

    def resample(self, idx: ArrayLike) -> None:
        """Map ``j`` becomes a copy of map ``idx[j]``: tables copied, references recounted, no cell copied.

        Tiles no table holds any more are recycled.
        """
        ix = np.asarray(idx, dtype=np.int64).reshape(-1)
        if len(ix) != self.n or (len(ix) and (ix.min() < 0 or ix.max() >= self.n)):
            raise ValueError(f"TiledMaps.resample: need {self.n} indices in [0, {self.n}), got {ix.tolist()}")
        self.tables = self.tables[ix]
        self._recount()

    def _recount(self) -> None:
        high = int(self._state[1])
        t = self.tables[self.tables >= 0]
        counts = np.bincount(t, minlength=high).astype(np.int32)
        self.refcount[:high] = counts
        free = np.flatnonzero(counts == 0).astype(np.int32)
        self.free[: len(free)] = free[::-1]  # lowest ids popped first
        self._state[0] = len(free)

    # -- read -----------------------------------------------------------------------------------------

    def _points(self, points_body_m: ArrayLike) -> tuple[F64, F64]:
        pts = np.asarray(points_body_m, dtype=np.float64).reshape(-1, 2)
        return np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])

    def score(self, poses: ArrayLike, points_body_m: ArrayLike, owner: ArrayLike | None = None) -> F64:
        """Scan log-likelihood (sum of the field, bilinear) of the points at each pose, on its map.

        Parameters
        ----------
        poses : (M, 3) array_like of float
            Poses ``[x_m, y_m, yaw_rad]``, map frame.
        points_body_m : (B, 2) array_like of float
            End points in the body frame.
        owner : (M,) array_like of int, optional
            The map each pose is read on; default ``0 … N-1`` (``M = N``, pose ``i`` on map ``i``).

        Returns
        -------
        (M,) ndarray of float64
        """
        p = np.ascontiguousarray(np.asarray(poses, dtype=np.float64).reshape(-1, 3))
        own = np.arange(self.n, dtype=np.int64) if owner is None else np.asarray(owner, dtype=np.int64).reshape(-1)
        if len(own) != len(p) or (len(own) and (own.min() < 0 or own.max() >= self.n)):
            raise ValueError("TiledMaps.score: owner must give one map in [0, N) per pose")
        bx, by = self._points(points_body_m)
        out = np.empty(len(p), dtype=np.float64)
        _score_particles(p, np.ascontiguousarray(own), bx, by, self.tables, self.field, self.x0_m, self.y0_m,
                         1.0 / self.resolution_m, self.floor, self.shift, out)
        return out

    def probe(self, pose: ArrayLike, points_body_m: ArrayLike, i: int, margin_cells: int = 1,
              heights_m: ArrayLike | None = None) -> tuple[NDArray[np.bool_], F64]:
        """What map ``i`` knows where each end point falls at ``pose``, in one pass.

        Parameters
        ----------
        pose : (3,) array_like of float
        points_body_m : (H, 2) array_like of float
        i : int
        margin_cells : int
            How near a reached cell a point must fall to be known: 1 (default) within one cell (3 × 3),
            0 in a reached cell itself.
        heights_m : (H,) array_like of float, optional
            The points' heights above the ground, for maps that keep heights: a cell that beams only crossed
            above a point's height is not known to it (a beam that passed over an obstacle says nothing
            about its top, where the point may lie). A hit cell is known at any height.

        Returns
        -------
        known : (H,) ndarray of bool
            Whether the point falls within ``margin_cells`` of a cell that was hit or crossed by a beam; the
            rest lie where the map knows nothing (it counts misses only where the writes trace them).
        field : (H,) ndarray of float64
            The field ``−½ (min(d, d_max) / σ)²`` in the point's cell (nearest cell); the floor where the
            map knows nothing.
        """
        p = np.asarray(pose, dtype=np.float64).reshape(3)
        if not 0 <= i < self.n:
            raise ValueError(f"TiledMaps.probe: map {i} not in [0, {self.n})")
        if not (isinstance(margin_cells, (int, np.integer)) and margin_cells >= 0):
            raise ValueError(f"TiledMaps.probe: margin_cells must be a non-negative integer, got {margin_cells!r}")
        bx, by = self._points(points_body_m)
        bz_mm = np.zeros(0)
        if heights_m is not None:
            if not self.heights:
                raise ValueError("TiledMaps.probe: heights_m given, but these maps keep no heights (heights=False)")
            bz_mm = 1000.0 * np.asarray(heights_m, dtype=np.float64).reshape(-1)
            if len(bz_mm) != len(bx):
                raise ValueError(f"TiledMaps.probe: {len(bz_mm)} heights for {len(bx)} points")
        known = np.zeros(len(bx), dtype=np.bool_)
        fld = np.empty(len(bx), dtype=np.float64)
        _probe_points(float(p[0]), float(p[1]), float(p[2]), bx, by, self.tables, int(i), self.hits, self.misses,
                      self.low, np.ascontiguousarray(bz_mm), self.field, self.x0_m, self.y0_m, 1.0 / self.resolution_m, self.floor, self.shift, int(margin_cells),
                      known, fld)
        return known, fld

    def known(self, pose: ArrayLike, points_body_m: ArrayLike, i: int, margin_cells: int = 1,
              heights_m: ArrayLike | None = None) -> NDArray[np.bool_]:
        """``(H,)`` bool: the ``known`` half of :meth:`probe`."""
        return self.probe(pose, points_body_m, i, margin_cells, heights_m)[0]

    def climb(self, poses: ArrayLike, points_body_m: ArrayLike, xy_step_m: float = 0.05, yaw_step_rad: float = 0.02,
              n_halvings: int = 4, max_iters: int = 40, prior: ArrayLike | None = None,
              prior_sigma: ArrayLike | None = None, prior_weight: float = 1.0, outlier_rate: float = 0.01,
              volume: float = 1.0, box_xy_m: float = 0.0, box_yaw_rad: float = 0.0) -> tuple[F64, F64]:
        """GMapping's hill climb of every pose ``(N, 3)`` on its own map (as :func:`pfslam.frontend.scanmatch.refine_poses`).

        Parameters
        ----------
        poses : (N, 3) array_like of float
            Where each particle's climb starts.
        points_body_m : (H, 2) array_like of float
        xy_step_m, yaw_step_rad, n_halvings, max_iters
            The climb: first steps, how often they halve, most steps.
        prior : (N, 3) array_like of float, optional
            Each particle's predicted pose. Given, the climb goes up the score plus ``prior_weight`` times the
            robust motion prior about it (:func:`pfslam.rbpf.robust_motion_log_prior` with ``prior_sigma``,
            ``outlier_rate``, ``volume``): a posterior mode, so that where the scan does not constrain the
            pose (along a corridor) the odometry holds it. Without it, the likelihood's mode.
        prior_sigma : (3,) array_like of float
            Body-frame ``[σx_m, σy_m, σyaw_rad]``; needed with ``prior``.
        prior_weight : float
            Scales the prior against the score: the climb's points per point of the weights when the climb
            scores more points than the sensor model counts as independent.
        box_xy_m, box_yaw_rad : float
            When positive, no step takes a pose farther than this from its start (each of x, y; the heading):
            the climb refines within a box and cannot wander to a far mode. 0: unbounded.

        Returns
        -------
        poses : (N, 3) ndarray of float64
        log_likelihood : (N,) ndarray of float64
            The score (without the prior) at each end.
        """
        p = np.ascontiguousarray(np.asarray(poses, dtype=np.float64).reshape(self.n, 3))
        bx, by = self._points(points_body_m)
        out = np.empty_like(p)
        ll = np.empty(self.n, dtype=np.float64)
        if prior is None:
            pr, inv_sg, w, log_eps_c, log_1m_eps = p, np.ones(3), 0.0, 0.0, 0.0
        else:
            if prior_sigma is None:
                raise ValueError("TiledMaps.climb: a prior needs prior_sigma")
            if not 0.0 < outlier_rate < 1.0 or volume <= 0 or prior_weight <= 0:
                raise ValueError("TiledMaps.climb: outlier_rate in (0, 1), volume > 0 and prior_weight > 0 needed")
            pr = np.ascontiguousarray(np.asarray(prior, dtype=np.float64).reshape(self.n, 3))
            inv_sg = 1.0 / np.maximum(np.asarray(prior_sigma, dtype=np.float64).reshape(3), 1e-9)
            w = float(prior_weight)
            log_1m_eps, log_eps_c = robust_prior_log_terms(prior_sigma, outlier_rate, volume)
        _climb_particles(p, bx, by, self.tables, self.field, self.x0_m, self.y0_m, 1.0 / self.resolution_m,
                         self.floor, self.shift, float(xy_step_m), float(yaw_step_rad), int(n_halvings),
                         int(max_iters), pr, inv_sg, w, log_eps_c, log_1m_eps, float(box_xy_m), float(box_yaw_rad),
                         out, ll)
        return out, ll

    def dense(self, i: int, layer: str = "hits", crop: bool = True) -> tuple[NDArray[np.generic], GridSpec]:
        """Map ``i``'s layer (``"hits"``, ``"misses"``, ``"field"``; ``"low"`` with heights) as one dense grid.

        Unknown tiles read 0 (counts), the floor (field) or 65535 (low: no crossing). ``crop``: only the box
        of known tiles. Returns the grid and its placement.
        """
        layers: dict[str, NDArray[np.generic]] = {"hits": self.hits, "misses": self.misses, "field": self.field}
        if self.heights:
            layers["low"] = self.low
        if layer not in layers:
            raise ValueError(f"TiledMaps.dense: layer must be one of {sorted(layers)}, got {layer!r}")
        src = layers[layer]
        tab = self.tables[i]
        t = self.tile_cells
        known = np.argwhere(tab >= 0)
        if crop and len(known):
            (r0, c0), (r1, c1) = known.min(axis=0), known.max(axis=0) + 1
        else:
            r0, c0, r1, c1 = 0, 0, tab.shape[0], tab.shape[1]
        fill = self.floor if layer == "field" else (_NO_CROSSING if layer == "low" else 0)
        out = np.full(((r1 - r0) * t, (c1 - c0) * t), fill, dtype=src.dtype)
        for tr, tc in known:
            if r0 <= tr < r1 and c0 <= tc < c1:
                out[(tr - r0) * t : (tr - r0 + 1) * t, (tc - c0) * t : (tc - c0 + 1) * t] = src[tab[tr, tc]]
        spec = GridSpec(self.resolution_m, float(self.x0_m + c0 * self.tile_m), float(self.y0_m + r0 * self.tile_m),
                        max(out.shape[0], 1), max(out.shape[1], 1))
        return out, spec

    def stats(self) -> TileStats:
        """Tiles live, shared, free, the pool's high-water mark and the bytes per particle."""
        n_free, high = int(self._state[0]), int(self._state[1])
        rc = self.refcount[:high]
        t = self.tile_cells
        tile_bytes = t * t * (4 + 2 + 2 + 4 + (2 if self.heights else 0))
        live = int(np.count_nonzero(rc > 0))
        table_bytes = int(self.tables.nbytes)
        return TileStats(
            tiles_live=live, tiles_shared=int(np.count_nonzero(rc > 1)), tiles_free=n_free, tiles_high=high,
            tile_bytes=tile_bytes, table_bytes=table_bytes,
            bytes_per_particle=(live * tile_bytes + table_bytes) / self.n,
            entries_per_particle=float(np.count_nonzero(self.tables >= 0)) / self.n,
            tiles_copied=int(self._state[2]), tiles_fresh=int(self._state[3]),
        )  # fmt: skip
