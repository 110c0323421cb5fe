"""The pose graph of a SLAM run and its loop closures: thin state over :mod:`pfslam.backend.posegraph` and
:mod:`pfslam.backend.loopclosure`, driven by :class:`pfslam.slam.ParticleSlam` when ``SlamConfig.pose_graph.enabled`` is on.

:class:`GraphMapper` holds the nodes (update poses, with their scans' end points in the body frame),
the odometry edges between consecutive nodes, the submaps (runs of ``submap_nodes`` consecutive
nodes in the frame of their middle node, their likelihood fields built when first needed and rebuilt
when an optimisation has bent them), and the accepted loop edges. See :class:`pfslam.config.PoseGraphConfig` for
the procedure and its settings.
"""

from __future__ import annotations

import math
import time
from dataclasses import astuple, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..geometry import body_to_map_xy, se2_compose, se2_relative
from ..mapping import LogOddsMap
from ..scans import ScanPoints
from .loopclosure import (
    anisotropic_information,
    candidate_submaps,
    closure_correction,
    corrections_agree,
    match_hessian,
    match_submap,
    submap_field,
    submap_points,
)
from ..frontend.scanmatch import field_floor
from .posegraph import edge_errors, optimize, path_variance

if TYPE_CHECKING:
    from ..config import MapConfig, PoseGraphConfig

F64 = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class GraphRecord:
    """The pose graph of a run with ``pose_graph.enabled``.

    Attributes
    ----------
    node_scans : (N,) ndarray of int64
        Scan index of each node (the update scans that had end points).
    node_poses : (N, 3) ndarray of float64
        Final (optimised) node poses, map frame.
    raw_poses : (N, 3) ndarray of float64
        Each node's pose when it was made (before any later optimisation).
    loop_edges : (L, 2) ndarray of int64
        ``(submap anchor node, node)`` of the loop edges kept at the end.
    loop_z : (L, 3) ndarray of float64
        Their measurements: the node's pose in the frame of the anchor.
    loop_scores : (L,) ndarray of float64
        Their normalised match scores.
    stats : dict
        Counts: ``attempts`` (scan-to-submap matches), ``accepted``, ``pruned``, ``optimisations``,
        ``submaps``, ``submap_fields`` (fields built); seconds: ``search_s``, ``optimise_s``.
    """

    node_scans: NDArray[np.int64]
    node_poses: F64
    raw_poses: F64
    loop_edges: NDArray[np.int64]
    loop_z: F64
    loop_scores: F64
    stats: dict[str, float]


@dataclass
class _Submap:
    first: int
    last: int  # inclusive
    anchor: int
    field: Any = None
    grid: Any = None
    rel: F64 | None = None  # node poses in the anchor frame when the field was built


class GraphMapper:
    """Nodes, edges, submaps and loop closures of one run (see the module docstring).

    Parameters
    ----------
    cfg : PoseGraphConfig
        The back end's settings (its own matcher among them).
    resolution_m : float
        Cell size of the submaps' fields (the map's).
    capacity : int
        Nodes to make room for at first (the arrays grow as needed).
    """

    def __init__(self, cfg: PoseGraphConfig, resolution_m: float, capacity: int = 1024) -> None:
        self.cfg = cfg
        self.resolution_m = float(resolution_m)
        self.poses = np.zeros((max(capacity, 1), 3))
        self.raw = np.zeros((max(capacity, 1), 3))
        self.scans: list[int] = []
        self.hits_body: list[F64] = []
        self.points: list[ScanPoints] = []
        self.edge_i: list[int] = []
        self.edge_j: list[int] = []
        self.edge_z: list[F64] = []
        self.edge_info: list[F64] = []
        self.edge_robust: list[bool] = []
        self.edge_score: list[float] = []
        self.edge_var: list[tuple[float, float]] = []  # (translation m², yaw rad²) for the drift gate
        self._gate_cache: tuple[int, F64, F64] | None = None
        self._gate_n = 0
        self.submaps: list[_Submap] = []
        self.pending = False
        self.last_opt = 0
        self.buffer: list[tuple[int, int, F64, F64, float]] = []
        self.stats: dict[str, float] = dict(attempts=0, accepted=0, deferred=0, gated=0, pruned=0, optimisations=0, submaps=0,
                                            submap_fields=0, search_s=0.0, optimise_s=0.0)

    @property
    def n(self) -> int:
        """Number of nodes."""
        return len(self.scans)

    def add_node(self, scan: int, pose: F64, points: ScanPoints) -> int:
        """Add a node at ``pose`` (map frame) with its scan (body frame); returns its index.

        From the second node on, an odometry edge from the previous node measures the motion between
        their current poses.
        """
        m = self.n
        if m == len(self.poses):  # room for twice as many nodes
            self.poses = np.concatenate([self.poses, np.zeros_like(self.poses)])
            self.raw = np.concatenate([self.raw, np.zeros_like(self.raw)])
        hits_body = points.hits_xy_m
        self.poses[m] = pose
        self.raw[m] = pose
        self.scans.append(int(scan))
        self.hits_body.append(np.asarray(hits_body, dtype=np.float64).reshape(-1, 2))
        self.points.append(points)
        if m > 0:
            z = se2_relative(self.poses[m - 1], pose)
            c = self.cfg
            sxy = c.odometry.sigma_xy_m + c.odometry.sigma_per_motion * math.hypot(z[0], z[1])
            syaw = c.odometry.sigma_yaw_rad + c.odometry.sigma_per_motion * abs(z[2])
            self._edge(m - 1, m, z, np.diag([sxy**-2, sxy**-2, syaw**-2]), False, math.nan, (sxy**2, syaw**2))
        size = self.cfg.submap_nodes
        if (m + 1) % size == 0:
            self.submaps.append(_Submap(m + 1 - size, m, m + 1 - size + size // 2))
            self.stats["submaps"] += 1
        return m

    def _edge(self, i: int, j: int, z: F64, info: F64, robust: bool, score: float, var: tuple[float, float]) -> None:
        self.edge_var.append(var)
        self.edge_i.append(i)
        self.edge_j.append(j)
        self.edge_z.append(np.asarray(z, dtype=np.float64))
        self.edge_info.append(info)
        self.edge_robust.append(robust)
        self.edge_score.append(score)

    def _field(self, sm: _Submap) -> tuple[Any, Any]:
        rel = se2_relative(self.poses[sm.anchor], self.poses[sm.first : sm.last + 1])
        stale = sm.rel is None or float(np.max(np.abs(rel[:, :2] - sm.rel[:, :2]))) > 0.25 * self.resolution_m or (
            float(np.max(np.abs(rel[:, 2] - sm.rel[:, 2]))) > 0.002
        )
        if stale:
            pts = submap_points(self.poses[sm.first : sm.last + 1], self.poses[sm.anchor], self.hits_body[sm.first : sm.last + 1])
            if len(pts) == 0:
                return None, None
            sm.field, sm.grid = submap_field(pts, self.resolution_m, self.cfg.constraints.matcher.sigma_m, self.cfg.constraints.matcher.field_max_m,
                                             margin_m=1.0)
            sm.rel = rel
            self.stats["submap_fields"] += 1
        return sm.field, sm.grid

    def close_loops(self) -> bool:
        """Try loop closures for the newest node (every ``constraints.every``-th); True when an optimisation is due."""
        c = self.cfg
        m = self.n - 1
        if m <= 0 or m % c.constraints.every != 0 or not self.submaps:
            return self._due(m)
        t0 = time.perf_counter()
        anchors = np.array([s.anchor for s in self.submaps])
        lasts = np.array([s.last for s in self.submaps])
        cand = candidate_submaps(self.poses[m, :2], self.poses[anchors, :2], lasts, m, c.constraints.min_gap_nodes,
                                 c.constraints.max_dist_m, c.constraints.max_candidates)
        pts = self.hits_body[m]
        if len(pts) > c.constraints.matcher.points:
            pts = pts[np.linspace(0, len(pts) - 1, c.constraints.matcher.points).round().astype(np.int64)]
        if len(pts) >= 10:
            for s in cand:
                sm = self.submaps[int(s)]
                field, grid = self._field(sm)
                if field is None:
                    continue
                guess = se2_relative(self.poses[sm.anchor], self.poses[m])
                self.stats["attempts"] += 1
                z, _, score = match_submap(field, grid, c.constraints.matcher.sigma_m, c.constraints.matcher.field_max_m, pts, guess,
                                           c.constraints.matcher.window_xy_m, c.constraints.matcher.window_yaw_rad, c.constraints.matcher.yaw_step_rad, c.constraints.matcher.block,
                                           *astuple(c.constraints.matcher.climb))
                if not score >= c.constraints.matcher.min_score:
                    continue
                if c.constraints.anisotropic:
                    hess = match_hessian(field, grid, field_floor(c.constraints.matcher.sigma_m, c.constraints.matcher.field_max_m), pts, z,
                                         self.resolution_m, c.constraints.matcher.yaw_step_rad)
                    info = anisotropic_information(hess, c.constraints.edge_sigma_xy_m, c.constraints.edge_sigma_yaw_rad, 1e-3)
                else:
                    info = np.diag([c.constraints.edge_sigma_xy_m**-2, c.constraints.edge_sigma_xy_m**-2, c.constraints.edge_sigma_yaw_rad**-2])
                self._consider((m, sm.anchor, z, info, float(score)))
        self.stats["search_s"] += time.perf_counter() - t0
        return self._due(m)

    def _consider(self, cand: tuple[int, int, F64, F64, float]) -> None:
        """Accept a closure that agrees with the estimate or with another recent closure (``constraints.consistency``)."""
        c = self.cfg
        m, a, z, _, _ = cand
        t_c = closure_correction(self.poses[a], self.poses[m], z)
        if c.constraints.gate_sigmas is not None and not self._within_drift(m, a, t_c):
            self.stats["gated"] += 1
            return
        if not c.constraints.consistency:
            self._accept(cand)
            return
        self.buffer = [b for b in self.buffer if b[0] >= m - c.constraints.consistency_nodes]
        tol = (c.constraints.consistency_xy_m, c.constraints.consistency_yaw_rad)
        if corrections_agree(t_c, np.zeros(3), self.poses[m], *tol):
            self._accept(cand)
            return
        agree = [b for b in self.buffer if b[0] != m and corrections_agree(
            t_c, closure_correction(self.poses[b[1]], self.poses[b[0]], b[2]), self.poses[m], *tol)]
        if agree:
            for b in agree:
                self.buffer.remove(b)
                self._accept(b)
            self._accept(cand)
        else:
            self.buffer.append(cand)
            self.stats["deferred"] += 1

    def _within_drift(self, m: int, a: int, t_c: F64) -> bool:
        """Whether the correction asked of node ``m`` fits the drift the graph allows between ``a`` and ``m``."""
        c = self.cfg
        if self._gate_cache is None or self._gate_cache[0] != m or len(self.edge_i) != self._gate_n:
            var = np.array(self.edge_var)
            vxy = path_variance(self.n, self.edge_i, self.edge_j, var[:, 0], m)
            vyaw = path_variance(self.n, self.edge_i, self.edge_j, var[:, 1], m)
            self._gate_cache, self._gate_n = (m, vxy, vyaw), len(self.edge_i)
        _, vxy, vyaw = self._gate_cache
        moved = se2_compose(t_c, self.poses[m]) - self.poses[m]
        dyaw = abs(math.remainder(float(t_c[2]), 2 * math.pi))
        assert c.constraints.gate_sigmas is not None  # the caller checks
        k = float(c.constraints.gate_sigmas)
        return bool(math.hypot(moved[0], moved[1]) <= k * math.sqrt(vxy[a]) + c.constraints.consistency_xy_m
                    and dyaw <= k * math.sqrt(vyaw[a]) + c.constraints.consistency_yaw_rad)

    def _accept(self, cand: tuple[int, int, F64, F64, float]) -> None:
        m, a, z, info, score = cand
        self._edge(a, m, z, info, True, score, (self.cfg.constraints.edge_sigma_xy_m**2, self.cfg.constraints.edge_sigma_yaw_rad**2))
        self.stats["accepted"] += 1
        e = edge_errors(self.poses, [a], [m], z[None])[0]
        if math.sqrt(float(e @ info @ e)) > self.cfg.optimization.trigger_mahalanobis:
            self.pending = True

    def _due(self, m: int) -> bool:
        return self.pending and m - self.last_opt >= self.cfg.optimization.optimize_every

    def optimise(self) -> bool:
        """Optimise the graph (then prune bad loop edges and optimise again); True if any pose moved."""
        c = self.cfg
        m = self.n
        self.pending = False
        self.last_opt = m - 1
        if not any(self.edge_robust):
            return False
        t0 = time.perf_counter()
        moved = False
        for _ in range(3):
            sol = optimize(self.poses[:m], self.edge_i, self.edge_j, np.array(self.edge_z), np.array(self.edge_info),
                           robust=np.array(self.edge_robust), kernel=c.optimization.kernel, scale=c.optimization.kernel_scale,
                           fixed=(0,), max_iters=c.optimization.iterations)
            moved = moved or sol.iterations > 0
            self.poses[:m] = sol.poses
            self.stats["optimisations"] += 1
            bad = [k for k, r in enumerate(self.edge_robust) if r and sol.mahalanobis[k] > c.optimization.prune_mahalanobis]
            if not bad:
                break
            for k in reversed(bad):
                for lst in (self.edge_i, self.edge_j, self.edge_z, self.edge_info, self.edge_robust, self.edge_score,
                            self.edge_var):
                    del lst[k]
            self.stats["pruned"] += len(bad)
        self.stats["optimise_s"] += time.perf_counter() - t0
        return moved

    def world_hits(self) -> F64:
        """All nodes' end points ``(P, 2)`` at the current node poses (map frame)."""
        m = self.n
        if m == 0:
            return np.zeros((0, 2))
        counts = np.array([len(h) for h in self.hits_body])
        pts = np.concatenate(self.hits_body)
        node = np.repeat(np.arange(m), counts)
        p = self.poses[node]
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        return np.stack([p[:, 0] + c * pts[:, 0] - s * pts[:, 1], p[:, 1] + s * pts[:, 0] + c * pts[:, 1]], axis=-1)

    def logodds_map(self, cfg: MapConfig) -> LogOddsMap:
        """A log-odds map of every node's scan at the nodes' current poses, as the filter builds its own."""
        grid_map = LogOddsMap.from_config(cfg)
        for sp, pose in zip(self.points, self.poses[: self.n]):
            if len(sp.vertices_xy_m):
                grid_map.update(body_to_map_xy(pose, sp.origin_xy_m), body_to_map_xy(pose, sp.vertices_xy_m),
                                body_to_map_xy(pose, sp.hits_xy_m))  # fmt: skip
        return grid_map

    def record(self) -> GraphRecord:
        """The graph as it stands (see :class:`GraphRecord`)."""
        m = self.n
        loops = [k for k, r in enumerate(self.edge_robust) if r]
        return GraphRecord(
            node_scans=np.array(self.scans, dtype=np.int64),
            node_poses=self.poses[:m].copy(),
            raw_poses=self.raw[:m].copy(),
            loop_edges=np.array([[self.edge_i[k], self.edge_j[k]] for k in loops], dtype=np.int64).reshape(-1, 2),
            loop_z=np.array([self.edge_z[k] for k in loops], dtype=np.float64).reshape(-1, 3),
            loop_scores=np.array([self.edge_score[k] for k in loops], dtype=np.float64),
            stats=dict(self.stats),
        )
