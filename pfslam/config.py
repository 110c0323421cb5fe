"""The configuration of a run: one frozen dataclass per component, nested in :class:`SlamConfig`.

Like Cartographer's ``trajectory_builder_2d { motion_filter, ceres_scan_matcher, submaps }`` and
``pose_graph { constraint_builder, optimization_problem }``, each component reads only its own
section, and each section checks its own values when it is made::

    SlamConfig
      particles, seed                     the rules that span components live here too
      scan         ScanConfig             which beams are hits, no returns, floor (pfslam.scans)
      motion       MotionConfig           the prediction model and its noise (pfslam.motion)
        noise      NoiseConfig
      gating       GatingConfig           when an update is due (pfslam.frontend.gating)
      map          MapConfig              the log-odds map (pfslam.mapping)
      weighting    WeightingConfig        correlation, offset search, temperature (pfslam.likelihood)
      proposal     ProposalConfig         the improved proposal (pfslam.frontend.proposal)
        matcher    MatcherConfig
          field    FieldConfig            what the likelihood field is built from
          window   WindowConfig           the exhaustive search of the heaviest particle
          climb    ClimbConfig            the hill climb of every particle
      resample     ResampleConfig         (pfslam.resample)
      estimate     EstimateConfig         heaviest particle or weighted mean
      pose_graph   PoseGraphConfig        loop closure (pfslam.backend)
        odometry, constraints (with its own matcher), optimization
      time_offset  TimeOffsetConfig       the odometry's time offset (pfslam.frontend.timeoffset)
      odometry_scale OdometryScaleConfig  the odometry's distance scale, online (pfslam.frontend.odomscale)
      rbpf         RbpfSection            per-particle maps, the RBPF (pfslam.rbpf, pfslam.maps)
        sensor, proposal

A configuration is written down as nested plain values (:meth:`SlamConfig.to_dict`, read back by
:meth:`SlamConfig.from_dict`), as TOML (:func:`to_toml`, :func:`from_toml`; ``pfslam run --config FILE``),
and changed by dotted paths (``cfg.with_({"proposal.matcher.field.min_hit_ratio": 0.3})``). Every
``metrics.json`` carries the whole configuration it was made with.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from .checks import at_least_one, non_negative, one_of, optional_positive, positive
from .frontend.odomscale import OdometryScaleConfig
from .mapping import LOG4
from .motion import noise_vector
from .rbpf import ProposalConfig as RbpfProposalConfig
from .rbpf import SensorModelConfig
from .rbpf import RbpfConfig
from .resample import RESAMPLERS

NoiseSpec = float | tuple[float, float, float]
SearchSpec = tuple[float, int, float, int]
C = TypeVar("C")


# --- the study's steps -------------------------------------------------------------------------


@dataclass(frozen=True)
class ScanConfig:
    """Scan classification (:class:`pfslam.scans.ScanClassifier`).

    Beams with a NaN range or below ``range_min_m`` are invalid; beams at or beyond the range limit are
    "no return": they clear free space up to ``no_return_clear_m`` (or to where a tilted beam comes
    down to ``ground_height_m``) but are not end points. End points lower than ``ground_height_m``
    above the ground are floor hits and are dropped.

    Attributes
    ----------
    range_min_m, range_max_m : float or None
        Valid range limits; ``None`` takes the log's.
    max_hit_range_m : float or None
        Hits at or beyond this range count as no returns too, for the map and the matcher alike
        (long beams end far from where their angle error puts them). ``None``: the range limit only.
    no_return_clear_m : float
        How far a no-return beam clears free space (0: not at all).
    ground_height_m : float
        End points lower than this above the ground are floor hits.
    """

    range_min_m: float | None = None
    range_max_m: float | None = None
    max_hit_range_m: float | None = None
    no_return_clear_m: float = 4.0
    ground_height_m: float = 0.1

    def __post_init__(self) -> None:
        optional_positive(self, "range_max_m", "max_hit_range_m")
        if self.range_min_m is not None:
            non_negative(self, "range_min_m")
        non_negative(self, "no_return_clear_m")
        if not math.isfinite(self.ground_height_m):
            raise ValueError(f"ScanConfig.ground_height_m must be finite, got {self.ground_height_m!r}")

    def limits(self, log_range_min_m: float, log_range_max_m: float) -> tuple[float, float]:
        """``(range_min_m, range_max_m)`` of hits: the log's unless set, capped by ``max_hit_range_m``."""
        rmin = log_range_min_m if self.range_min_m is None else self.range_min_m
        rmax = log_range_max_m if self.range_max_m is None else self.range_max_m
        if not (0 <= rmin < rmax):
            raise ValueError(f"bad range limits [{rmin}, {rmax})")
        if self.max_hit_range_m is not None:
            rmax = min(rmax, self.max_hit_range_m)
        return rmin, rmax


@dataclass(frozen=True)
class NoiseConfig:
    """Prediction noise (standard deviations ``[x_m, y_m, yaw_rad]``, a scalar meaning all three).

    Attributes
    ----------
    std : float or (3,) tuple
        Per prediction step: per scan, or per update when :attr:`MotionConfig.noise_at` is
        ``"update"``. For the SE(2) model it is in the body frame.
    per_motion : float or (3,) tuple or None
        SE(2) only: extra standard deviation per metre / radian of the step's motion
        (:func:`pfslam.motion.predict_se2`); the additive model does not use it (an ablation may
        switch the noise on alone, without the model). ``None``: none.
    """

    std: NoiseSpec = 3e-2
    per_motion: NoiseSpec | None = None

    def __post_init__(self) -> None:
        try:
            noise_vector(self.std)
            if self.per_motion is not None:
                noise_vector(self.per_motion)
        except ValueError as e:
            raise ValueError(f"NoiseConfig: {e}") from None


@dataclass(frozen=True)
class MotionConfig:
    """The prediction step (:class:`pfslam.motion.MotionModel`).

    Attributes
    ----------
    model : {"additive", "se2"}
        The study's ``mu + delta_mu + noise`` (odometry-frame increments) or the SE(2) composition
        ``mu ⊕ (u + e)`` (body-frame increments).
    noise : NoiseConfig
    noise_at : {"scan", "update"}
        ``"scan"``: every scan moves and diffuses the particles (the study). ``"update"``: every scan
        moves them by the odometry alone, and the noise of the motion accumulated since the last update
        is added once, when an update is due (GMapping, with motion gating; SE(2) only). A run with one
        particle adds no noise at updates: there is nobody to compare it with.
    """

    model: str = "additive"
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    noise_at: str = "scan"

    def __post_init__(self) -> None:
        one_of(self, "model", ("additive", "se2"))
        one_of(self, "noise_at", ("scan", "update"))
        if self.noise_at == "update" and self.model != "se2":
            raise ValueError("MotionConfig.noise_at='update' needs model='se2' (the accumulated motion is in the body frame)")


@dataclass(frozen=True)
class GatingConfig:
    """When an update (weights, map, resampling) is due (:class:`pfslam.frontend.gating.UpdateGate`).

    Attributes
    ----------
    every_scans : int
        One update every ``every_scans`` scans (the study's ``it % 2 == 0``: 2), when no motion
        threshold is set.
    travel_m, turn_rad : float or None
        Motion gating (GMapping's ``linearUpdate`` / ``angularUpdate``): an update is due once the
        motion since the last one reaches ``travel_m`` metres or ``turn_rad`` radians; either set
        replaces ``every_scans``. Needs ``MotionConfig(noise_at="update")``.
    """

    every_scans: int = 2
    travel_m: float | None = None
    turn_rad: float | None = None

    def __post_init__(self) -> None:
        at_least_one(self, "every_scans")
        for name in ("travel_m", "turn_rad"):
            if getattr(self, name) is not None:
                non_negative(self, name)

    @property
    def by_motion(self) -> bool:
        """Whether motion thresholds, not a scan count, decide."""
        return self.travel_m is not None or self.turn_rad is not None


@dataclass(frozen=True)
class MapConfig:
    """The log-odds map (:meth:`pfslam.mapping.LogOddsMap.from_config`).

    Attributes
    ----------
    resolution_m : float
        Cell size (the study: 0.05 m).
    half_width_m, chunk_m, margin_m : float
        Initial map ``GridSpec.centred(resolution_m, half_width_m)``; growth by whole chunks of
        ``chunk_m`` when anything comes within ``margin_m`` of an edge.
    logodds_step, logodds_min, logodds_max : float
        Update of a hit cell (``log 4``) and clipping bounds.
    occupied_threshold : float
        Log-odds above which a cell is occupied.
    free_step : float or None
        Decrement of a free cell (``None``: ``logodds_step``, the study's).
    sticky : float or None
        Log-odds at or above which free space no longer clears a cell (``None``: never, the study's).
        A level beam passes over an obstacle that a pitched beam saw; sticky cells keep it.
    """

    resolution_m: float = 0.05
    half_width_m: float = 20.0
    chunk_m: float = 10.0
    margin_m: float = 1.0
    logodds_step: float = LOG4
    logodds_min: float = -10 * LOG4
    logodds_max: float = 10 * LOG4
    occupied_threshold: float = 0.0
    free_step: float | None = None
    sticky: float | None = None

    def __post_init__(self) -> None:
        positive(self, "resolution_m", "half_width_m", "chunk_m", "logodds_step")
        non_negative(self, "margin_m")
        if not (self.logodds_min < 0 < self.logodds_max):
            raise ValueError(f"MapConfig needs logodds_min < 0 < logodds_max, got {self.logodds_min}, {self.logodds_max}")
        if not (self.logodds_min <= self.occupied_threshold < self.logodds_max):
            raise ValueError(f"MapConfig.occupied_threshold {self.occupied_threshold} must lie in [logodds_min, logodds_max)")
        if self.free_step is not None:
            non_negative(self, "free_step")


@dataclass(frozen=True)
class WeightingConfig:
    """How the weights follow a scan (:class:`pfslam.likelihood.CorrelationWeights`; with the
    scan-matching proposal, the matched log-likelihood takes the correlation's place).

    Attributes
    ----------
    temperature : float
        ``log_w += score / temperature`` (the study's softmax: 1).
    beam_stride : int
        Use every ``beam_stride``-th end point for the weights (the map always uses all).
    search : (xy_step_m, xy_half, yaw_step_rad, yaw_half) or None
        Course-style search of the best correlation on a grid of offsets around each particle, which
        then moves there. ``None``: off (the study's).
    """

    temperature: float = 1.0
    beam_stride: int = 1
    search: SearchSpec | None = None

    def __post_init__(self) -> None:
        positive(self, "temperature")
        at_least_one(self, "beam_stride")
        if self.search is not None and len(self.search) != 4:
            raise ValueError("WeightingConfig.search must be (xy_step_m, xy_half, yaw_step_rad, yaw_half) or None")


@dataclass(frozen=True)
class ResampleConfig:
    """Resampling (:class:`pfslam.resample.Resampler`).

    Attributes
    ----------
    method : {"stratified", "systematic", "multinomial"}
    threshold : float
        Resample when ``N_eff < threshold · N`` (the study: 25 %; its prose, not its pseudo-code).
    """

    method: str = "stratified"
    threshold: float = 0.25

    def __post_init__(self) -> None:
        one_of(self, "method", RESAMPLERS)
        if not (0.0 <= self.threshold <= 1.0):
            raise ValueError(f"ResampleConfig.threshold must be in [0, 1], got {self.threshold}")


@dataclass(frozen=True)
class EstimateConfig:
    """The pose estimate of the particle set (:func:`pfslam.slam.estimate_pose`).

    Attributes
    ----------
    method : {"heaviest", "mean"}
        The study's heaviest particle, or the weighted mean (heading averaged on the circle).
    """

    method: str = "heaviest"

    def __post_init__(self) -> None:
        one_of(self, "method", ("heaviest", "mean"))


# --- the improved proposal ---------------------------------------------------------------------


@dataclass(frozen=True)
class FieldConfig:
    """The matcher's likelihood field and the map it is built from (:mod:`pfslam.frontend.hitmiss`).

    Attributes
    ----------
    source : {"logodds", "hits"}
        The occupied cells of the log-odds map, or every cell with at least one end point so far (a
        hit-count grid beside the map; the study's polygon carving erodes walls, the count keeps them).
    sigma_m, max_dist_m : float
        End-point standard deviation, and the distance at which the field floors.
    cleared_logodds : float or None
        ``source="hits"`` only: a hit cell counts only while its log-odds stays above this value (what
        free space clears again and again leaves the field). ``None``: off.
    min_hit_ratio : float or None
        ``source="hits"`` only: count misses too (beams traced cell by cell), and let a hit cell count
        only while it was hit in at least this fraction of the scans that observed it. ``None``: off.
    miss_margin_m : float
        Beams count no miss within this distance of their end (whole cells).
    keep_hits : int or None
        Cells hit at least this often stay whatever their misses (``None``: no such floor).
    """

    source: str = "logodds"
    sigma_m: float = 0.05
    max_dist_m: float = 0.3
    cleared_logodds: float | None = None
    min_hit_ratio: float | None = None
    miss_margin_m: float = 0.0
    keep_hits: int | None = None

    def __post_init__(self) -> None:
        one_of(self, "source", ("logodds", "hits"))
        positive(self, "sigma_m", "max_dist_m")
        non_negative(self, "miss_margin_m")
        if self.min_hit_ratio is not None and not (0.0 < self.min_hit_ratio <= 1.0):
            raise ValueError(f"FieldConfig.min_hit_ratio must be in (0, 1] or None, got {self.min_hit_ratio}")
        if self.source != "hits" and (self.cleared_logodds is not None or self.min_hit_ratio is not None):
            raise ValueError("FieldConfig.cleared_logodds and min_hit_ratio need source='hits'")
        if self.keep_hits is not None:
            at_least_one(self, "keep_hits")


@dataclass(frozen=True)
class WindowConfig:
    """The exhaustive search of :func:`pfslam.frontend.scanmatch.match_scan` (half-widths; 0: none)."""

    xy_m: float = 0.6
    yaw_rad: float = 0.2
    xy_step_m: float = 0.1
    yaw_step_rad: float = 0.02

    def __post_init__(self) -> None:
        non_negative(self, "xy_m", "yaw_rad")
        positive(self, "xy_step_m", "yaw_step_rad")


@dataclass(frozen=True)
class ClimbConfig:
    """The hill climb of :func:`pfslam.frontend.scanmatch.refine_poses` (steps halved ``halvings`` times)."""

    xy_step_m: float = 0.05
    yaw_step_rad: float = 0.02
    halvings: int = 4
    max_iters: int = 40

    def __post_init__(self) -> None:
        positive(self, "xy_step_m", "yaw_step_rad")
        for name in ("halvings", "max_iters"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 0):
                raise ValueError(f"ClimbConfig.{name} must be a non-negative integer, got {v!r}")


@dataclass(frozen=True)
class MatcherConfig:
    """The front end's scan matcher: its field, its window, its climb and its motion prior.

    Attributes
    ----------
    field : FieldConfig
    window : WindowConfig
    climb : ClimbConfig
    prior_xy_m, prior_yaw_rad : float or None
        A motion prior in the heaviest particle's match: standard deviations of the correction away
        from the odometry prediction, penalised as ``−½ (|Δt|² / prior_xy_m² + Δyaw² / prior_yaw_rad²)``.
        ``None``: no prior.
    """

    # (dataclasses.field spelled out: the setting named `field` shadows it in the class body)
    field: FieldConfig = dataclasses.field(default_factory=FieldConfig)
    window: WindowConfig = dataclasses.field(default_factory=WindowConfig)
    climb: ClimbConfig = dataclasses.field(default_factory=ClimbConfig)
    prior_xy_m: float | None = None
    prior_yaw_rad: float | None = None

    def __post_init__(self) -> None:
        optional_positive(self, "prior_xy_m", "prior_yaw_rad")


@dataclass(frozen=True)
class ProposalConfig:
    """Where the particles are drawn from (:class:`pfslam.frontend.proposal.ScanMatchProposal`).

    Attributes
    ----------
    kind : {"motion", "scanmatch"}
        ``"motion"``: the motion model alone, weights from the map correlation (the study).
        ``"scanmatch"``: GMapping's improved proposal. At each update the scan is matched against the
        likelihood field of a window of the map around the heaviest particle (the window reaches
        ``ScanConfig.max_hit_range_m`` + 1 m): one particle is moved by ``match_scan``; several are all
        shifted by the correction found for the heaviest, then each climbs with ``refine_poses``; the
        weights take ``log_w + ll / temperature`` (``ll``: the scan log-likelihood).
    matcher : MatcherConfig
    """

    kind: str = "motion"
    matcher: MatcherConfig = field(default_factory=MatcherConfig)

    def __post_init__(self) -> None:
        one_of(self, "kind", ("motion", "scanmatch"))


# --- the back end ------------------------------------------------------------------------------


@dataclass(frozen=True)
class OdometryEdgeConfig:
    """Odometry edges between consecutive nodes: the matcher's motion since the previous node, with
    standard deviations ``sigma_xy_m`` / ``sigma_yaw_rad`` plus ``sigma_per_motion`` times the motion."""

    sigma_xy_m: float = 0.02
    sigma_yaw_rad: float = 0.005
    sigma_per_motion: float = 0.05

    def __post_init__(self) -> None:
        positive(self, "sigma_xy_m", "sigma_yaw_rad")
        non_negative(self, "sigma_per_motion")


@dataclass(frozen=True)
class LoopMatcherConfig:
    """The back end's own scan-to-submap matcher (:func:`pfslam.backend.loopclosure.match_submap`).

    Attributes
    ----------
    points : int
        At most this many end points of the node's scan.
    window_xy_m, window_yaw_rad, yaw_step_rad : float
        The search window (``±``) and its heading step.
    block : int
        Cells per block of the branch and bound.
    sigma_m, field_max_m : float
        The submap's likelihood field.
    min_score : float
        A normalised score of at least this adds a loop edge.
    climb : ClimbConfig
        The hill climb that refines the best match (its own, not the front end's).
    """

    points: int = 120
    window_xy_m: float = 1.5
    window_yaw_rad: float = 0.3
    yaw_step_rad: float = 0.01
    block: int = 4
    sigma_m: float = 0.05
    field_max_m: float = 0.3
    min_score: float = 0.7
    climb: ClimbConfig = field(default_factory=ClimbConfig)

    def __post_init__(self) -> None:
        at_least_one(self, "points", "block")
        positive(self, "window_xy_m", "window_yaw_rad", "yaw_step_rad", "sigma_m", "field_max_m")
        if not (0.0 <= self.min_score <= 1.0):
            raise ValueError(f"LoopMatcherConfig.min_score must be in [0, 1], got {self.min_score}")


@dataclass(frozen=True)
class ConstraintBuilderConfig:
    """Which closures are searched and which are kept (:class:`pfslam.backend.graphmap.GraphMapper`).

    Attributes
    ----------
    every : int
        Every ``every``-th node's scan is matched...
    max_candidates, min_gap_nodes, max_dist_m
        ...against up to ``max_candidates`` old submaps whose last node is at least ``min_gap_nodes``
        before it and whose anchor is within ``max_dist_m``.
    matcher : LoopMatcherConfig
    edge_sigma_xy_m, edge_sigma_yaw_rad : float
        Standard deviations of a loop edge.
    anisotropic : bool
        Shape the translation information by the curvature of the match score
        (:func:`pfslam.backend.loopclosure.anisotropic_information`): a corridor's length is barely
        constrained.
    gate_sigmas : float or None
        Reject a closure whose correction exceeds this many standard deviations of what the graph
        allows between the two nodes (plus the consistency tolerances). ``None``: no gate.
    consistency : bool
        Accept a closure only when its correction agrees (within ``consistency_xy_m``,
        ``consistency_yaw_rad``) with the current estimate or with another closure of a node less than
        ``consistency_nodes`` back; others wait for such a partner.
    """

    every: int = 3
    max_candidates: int = 3
    min_gap_nodes: int = 40
    max_dist_m: float = 6.0
    matcher: LoopMatcherConfig = field(default_factory=LoopMatcherConfig)
    edge_sigma_xy_m: float = 0.05
    edge_sigma_yaw_rad: float = 0.01
    anisotropic: bool = True
    gate_sigmas: float | None = 3.0
    consistency: bool = True
    consistency_nodes: int = 30
    consistency_xy_m: float = 0.1
    consistency_yaw_rad: float = 0.02

    def __post_init__(self) -> None:
        at_least_one(self, "every", "max_candidates", "consistency_nodes")
        non_negative(self, "min_gap_nodes")
        positive(self, "max_dist_m", "edge_sigma_xy_m", "edge_sigma_yaw_rad", "consistency_xy_m", "consistency_yaw_rad")
        optional_positive(self, "gate_sigmas")


@dataclass(frozen=True)
class OptimizationConfig:
    """When and how the graph is optimised (:func:`pfslam.backend.posegraph.optimize`).

    Attributes
    ----------
    kernel : {"none", "huber", "cauchy"}
        Robust kernel of the loop edges, of scale ``kernel_scale``.
    kernel_scale : float
    trigger_mahalanobis : float
        Optimise when a new loop edge disagrees with the current poses by more than this...
    optimize_every : int
        ...at most once every this many nodes (and once at the end).
    prune_mahalanobis : float
        Loop edges left with a larger error are dropped and the graph optimised again.
    iterations : int
        At most this many iterations per optimisation.
    """

    kernel: str = "huber"
    kernel_scale: float = 3.0
    trigger_mahalanobis: float = 3.0
    optimize_every: int = 10
    prune_mahalanobis: float = 15.0
    iterations: int = 10

    def __post_init__(self) -> None:
        from .backend.posegraph import ROBUST_KERNELS

        one_of(self, "kernel", ROBUST_KERNELS)
        positive(self, "kernel_scale", "prune_mahalanobis")
        non_negative(self, "trigger_mahalanobis")
        at_least_one(self, "optimize_every", "iterations")


@dataclass(frozen=True)
class PoseGraphConfig:
    """Loop closure: a pose graph of the update poses (needs one particle and the scan matcher on hits).

    Each update adds a node and an odometry edge; every ``submap_nodes`` nodes close a submap (their end
    points in the frame of their middle node); the constraint builder matches scans against old
    submaps and adds loop edges; the optimisation bends the graph, after which the matcher's hit
    counts are rebuilt from the corrected nodes and the current pose follows its node. The result's
    pose at every scan is its node's corrected pose composed with the odometry since that node, and
    the log-odds map is built from the corrected nodes.

    Attributes
    ----------
    enabled : bool
    submap_nodes : int
    odometry : OdometryEdgeConfig
    constraints : ConstraintBuilderConfig
    optimization : OptimizationConfig
    """

    enabled: bool = False
    submap_nodes: int = 20
    odometry: OdometryEdgeConfig = field(default_factory=OdometryEdgeConfig)
    constraints: ConstraintBuilderConfig = field(default_factory=ConstraintBuilderConfig)
    optimization: OptimizationConfig = field(default_factory=OptimizationConfig)

    def __post_init__(self) -> None:
        at_least_one(self, "submap_nodes")


@dataclass(frozen=True)
class TimeOffsetConfig:
    """The odometry's time offset against the scans (:mod:`pfslam.frontend.timeoffset`).

    Attributes
    ----------
    offset_s : float or "auto" or None
        Read each scan's odometry at its stamp plus this offset. ``"auto"``: estimate it first
        (offsets −0.3 … 0.3 s in 0.01 s steps) from a run of this configuration without the offset and
        without loop closure on the first ``scans`` scans; the run then starts over with it.
        ``None``: the log's odometry as it is.
    scans : int
    """

    offset_s: float | str | None = None
    scans: int = 600

    def __post_init__(self) -> None:
        if self.offset_s is not None and self.offset_s != "auto":
            if isinstance(self.offset_s, str) or not math.isfinite(self.offset_s):
                raise ValueError(f"TimeOffsetConfig.offset_s must be a finite number, 'auto' or None, got {self.offset_s!r}")
        if not (isinstance(self.scans, int) and self.scans >= 10):
            raise ValueError(f"TimeOffsetConfig.scans must be at least 10, got {self.scans!r}")


# --- per-particle maps ---------------------------------------------------------------------------


@dataclass(frozen=True)
class RbpfSection:
    """The Rao-Blackwellized filter (:mod:`pfslam.rbpf`): every particle with its own map, on shared
    copy-on-write tiles (:mod:`pfslam.maps`).

    Its particles, gating, resampling and map resolution are the configuration's own sections; this
    section holds only what the shared-map filter has no counterpart for. The RBPF carries its motion
    noise in its proposal and takes its weights from its sensor model, so with it the ``motion`` noise
    is zero and ``weighting`` stays at its defaults (checked).

    Attributes
    ----------
    enabled : bool
    tile_cells : int
        Tile side in cells (a power of two).
    trace_misses : bool
        Trace every beam into the maps' miss counts (free space in :meth:`pfslam.slam.ParticleSlam.map`).
    min_hit_ratio : float or None
        The field keeps the cells hit in at least this fraction of the scans that saw them
        (:attr:`pfslam.rbpf.RbpfConfig.min_hit_ratio`); ``None``: every cell ever hit.
    count_per_scan : bool
        Hits and misses counted once per cell and scan (:attr:`pfslam.rbpf.RbpfConfig.count_per_scan`).
    refine_final : bool
        At the end, every scan's pose climbed on the heaviest particle's final map
        (:attr:`pfslam.rbpf.RbpfConfig.refine_final`).
    min_fit_ratio : float or None
        Skip an update whose scan fits no pose in the window (:attr:`pfslam.rbpf.RbpfConfig.min_fit_ratio`).
    max_skips : int
        The most updates in a row it may skip.
    stale_search_yaw_rad, stale_fit_gain : float
        Skip only where a pose farther out fits that many times better
        (:attr:`pfslam.rbpf.RbpfConfig.stale_search_yaw_rad`).
    sensor : pfslam.rbpf.SensorModelConfig
        The end-point model: σ, the field's reach, and the beam-correlation length (no temperature).
    proposal : pfslam.rbpf.ProposalConfig
        The improved proposal of each particle on its own map.
    map_scans : {"updates", "all"}
        Which scans make the output map (:attr:`pfslam.slam.SlamResult.logodds`), each placed at its
        pose on the heaviest particle's path and mapped with the ``map`` section (so ``map.sticky``
        acts there, and only there: the particles' own maps are their tiles): ``"updates"`` (the
        default) the update scans, the path's nodes, as GMapping renders its best particle's map;
        ``"all"`` every scan, at the estimate after it (the odometry's between updates). The path and
        every other output are the same either way.
    """

    enabled: bool = False
    tile_cells: int = 32
    trace_misses: bool = False
    min_hit_ratio: float | None = RbpfConfig.min_hit_ratio
    count_per_scan: bool = RbpfConfig.count_per_scan
    refine_final: bool = RbpfConfig.refine_final
    min_fit_ratio: float | None = RbpfConfig.min_fit_ratio
    max_skips: int = RbpfConfig.max_skips
    stale_search_yaw_rad: float = RbpfConfig.stale_search_yaw_rad
    stale_fit_gain: float = RbpfConfig.stale_fit_gain
    sensor: SensorModelConfig = field(default_factory=SensorModelConfig)
    proposal: RbpfProposalConfig = field(default_factory=RbpfProposalConfig)
    map_scans: str = "updates"

    def __post_init__(self) -> None:
        if self.tile_cells < 2 or self.tile_cells & (self.tile_cells - 1):
            raise ValueError(f"RbpfSection.tile_cells must be a power of two >= 2, got {self.tile_cells}")
        one_of(self, "map_scans", ("updates", "all"))


# --- the whole ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class SlamConfig:
    """Every setting of :func:`pfslam.slam.run` (defaults: the study's configuration).

    Attributes
    ----------
    particles : int
        Number of particles ``N`` (the study: 1200 and 2000).
    seed : int or None
        ``None``: nondeterministic; every integer (0 included) is deterministic.
    scan, motion, gating, map, weighting, proposal, resample, estimate, pose_graph, time_offset, odometry_scale, rbpf
        One section per component (see the module docstring).

    The rules that span components are checked here: motion gating moves the particles by the
    odometry at every scan and diffuses them at updates (``motion.noise_at="update"``, and only then);
    the scan-matching proposal needs ``scan.max_hit_range_m`` (its window's reach); loop closure needs
    the scan matcher on hit counts and one particle.
    """

    particles: int = 2000
    seed: int | None = 0
    scan: ScanConfig = field(default_factory=ScanConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    gating: GatingConfig = field(default_factory=GatingConfig)
    map: MapConfig = field(default_factory=MapConfig)
    weighting: WeightingConfig = field(default_factory=WeightingConfig)
    proposal: ProposalConfig = field(default_factory=ProposalConfig)
    resample: ResampleConfig = field(default_factory=ResampleConfig)
    estimate: EstimateConfig = field(default_factory=EstimateConfig)
    pose_graph: PoseGraphConfig = field(default_factory=PoseGraphConfig)
    time_offset: TimeOffsetConfig = field(default_factory=TimeOffsetConfig)
    odometry_scale: OdometryScaleConfig = field(default_factory=OdometryScaleConfig)
    rbpf: RbpfSection = field(default_factory=RbpfSection)

    def __post_init__(self) -> None:
        at_least_one(self, "particles")
        if self.seed is not None and not (isinstance(self.seed, int) and self.seed >= 0):
            raise ValueError(f"SlamConfig.seed must be a non-negative integer or None, got {self.seed!r}")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            want = _SECTIONS.get(f.name)
            if want is not None and not isinstance(v, want):
                raise TypeError(f"SlamConfig.{f.name} must be a {want.__name__}, got {type(v).__name__}")
        if self.gating.by_motion != (self.motion.noise_at == "update"):
            raise ValueError("SlamConfig: motion gating (gating.travel_m / turn_rad) and motion.noise_at='update' go together: "
                             "with gating the particles move by the odometry at every scan and are diffused at updates")
        if self.proposal.kind == "scanmatch" and self.scan.max_hit_range_m is None:
            raise ValueError("SlamConfig: proposal.kind='scanmatch' needs scan.max_hit_range_m (the reach of the matcher's window)")
        if self.pose_graph.enabled:
            fc = self.proposal.matcher.field
            if self.proposal.kind != "scanmatch" or self.particles != 1 or fc.source != "hits":
                raise ValueError("SlamConfig: pose_graph.enabled needs proposal.kind='scanmatch', particles=1 and proposal.matcher.field.source='hits'")
            if fc.cleared_logodds is not None or fc.min_hit_ratio is not None:
                raise ValueError("SlamConfig: pose_graph.enabled does not support proposal.matcher.field.cleared_logodds or min_hit_ratio")
        if self.rbpf.enabled:
            self._check_rbpf()

    def _check_rbpf(self) -> None:
        """The rules of ``rbpf.enabled``: what the per-particle filter reads from the other sections."""
        why = []
        if self.gating.travel_m is None or self.gating.turn_rad is None:
            why.append("motion gating with both gating.travel_m and gating.turn_rad")
        if self.proposal.kind != "motion" or self.pose_graph.enabled:
            why.append("proposal.kind='motion' and no pose_graph (each particle matches on its own map instead)")
        if self.scan.max_hit_range_m != self.rbpf.sensor.max_range_m:
            why.append(f"scan.max_hit_range_m equal to rbpf.sensor.max_range_m ({self.rbpf.sensor.max_range_m})")
        if noise_vector(self.motion.noise.std).any() or self.motion.noise.per_motion is not None:
            why.append("motion.noise zero (the RBPF's proposal carries the motion noise: rbpf.proposal.noise_*)")
        if self.weighting != WeightingConfig():
            why.append("weighting at its defaults (the weights come from rbpf.sensor)")
        if self.estimate.method != "heaviest":
            why.append("estimate.method='heaviest' (the output is the heaviest particle's path)")
        if why:
            raise ValueError("SlamConfig: rbpf.enabled needs " + "; ".join(why))

    # --- changing and writing down ---

    def with_(self, changes: Mapping[str, Any] | None = None, /, **top: Any) -> SlamConfig:
        """A copy with some settings changed, by dotted path or top-level name.

        All changes are made together and the whole is checked once, so that settings which must
        change together (motion gating and the motion noise) can.

        >>> cfg = SlamConfig().with_({"motion.model": "se2", "weighting.temperature": 5.0}, particles=40)
        >>> cfg.motion.model, cfg.weighting.temperature, cfg.particles
        ('se2', 5.0, 40)
        """
        nested: dict[str, Any] = {}
        for path, value in {**dict(changes or {}), **top}.items():
            *heads, leaf = path.split(".")
            d = nested
            for h in heads:
                d = d.setdefault(h, {})
                if not isinstance(d, dict):
                    raise KeyError(f"{path!r} changes a section that another change sets whole")
            d[leaf] = value
        return _from_plain(self, nested, "")

    def to_dict(self) -> dict[str, Any]:
        """Nested plain values (tuples as lists), read back by :meth:`from_dict`."""
        return _to_plain(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], base: SlamConfig | None = None) -> SlamConfig:
        """A configuration from nested plain values; what ``data`` leaves out comes from ``base``
        (default: the study's). Unknown keys are an error that names them.

        >>> SlamConfig.from_dict({"particles": 30, "motion": {"noise": {"std": [0.1, 0.1, 0.01]}}}).motion.noise.std
        (0.1, 0.1, 0.01)
        """
        return _from_plain(base if base is not None else cls(), data, "")

    def leaves(self) -> Iterator[tuple[str, Any]]:
        """``(dotted path, value)`` of every setting that is not a section, in declaration order."""
        yield from _leaves(self, "")


_SECTIONS: dict[str, type] = {
    "scan": ScanConfig, "motion": MotionConfig, "gating": GatingConfig, "map": MapConfig,
    "weighting": WeightingConfig, "proposal": ProposalConfig, "resample": ResampleConfig,
    "estimate": EstimateConfig, "pose_graph": PoseGraphConfig, "time_offset": TimeOffsetConfig,
    "odometry_scale": OdometryScaleConfig, "rbpf": RbpfSection,
}  # fmt: skip


def _is_section(value: Any) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _leaves(obj: Any, prefix: str) -> Iterator[tuple[str, Any]]:
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if _is_section(v):
            yield from _leaves(v, prefix + f.name + ".")
        else:
            yield prefix + f.name, v


def replace_path(config: SlamConfig, path: str, value: Any) -> SlamConfig:
    """A copy of ``config`` with the setting at a dotted path replaced (``config.with_({path: value})``).

    Raises ``KeyError`` naming the path when it does not exist; the sections' own checks run again.
    """
    return config.with_({path: value})


def _coerce(value: Any) -> Any:
    return tuple(_coerce(v) for v in value) if isinstance(value, list) else value


def _to_plain(obj: Any) -> Any:
    if _is_section(obj):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (tuple, list)):
        return [_to_plain(v) for v in obj]
    return obj


def _from_plain(base: Any, data: Mapping[str, Any], where: str) -> Any:
    if not isinstance(data, Mapping):
        raise TypeError(f"{where.rstrip('.') or 'the configuration'} must be a table of settings, got {data!r}")
    fields = {f.name: f for f in dataclasses.fields(base)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise KeyError(f"unknown setting(s) {', '.join(where + u for u in unknown)}; {where.rstrip('.') or 'SlamConfig'} has {sorted(fields)}")
    changes = {}
    for name, value in data.items():
        current = getattr(base, name)
        if _is_section(current) and isinstance(value, Mapping):
            changes[name] = _from_plain(current, value, f"{where}{name}.")
        elif _is_section(current) and not isinstance(value, type(current)):
            raise TypeError(f"{where}{name} is a section ({type(current).__name__}); got {value!r}")
        else:
            changes[name] = _coerce(value)
    return dataclasses.replace(base, **changes)


# --- TOML ----------------------------------------------------------------------------------------

NONE_IN_TOML = "none"
"""TOML has no null: a setting that is ``None`` is written (and may be given) as the string ``"none"``."""


def _toml_value(v: Any) -> str:
    if v is None:
        return f'"{NONE_IN_TOML}"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) and not math.isfinite(v) else repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def to_toml(config: SlamConfig, base: str | None = None) -> str:
    """The whole configuration as TOML, one table per section (``None`` as ``"none"``).

    With ``base`` (a profile name) only the settings that differ from that profile are written,
    after a ``base = "..."`` line: the short form of a variant.
    """
    from .profiles import PROFILES

    ref = None if base is None else dict(PROFILES[base].leaves())
    tables: dict[str, list[str]] = {}
    for path, v in config.leaves():
        if ref is not None and ref[path] == v:
            continue
        table, _, key = path.rpartition(".")
        tables.setdefault(table, []).append(f"{key} = {_toml_value(v)}")
    out = [] if base is None else [f'base = "{base}"']
    out += tables.pop("", [])
    for table, lines in tables.items():
        out += ["", f"[{table}]", *lines]
    return "\n".join(out) + "\n"


def _nones(data: Any, base: Any, where: str) -> Any:
    """Replace ``"none"`` by ``None`` where the setting may be ``None`` (its type says so)."""
    if not isinstance(data, Mapping):
        return data
    out = {}
    types = {f.name: str(f.type) for f in dataclasses.fields(base)}
    for k, v in data.items():
        if k in types and _is_section(getattr(base, k)):
            out[k] = _nones(v, getattr(base, k), where + k + ".")
        elif v == NONE_IN_TOML and k in types and "None" in types[k]:
            out[k] = None
        else:
            out[k] = v
    return out


def from_toml(text: str) -> SlamConfig:
    """A configuration from TOML: an optional ``base = "<profile>"``, then any settings by section.

    >>> cfg = from_toml('base = "benchmark"\\nparticles = 30\\n[proposal.matcher.field]\\nmin_hit_ratio = "none"\\n')
    >>> cfg.particles, cfg.proposal.matcher.field.min_hit_ratio, cfg.proposal.kind
    (30, None, 'scanmatch')
    """
    import tomllib

    from .profiles import PROFILES

    data = tomllib.loads(text)
    base_name = data.pop("base", "study")
    if base_name not in PROFILES:
        raise KeyError(f"base = {base_name!r} is not a profile; profiles: {sorted(PROFILES)}")
    base = PROFILES[base_name]
    return SlamConfig.from_dict(_nones(data, base, ""), base=base)


# --- describing a configuration ------------------------------------------------------------------


@dataclass(frozen=True)
class Departure:
    """One setting in which a configuration departs from a reference one.

    Attributes
    ----------
    setting : str
        Its dotted path (``"weighting.temperature"``).
    reference, value
        Its value in the reference configuration (the study's) and in the described one.
    why : str
        The reason given for it (``""``: none given).
    """

    setting: str
    reference: Any
    value: Any
    why: str


def format_value(value: Any) -> str:
    """A setting's value as a page shows it: integers as integers, floats to 4 significant digits
    (never in exponent form above 1000), tuples in parentheses, ``None`` as ``none``.

    >>> format_value(1200), format_value(12886.0), format_value(2.772588722239781), format_value(0.001)
    ('1200', '12886', '2.773', '0.001')
    >>> format_value((0.05, 0.05, 0.05)), format_value(None), format_value(True), format_value("se2")
    ('(0.05, 0.05, 0.05)', 'none', 'true', 'se2')
    """
    if value is None:
        return NONE_IN_TOML
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        if value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return f"{value:.4g}" if abs(value) < 1e3 else f"{value:.0f}"
    if isinstance(value, (tuple, list)):
        return "(" + ", ".join(format_value(v) for v in value) + ")"
    return str(value)


def departures(config: SlamConfig, against: SlamConfig | None = None,
               reasons: Mapping[str, str] | None = None) -> list[Departure]:
    """Every setting in which ``config`` differs from ``against`` (default: the study's defaults),
    in the configuration's order, each with its reason from ``reasons`` (dotted path → text).

    Raises ``KeyError`` when ``reasons`` names a setting that does not exist (a typo would otherwise
    leave a departure unexplained without a word).

    >>> [(d.setting, d.reference, d.value) for d in departures(SlamConfig(particles=40, seed=3))]
    [('particles', 2000, 40), ('seed', 0, 3)]
    """
    ref = dict((against if against is not None else SlamConfig()).leaves())
    why = dict(reasons or {})
    unknown = sorted(set(why) - set(ref))
    if unknown:
        raise KeyError(f"reasons for unknown settings {unknown}")
    return [Departure(path, ref[path], v, why.get(path, "")) for path, v in config.leaves() if ref[path] != v]


def describe(config: SlamConfig, against: SlamConfig | None = None, reasons: Mapping[str, str] | None = None,
             names: tuple[str, str] = ("study", "this chapter")) -> str:
    """The configuration a page runs, as Markdown: one row per departure from ``against`` (default:
    the study's), with the reference's value, this one's and why (``reasons``: dotted path → text).

    Parameters
    ----------
    config, against : SlamConfig
    reasons : mapping of str to str, optional
        E.g. ``{**pfslam.profiles.REASONS["best"], "particles": "fewer, so that the page builds quickly"}``.
    names : (str, str)
        The two columns' headers: the reference and the described configuration.

    Returns
    -------
    str
        A Markdown table (or one sentence when nothing departs), ending with a line that says every
        other setting is the reference's.

    Examples
    --------
    >>> print(describe(SlamConfig(particles=40), reasons={"particles": "a quick page"}))
    | setting | study | this chapter | why |
    |---|---|---|---|
    | `particles` | 2000 | 40 | a quick page |
    <BLANKLINE>
    Every other setting is the study's.
    <BLANKLINE>
    """
    rows = departures(config, against, reasons)
    if not rows:
        return f"Every setting is the {names[0]}'s.\n"
    lines = [f"| setting | {names[0]} | {names[1]} | why |", "|---|---|---|---|"]
    for d in rows:
        cells = [f"`{d.setting}`", format_value(d.reference), format_value(d.value), d.why or "—"]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + f"\n\nEvery other setting is the {names[0]}'s.\n"
