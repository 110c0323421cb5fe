"""Loop closure: submaps of old scans, a wide correlative search against them, and its acceptance.

A *submap* is the end points of a run of consecutive nodes (update poses) expressed in the frame of one
of them, its *anchor*, and rasterised into a likelihood field (:func:`submap_field`, the field of
:mod:`pfslam.frontend.scanmatch`). A loop closure matches the scan of the current node against an old submap:

* :func:`correlative_search` — the best pose of a scan on a window of poses around a guess, exact over
  a lattice of whole-cell translations (``±window_xy_m``) and yaw steps (``±window_yaw_rad``), each end
  point reading the field of the cell it falls in (nearest cell). It is a one-level branch and bound
  (as Cartographer's, with one level): the translations are split into blocks of ``block × block``
  cells, each block's score is bounded above by reading a max-pooled field (:func:`max_pool`), and
  blocks are opened best bound first until no bound beats the best score found. The result equals the
  exhaustive search of :func:`correlative_search_reference` (same best score; ties may pick another
  pose of equal score). Numba, serial.
* :func:`match_submap` — that search, then the hill climb of :func:`pfslam.frontend.scanmatch.refine_poses`
  (bilinear field, below a cell), and a score normalised to ``[0, 1]``: ``1 − ll / (B · floor)``,
  1 when every end point lies on an occupied cell, 0 when all read the floor.
* :func:`candidate_submaps` — which old submaps are near enough to try.

The loop of :func:`pfslam.slam.run` accepts a closure when the normalised score reaches a threshold,
adds it to the pose graph (:mod:`pfslam.backend.posegraph`) as a robust edge, and optimises.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import se2_compose
from ..grid import GridSpec
from ..frontend.scanmatch import field_floor, likelihood_field, refine_poses, scan_log_likelihood

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]
I64 = NDArray[np.int64]


def submap_points(node_poses: ArrayLike, anchor_pose: ArrayLike, points_body: list[F64]) -> F64:
    """End points of several nodes in the frame of an anchor pose.

    Parameters
    ----------
    node_poses : (n, 3) array_like of float
        Poses ``[x_m, y_m, yaw_rad]`` of the nodes (map frame).
    anchor_pose : (3,) array_like of float
        Pose of the submap's frame (map frame).
    points_body : list of n (B_k, 2) ndarrays of float64
        Each node's end points in its body frame.

    Returns
    -------
    (ΣB_k, 2) ndarray of float64
        ``[x_m, y_m]`` in the anchor frame.

    Examples
    --------
    >>> submap_points([[1.0, 0.0, np.pi / 2]], [1.0, 0.0, 0.0], [np.array([[2.0, 0.0]])]).round(6).tolist()
    [[0.0, 2.0]]
    """
    p = np.asarray(node_poses, dtype=np.float64).reshape(-1, 3)
    if len(p) != len(points_body):
        raise ValueError(f"submap_points: {len(p)} poses but {len(points_body)} point sets")
    a = np.asarray(anchor_pose, dtype=np.float64).reshape(3)
    ca, sa = math.cos(a[2]), math.sin(a[2])
    out = []
    for pose, pts in zip(p, points_body):
        # pose in the anchor frame, then the points
        dx, dy = pose[0] - a[0], pose[1] - a[1]
        rx, ry = ca * dx + sa * dy, -sa * dx + ca * dy
        yaw = pose[2] - a[2]
        c, s = math.cos(yaw), math.sin(yaw)
        q = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        out.append(np.stack([rx + c * q[:, 0] - s * q[:, 1], ry + s * q[:, 0] + c * q[:, 1]], axis=-1))
    return np.concatenate(out) if out else np.zeros((0, 2))


def submap_field(
    points_xy_m: ArrayLike, resolution_m: float, sigma_m: float, max_dist_m: float, margin_m: float
) -> tuple[F32, GridSpec]:
    """Likelihood field of a submap: cells holding at least one end point are occupied.

    Parameters
    ----------
    points_xy_m : (P, 2) array_like of float
        End points in the submap frame (:func:`submap_points`), at least one.
    resolution_m, sigma_m, max_dist_m : float
        Cell size and the field of :func:`pfslam.frontend.scanmatch.likelihood_field`.
    margin_m : float
        Free border around the points (so that a scan matched near the edge still reads the field).

    Returns
    -------
    field : (R, C) ndarray of float32
    grid : GridSpec
        Its placement in the submap frame.
    """
    pts = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
    if len(pts) == 0:
        raise ValueError("submap_field: a submap needs at least one end point")
    grid = GridSpec.covering(resolution_m, pts.min(axis=0), pts.max(axis=0), margin_m)
    cells = grid.world_to_cell(pts)
    occ = np.zeros(grid.shape, dtype=bool)
    occ[cells[:, 0], cells[:, 1]] = True
    return likelihood_field(occ, resolution_m, sigma_m, max_dist_m), grid


def max_pool(field: ArrayLike, block: int, floor: float) -> F32:
    """Upper bounds for a block of translations: ``out[r + block − 1, c + block − 1] = max field[r:r+block, c:c+block]``.

    Cells off the field count as ``floor``; ``out`` has shape ``(R + block − 1, C + block − 1)``, so
    that ``r`` runs from ``−(block − 1)`` to ``R − 1``.

    >>> max_pool(np.array([[0.0, -2.0, -3.0]], np.float32), 2, -9.0).tolist()
    [[0.0, 0.0, -2.0, -3.0], [0.0, 0.0, -2.0, -3.0]]
    """
    f = np.asarray(field, dtype=np.float32)
    if block < 1:
        raise ValueError(f"block must be >= 1, got {block}")
    b = int(block)
    pad = np.full((f.shape[0] + 2 * (b - 1), f.shape[1] + 2 * (b - 1)), np.float32(floor), dtype=np.float32)
    pad[b - 1 : b - 1 + f.shape[0], b - 1 : b - 1 + f.shape[1]] = f
    rows = pad.shape[0] - b + 1
    cols = pad.shape[1] - b + 1
    out = pad[:rows, :].copy()
    for k in range(1, b):
        np.maximum(out, pad[k : k + rows, :], out=out)
    res = out[:, :cols].copy()
    for k in range(1, b):
        np.maximum(res, out[:, k : k + cols], out=res)
    return res


def _lattice(window_xy_m: float, window_yaw_rad: float, yaw_step_rad: float, resolution_m: float) -> tuple[int, int]:
    if not (window_xy_m >= 0 and window_yaw_rad >= 0 and yaw_step_rad > 0):
        raise ValueError("correlative search: windows must be >= 0 and the yaw step > 0")
    return int(round(window_xy_m / resolution_m)), int(round(window_yaw_rad / yaw_step_rad))


def _point_cells(points_body: F64, guess: F64, yaws: F64, grid: GridSpec) -> tuple[I64, I64]:
    """Cells ``(Y, B)`` (rows, cols) of the end points at the guess position and each yaw."""
    c, s = np.cos(yaws)[:, None], np.sin(yaws)[:, None]
    wx = guess[0] + c * points_body[:, 0] - s * points_body[:, 1]
    wy = guess[1] + s * points_body[:, 0] + c * points_body[:, 1]
    inv = 1.0 / grid.resolution_m
    cols = np.floor((wx - grid.x_min_m) * inv).astype(np.int64)
    rows = np.floor((wy - grid.y_min_m) * inv).astype(np.int64)
    return rows, cols


def correlative_search_reference(
    field: ArrayLike,
    grid: GridSpec,
    floor: float,
    points_body: ArrayLike,
    guess: ArrayLike,
    window_xy_m: float,
    window_yaw_rad: float,
    yaw_step_rad: float,
) -> tuple[F64, float]:
    """Exhaustive :func:`correlative_search` (NumPy; for tests): every lattice pose is scored.

    Ties go to the first pose in the order (yaw step, row offset, column offset), each from its lowest.
    """
    f = np.asarray(field, dtype=np.float64)
    pts = np.asarray(points_body, dtype=np.float64).reshape(-1, 2)
    g = np.asarray(guess, dtype=np.float64).reshape(3)
    n, na = _lattice(window_xy_m, window_yaw_rad, yaw_step_rad, grid.resolution_m)
    ka = np.arange(-na, na + 1)
    rows, cols = _point_cells(pts, g, g[2] + ka * yaw_step_rad, grid)
    off = np.arange(-n, n + 1)
    best, arg = -math.inf, (0, 0, 0)
    for a in range(len(ka)):
        r = rows[a][None, None, :] + off[:, None, None]
        c = cols[a][None, None, :] + off[None, :, None]
        inside = (r >= 0) & (r < grid.rows) & (c >= 0) & (c < grid.cols)
        v = np.where(inside, f[np.clip(r, 0, grid.rows - 1), np.clip(c, 0, grid.cols - 1)], floor).sum(axis=2)
        k = int(np.argmax(v))
        if v.flat[k] > best:
            best, arg = float(v.flat[k]), (a, k // len(off), k % len(off))
    a, dr, dc = arg
    pose = np.array([g[0] + off[dc] * grid.resolution_m, g[1] + off[dr] * grid.resolution_m, g[2] + ka[a] * yaw_step_rad])
    return pose, best


@numba.njit(cache=True)
def _block_bounds(pooled, rows, cols, n, block, floor):  # pragma: no cover - compiled
    ny, nb = rows.shape[0], rows.shape[1]
    nblk = (2 * n + block) // block  # blocks of offsets -n .. n
    pr, pc = pooled.shape
    out = np.empty((ny, nblk, nblk))
    for a in range(ny):
        for br in range(nblk):
            dr = -n + br * block
            for bc in range(nblk):
                dc = -n + bc * block
                s = 0.0
                for j in range(nb):
                    r = rows[a, j] + dr + block - 1
                    c = cols[a, j] + dc + block - 1
                    if 0 <= r < pr and 0 <= c < pc:
                        s += pooled[r, c]
                    else:
                        s += floor
                out[a, br, bc] = s
    return out


@numba.njit(cache=True)
def _open_blocks(field, rows, cols, n, block, floor, bounds, order):  # pragma: no cover - compiled
    fr, fc = field.shape
    nb = rows.shape[1]
    nblk = bounds.shape[1]
    best = -np.inf
    ba, bdr, bdc = 0, 0, 0
    opened = 0
    for idx in order:
        a = idx // (nblk * nblk)
        rest = idx % (nblk * nblk)
        br = rest // nblk
        bc = rest % nblk
        if not bounds[a, br, bc] > best:
            break
        opened += 1
        for dr in range(-n + br * block, min(-n + (br + 1) * block, n + 1)):
            for dc in range(-n + bc * block, min(-n + (bc + 1) * block, n + 1)):
                s = 0.0
                for j in range(nb):
                    r = rows[a, j] + dr
                    c = cols[a, j] + dc
                    if 0 <= r < fr and 0 <= c < fc:
                        s += field[r, c]
                    else:
                        s += floor
                if s > best:
                    best, ba, bdr, bdc = s, a, dr, dc
    return best, ba, bdr, bdc, opened


def correlative_search(
    field: ArrayLike,
    grid: GridSpec,
    floor: float,
    points_body: ArrayLike,
    guess: ArrayLike,
    window_xy_m: float,
    window_yaw_rad: float,
    yaw_step_rad: float,
    block: int = 4,
) -> tuple[F64, float]:
    """Best pose of a scan on a lattice window around a guess (exact branch and bound; module docstring).

    Parameters
    ----------
    field : (R, C) array_like of float32
        Likelihood field placed by ``grid`` (e.g. :func:`submap_field`).
    grid : GridSpec
    floor : float
        What an end point off the field reads (:func:`pfslam.frontend.scanmatch.field_floor`).
    points_body : (B, 2) array_like of float
        End points in the body frame.
    guess : (3,) array_like of float
        Centre of the window ``[x_m, y_m, yaw_rad]`` in the field's frame.
    window_xy_m, window_yaw_rad : float
        Half-widths: translations of whole cells up to ``window_xy_m`` in x and y, yaws in steps of
        ``yaw_step_rad`` up to ``window_yaw_rad``.
    yaw_step_rad : float
    block : int
        Side, in cells, of a block of translations bounded together.

    Returns
    -------
    pose : (3,) ndarray of float64
        The best lattice pose.
    score : float
        The sum of the field over the end points there (nearest cell).

    Examples
    --------
    One end point, a field that peaks two cells to the right of it:

    >>> spec = GridSpec(1.0, 0.0, 0.0, 1, 6)
    >>> f = np.array([[-4, -3, -2, -1, 0, -1]], np.float32)
    >>> pose, s = correlative_search(f, spec, -9.0, [[0.0, 0.0]], [2.5, 0.5, 0.0], 3.0, 0.0, 0.1)
    >>> pose.tolist(), s
    ([4.5, 0.5, 0.0], 0.0)
    """
    f = np.ascontiguousarray(field, dtype=np.float32)
    if f.shape != grid.shape:
        raise ValueError(f"field has shape {f.shape}, but the grid is {grid.shape}")
    pts = np.asarray(points_body, dtype=np.float64).reshape(-1, 2)
    if len(pts) == 0:
        raise ValueError("correlative_search: no end points")
    g = np.asarray(guess, dtype=np.float64).reshape(3)
    n, na = _lattice(window_xy_m, window_yaw_rad, yaw_step_rad, grid.resolution_m)
    ka = np.arange(-na, na + 1)
    rows, cols = _point_cells(pts, g, g[2] + ka * yaw_step_rad, grid)
    b = max(1, int(block))
    pooled = max_pool(f, b, floor)
    bounds = _block_bounds(pooled, rows, cols, n, b, float(floor))
    order = np.argsort(-bounds.reshape(-1), kind="stable")
    best, a, dr, dc, _ = _open_blocks(f, rows, cols, n, b, float(floor), bounds, order)
    res = grid.resolution_m
    return np.array([g[0] + dc * res, g[1] + dr * res, g[2] + ka[a] * yaw_step_rad]), float(best)


def normalised_score(log_likelihood: float, n_points: int, floor: float) -> float:
    """``1 − ll / (n_points · floor)``: 1 when every point reads 0 (on a hit), 0 when all read the floor.

    >>> normalised_score(-9.0, 2, -18.0)
    0.75
    """
    if n_points <= 0:
        return 0.0
    return 1.0 - float(log_likelihood) / (n_points * float(floor))


def match_submap(
    field: ArrayLike,
    grid: GridSpec,
    sigma_m: float,
    max_dist_m: float,
    points_body: ArrayLike,
    guess: ArrayLike,
    window_xy_m: float,
    window_yaw_rad: float,
    yaw_step_rad: float,
    block: int = 4,
    xy_step_m: float = 0.05,
    yaw_step_climb_rad: float = 0.02,
    n_halvings: int = 4,
    max_iters: int = 40,
) -> tuple[F64, float, float]:
    """A scan against a submap: :func:`correlative_search`, then the bilinear hill climb.

    Parameters
    ----------
    field, grid
        The submap (:func:`submap_field`), in its own frame.
    sigma_m, max_dist_m : float
        The field's parameters (for its floor).
    points_body : (B, 2) array_like of float
    guess : (3,) array_like of float
        The current estimate of the scan's pose in the submap frame.
    window_xy_m, window_yaw_rad, yaw_step_rad, block
        :func:`correlative_search`.
    xy_step_m, yaw_step_climb_rad, n_halvings, max_iters
        :func:`pfslam.frontend.scanmatch.refine_poses`.

    Returns
    -------
    pose : (3,) ndarray of float64
        The scan's pose in the submap frame.
    log_likelihood : float
        Bilinear scan log-likelihood there (:func:`pfslam.frontend.scanmatch.scan_log_likelihood`).
    score : float
        :func:`normalised_score` of it.
    """
    floor = field_floor(sigma_m, max_dist_m)
    pts = np.asarray(points_body, dtype=np.float64).reshape(-1, 2)
    p0, _ = correlative_search(field, grid, floor, pts, guess, window_xy_m, window_yaw_rad, yaw_step_rad, block)
    p, ll = refine_poses(p0[None], pts, field, grid, floor, xy_step_m, yaw_step_climb_rad, n_halvings, max_iters)
    if not ll[0] >= scan_log_likelihood(p0[None], pts, field, grid, floor)[0]:  # pragma: no cover - the climb never descends
        raise AssertionError("match_submap: the hill climb went down")
    return p[0], float(ll[0]), normalised_score(float(ll[0]), len(pts), floor)


def match_hessian(
    field: ArrayLike, grid: GridSpec, floor: float, points_body: ArrayLike, pose: ArrayLike, h_xy_m: float, h_yaw_rad: float
) -> F64:
    """``−∇² ll`` of the scan log-likelihood at a pose, by central differences (the match's information
    up to a scale: small along a corridor, large across it).

    Parameters
    ----------
    field, grid, floor
        As :func:`match_submap` (the field's floor: :func:`pfslam.frontend.scanmatch.field_floor`).
    points_body : (B, 2) array_like of float
    pose : (3,) array_like of float
        ``[x_m, y_m, yaw_rad]`` in the field's frame, e.g. the result of :func:`match_submap`.
    h_xy_m, h_yaw_rad : float
        Difference steps.

    Returns
    -------
    (3, 3) ndarray of float64
        Symmetric; rows and columns ``x, y, yaw``.

    Examples
    --------
    A field that is a parabola across y and flat along x (a corridor wall): no curvature along x.

    >>> spec = GridSpec(0.1, 0.0, 0.0, 40, 40)
    >>> y = spec.cell_to_world(np.stack(np.meshgrid(np.arange(40), np.arange(40), indexing="ij"), -1))[..., 1]
    >>> f = (-0.5 * ((y - 2.0) / 0.5) ** 2).astype(np.float32)
    >>> H = match_hessian(f, spec, -50.0, [[0.0, 0.0]], [2.0, 2.0, 0.0], 0.1, 0.01)
    >>> (np.round(H[:2, :2], 6) + 0.0).tolist()
    [[0.0, 0.0], [0.0, 4.0]]
    """
    p0 = np.asarray(pose, dtype=np.float64).reshape(3)
    h = np.array([h_xy_m, h_xy_m, h_yaw_rad], dtype=np.float64)
    eye = np.eye(3) * h
    cand = [p0]
    for a in range(3):
        cand += [p0 + eye[a], p0 - eye[a]]
    for a in range(3):
        for b in range(a + 1, 3):
            cand += [p0 + eye[a] + eye[b], p0 + eye[a] - eye[b], p0 - eye[a] + eye[b], p0 - eye[a] - eye[b]]
    ll = scan_log_likelihood(np.array(cand), points_body, field, grid, floor)
    H = np.empty((3, 3))
    for a in range(3):
        H[a, a] = -(ll[1 + 2 * a] - 2 * ll[0] + ll[2 + 2 * a]) / h[a] ** 2
    k = 7
    for a in range(3):
        for b in range(a + 1, 3):
            pp, pm, mp, mm = ll[k : k + 4]
            H[a, b] = H[b, a] = -(pp - pm - mp + mm) / (4 * h[a] * h[b])
            k += 4
    return H


def anisotropic_information(hessian: ArrayLike, sigma_xy_m: float, sigma_yaw_rad: float, min_ratio: float = 0.0) -> F64:
    """Information of a match: ``1/sigma²`` along its best-constrained direction in the plane, less along
    the others in proportion to the curvature of the score (a corridor's length gets ~0).

    Parameters
    ----------
    hessian : (3, 3) array_like of float
        :func:`match_hessian`.
    sigma_xy_m, sigma_yaw_rad : float
        Standard deviations of a well-constrained match.
    min_ratio : float
        Floor of the ratio of the two planar eigenvalues.

    Returns
    -------
    (3, 3) ndarray of float64
        Diagonal in yaw (``1/sigma_yaw_rad²``); the xy block ``V diag(1, r) Vᵀ / sigma_xy_m²`` with ``V`` the
        eigenvectors of the xy block of the Hessian and ``r = max(λ_min / λ_max, min_ratio)`` (eigenvalues
        clipped at 0; all zero: ``r = min_ratio`` in every direction).

    >>> anisotropic_information([[0, 0, 0], [0, 4, 0], [0, 0, 1]], 0.1, 0.01).round(6).tolist()
    [[0.0, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 0.0, 10000.0]]
    """
    H = np.asarray(hessian, dtype=np.float64).reshape(3, 3)
    lam, vec = np.linalg.eigh(0.5 * (H[:2, :2] + H[:2, :2].T))
    lam = np.maximum(lam, 0.0)
    ratio = np.full(2, float(min_ratio)) if lam[1] <= 0 else np.maximum(lam / lam[1], min_ratio)
    out = np.zeros((3, 3))
    out[:2, :2] = (vec * ratio) @ vec.T / sigma_xy_m**2
    out[2, 2] = 1.0 / sigma_yaw_rad**2
    return out


def closure_correction(anchor_pose: ArrayLike, node_pose: ArrayLike, z: ArrayLike) -> F64:
    """The map-frame correction ``T`` that a loop closure asks of a node: ``T ⊕ node_pose = anchor_pose ⊕ z``.

    Parameters
    ----------
    anchor_pose, node_pose : (3,) array_like of float
        Current estimates (map frame) of the submap's anchor and of the node.
    z : (3,) array_like of float
        The closure: the node's pose in the anchor's frame.

    Returns
    -------
    (3,) ndarray of float64
        ``(anchor ⊕ z) ⊕ node⁻¹``; ``[0, 0, 0]`` when the closure agrees with the estimates.

    >>> closure_correction([0, 0, 0], [1.0, 0.0, 0.0], [1.0, 0.5, 0.0]).round(6).tolist()
    [0.0, 0.5, 0.0]
    """
    from ..geometry import se2_inverse

    return se2_compose(se2_compose(anchor_pose, z), se2_inverse(node_pose))


def corrections_agree(a: ArrayLike, b: ArrayLike, at_pose: ArrayLike, tol_xy_m: float, tol_yaw_rad: float) -> bool:
    """Whether two map-frame corrections move a pose to within ``tol_xy_m`` and ``tol_yaw_rad`` of each other.

    Two true loop closures of neighbouring nodes ask (nearly) the same rigid correction; closures that
    alias a corridor or a twin room scatter. ``b`` may be ``[0, 0, 0]``: agreement with the estimate.

    >>> corrections_agree([0.1, 0, 0], [0.15, 0, 0], [5, 0, 0], 0.1, 0.01), corrections_agree([0, 0, 0.02], [0, 0, 0], [5, 0, 0], 0.05, 0.05)
    (True, False)
    """
    pa = se2_compose(a, at_pose)
    pb = se2_compose(b, at_pose)
    d = pa - pb
    dyaw = math.remainder(float(d[2]), 2 * math.pi)
    return bool(math.hypot(float(d[0]), float(d[1])) <= tol_xy_m and abs(dyaw) <= tol_yaw_rad)


def candidate_submaps(
    pose_xy_m: ArrayLike,
    submap_centres_xy_m: ArrayLike,
    submap_last_nodes: ArrayLike,
    node: int,
    min_node_gap: int,
    max_dist_m: float,
    max_candidates: int,
) -> I64:
    """Old submaps near a pose, nearest first.

    Parameters
    ----------
    pose_xy_m : (2,) array_like of float
        The current node's position (map frame).
    submap_centres_xy_m : (S, 2) array_like of float
        A position per submap (e.g. its anchor), map frame.
    submap_last_nodes : (S,) array_like of int
        The last node of each submap.
    node : int
        The current node.
    min_node_gap : int
        A submap is old when its last node is at least this many nodes before ``node``.
    max_dist_m : float
        Largest distance from the pose to the submap's centre.
    max_candidates : int

    Returns
    -------
    (n,) ndarray of int64
        Submap indices, ``n <= max_candidates``.

    >>> candidate_submaps([0, 0], [[1, 0], [0.5, 0], [9, 9], [0, 0]], [10, 20, 30, 95], 100, 10, 2.0, 5).tolist()
    [1, 0]
    """
    c = np.asarray(submap_centres_xy_m, dtype=np.float64).reshape(-1, 2)
    last = np.asarray(submap_last_nodes, dtype=np.int64).reshape(-1)
    if len(c) == 0:
        return np.zeros(0, dtype=np.int64)
    d = np.hypot(c[:, 0] - float(np.asarray(pose_xy_m)[0]), c[:, 1] - float(np.asarray(pose_xy_m)[1]))
    ok = np.flatnonzero((last <= node - min_node_gap) & (d <= max_dist_m))
    return ok[np.argsort(d[ok], kind="stable")][:max_candidates].astype(np.int64)


def compose_at_scans(node_poses: ArrayLike, scan_node: ArrayLike, offset_body: ArrayLike) -> F64:
    """Pose at every scan: the pose of its node composed with the odometry since that node.

    Parameters
    ----------
    node_poses : (N, 3) array_like of float
        Node poses (map frame), e.g. after a graph optimisation.
    scan_node : (K,) array_like of int
        The node each scan follows (the last node at or before it).
    offset_body : (K, 3) array_like of float
        Motion from that node to the scan, in the node's body frame (zero at the node's own scan).

    Returns
    -------
    (K, 3) ndarray of float64

    >>> compose_at_scans([[1.0, 0.0, np.pi / 2]], [0, 0], [[0, 0, 0], [1.0, 0, 0]]).round(6).tolist()
    [[1.0, 0.0, 1.570796], [1.0, 1.0, 1.570796]]
    """
    p = np.asarray(node_poses, dtype=np.float64).reshape(-1, 3)
    k = np.asarray(scan_node, dtype=np.int64)
    return se2_compose(p[k], np.asarray(offset_body, dtype=np.float64))
