"""A planar pose graph and its least-squares optimisation (sparse Gauss-Newton / Levenberg-Marquardt).

Nodes are SE(2) poses ``[x_m, y_m, yaw_rad]`` in the map frame. An edge ``(i, j, z, Ω)`` says "the pose
of node ``j`` seen from node ``i`` is ``z``" with information (inverse covariance) ``Ω``; its error is

    e = t2v(Z⁻¹ · X_i⁻¹ · X_j)  =  [R_zᵀ (R_iᵀ (t_j − t_i) − t_z),  wrap(θ_j − θ_i − θ_z)]

(as in g2o's ``EdgeSE2``), and the optimiser minimises ``Σ ρ(eᵀ Ω e)`` over the free nodes, with ``ρ``
the identity for ordinary edges and a robust kernel (Huber or Cauchy, on the Mahalanobis length
``s = √(eᵀ Ω e)``) for edges flagged ``robust`` (loop closures), by iteratively reweighted least squares:
each iteration solves the sparse normal equations ``(H + λ·diag H) Δ = −b`` with SciPy's sparse LU
(COLAMD ordering), rejecting steps that raise the cost (then ``λ`` grows). Fixed nodes (node 0 by default)
remove the gauge freedom.

* :func:`edge_errors` — ``(M, 3)`` errors of the edges at given poses.
* :func:`edge_jacobians` — their analytic Jacobians ``A = ∂e/∂x_i`` and ``B = ∂e/∂x_j``.
* :func:`robust_weights` — the IRLS weights of the robust kernels.
* :func:`optimize` — the optimisation; returns :class:`GraphSolution`.
* :func:`path_variance` — an upper bound of the variance between nodes: the smallest sum of edge
  variances along a path (Dijkstra), for gating loop closures against the drift the graph allows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike, NDArray

from ..geometry import wrap_angle

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]

ROBUST_KERNELS = ("none", "huber", "cauchy")


def _edges(poses: ArrayLike, i: ArrayLike, j: ArrayLike, z: ArrayLike) -> tuple[F64, I64, I64, F64]:
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3), got {p.shape}")
    ii = np.asarray(i, dtype=np.int64).reshape(-1)
    jj = np.asarray(j, dtype=np.int64).reshape(-1)
    zz = np.asarray(z, dtype=np.float64).reshape(-1, 3)
    if not (len(ii) == len(jj) == len(zz)):
        raise ValueError(f"edges: i, j and z must have the same length, got {len(ii)}, {len(jj)}, {len(zz)}")
    if len(ii) and (min(ii.min(), jj.min()) < 0 or max(ii.max(), jj.max()) >= len(p)):
        raise ValueError(f"edges: node indices must lie in [0, {len(p)})")
    return p, ii, jj, zz


def edge_errors(poses: ArrayLike, i: ArrayLike, j: ArrayLike, z: ArrayLike) -> F64:
    """Errors ``t2v(Z⁻¹ X_i⁻¹ X_j)`` of the edges (the yaw error wrapped to ``[-π, π)``).

    Parameters
    ----------
    poses : (N, 3) array_like of float
        Node poses ``[x_m, y_m, yaw_rad]``, map frame.
    i, j : (M,) array_like of int
        The two nodes of each edge.
    z : (M, 3) array_like of float
        Measured pose of node ``j`` in the frame of node ``i``.

    Returns
    -------
    (M, 3) ndarray of float64
        ``[ex_m, ey_m, eyaw_rad]`` in the frame of the measurement ``z``.

    Examples
    --------
    >>> edge_errors([[0, 0, 0], [1.0, 0.1, 0.05]], [0], [1], [[1.0, 0.0, 0.0]]).round(6).tolist()
    [[0.0, 0.1, 0.05]]
    """
    p, ii, jj, zz = _edges(poses, i, j, z)
    pi, pj = p[ii], p[jj]
    ci, si = np.cos(pi[:, 2]), np.sin(pi[:, 2])
    cz, sz = np.cos(zz[:, 2]), np.sin(zz[:, 2])
    dx, dy = pj[:, 0] - pi[:, 0], pj[:, 1] - pi[:, 1]
    lx = ci * dx + si * dy - zz[:, 0]  # R_iᵀ Δt − t_z
    ly = -si * dx + ci * dy - zz[:, 1]
    out = np.empty((len(ii), 3))
    out[:, 0] = cz * lx + sz * ly
    out[:, 1] = -sz * lx + cz * ly
    out[:, 2] = wrap_angle(pj[:, 2] - pi[:, 2] - zz[:, 2])
    return out


def edge_jacobians(poses: ArrayLike, i: ArrayLike, j: ArrayLike, z: ArrayLike) -> tuple[F64, F64]:
    """Jacobians of :func:`edge_errors` with respect to the two nodes of each edge.

    Returns
    -------
    A, B : (M, 3, 3) ndarray of float64
        ``∂e/∂x_i`` and ``∂e/∂x_j`` (rows ``ex, ey, eyaw``; columns ``x, y, yaw``).
    """
    p, ii, jj, zz = _edges(poses, i, j, z)
    pi, pj = p[ii], p[jj]
    ci, si = np.cos(pi[:, 2]), np.sin(pi[:, 2])
    cz, sz = np.cos(zz[:, 2]), np.sin(zz[:, 2])
    dx, dy = pj[:, 0] - pi[:, 0], pj[:, 1] - pi[:, 1]
    m = len(ii)
    # R_zᵀ R_iᵀ = rotation by −(θ_i + θ_z)
    c, s = ci * cz - si * sz, si * cz + ci * sz
    RT = np.empty((m, 2, 2))
    RT[:, 0, 0], RT[:, 0, 1], RT[:, 1, 0], RT[:, 1, 1] = c, s, -s, c
    # d(R_iᵀ)/dθ_i Δt = [−s_i dx + c_i dy, −c_i dx − s_i dy], then R_zᵀ
    gx, gy = -si * dx + ci * dy, -ci * dx - si * dy
    A = np.zeros((m, 3, 3))
    B = np.zeros((m, 3, 3))
    A[:, :2, :2] = -RT
    A[:, 0, 2] = cz * gx + sz * gy
    A[:, 1, 2] = -sz * gx + cz * gy
    A[:, 2, 2] = -1.0
    B[:, :2, :2] = RT
    B[:, 2, 2] = 1.0
    return A, B


def robust_weights(s: ArrayLike, kernel: str, scale: float) -> F64:
    """IRLS weights ``ρ'(s²)`` of a robust kernel on Mahalanobis lengths ``s = √(eᵀ Ω e)``.

    ``"none"``: 1; ``"huber"``: 1 for ``s <= scale``, ``scale / s`` beyond; ``"cauchy"``:
    ``1 / (1 + (s / scale)²)``.

    >>> robust_weights([0.5, 2.0, 4.0], "huber", 2.0).tolist(), robust_weights([2.0], "cauchy", 2.0).tolist()
    ([1.0, 1.0, 0.5], [0.5])
    """
    s = np.abs(np.asarray(s, dtype=np.float64))
    if kernel == "none":
        return np.ones_like(s)
    if not (scale > 0):
        raise ValueError(f"robust scale must be positive, got {scale}")
    if kernel == "huber":
        return np.where(s <= scale, 1.0, scale / np.maximum(s, 1e-300))
    if kernel == "cauchy":
        return 1.0 / (1.0 + (s / scale) ** 2)
    raise ValueError(f"robust kernel must be one of {ROBUST_KERNELS}, got {kernel!r}")


def _rho(s2: F64, kernel: str, scale: float) -> F64:
    """The robust cost ``ρ(s²)`` (``s²`` for ``"none"``)."""
    if kernel == "none":
        return s2
    if kernel == "huber":
        s = np.sqrt(s2)
        return np.where(s <= scale, s2, 2.0 * scale * s - scale * scale)
    return scale * scale * np.log1p(s2 / (scale * scale))


def _information(info: ArrayLike, m: int) -> F64:
    om = np.asarray(info, dtype=np.float64)
    if om.shape == (m, 3):
        full = np.zeros((m, 3, 3))
        full[:, [0, 1, 2], [0, 1, 2]] = om
        return full
    if om.shape == (3,):
        return np.broadcast_to(np.diag(om), (m, 3, 3)).copy()
    if om.shape != (m, 3, 3):
        raise ValueError(f"info must have shape (M, 3) (diagonal), (3,) or (M, 3, 3), got {om.shape} for M = {m}")
    return om


@dataclass(frozen=True, eq=False)
class GraphSolution:
    """What :func:`optimize` returns.

    Attributes
    ----------
    poses : (N, 3) ndarray of float64
        Optimised poses (yaw wrapped).
    errors : (M, 3) ndarray of float64
        Edge errors at the optimised poses.
    mahalanobis : (M,) ndarray of float64
        ``√(eᵀ Ω e)`` of each edge at the optimised poses.
    weights : (M,) ndarray of float64
        Final robust weights (1 for non-robust edges).
    cost_start, cost : float
        Robust cost ``Σ ρ(eᵀ Ω e)`` at the start and at the end.
    iterations : int
        Accepted Gauss-Newton steps.
    """

    poses: F64
    errors: F64
    mahalanobis: F64
    weights: F64
    cost_start: float
    cost: float
    iterations: int


def optimize(
    poses: ArrayLike,
    i: ArrayLike,
    j: ArrayLike,
    z: ArrayLike,
    info: ArrayLike,
    robust: ArrayLike | None = None,
    kernel: str = "huber",
    scale: float = 1.0,
    fixed: ArrayLike = (0,),
    max_iters: int = 20,
    tol: float = 1e-6,
) -> GraphSolution:
    """Least-squares poses of a planar pose graph (see the module docstring).

    Parameters
    ----------
    poses : (N, 3) array_like of float
        Initial node poses ``[x_m, y_m, yaw_rad]`` (map frame).
    i, j : (M,) array_like of int
        Nodes of each edge.
    z : (M, 3) array_like of float
        Measured pose of ``j`` in the frame of ``i``.
    info : (M, 3) or (3,) or (M, 3, 3) array_like of float
        Information of each edge: its diagonal (``1/σ²`` per axis), one diagonal for all, or full
        symmetric positive-definite matrices.
    robust : (M,) array_like of bool, optional
        Edges that get the robust ``kernel`` (default: none).
    kernel : {"none", "huber", "cauchy"}
    scale : float
        Kernel scale on the Mahalanobis length.
    fixed : array_like of int
        Nodes held at their initial poses (at least one, or the graph floats).
    max_iters : int
        Most Gauss-Newton iterations (accepted or rejected steps).
    tol : float
        Stop when the largest step component (m or rad) falls below it.

    Returns
    -------
    GraphSolution

    Examples
    --------
    Three nodes, two odometry edges and one measurement that closes the chain: the consistent edges
    are met exactly.

    >>> sol = optimize([[0, 0, 0], [1.1, 0, 0], [2.3, 0.1, 0]], [0, 1, 0], [1, 2, 2],
    ...                [[1, 0, 0], [1, 0, 0], [2, 0, 0]], [1.0, 1.0, 1.0])
    >>> (sol.poses.round(9) + 0.0).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
    """
    p, ii, jj, zz = _edges(poses, i, j, z)
    n, m = len(p), len(ii)
    om = _information(info, m)
    rob = np.zeros(m, dtype=bool) if robust is None else np.asarray(robust, dtype=bool).reshape(-1)
    if rob.shape != (m,):
        raise ValueError(f"robust must have shape ({m},), got {rob.shape}")
    if kernel not in ROBUST_KERNELS:
        raise ValueError(f"kernel must be one of {ROBUST_KERNELS}, got {kernel!r}")
    fix = np.unique(np.asarray(fixed, dtype=np.int64).reshape(-1))
    if len(fix) == 0 or fix.min() < 0 or fix.max() >= n:
        raise ValueError(f"fixed must name at least one node in [0, {n})")
    free = np.ones(n, dtype=bool)
    free[fix] = False
    col = np.full(n, -1, dtype=np.int64)
    col[free] = np.arange(int(free.sum()))
    nf = int(free.sum())
    p = p.copy()

    def evaluate(x: F64) -> tuple[F64, F64, F64, float]:
        e = edge_errors(x, ii, jj, zz)
        s2 = np.maximum(np.einsum("ma,mab,mb->m", e, om, e), 0.0)
        w = np.where(rob, robust_weights(np.sqrt(s2), kernel, scale), 1.0)
        cost = float(np.sum(np.where(rob, _rho(s2, kernel, scale), s2)))
        return e, s2, w, cost

    e, s2, w, cost = evaluate(p)
    cost0 = cost
    lam = 0.0
    accepted = 0
    if nf and m:
        # block (a, b) of 3 x 3 at node pair (u, v): rows 3u + r, cols 3v + c
        rr = np.repeat(np.arange(3), 3)
        cc = np.tile(np.arange(3), 3)
        for _ in range(max_iters):
            A, B = edge_jacobians(p, ii, jj, zz)
            wo = om * w[:, None, None]
            blocks = {
                (0, 0): np.einsum("mka,mkl,mlb->mab", A, wo, A),
                (0, 1): np.einsum("mka,mkl,mlb->mab", A, wo, B),
                (1, 1): np.einsum("mka,mkl,mlb->mab", B, wo, B),
            }
            blocks[(1, 0)] = np.transpose(blocks[(0, 1)], (0, 2, 1))
            g = {0: np.einsum("mka,mkl,ml->ma", A, wo, e), 1: np.einsum("mka,mkl,ml->ma", B, wo, e)}
            nodes = {0: col[ii], 1: col[jj]}
            rows_l, cols_l, data_l = [], [], []
            for (a, b), blk in blocks.items():
                ok = (nodes[a] >= 0) & (nodes[b] >= 0)
                rows_l.append((3 * nodes[a][ok][:, None] + rr).ravel())
                cols_l.append((3 * nodes[b][ok][:, None] + cc).ravel())
                data_l.append(blk[ok].reshape(-1, 9).ravel())
            H = sp.coo_matrix(
                (np.concatenate(data_l), (np.concatenate(rows_l), np.concatenate(cols_l))), shape=(3 * nf, 3 * nf)
            ).tocsc()
            bvec = np.zeros(3 * nf)
            for a in (0, 1):
                ok = nodes[a] >= 0
                np.add.at(bvec, (3 * nodes[a][ok][:, None] + np.arange(3)).ravel(), g[a][ok].ravel())
            diag = H.diagonal()
            # a node that no edge reaches keeps its pose (a unit diagonal, zero gradient)
            H = H + sp.diags(np.where(diag > 0, lam * diag, 1.0))
            dx = spla.spsolve(H.tocsc(), -bvec)
            if not np.all(np.isfinite(dx)):
                raise ValueError("optimize: the normal equations are singular (is every node linked to a fixed one?)")
            trial = p.copy()
            trial[free] += dx.reshape(-1, 3)
            trial[:, 2] = wrap_angle(trial[:, 2])
            e_t, s2_t, w_t, cost_t = evaluate(trial)
            step = float(np.max(np.abs(dx)))
            if cost_t <= cost:
                p, e, s2, w, cost = trial, e_t, s2_t, w_t, cost_t
                accepted += 1
                lam = 0.0 if lam <= 1e-4 else lam / 10.0
                if step < tol:
                    break
            else:  # Levenberg-Marquardt: damp and retry
                if step < tol:
                    break
                lam = 1e-4 if lam == 0 else lam * 10.0
    return GraphSolution(
        poses=p, errors=e, mahalanobis=np.sqrt(s2), weights=w, cost_start=cost0, cost=cost, iterations=accepted
    )


def path_variance(n: int, i: ArrayLike, j: ArrayLike, variance: ArrayLike, source: int) -> F64:
    """Smallest sum of edge variances along any path from ``source`` to every node (``inf`` if unreached).

    Along a chain of edges with independent errors the variance of the relative pose is the sum of the
    edges' variances (to first order, ignoring the lever arm of heading errors); where the graph offers
    several paths, the best one bounds the uncertainty from above.

    Parameters
    ----------
    n : int
        Number of nodes.
    i, j : (M,) array_like of int
        Edges (undirected here).
    variance : (M,) array_like of float
        A positive variance per edge (e.g. of its translation, m²).
    source : int

    Returns
    -------
    (n,) ndarray of float64

    >>> path_variance(4, [0, 1, 2, 0, 1], [1, 2, 3, 3, 0], [1.0, 1.0, 1.0, 0.5, 0.25], 0).tolist()
    [0.0, 0.25, 1.25, 0.5]
    """
    ii = np.asarray(i, dtype=np.int64).reshape(-1)
    jj = np.asarray(j, dtype=np.int64).reshape(-1)
    v = np.asarray(variance, dtype=np.float64).reshape(-1)
    if not (len(ii) == len(jj) == len(v)):
        raise ValueError("path_variance: i, j and variance must have the same length")
    if np.any(v <= 0):
        raise ValueError("path_variance: edge variances must be positive")
    # parallel edges: keep the smallest variance (a sparse matrix would add them)
    a, b = np.minimum(ii, jj), np.maximum(ii, jj)
    order = np.lexsort((v, b, a))
    a, b, v = a[order], b[order], v[order]
    first = np.r_[True, (a[1:] != a[:-1]) | (b[1:] != b[:-1])]
    ii, jj, v = a[first], b[first], v[first]
    g = sp.coo_matrix((v, (ii, jj)), shape=(n, n)).tocsr()
    out: F64 = csgraph.dijkstra(g, directed=False, indices=int(source))
    return out
