"""The filter: :class:`ParticleSlam` (one scan at a time) and :func:`run` (a whole log), the study's
Algorithm 1 built from components.

::

    particles at [0, 0, 0], equal weights; map from the first scan
    for each later scan k:                                   ParticleSlam.update(ranges_m, odom_pose, joints_rad)
        predict with the odometry increment of scan k        MotionModel (pfslam.motion)
            (its distance scaled, when estimated)            OdometryScale (pfslam.frontend.odomscale)
        if an update is due:                                 UpdateGate (pfslam.frontend.gating)
            classify the beams                               ScanClassifier (pfslam.scans)
            weigh the particles against the map              CorrelationWeights (pfslam.likelihood)
                (or move them first: the improved proposal)  ScanMatchProposal (pfslam.frontend.proposal)
            estimate; write the scan into the map there      estimate (pfslam.estimate), LogOddsMap (pfslam.mapping)
            (close loops, with a pose graph)                 GraphMapper (pfslam.backend.graphmap)
            (a new odometry scale from the estimates' path)  OdometryScale
            resample if N_eff < threshold · N                Resampler (pfslam.resample)

Each component is built from its own section of :class:`pfslam.config.SlamConfig`.

Departures from the study's letter: its pseudo-code resamples ``if N_eff > threshold``, its prose
"when N_eff is lower than a threshold"; we follow the prose (resampling a healthy set only adds noise,
resampling a degenerate one is the point). The study's update falls on ``it % 2 == 0`` with
``it = k + 1``: ``gating.every_scans = 2``.

An update scan left with no end point is skipped (counted in ``SlamResult.skipped_updates``); a log
where no scan has a finite range is an error.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .backend.graphmap import GraphMapper, GraphRecord
from .backend.loopclosure import compose_at_scans
from .config import SlamConfig
from .estimate import ESTIMATORS
from .frontend.gating import UpdateGate
from .frontend.odomscale import OdometryScale
from .frontend.proposal import ScanMatchProposal
from .frontend.timeoffset import estimate_time_offset, shift_odometry
from .geometry import body_to_map_xy, se2_compose, se2_relative
from .grid import GridSpec
from .likelihood import CorrelationWeights, padded_map, weights_from_log
from .logs.log import ScanLog
from .mapping import LogOddsMap
from .motion import MotionModel
from .profiles import PROFILES
from .resample import Resampler
from .robot import Robot
from .rbpf import Rbpf, RbpfConfig
from .scans import ScanClassifier, ScanPoints, map_from_poses

F64 = NDArray[np.float64]

__all__ = ["ParticleSlam", "Step", "SlamResult", "SlamConfig", "PROFILES", "run", "estimate_odometry_offset"]


@dataclass(frozen=True, eq=False)
class Step:
    """What one :meth:`ParticleSlam.update` did.

    Attributes
    ----------
    scan : int
        0-based index of the scan among those given to the filter.
    pose : (3,) ndarray of float64
        The estimate after the scan, map frame.
    updated : bool
        Whether the scan was an update with end points (weights, map, maybe resampling).
    skipped : bool
        An update was due but the scan had no end point.
    update_pose : (3,) ndarray of float64 or None
        The estimate right after the weights (where the scan was written into the map).
    neff, max_weight, score_max : float
        ``N_eff`` and the largest weight before any resampling, and the largest correlation or scan
        log-likelihood over the particles (NaN when not updated).
    resampled : bool
    node : int
        With a pose graph: the node this scan follows (else -1)...
    node_offset : (3,) ndarray of float64 or None
        ...and the odometry since that node, in the node's body frame.
    """

    scan: int
    pose: F64
    updated: bool = False
    skipped: bool = False
    update_pose: F64 | None = None
    neff: float = math.nan
    max_weight: float = math.nan
    score_max: float = math.nan
    resampled: bool = False
    node: int = -1
    node_offset: F64 | None = None


class ParticleSlam:
    """Particle-filter SLAM one scan at a time: ``update``, ``pose``, ``map``.

    Parameters
    ----------
    config : SlamConfig
    robot : ThorHead or PlanarLaser
        How the sensor sits on the body.
    angles_rad : (B,) array_like of float
        Beam angles in the sensor frame.
    sensor_range_m : (float, float)
        The sensor's ``[range_min_m, range_max_m)`` (``config.scan`` may narrow it); readings at or
        beyond the maximum are no returns.

    Examples
    --------
    >>> from pfslam.robot import PlanarLaser
    >>> slam = ParticleSlam(PROFILES["study"].with_(particles=10), PlanarLaser(), np.linspace(-1.5, 1.5, 31), (0.1, 30.0))
    >>> for k in range(4):  # a wall 3 m ahead, the robot still
    ...     step = slam.update(np.full(31, 3.0), [0.0, 0.0, 0.0])
    >>> step.scan, step.updated, slam.pose().shape, bool(slam.map().logodds.max() > 0)
    (3, True, (3,), True)
    """

    def __init__(self, config: SlamConfig, robot: Robot, angles_rad: ArrayLike,
                 sensor_range_m: tuple[float, float] = (0.0, math.inf)) -> None:  # fmt: skip
        c = self.config = config
        self.rng = np.random.default_rng(c.seed)
        self.classifier = ScanClassifier(c.scan, robot, angles_rad, sensor_range_m)
        self.motion = MotionModel(c.motion)
        self.gate = UpdateGate(c.gating)
        self.grid_map = LogOddsMap.from_config(c.map)
        self.proposal = None
        if c.proposal.kind == "scanmatch":
            assert c.scan.max_hit_range_m is not None  # SlamConfig checks it
            self.proposal = ScanMatchProposal(c.proposal.matcher, c.weighting.temperature, c.scan.max_hit_range_m)
        self.weights = CorrelationWeights(c.weighting)
        self.estimate = ESTIMATORS[c.estimate.method]
        self.resampler = Resampler(c.resample)
        self.graph = GraphMapper(c.pose_graph, c.map.resolution_m) if c.pose_graph.enabled else None
        self.rbpf = Rbpf(rbpf_config(c), self.rng) if c.rbpf.enabled else None
        self.odometry_scale = OdometryScale(c.odometry_scale) if c.odometry_scale.enabled else None
        self._raw_since_update = np.zeros(3)  # the raw odometry since the last update (odometry_scale)
        self._scale_path = _PathBuffer()  # the shared-map filter's pose at its start and at every update (odometry_scale)
        self.poses = np.zeros((c.particles, 3))
        self.log_w = np.full(c.particles, -math.log(c.particles))
        self.timings: dict[str, float] = dict(predict_s=0.0, update_s=0.0, map_s=0.0, resample_s=0.0, scan_s=0.0)
        self._odom: F64 | None = None
        self._k = 0
        self._offset = np.zeros(3)  # pose graph: the odometry since the newest node

    @contextmanager
    def _timed(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - t0

    def pose(self) -> F64:
        """The current estimate ``(3,)`` ``[x_m, y_m, yaw_rad]``, map frame."""
        return self.estimate(self.poses, self.log_w) if self.rbpf is None else self.rbpf.pose()

    def map(self) -> LogOddsMap:
        """The log-odds map (with a pose graph: rebuilt from the nodes at their current poses; with the
        RBPF: the heaviest particle's, from its hit and miss counts)."""
        if self.rbpf is not None:
            return self._rbpf_map()
        return self.grid_map if self.graph is None else self.graph.logodds_map(self.config.map)

    def _rbpf_map(self) -> LogOddsMap:
        assert self.rbpf is not None
        hits, grid = self.rbpf.map("hits")
        misses, _ = self.rbpf.map("misses")
        out = LogOddsMap.from_config(self.config.map, grid)
        lo = hits.astype(np.float32) * np.float32(out.step) - misses.astype(np.float32) * np.float32(out.free_step)
        out.logodds[:] = np.clip(lo, out.logodds_min, out.logodds_max)
        out.occupied_flat[:] = padded_map(out.logodds > np.float32(out.occupied_threshold), grid)
        return out

    def update(self, ranges_m: ArrayLike, odom_pose: ArrayLike, joints_rad: ArrayLike | None = None,
               angles_rad: ArrayLike | None = None) -> Step:  # fmt: skip
        """Take one scan.

        Parameters
        ----------
        ranges_m : (B,) array_like of float
            One range per beam angle (NaN: no reading).
        odom_pose : (3,) array_like of float
            The odometry's pose ``[x_m, y_m, yaw_rad]`` at the scan's stamp, odometry frame. The filter
            takes the increment from the previous scan's in the frame its motion model needs (the
            study's additive model adds odometry-frame differences, which a body-frame increment
            alone cannot give).
        joints_rad : (2,) array_like of float, optional
            ``[neck_yaw_rad, head_pitch_rad]`` of a robot with joints (THOR).
        angles_rad : (B,) array_like of float, optional
            This scan's beam angles, when they differ from scan to scan (an interlaced laser).
        """
        k, self._k = self._k, self._k + 1
        odom = np.asarray(odom_pose, dtype=np.float64)
        if odom.shape != (3,) or not np.isfinite(odom).all():
            raise ValueError(f"scan {k}: odom_pose must be 3 finite numbers [x_m, y_m, yaw_rad], got {odom_pose!r}")
        if self.rbpf is not None:
            return self._rbpf_update(k, ranges_m, odom, joints_rad, angles_rad)
        if self._odom is None:
            self._odom = odom
            return self._start(ranges_m, joints_rad, angles_rad)
        with self._timed("predict_s"):
            due = self._predict(k, odom)
        out = self._update(k, ranges_m, joints_rad, angles_rad) if due else {}
        return Step(k, self.pose(), node=-1 if self.graph is None else self.graph.n - 1,
                    node_offset=None if self.graph is None else self._offset.copy(), **out)  # fmt: skip

    def _start(self, ranges_m: ArrayLike, joints_rad: ArrayLike | None, angles_rad: ArrayLike | None) -> Step:
        """The first scan builds the first map, at ``[0, 0, 0]``."""
        sp = self.classifier.classify(ranges_m, joints_rad, angles_rad)
        if len(sp.vertices_xy_m):
            self.grid_map.update(sp.origin_xy_m, sp.vertices_xy_m, sp.hits_xy_m)
        if self.proposal is not None:
            self.proposal.start(self.grid_map, sp.origin_xy_m, sp.vertices_xy_m, sp.hits_xy_m)
        if self.graph is not None:
            self.graph.add_node(0, np.zeros(3), sp)
        if self.odometry_scale is not None:
            self._scale_path.append(self.pose())
        return Step(0, self.pose(), node=0 if self.graph is not None else -1,
                    node_offset=None if self.graph is None else np.zeros(3))  # fmt: skip

    def _predict(self, k: int, odom: F64) -> bool:
        assert self._odom is not None
        inc = self.motion.increment(self._odom, odom)
        if self.odometry_scale is not None:  # the translation scaled (body or odometry frame: a scale either way)
            self._raw_since_update = se2_compose(self._raw_since_update, se2_relative(self._odom, odom))
            inc = self.odometry_scale.correct(inc)
        inc_body = inc if self.config.motion.model == "se2" else None
        if self.graph is not None:
            inc_body = se2_relative(self._odom, odom) if inc_body is None else inc_body
            self._offset = se2_compose(self._offset, inc_body)
        self._odom = odom
        if self.gate.by_motion:  # SlamConfig: model se2, noise at updates
            self.poses = self.motion.move(self.poses, inc)
            due = self.gate.due(k, inc)
            if due and len(self.poses) > 1:
                self.poses = self.motion.diffuse(self.poses, self.gate.moved_at_update, self.rng)
            return due
        self.poses = self.motion.predict(self.poses, inc, self.rng)
        return self.gate.due(k, inc)

    def _update(self, k: int, ranges_m: ArrayLike, joints_rad: ArrayLike | None, angles_rad: ArrayLike | None) -> dict[str, Any]:
        with self._timed("scan_s"):
            sp = self.classifier.classify(ranges_m, joints_rad, angles_rad)
        if len(sp.hits_xy_m) == 0:
            return dict(skipped=True)
        with self._timed("update_s"):
            pts = sp.hits_xy_m[:: self.config.weighting.beam_stride]
            weigh = self.weights.weigh if self.proposal is None else self.proposal.weigh
            self.poses, self.log_w, score = weigh(self.poses, self.log_w, pts, self.grid_map)
            best = int(np.argmax(self.log_w))
            est = self.estimate(self.poses, self.log_w)
        with self._timed("map_s"):
            self._write(est, sp)
        if self.graph is not None:
            with self._timed("loop_s"):
                est = self._close_loops(k, est, sp)
        if self.odometry_scale is not None:
            self._observe_scale(est)
        with self._timed("resample_s"):
            w_max = float(weights_from_log(self.log_w)[best])
            self.poses, self.log_w, neff, resampled = self.resampler.resample(self.poses, self.log_w, best, self.rng)
        return dict(updated=True, update_pose=est, neff=neff, max_weight=w_max, score_max=score, resampled=resampled)

    def _observe_scale(self, est: F64) -> None:
        """An update of the shared-map filter for the odometry scale: the raw odometry since the last one,
        the estimate now, and a new scale from the estimates' path when due."""
        scale = self.odometry_scale
        assert scale is not None
        scale.observe(self._raw_since_update)
        self._raw_since_update = np.zeros(3)
        self._scale_path.append(est)
        if scale.due():
            scale.refit(self._scale_path.view())

    def _write(self, est: F64, sp: ScanPoints) -> None:
        """The scan into the map at the estimate (with a pose graph only grown here: built at the end)."""
        origin, verts, hits = body_to_map_xy(est, sp.origin_xy_m), body_to_map_xy(est, sp.vertices_xy_m), body_to_map_xy(est, sp.hits_xy_m)
        if self.graph is None:
            self.grid_map.update(origin, verts, hits)
        else:
            self.grid_map.ensure_contains(np.concatenate([origin[None], verts]))
        if self.proposal is not None:
            self.proposal.observe(self.grid_map, origin, verts, hits)

    def _close_loops(self, k: int, est: F64, sp: ScanPoints) -> F64:
        """A node for this update; after an optimisation the matcher's map and the pose follow the graph."""
        assert self.graph is not None and self.proposal is not None
        m = self.graph.add_node(k, est, sp)
        self._offset = np.zeros(3)
        if self.graph.close_loops() and self.graph.optimise():
            self.proposal.rebuild(self.grid_map, self.graph.world_hits())
            self.poses = self.graph.poses[m][None].copy()
            est = self.poses[0].copy()
        return est

    def _rbpf_update(self, k: int, ranges_m: ArrayLike, odom: F64, joints_rad: ArrayLike | None,
                     angles_rad: ArrayLike | None) -> Step:  # fmt: skip
        """One scan through the RBPF (its own gating, proposal, weights, maps and resampling)."""
        assert self.rbpf is not None
        inc = np.zeros(3) if self._odom is None else se2_relative(self._odom, odom)
        self._odom = odom
        scale = self.odometry_scale
        if scale is not None:
            self._raw_since_update = se2_compose(self._raw_since_update, inc)
            inc = scale.correct(inc)
        with self._timed("scan_s"):
            sp = self.classifier.classify(ranges_m, joints_rad, angles_rad)
        with self._timed("update_s"):
            heights = sp.heights() if self.rbpf.config.sensor.unknown_by_height else None
            st = self.rbpf.update(sp.hits_xy_m, sp.origin_xy_m, inc, sp.vertices_xy_m, heights)
        up = st.updated and k > 0
        if scale is not None and up:
            scale.observe(self._raw_since_update)
            self._raw_since_update = np.zeros(3)
            if scale.due():
                scale.refit(self.rbpf.best_path())
        return Step(k, st.pose, updated=up, update_pose=st.pose if up else None,
                    neff=math.nan if st.neff is None else st.neff, resampled=st.resampled,
                    node=self.rbpf.n_updates - 1, node_offset=self.rbpf.moved.copy())  # fmt: skip

    def finish(self, steps: list[Step]) -> F64 | None:
        """End a run: every scan's pose ``(K, 3)`` as the end knows it, or ``None`` when that is the
        estimate as it ran. With a pose graph, optimise once more and compose each node's corrected pose
        with the odometry since it; with the RBPF, the heaviest particle's line of ancestors instead."""
        if self.rbpf is not None:
            nodes = np.array([s.node for s in steps], dtype=np.int64)
            offsets = np.array([s.node_offset for s in steps], dtype=np.float64).reshape(-1, 3)
            path = se2_compose(self.rbpf.best_path()[nodes], offsets)
            return self.rbpf.refine_path(path) if self.rbpf.config.refine_final else path
        if self.graph is None:
            return None
        with self._timed("loop_s"):
            if self.graph.n and any(self.graph.edge_robust):
                self.graph.optimise()
            nodes = np.array([s.node for s in steps], dtype=np.int64)
            offsets = np.array([s.node_offset for s in steps], dtype=np.float64).reshape(-1, 3)
            return compose_at_scans(self.graph.poses[: self.graph.n], nodes, offsets)

    @classmethod
    def for_log(cls, log: ScanLog, config: SlamConfig) -> ParticleSlam:
        """The filter for a log's sensor: its robot, beam angles and range limits."""
        return cls(config, log.robot, log.beam_angles(0), (log.range_min_m, log.range_max_m))


@dataclass(frozen=True, eq=False)
class SlamResult:
    """What :func:`run` returns: poses, the map, per-update statistics and timings.

    Attributes
    ----------
    pose : (K, 3) ndarray of float64
        Estimate after each scan, map frame; row 0 is ``[0, 0, 0]``.
    stamps_s : (K,) ndarray of float64
        Scan time stamps.
    track : (T, 3) ndarray of float64
        The study's track: the estimate at the start of every iteration and after every update.
    logodds : (R, C) ndarray of float32
        Final log-odds map.
    grid : GridSpec
        Its placement (map frame).
    update_scans : (U,) ndarray of int64
        Scan index of each update.
    neff, max_weight, corr_max : (U,) ndarray of float64
        ``N_eff`` and the largest weight after each update (before any resampling), and the largest
        correlation (or scan log-likelihood) over the particles.
    resampled : (U,) ndarray of bool
        Whether the update resampled.
    skipped_updates : int
        Update scans skipped for want of a valid end point.
    timings : dict
        Seconds: ``wall_s``, ``predict_s``, ``update_s`` (weights, and matching with the proposal),
        ``map_s``, ``resample_s``, ``scan_s`` (beams to body frame); ``loop_s`` with a pose graph,
        ``offset_s`` with a time offset, ``output_map_s`` with the RBPF (its output map, made at the end).
    snapshots : list of (int, ndarray, GridSpec)
        ``(scan index, log-odds copy, grid)`` after each requested scan.
    config : SlamConfig
    graph : GraphRecord or None
        The pose graph (``pose_graph.enabled``), else ``None``.
    odom_time_offset_s : float
        The odometry time offset used (``time_offset``; 0 when off).
    rbpf : dict or None
        With ``rbpf.enabled``: :meth:`pfslam.rbpf.Rbpf.summary` at the end (``N_eff``, resampling,
        tiles, seconds per phase); else ``None``.
    odometry_scale : dict or None
        With ``odometry_scale.enabled``: :meth:`pfslam.frontend.odomscale.OdometryScale.summary` (the
        final scale, its range, the number of estimates); else ``None``.
    """

    pose: F64
    stamps_s: F64
    track: F64
    logodds: NDArray[np.float32]
    grid: GridSpec
    update_scans: NDArray[np.int64]
    neff: F64
    max_weight: F64
    corr_max: F64
    resampled: NDArray[np.bool_]
    skipped_updates: int
    timings: dict[str, float]
    snapshots: list[tuple[int, NDArray[np.float32], GridSpec]] = field(default_factory=list)
    config: SlamConfig = field(default_factory=SlamConfig)
    graph: GraphRecord | None = None
    odom_time_offset_s: float = 0.0
    rbpf: dict[str, Any] | None = None
    odometry_scale: dict[str, Any] | None = None

    @property
    def occupied(self) -> NDArray[np.bool_]:
        """``(R, C)`` cells whose log-odds exceed the configured threshold."""
        return self.logodds > self.config.map.occupied_threshold

    @property
    def scans_per_s(self) -> float:
        """Scans processed per second of wall time."""
        return len(self.pose) / max(self.timings["wall_s"], 1e-12)


class _PathBuffer:
    """A growing ``(n, 3)`` array of poses (amortised O(1) appends; :meth:`view` without a copy)."""

    def __init__(self) -> None:
        self._a = np.zeros((256, 3))
        self._n = 0

    def append(self, pose: ArrayLike) -> None:
        if self._n == len(self._a):
            self._a = np.concatenate([self._a, np.zeros_like(self._a)])
        self._a[self._n] = pose
        self._n += 1

    def view(self) -> F64:
        return self._a[: self._n]


def rbpf_config(cfg: SlamConfig) -> RbpfConfig:
    """The :class:`~pfslam.rbpf.RbpfConfig` of ``cfg.rbpf``: particles, gating, resampling and map
    placement come from the configuration's own sections (scan classification is done before)."""
    g, r = cfg.gating, cfg.rbpf
    assert g.travel_m is not None and g.turn_rad is not None  # SlamConfig checks it
    return RbpfConfig(
        particles=cfg.particles, update_travel_m=g.travel_m, update_turn_rad=g.turn_rad, resample_threshold=cfg.resample.threshold,
        resampler=cfg.resample.method, resolution_m=cfg.map.resolution_m, tile_cells=r.tile_cells,
        map_half_width_m=cfg.map.half_width_m, trace_misses=r.trace_misses, min_hit_ratio=r.min_hit_ratio,
        count_per_scan=r.count_per_scan, refine_final=r.refine_final, min_fit_ratio=r.min_fit_ratio,
        max_skips=r.max_skips, stale_search_yaw_rad=r.stale_search_yaw_rad,
        stale_fit_gain=r.stale_fit_gain, sensor=r.sensor, proposal=r.proposal,
    )  # fmt: skip


def estimate_odometry_offset(log: ScanLog, cfg: SlamConfig) -> float:
    """The odometry time offset of ``time_offset.offset_s = "auto"`` (seconds, a multiple of 0.01).

    Runs ``cfg`` without the offset and without loop closure on the first ``time_offset.scans`` scans,
    and returns the offset in −0.3 … 0.3 s that best explains its update poses' heading changes
    (:func:`~pfslam.frontend.timeoffset.estimate_time_offset`); 0 with fewer than 10 updates.
    """
    prefix = log.slice(0, min(len(log), cfg.time_offset.scans))
    first = run(prefix, cfg.with_({"time_offset.offset_s": None, "pose_graph.enabled": False}))
    scans = np.r_[0, first.update_scans]
    if len(scans) < 10:
        return 0.0
    candidates = np.round(np.arange(-30, 31) * 0.01, 2)
    offset, _ = estimate_time_offset(prefix.stamps_s, prefix.odom_pose, scans, first.pose[scans, 2], candidates)
    return offset


def apply_time_offset(log: ScanLog, cfg: SlamConfig) -> tuple[ScanLog, float]:
    """The log with its odometry read at each stamp plus the configured offset, and that offset."""
    spec = cfg.time_offset.offset_s
    if spec is None:
        return log, 0.0
    offset = estimate_odometry_offset(log, cfg) if spec == "auto" else float(spec)
    if offset != 0.0:
        log = replace(log, odom_pose=shift_odometry(log.stamps_s, log.odom_pose, offset))
    return log, offset


def _collect(steps: list[Step], pose: F64) -> dict[str, object]:
    """The per-update arrays and the study's track (the estimate at the start of every iteration and after every update)."""
    ups = [s for s in steps if s.updated]
    track = [p for prev, s in zip(steps, steps[1:]) for p in ([prev.pose] + ([s.update_pose] if s.updated else []))]
    return dict(
        pose=pose, track=np.array(track, dtype=np.float64).reshape(-1, 3),
        update_scans=np.array([s.scan for s in ups], dtype=np.int64), neff=np.array([s.neff for s in ups]),
        max_weight=np.array([s.max_weight for s in ups]), corr_max=np.array([s.score_max for s in ups]),
        resampled=np.array([s.resampled for s in ups], dtype=bool), skipped_updates=sum(s.skipped for s in steps),
    )  # fmt: skip


def _rbpf_output_map(slam: ParticleSlam, log: ScanLog, pose: F64, steps: list[Step]) -> LogOddsMap:
    """The RBPF's output map: the study's log-odds map of its update scans (``rbpf.map_scans = "all"``:
    of every scan) placed along the best particle's path ``pose`` (K, 3), timed as ``output_map_s``."""
    with slam._timed("output_map_s"):
        mapped = range(len(log)) if slam.config.rbpf.map_scans == "all" else [0, *(s.scan for s in steps if s.updated)]
        return map_from_poses(log, pose, mapped, slam.config)[0]


def run(
    log: ScanLog,
    config: SlamConfig | None = None,
    progress: bool = False,
    snapshot_scans: Iterable[int] | None = None,
) -> SlamResult:
    """Run particle-filter SLAM over a log: :meth:`ParticleSlam.update` on every scan, in order.

    Parameters
    ----------
    log : ScanLog
        Scans, beam angles, odometry, joints and robot description.
    config : SlamConfig, optional
        Defaults to ``SlamConfig()`` (the study's configuration).
    progress : bool
        Show a tqdm progress bar (scans/s).
    snapshot_scans : iterable of int, optional
        Scan indices after which to keep a copy of the map.

    Returns
    -------
    SlamResult
    """
    cfg = SlamConfig() if config is None else config
    if not np.isfinite(log.ranges_m).any():
        raise ValueError(f"{log.name}: every range of every scan is NaN or infinite; nothing to map")
    t_start = time.perf_counter()
    log, offset_s = apply_time_offset(log, cfg)
    t_offset = time.perf_counter() - t_start
    slam = ParticleSlam.for_log(log, cfg)
    wanted = set() if snapshot_scans is None else {int(s) for s in snapshot_scans}
    steps, snapshots = [], []
    scans: Iterable[int] = range(len(log))
    if progress:
        from tqdm.auto import tqdm

        scans = tqdm(scans, unit="scan", desc=log.name)
    for k in scans:
        joints, angles = None if log.joints_rad is None else log.joints_rad[k], log.beam_angles(k) if log.per_scan_angles else None
        steps.append(slam.update(log.ranges_m[k], log.odom_pose[k], joints, angles))
        if k in wanted:
            grid_map = slam.map()
            snapshots.append((k, grid_map.logodds.copy(), grid_map.spec))
    corrected = slam.finish(steps)
    pose = np.array([s.pose for s in steps]) if corrected is None else corrected
    grid_map = slam.map() if slam.rbpf is None else _rbpf_output_map(slam, log, pose, steps)
    timings = dict(slam.timings, **({"offset_s": t_offset} if cfg.time_offset.offset_s is not None else {}))
    timings["wall_s"] = time.perf_counter() - t_start
    return SlamResult(
        stamps_s=np.asarray(log.stamps_s, dtype=np.float64).copy(), logodds=grid_map.logodds, grid=grid_map.spec,
        timings=timings, snapshots=snapshots, config=cfg, graph=None if slam.graph is None else slam.graph.record(),
        odom_time_offset_s=offset_s, rbpf=None if slam.rbpf is None else slam.rbpf.summary(),
        odometry_scale=None if slam.odometry_scale is None else slam.odometry_scale.summary(),
        **_collect(steps, pose),  # type: ignore[arg-type]
    )  # fmt: skip
