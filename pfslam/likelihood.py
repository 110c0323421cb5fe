"""The update step: map correlation of a scan for every particle, and log-space weights.

The correlation of particle ``i`` is the number of scan end points that fall on occupied cells of
the map when the scan is placed at the particle's pose (the study's ``corr``). Two implementations
compute exactly the same integers:

* :func:`map_correlation_reference` — pure NumPy, broadcast over particles × points (in chunks);
* :func:`map_correlation` — a numba kernel, parallel over blocks of particles.

Both first bring everything into *cell units* with the same NumPy code (:func:`_cell_units`), as
float32: point ``[x, y] / res`` in the body frame, particle ``[(x - x_min) / res, (y - y_min) / res]``,
and ``cos``, ``sin`` of each particle's yaw (float32 lets the kernel run 8 lanes wide; its round-off
is below 1e-3 cell on maps up to 8000 cells across). Then, in float32, with the same operations in
the same order,

``colf = u + (c·bx - s·by)``, ``rowf = v + (s·bx + c·by)``,

a point counts when ``0 <= colf < cols`` and ``0 <= rowf < rows`` (half-open, as
:class:`~pfslam.grid.GridSpec`), on cell ``(int(rowf), int(colf))`` (truncation = floor there);
other points read an extra always-0 cell at the end of the flattened map (:func:`padded_map`).
The numba kernel is compiled without floating-point contraction or reassociation (no FMA), so it
rounds every operation exactly as NumPy does and the two agree bit for bit, cell borders included.

Weights live in log space: :func:`update_log_weights` is the study's ``alpha <- alpha · softmax(corr)``
with an optional temperature, normalised with log-sum-exp, so that correlations in the thousands can
neither overflow nor leave every weight zero.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .grid import GridSpec

if TYPE_CHECKING:
    from .config import WeightingConfig
    from .mapping import LogOddsMap

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]
I64 = NDArray[np.int64]
U8 = NDArray[np.uint8]

# fastmath flags that keep every float operation IEEE-exact (no 'contract' → no FMA, no 'reassoc',
# no 'nnan'/'ninf' → NaN points are still refused by the bounds test). The kernel is a gather over
# the map; measured, full fastmath=True is no faster and breaks exactness (FMA).
_EXACT_FASTMATH = {"nsz", "arcp"}

_REFERENCE_CHUNK = 128  # particles per NumPy chunk: bounds the temporaries to a few MB


def _cell_units(points_body: ArrayLike, poses: ArrayLike, spec: GridSpec) -> tuple[F32, F32, F32, F32, F32, F32]:
    """``(u, v, c, s, bx, by)`` as float32: particles and points in cell units (shared by both paths)."""
    pts = np.asarray(points_body, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] < 2:
        raise ValueError(f"points_body must have shape (B, 2), got {pts.shape}")
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3), got {p.shape}")
    res = spec.resolution_m
    u = ((p[:, 0] - spec.x_min_m) / res).astype(np.float32)
    v = ((p[:, 1] - spec.y_min_m) / res).astype(np.float32)
    c = np.cos(p[:, 2]).astype(np.float32)
    s = np.sin(p[:, 2]).astype(np.float32)
    bx = (pts[:, 0] / res).astype(np.float32)
    by = (pts[:, 1] / res).astype(np.float32)
    return u, v, c, s, bx, by


def padded_map(occupied: ArrayLike, spec: GridSpec) -> U8:
    """The occupied map as the kernel reads it: ``(R·C + 1,)`` uint8, row-major, one extra 0 cell.

    Points off the map are sent to the extra cell, which keeps the kernel free of branches. Keep a
    buffer like this up to date (as :func:`pfslam.run` does) to call :func:`map_correlation` with no copy.

    Parameters
    ----------
    occupied : (R, C) array_like of bool or uint8 (0/1), or an already padded ``(R·C + 1,)`` uint8 array
    spec : GridSpec

    Returns
    -------
    (R·C + 1,) ndarray of uint8
    """
    occ = np.asarray(occupied)
    n = spec.rows * spec.cols
    if n + 1 > np.iinfo(np.int32).max:
        raise ValueError(f"map of {spec.shape} cells is too large for the correlation kernel")
    if occ.ndim == 1 and occ.shape == (n + 1,) and occ.dtype == np.uint8 and occ.flags.c_contiguous:
        if occ[n] != 0:
            raise ValueError("padded occupied map: the extra last cell must be 0")
        return occ
    if occ.shape != spec.shape:
        raise ValueError(f"occupied map has shape {occ.shape}, the grid says {spec.shape}")
    if occ.dtype != np.bool_ and occ.dtype != np.uint8:
        raise ValueError(f"occupied map must be bool or uint8 (0/1), got {occ.dtype}")
    out = np.zeros(n + 1, dtype=np.uint8)
    out[:n] = occ.reshape(-1) != 0
    return out


def map_correlation_reference(points_body: ArrayLike, poses: ArrayLike, occupied: ArrayLike, spec: GridSpec) -> I64:
    """Map correlation in pure NumPy: end points on occupied cells, for every particle.

    Parameters
    ----------
    points_body : (B, 2) array_like of float
        Scan end points ``[x_m, y_m]`` in the body frame (valid beams only).
    poses : (N, 3) array_like of float
        Particles ``[x_m, y_m, yaw_rad]`` in the map frame.
    occupied : (R, C) array_like of bool or uint8 (0/1)
        Occupied cells, in the convention of ``spec`` (row from y, column from x); or the padded
        buffer of :func:`padded_map`.
    spec : GridSpec
        Placement of the map.

    Returns
    -------
    (N,) ndarray of int64
        Count of end points on occupied cells; points off the map count 0.

    Examples
    --------
    >>> spec = GridSpec(1.0, 0.0, 0.0, 3, 3)
    >>> occ = np.zeros((3, 3), bool); occ[1, 2] = True
    >>> map_correlation_reference([[1.0, 0.0], [9.0, 0.0]], [[1.5, 1.5, 0.0], [1.5, 1.5, np.pi]], occ, spec).tolist()
    [1, 0]
    """
    flat = padded_map(occupied, spec)
    u, v, c, s, bx, by = _cell_units(points_body, poses, spec)
    rows, cols = spec.rows, spec.cols
    out = np.zeros(len(u), dtype=np.int64)
    for a in range(0, len(u), _REFERENCE_CHUNK):
        b = a + _REFERENCE_CHUNK
        # float32 throughout, the same operations in the same order as the kernel
        with np.errstate(invalid="ignore"):  # NaN / inf points: NaN here, refused by the bounds test
            colf = u[a:b, None] + (c[a:b, None] * bx[None, :] - s[a:b, None] * by[None, :])
            rowf = v[a:b, None] + (s[a:b, None] * bx[None, :] + c[a:b, None] * by[None, :])
        inside = (colf >= 0.0) & (colf < cols) & (rowf >= 0.0) & (rowf < rows)
        idx = np.full(colf.shape, rows * cols, dtype=np.int64)
        idx[inside] = rowf[inside].astype(np.int64) * cols + colf[inside].astype(np.int64)
        out[a:b] = flat[idx].sum(axis=1, dtype=np.int64)
    return out


_BLOCK = 256  # particles per block of the kernel: its index buffer and counts stay in L1


@numba.njit(fastmath=_EXACT_FASTMATH, cache=True)
def _correlation_block(u, v, c, s, bx, by, flat, rows, cols, out):  # pragma: no cover - compiled
    # One point at a time for all the block's particles: the first inner loop (the float32 placement
    # and the bounds test) runs over contiguous particle arrays and vectorises, the second gathers.
    n = u.shape[0]
    m = bx.shape[0]
    off_map = rows * cols  # the extra 0 cell
    fr = np.float32(rows)
    fc = np.float32(cols)
    zero = np.float32(0.0)
    idx = np.empty(n, dtype=np.int32)
    total = np.zeros(n, dtype=np.int32)  # at most m <= 2**31 points
    for j in range(m):
        bxj = bx[j]
        byj = by[j]
        for i in range(n):
            colf = u[i] + (c[i] * bxj - s[i] * byj)
            rowf = v[i] + (s[i] * bxj + c[i] * byj)
            inside = (colf >= zero) & (colf < fc) & (rowf >= zero) & (rowf < fr)
            idx[i] = np.int32(rowf) * cols + np.int32(colf) if inside else off_map
        for i in range(n):
            total[i] += flat[idx[i]]
    for i in range(n):
        out[i] = total[i]


@numba.njit(parallel=True, fastmath=_EXACT_FASTMATH, cache=True)
def _correlation_kernel(u, v, c, s, bx, by, flat, rows, cols, out):  # pragma: no cover - compiled
    # Blocks of particles in parallel. Measured on three of data_1's scans (1,078 points, 2,000
    # particles, 801 × 1201 cells, one thread, medians of 15 rounds): 1.65 × the throughput of a loop
    # over points inside a loop over particles. The same loops written inline here, indexing the block
    # from i0, were 3 × slower than that loop (they do not vectorise), hence the separate function. A
    # bit-packed map (an eighth of the bytes) was no faster: the map's size in cache does not bound it.
    n = u.shape[0]
    for b in numba.prange((n + _BLOCK - 1) // _BLOCK):
        i0 = b * _BLOCK
        i1 = min(n, i0 + _BLOCK)
        _correlation_block(u[i0:i1], v[i0:i1], c[i0:i1], s[i0:i1], bx, by, flat, rows, cols, out[i0:i1])


def map_correlation(points_body: ArrayLike, poses: ArrayLike, occupied: ArrayLike, spec: GridSpec) -> I64:
    """Map correlation with the numba kernel (parallel over blocks of particles); same result as the reference.

    Parameters
    ----------
    points_body : (B, 2) array_like of float
        Scan end points ``[x_m, y_m]`` in the body frame (valid beams only).
    poses : (N, 3) array_like of float
        Particles ``[x_m, y_m, yaw_rad]`` in the map frame.
    occupied : (R, C) array_like of bool or uint8 (0/1), or the padded buffer of :func:`padded_map`
        Occupied cells; the padded buffer is used as it is (no copy).
    spec : GridSpec

    Returns
    -------
    (N,) ndarray of int64

    Examples
    --------
    >>> spec = GridSpec(1.0, 0.0, 0.0, 3, 3)
    >>> occ = np.zeros((3, 3), np.uint8); occ[1, 2] = 1
    >>> map_correlation([[1.0, 0.0], [9.0, 0.0]], [[1.5, 1.5, 0.0], [1.5, 1.5, np.pi]], occ, spec).tolist()
    [1, 0]
    """
    flat = padded_map(occupied, spec)
    u, v, c, s, bx, by = _cell_units(points_body, poses, spec)
    out = np.empty(len(u), dtype=np.int64)
    _correlation_kernel(u, v, c, s, bx, by, flat, np.int32(spec.rows), np.int32(spec.cols), out)
    return out


def offset_grid(xy_step_m: float, xy_half: int, yaw_step_rad: float, yaw_half: int) -> F64:
    """``(M, 3)`` search offsets ``[dx_m, dy_m, dyaw_rad]`` on a regular grid, the zero offset first.

    ``M = (2·xy_half + 1)² · (2·yaw_half + 1)``. With the zero offset first, a tie keeps the particle
    where it is.

    >>> g = offset_grid(0.05, 1, 0.01, 1)
    >>> g.shape, g[0].tolist()
    ((27, 3), [0.0, 0.0, 0.0])
    """
    if xy_half < 0 or yaw_half < 0 or xy_step_m < 0 or yaw_step_rad < 0:
        raise ValueError("offset_grid: steps and half-widths must be non-negative")
    k = np.arange(-xy_half, xy_half + 1) * xy_step_m
    a = np.arange(-yaw_half, yaw_half + 1) * yaw_step_rad
    g = np.stack(np.meshgrid(k, k, a, indexing="ij"), axis=-1).reshape(-1, 3)
    zero = np.flatnonzero(np.all(g == 0.0, axis=1))[0]
    return np.concatenate([g[zero : zero + 1], np.delete(g, zero, axis=0)])


def search_correlation(
    points_body: ArrayLike,
    poses: ArrayLike,
    occupied: ArrayLike,
    spec: GridSpec,
    offsets: ArrayLike,
    reference: bool = False,
) -> tuple[I64, F64]:
    """The course-style search: the best correlation over a grid of offsets around each particle.

    Parameters
    ----------
    points_body : (B, 2) array_like of float
        Scan end points in the body frame.
    poses : (N, 3) array_like of float
        Particles in the map frame.
    occupied : (R, C) array_like of bool or uint8
    spec : GridSpec
    offsets : (M, 3) array_like of float
        ``[dx_m, dy_m, dyaw_rad]`` added to each particle (map frame), e.g. :func:`offset_grid`.
    reference : bool
        Use the NumPy reference instead of the kernel.

    Returns
    -------
    best_corr : (N,) ndarray of int64
        The highest correlation over the offsets (the first one on ties).
    best_offset : (N, 3) ndarray of float64
        The offset that reached it.
    """
    p = np.asarray(poses, dtype=np.float64)
    off = np.asarray(offsets, dtype=np.float64)
    if off.ndim != 2 or off.shape[1] != 3 or len(off) == 0:
        raise ValueError(f"offsets must have shape (M, 3), got {off.shape}")
    cand = (p[:, None, :] + off[None, :, :]).reshape(-1, 3)
    fn = map_correlation_reference if reference else map_correlation
    corr = fn(points_body, cand, occupied, spec).reshape(len(p), len(off))
    best = np.argmax(corr, axis=1)
    return corr[np.arange(len(p)), best], off[best]


def normalise_log_weights(log_w: ArrayLike) -> F64:
    """Log-weights shifted so that their exponentials sum to 1 (log-sum-exp).

    Parameters
    ----------
    log_w : (N,) array_like of float
        Finite log-weights (any offset).

    Returns
    -------
    (N,) ndarray of float64
        ``log_w - logsumexp(log_w)``; the largest entry is at most 0 and at least ``-log N``.

    Examples
    --------
    >>> np.exp(normalise_log_weights([1000.0, 1.0])).round(6).tolist()
    [1.0, 0.0]
    """
    lw = np.asarray(log_w, dtype=np.float64)
    if lw.ndim != 1 or len(lw) == 0:
        raise ValueError(f"log-weights must be a non-empty 1-D array, got shape {lw.shape}")
    if not np.all(np.isfinite(lw)):
        raise ValueError("log-weights contain NaN or infinite values")
    m = lw.max()
    return lw - (m + np.log(np.sum(np.exp(lw - m))))


def update_log_weights(log_w: ArrayLike, corr: ArrayLike, temperature: float = 1.0) -> F64:
    """The study's weight update ``alpha <- alpha · softmax(corr / T)``, in log space and normalised.

    Parameters
    ----------
    log_w : (N,) array_like of float
        Current log-weights.
    corr : (N,) array_like of float
        Correlation of each particle (counts of end points on occupied cells).
    temperature : float
        Softmax temperature ``T > 0``; ``1`` is the study's softmax, larger values flatten it.

    Returns
    -------
    (N,) ndarray of float64
        Normalised log-weights: never NaN, and their exponentials sum to 1.

    Examples
    --------
    >>> lw = update_log_weights(np.log([0.5, 0.5]), [5000.0, 4999.0])
    >>> np.exp(lw).round(4).tolist()
    [0.7311, 0.2689]
    """
    if not (temperature > 0) or not np.isfinite(temperature):
        raise ValueError(f"temperature must be positive and finite, got {temperature!r}")
    lw = np.asarray(log_w, dtype=np.float64)
    c = np.asarray(corr, dtype=np.float64)
    if c.shape != lw.shape:
        raise ValueError(f"corr has shape {c.shape}, log-weights {lw.shape}")
    if not np.all(np.isfinite(c)):
        raise ValueError("correlations contain NaN or infinite values")
    # softmax(c/T) = exp(c/T - logsumexp(c/T)): the constant cancels in the normalisation
    return normalise_log_weights(lw + c / temperature)


def weights_from_log(log_w: ArrayLike) -> F64:
    """Normalised weights ``(N,)`` from log-weights, summing to 1 exactly up to round-off."""
    w = np.exp(normalise_log_weights(log_w))
    return w / w.sum()


class CorrelationWeights:
    """The study's update, built from a :class:`~pfslam.config.WeightingConfig`: each particle's
    log-weight grows by the map correlation of the scan at its pose over the temperature (with
    ``search``, at the best offset around it, where the particle then moves).

    ``weigh(poses, log_w, points_body, grid_map) -> (poses, log_w, best correlation)``.
    """

    def __init__(self, config: WeightingConfig) -> None:
        self.config = config
        self.offsets = None if config.search is None else offset_grid(*config.search)

    def weigh(self, poses: F64, log_w: F64, points_body: F64, grid_map: LogOddsMap) -> tuple[F64, F64, float]:
        """``(poses (N, 3), normalised log-weights (N,), the largest correlation)`` after one scan."""
        if self.offsets is None:
            corr = map_correlation(points_body, poses, grid_map.occupied_flat, grid_map.spec)
        else:
            corr, shift = search_correlation(points_body, poses, grid_map.occupied_flat, grid_map.spec, self.offsets)
            poses = poses + shift
        return poses, update_log_weights(log_w, corr, self.config.temperature), float(np.max(corr))
