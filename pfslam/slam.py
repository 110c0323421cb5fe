"""The study's particle-filter SLAM (its Algorithm 1): configuration, the loop, and its result.

::

    particles at [0, 0, 0], equal weights; map from the first scan
    for each later scan k:
        estimate (heaviest particle) -> track
        predict with the odometry increment of scan k
        every `downsample`-th scan (the study's "it % 2 == 0", it = k + 1):
            correlation of the scan with the map for every particle; alpha <- alpha·softmax(corr / T)
            estimate -> track
            update the map with the scan at the estimate
            resample if N_eff < resample_threshold·N

Resampling condition: the study's pseudo-code says ``if N_eff > threshold``, its prose says "when
N_eff is lower than a threshold"; we follow the prose (resampling a healthy particle set only adds
noise, and resampling a degenerate one is the point).

After a resampling the weights are equal, so "the heaviest particle" would be whichever copy comes
first; the loop moves a copy of the particle that was heaviest before resampling to index 0, so the
estimate does not jump to an arbitrary particle.

Scans: beams with a NaN range or below ``range_min_m`` are invalid; beams at or beyond ``range_max_m``
are "no return" (they clear free space up to ``no_return_clear_m``, or to where the beam comes down to
``ground_height_m``, but are not end points); end points
lower than ``ground_height_m`` above the ground (``z_body + robot.com_height_m``) are floor hits. Invalid
beams and floor hits are dropped from both the correlation and the map; no-return beams do not count
in the correlation. A scan left with no end point skips its update (counted in
``SlamResult.skipped_updates``); a log where no scan has a finite range is an error.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from .geometry import se2_compose
from .grid import GridSpec
from .likelihood import (
    map_correlation,
    normalise_log_weights,
    offset_grid,
    search_correlation,
    update_log_weights,
    weights_from_log,
)
from .logs.log import ScanLog
from .mapping import LOG4, LogOddsMap
from .motion import noise_vector, predict_additive, predict_se2
from .resample import RESAMPLERS
from .robot import Robot, ThorHead
from .graphmap import GraphMapper, GraphRecord
from .hitmiss import HitMissCounts
from .loopclosure import compose_at_scans
from .posegraph import ROBUST_KERNELS
from .scanmatch import field_floor, likelihood_field, local_field, local_window, match_scan, refine_poses
from .timeoffset import estimate_time_offset, shift_odometry

F64 = NDArray[np.float64]

NoiseSpec = float | tuple[float, float, float]
SearchSpec = tuple[float, int, float, int]


@dataclass(frozen=True)
class SlamConfig:
    """Every setting of :func:`run` (defaults: the study's configuration).

    Attributes
    ----------
    particles : int
        Number of particles ``N`` (the study: 1200 and 2000).
    downsample : int
        One update every ``downsample`` predictions (the study: 2).
    motion : {"additive", "se2"}
        Prediction model: the study's ``mu + delta_mu + noise`` or the SE(2) composition.
    noise : float or (3,) tuple
        Prediction noise standard deviation ``[x_m, y_m, yaw_rad]`` per scan (the study: 3e-2).
        For ``"se2"`` it is in the body frame.
    noise_per_motion : float or (3,) tuple or None
        ``"se2"`` only: extra noise per metre / radian of motion (see :func:`pfslam.motion.predict_se2`).
    resample_threshold : float
        Resample when ``N_eff < resample_threshold · N`` (the study: 25 %).
    resampler : {"stratified", "systematic", "multinomial"}
    resolution_m : float
        Map cell size (the study: 0.05 m).
    map_half_width_m, map_chunk_m, map_margin_m : float
        Initial map ``GridSpec.centred(resolution_m, map_half_width_m)``; growth by chunks.
    logodds_step, logodds_min, logodds_max, occupied_threshold : float
        Map update (``log 4``), clipping bounds, and the log-odds above which a cell is occupied.
    logodds_free_step, logodds_sticky : float or None
        Decrement of free cells (``None``: ``logodds_step``, the study's), and the log-odds at or above
        which free space no longer clears a cell (``None``: never sticky, the study's). A level beam
        passes over an obstacle that a pitched beam saw; sticky cells keep such obstacles in the map.
    range_min_m, range_max_m : float or None
        Valid range limits; ``None`` takes the log's.
    no_return_clear_m : float
        How far a no-return beam clears free space.
    ground_height_m : float
        End points lower than this above the ground are floor hits.
    temperature : float
        Softmax temperature (the study: 1).
    search : (xy_step_m, xy_half, yaw_step_rad, yaw_half) or None
        Course-style search of the best correlation on a grid of offsets around each particle, which
        then moves there (``None``: off, as in the study).
    beam_stride : int
        Use every ``beam_stride``-th end point in the correlation (the map always uses all).
    estimate : {"heaviest", "mean"}
        The pose estimate: the study's heaviest particle, or the weighted mean (circular in yaw).
    seed : int or None
        ``None``: nondeterministic; every integer (0 included) is deterministic.
    update_travel_m, update_turn_rad : float or None
        Motion gating (GMapping's ``linearUpdate`` / ``angularUpdate``): when either is set, it replaces
        ``downsample``. Every scan moves the particles by the odometry increment without noise; an update
        happens once the motion since the last update reaches ``update_travel_m`` metres or
        ``update_turn_rad`` radians, and then (``N > 1``) adds the noise ``noise + noise_per_motion ·
        [d, d, |dyaw|]`` of the accumulated motion, in the body frame. ``None``: off (the study's).
    proposal : {"none", "scanmatch"}
        ``"scanmatch"``: GMapping's improved proposal. At each update the scan (hits below
        ``match_max_range_m``; farther beams count as no return, for the map too) is matched against the
        likelihood field (:mod:`pfslam.scanmatch`) of a window of the map around the heaviest particle:
        one particle is moved by :func:`~pfslam.scanmatch.match_scan`; several are all shifted by the
        correction that ``match_scan`` finds for the heaviest, then each climbs with
        :func:`~pfslam.scanmatch.refine_poses`; the weights take ``log_w + ll / temperature`` (``ll``:
        the scan log-likelihood) instead of the map correlation. ``"none"``: the study's correlation.
    match_map : {"logodds", "hits"}
        What the field is built from: the occupied cells of the log-odds map, or every cell with at least
        one end point so far (a hit-count grid kept beside the map; the study's polygon carving erodes
        walls one cell thick, which the hit count keeps).
    match_sigma_m, match_max_dist_m : float
        Likelihood field: end-point standard deviation, and the distance where it floors.
    match_max_range_m : float
        Hits at or beyond this range are no returns when ``proposal="scanmatch"``.
    match_search_xy_m, match_search_yaw_rad, match_search_xy_step_m, match_search_yaw_step_rad : float
        The exhaustive window of :func:`~pfslam.scanmatch.match_scan` (half-widths and steps; 0: none).
    match_xy_step_m, match_yaw_step_rad, match_halvings, match_max_iters
        The hill climb (:func:`~pfslam.scanmatch.refine_poses`).
    match_cleared_logodds : float or None
        ``match_map="hits"`` only: a cell hit at least once counts for the field only while its log-odds
        stays above this value, so that what free space has cleared again and again (people walking by)
        leaves the field. ``None``: every cell ever hit counts (the default).
    match_min_hit_ratio : float or None
        ``match_map="hits"`` only: count misses too (the beams traced cell by cell,
        :class:`~pfslam.hitmiss.HitMissCounts`), and let a cell hit at least once count for the field
        only while it was hit in at least this fraction of the scans that observed it (hit or crossed).
        ``None``: off (the default). Beams count no miss within ``match_miss_margin_m`` of their end
        (rounded to whole cells); cells hit at least ``match_keep_hits`` times stay whatever their misses
        (``None``: no such floor).
    prior_xy_m, prior_yaw_rad : float or None
        A motion prior in the matcher (``proposal="scanmatch"``, the heaviest particle's match): standard
        deviations (m, rad) of the correction away from the odometry prediction, penalised as
        ``−½ (|Δt|² / prior_xy_m² + Δyaw² / prior_yaw_rad²)`` in the search and the climb
        (:func:`~pfslam.scanmatch.match_scan`). ``None``: no prior (the default).
    odom_time_offset_s : float or "auto" or None
        Read each scan's odometry at its stamp plus this offset (seconds; :func:`~pfslam.timeoffset.shift_odometry`).
        ``"auto"``: estimate it first (:func:`~pfslam.timeoffset.estimate_time_offset`, offsets −0.3 … 0.3 s
        in 0.01 s steps) from a run of this configuration without the offset and without loop closure on
        the first ``odom_time_offset_scans`` scans; the run then starts over with it
        (``SlamResult.odom_time_offset_s``). ``None``: the log's odometry as it is (the default).
    loop_closure : bool
        Keep a pose graph of the update poses (nodes) and close loops (needs ``proposal="scanmatch"``,
        one particle and ``match_map="hits"``). Each update adds a node and an odometry edge: the
        matcher's motion since the previous node, with standard deviations ``loop_odom_sigma_xy_m`` /
        ``loop_odom_sigma_yaw_rad`` plus ``loop_odom_sigma_per_motion`` times the motion. Every
        ``loop_submap_nodes`` nodes close a submap (their end points in the frame of their middle
        node). Every ``loop_every``-th node's scan (at most ``loop_points`` end points) is matched
        against up to ``loop_max_candidates`` old submaps (last node at least ``loop_min_gap_nodes``
        before it, anchor within ``loop_max_dist_m``) by :func:`~pfslam.loopclosure.match_submap`
        (window ``±loop_window_xy_m``, ``±loop_window_yaw_rad`` in steps of ``loop_yaw_step_rad``, blocks of
        ``loop_block`` cells; field ``loop_sigma_m``, ``loop_field_max_m``); a normalised score of at
        least ``loop_min_score`` adds a loop edge (standard deviations ``loop_edge_sigma_xy_m``,
        ``loop_edge_sigma_yaw_rad``; with ``loop_anisotropic``, the translation information is shaped by the
        curvature of the match score, :func:`~pfslam.loopclosure.anisotropic_information`, so that a
        corridor's length is barely constrained; robust kernel ``loop_kernel`` of scale
        ``loop_kernel_scale``). With ``loop_consistency``, a closure is only accepted when the correction it
        asks agrees (within ``loop_consistency_xy_m``, ``loop_consistency_yaw_rad``) with the current
        estimate or with that of another closure of a node less than ``loop_consistency_nodes`` back
        (:func:`~pfslam.loopclosure.corrections_agree`); others wait for such a partner. Before that,
        with ``loop_gate_sigmas`` set, a closure whose correction exceeds ``loop_gate_sigmas`` times the
        standard deviation that the graph allows between the two nodes (:func:`~pfslam.posegraph.path_variance`
        of the edges' variances), plus those tolerances, is rejected as implausible. The graph
        is optimised (:func:`~pfslam.posegraph.optimize`, at most ``loop_graph_iters`` iterations) when a
        new loop edge disagrees with the current poses by more than ``loop_trigger_mahalanobis``, at most
        once every ``loop_optimize_every`` nodes, and once at the end; loop edges left with a
        Mahalanobis error above ``loop_prune_mahalanobis`` are dropped and the graph optimised again.
        After each optimisation the hit counts the matcher reads are rebuilt from the corrected nodes,
        and the current pose follows its node. The result's ``pose`` at every scan is its node's
        corrected pose composed with the odometry since that node; the log-odds map (and every snapshot)
        is built from the corrected nodes. ``False``: off (the default).
    """

    particles: int = 2000
    downsample: int = 2
    motion: str = "additive"
    noise: NoiseSpec = 3e-2
    noise_per_motion: NoiseSpec | None = None
    resample_threshold: float = 0.25
    resampler: str = "stratified"
    resolution_m: float = 0.05
    map_half_width_m: float = 20.0
    map_chunk_m: float = 10.0
    map_margin_m: float = 1.0
    logodds_step: float = LOG4
    logodds_min: float = -10 * LOG4
    logodds_max: float = 10 * LOG4
    occupied_threshold: float = 0.0
    logodds_free_step: float | None = None
    logodds_sticky: float | None = None
    range_min_m: float | None = None
    range_max_m: float | None = None
    no_return_clear_m: float = 4.0
    ground_height_m: float = 0.1
    temperature: float = 1.0
    search: SearchSpec | None = None
    beam_stride: int = 1
    estimate: str = "heaviest"
    seed: int | None = 0
    update_travel_m: float | None = None
    update_turn_rad: float | None = None
    proposal: str = "none"
    match_map: str = "logodds"
    match_sigma_m: float = 0.05
    match_max_dist_m: float = 0.3
    match_max_range_m: float = 15.0
    match_search_xy_m: float = 0.6
    match_search_yaw_rad: float = 0.2
    match_search_xy_step_m: float = 0.1
    match_search_yaw_step_rad: float = 0.02
    match_xy_step_m: float = 0.05
    match_yaw_step_rad: float = 0.02
    match_halvings: int = 4
    match_max_iters: int = 40
    match_cleared_logodds: float | None = None
    match_min_hit_ratio: float | None = None
    match_miss_margin_m: float = 0.0
    match_keep_hits: int | None = None
    prior_xy_m: float | None = None
    prior_yaw_rad: float | None = None
    odom_time_offset_s: float | str | None = None
    odom_time_offset_scans: int = 600
    loop_closure: bool = False
    loop_odom_sigma_xy_m: float = 0.02
    loop_odom_sigma_yaw_rad: float = 0.005
    loop_odom_sigma_per_motion: float = 0.05
    loop_submap_nodes: int = 20
    loop_every: int = 3
    loop_points: int = 120
    loop_max_candidates: int = 3
    loop_min_gap_nodes: int = 40
    loop_max_dist_m: float = 6.0
    loop_window_xy_m: float = 1.5
    loop_window_yaw_rad: float = 0.3
    loop_yaw_step_rad: float = 0.01
    loop_block: int = 4
    loop_sigma_m: float = 0.05
    loop_field_max_m: float = 0.3
    loop_min_score: float = 0.7
    loop_edge_sigma_xy_m: float = 0.05
    loop_edge_sigma_yaw_rad: float = 0.01
    loop_anisotropic: bool = True
    loop_gate_sigmas: float | None = 3.0
    loop_consistency: bool = True
    loop_consistency_nodes: int = 30
    loop_consistency_xy_m: float = 0.1
    loop_consistency_yaw_rad: float = 0.02
    loop_kernel: str = "huber"
    loop_kernel_scale: float = 3.0
    loop_trigger_mahalanobis: float = 3.0
    loop_optimize_every: int = 10
    loop_prune_mahalanobis: float = 15.0
    loop_graph_iters: int = 10

    @property
    def gated(self) -> bool:
        """Whether motion gating replaces ``downsample``."""
        return self.update_travel_m is not None or self.update_turn_rad is not None

    def __post_init__(self) -> None:
        if self.particles < 1:
            raise ValueError(f"SlamConfig.particles must be at least 1, got {self.particles}")
        if self.downsample < 1:
            raise ValueError(f"SlamConfig.downsample must be at least 1, got {self.downsample}")
        if self.motion not in ("additive", "se2"):
            raise ValueError(f"SlamConfig.motion must be 'additive' or 'se2', got {self.motion!r}")
        try:
            noise_vector(self.noise)
            if self.noise_per_motion is not None:
                noise_vector(self.noise_per_motion)
        except ValueError as e:
            raise ValueError(f"SlamConfig.noise: {e}") from None
        if not (0.0 <= self.resample_threshold <= 1.0):
            raise ValueError(f"SlamConfig.resample_threshold must be in [0, 1], got {self.resample_threshold}")
        if self.resampler not in RESAMPLERS:
            raise ValueError(f"SlamConfig.resampler must be one of {sorted(RESAMPLERS)}, got {self.resampler!r}")
        if not (self.resolution_m > 0):
            raise ValueError(f"SlamConfig.resolution_m must be positive, got {self.resolution_m}")
        if not (self.temperature > 0) or not math.isfinite(self.temperature):
            raise ValueError(f"SlamConfig.temperature must be positive, got {self.temperature}")
        if self.estimate not in ("heaviest", "mean"):
            raise ValueError(f"SlamConfig.estimate must be 'heaviest' or 'mean', got {self.estimate!r}")
        if self.beam_stride < 1:
            raise ValueError(f"SlamConfig.beam_stride must be at least 1, got {self.beam_stride}")
        if not (self.no_return_clear_m >= 0):
            raise ValueError(f"SlamConfig.no_return_clear_m must be non-negative, got {self.no_return_clear_m}")
        if self.search is not None and len(self.search) != 4:
            raise ValueError("SlamConfig.search must be (xy_step_m, xy_half, yaw_step_rad, yaw_half) or None")
        for name in ("update_travel_m", "update_turn_rad"):
            v = getattr(self, name)
            if v is not None and not (v >= 0 and math.isfinite(v)):
                raise ValueError(f"SlamConfig.{name} must be non-negative and finite or None, got {v}")
        if self.proposal not in ("none", "scanmatch"):
            raise ValueError(f"SlamConfig.proposal must be 'none' or 'scanmatch', got {self.proposal!r}")
        if self.match_map not in ("logodds", "hits"):
            raise ValueError(f"SlamConfig.match_map must be 'logodds' or 'hits', got {self.match_map!r}")
        for name in ("match_sigma_m", "match_max_dist_m", "match_max_range_m", "match_search_xy_step_m",
                     "match_search_yaw_step_rad", "match_xy_step_m", "match_yaw_step_rad"):
            if not (getattr(self, name) > 0):
                raise ValueError(f"SlamConfig.{name} must be positive, got {getattr(self, name)}")
        for name in ("match_search_xy_m", "match_search_yaw_rad", "match_halvings", "match_max_iters"):
            if not (getattr(self, name) >= 0):
                raise ValueError(f"SlamConfig.{name} must be non-negative, got {getattr(self, name)}")
        for name in ("prior_xy_m", "prior_yaw_rad"):
            v = getattr(self, name)
            if v is not None and not (v > 0 and math.isfinite(v)):
                raise ValueError(f"SlamConfig.{name} must be positive and finite or None, got {v}")
        if self.odom_time_offset_s is not None and self.odom_time_offset_s != "auto":
            if isinstance(self.odom_time_offset_s, str) or not math.isfinite(self.odom_time_offset_s):
                raise ValueError(f"SlamConfig.odom_time_offset_s must be a finite number, 'auto' or None, got {self.odom_time_offset_s!r}")
        if self.odom_time_offset_scans < 10:
            raise ValueError(f"SlamConfig.odom_time_offset_scans must be at least 10, got {self.odom_time_offset_scans}")
        if self.loop_closure:
            if self.proposal != "scanmatch" or self.particles != 1 or self.match_map != "hits":
                raise ValueError("SlamConfig.loop_closure needs proposal='scanmatch', particles=1 and match_map='hits'")
            if self.match_cleared_logodds is not None or self.match_min_hit_ratio is not None:
                raise ValueError("SlamConfig.loop_closure: match_cleared_logodds and match_min_hit_ratio are not supported with it")
        if not (self.match_miss_margin_m >= 0):
            raise ValueError(f"SlamConfig.match_miss_margin_m must be >= 0, got {self.match_miss_margin_m}")
        if self.match_min_hit_ratio is not None and not (0.0 < self.match_min_hit_ratio <= 1.0):
            raise ValueError(f"SlamConfig.match_min_hit_ratio must be in (0, 1] or None, got {self.match_min_hit_ratio}")
        for name in ("loop_odom_sigma_xy_m", "loop_odom_sigma_yaw_rad", "loop_window_yaw_rad", "loop_yaw_step_rad",
                     "loop_sigma_m", "loop_field_max_m", "loop_edge_sigma_xy_m", "loop_edge_sigma_yaw_rad",
                     "loop_kernel_scale", "loop_max_dist_m", "loop_window_xy_m", "loop_prune_mahalanobis",
                     "loop_consistency_xy_m", "loop_consistency_yaw_rad"):
            if not (getattr(self, name) > 0):
                raise ValueError(f"SlamConfig.{name} must be positive, got {getattr(self, name)}")
        for name in ("loop_submap_nodes", "loop_every", "loop_points", "loop_max_candidates", "loop_block",
                     "loop_optimize_every", "loop_graph_iters", "loop_consistency_nodes"):
            if not (getattr(self, name) >= 1):
                raise ValueError(f"SlamConfig.{name} must be at least 1, got {getattr(self, name)}")
        if not (self.loop_min_gap_nodes >= 0 and self.loop_odom_sigma_per_motion >= 0 and self.loop_trigger_mahalanobis >= 0):
            raise ValueError("SlamConfig.loop_min_gap_nodes, loop_odom_sigma_per_motion and loop_trigger_mahalanobis must be >= 0")
        if self.loop_gate_sigmas is not None and not (self.loop_gate_sigmas > 0):
            raise ValueError(f"SlamConfig.loop_gate_sigmas must be positive or None, got {self.loop_gate_sigmas}")
        if not (0.0 <= self.loop_min_score <= 1.0):
            raise ValueError(f"SlamConfig.loop_min_score must be in [0, 1], got {self.loop_min_score}")
        if self.loop_kernel not in ROBUST_KERNELS:
            raise ValueError(f"SlamConfig.loop_kernel must be one of {ROBUST_KERNELS}, got {self.loop_kernel!r}")

    def with_(self, **changes: object) -> SlamConfig:
        """A copy with some fields changed (``dataclasses.replace``)."""
        return replace(self, **changes)  # type: ignore[arg-type]


PROFILES: dict[str, SlamConfig] = {
    # the study as written: additive motion, noise 3e-2 on every axis, untempered softmax, no search
    "study": SlamConfig(),
    # measured on the simulated data_0 (2000 particles; see docs of each field and the report of issue 3)
    "best": SlamConfig(
        motion="se2",  # each particle moves along its own heading
        noise=(0.001, 0.001, 0.001),  # per scan, body frame: ~3x the simulated odometry's per-scan error...
        noise_per_motion=(0.05, 0.05, 0.05),  # ...plus 5 % of the motion (scale and turn errors ~2 %)
        temperature=17.0,  # tempered softmax: N_eff stays ~830 instead of collapsing to 1 (T=15 breaks data_0, T=20-60 data_1)
        resampler="systematic",
        estimate="mean",  # weighted mean: the heaviest particle jumps and smears the map
        logodds_sticky=2 * LOG4,  # walls seen twice survive level beams passing over low obstacles
    ),
}
# the Freiburg benchmark, first round (issue 4): GMapping's improved proposal, one configuration for all
# three logs (Intel 0.0412, FR079 0.0744, MIT CSAIL 0.0367 m); the base of the benchmark's ablation
PROFILES["scanmatch"] = SlamConfig(
    particles=1,  # the scan matcher does the work: 5 or 20 (one shared map) measured no better on MIT
    # CSAIL and FR079, and 5 broke Intel (0.7-0.8 m, two seeds) — the report of issue 4
    motion="se2",
    noise=(0.02, 0.02, 0.01),  # at each update (N > 1 only): body frame...
    noise_per_motion=(0.1, 0.1, 0.1),  # ...plus 10 % of the motion since the last update
    temperature=20.0,  # scan log-likelihoods are in the hundreds: tempered, N_eff does not collapse
    resampler="systematic",
    resample_threshold=0.5,
    update_travel_m=0.2,  # GMapping's linearUpdate / angularUpdate
    update_turn_rad=0.1,
    proposal="scanmatch",
    match_map="hits",
)
# the Freiburg benchmark (issue 4): the same, one configuration for all three logs, plus (measured with
# python -m pfslam.ablation, each switched off alone):
PROFILES["benchmark"] = PROFILES["scanmatch"].with_(
    # the odometry is ~0.1 s ahead of the scans on FR079 and MIT CSAIL, on time on Intel: estimated from a
    # first run over 600 scans (-0.13 / -0.10 / 0.00 s)
    odom_time_offset_s="auto",
    # hits and misses: cells hit in under 30 % of the scans that saw them (people walking by) leave the
    # matcher's field; 0.15 and 0.3 keep Intel, 0.35-0.45 break it, while FR079 gains up to 0.45
    match_min_hit_ratio=0.3,
)
"""Named configurations: ``"study"`` (faithful), ``"best"`` (what reaches the accuracy targets on the
simulated THOR data), ``"scanmatch"`` (the real Freiburg logs: motion-gated scan matching) and
``"benchmark"`` (that, with the odometry time offset estimated and moving objects faded from the
matcher's map)."""


@dataclass(frozen=True, eq=False)
class SlamResult:
    """What :func:`run` returns: poses, the map, per-update statistics and timings.

    Attributes
    ----------
    pose : (K, 3) ndarray of float64
        Estimate (heaviest particle) after each scan, map frame; row 0 is ``[0, 0, 0]``.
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
        correlation over the particles.
    resampled : (U,) ndarray of bool
        Whether the update resampled.
    skipped_updates : int
        Update scans skipped for want of a valid end point.
    timings : dict
        Seconds: ``wall_s``, ``predict_s``, ``update_s`` (correlation and weights), ``map_s``,
        ``resample_s``, ``scan_s`` (beams to body frame).
    snapshots : list of (int, ndarray, GridSpec)
        ``(scan index, log-odds copy, grid)`` after each requested scan.
    config : SlamConfig
    graph : GraphRecord or None
        The pose graph (``loop_closure=True``), else ``None``.
    odom_time_offset_s : float
        The odometry time offset used (``SlamConfig.odom_time_offset_s``; 0 when off).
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

    @property
    def occupied(self) -> NDArray[np.bool_]:
        """``(R, C)`` cells whose log-odds exceed the configured threshold."""
        return self.logodds > self.config.occupied_threshold

    @property
    def scans_per_s(self) -> float:
        """Scans processed per second of wall time."""
        return len(self.pose) / max(self.timings["wall_s"], 1e-12)


@dataclass(frozen=True)
class ScanPoints:
    """One scan reduced to what the filter needs (body frame, metres)."""

    hits_xy_m: F64  # (H, 2) end points of valid hits, beam order
    vertices_xy_m: F64  # (M, 2) polygon vertices: hits and no-return clearing points, beam order
    origin_xy_m: F64  # (2,) lidar position


def sensor_frame(robot: Robot, joints_rad: F64 | None) -> tuple[F64, F64]:
    """``(D, t)``: the sensor plane in the body frame, so that a beam of range ``r`` at angle ``a``
    ends at ``t + r·(D[:, 0] cos a + D[:, 1] sin a)``.

    Derived from ``robot.scan_to_body`` (any robot whose scan is planar in its sensor frame).

    Returns
    -------
    D : (3, 2) ndarray of float64
        Body-frame images of the sensor's x and y axes.
    t : (3,) ndarray of float64
        Sensor origin in the body frame.
    """
    p = robot.scan_to_body(np.array([0.0, 1.0, 1.0]), np.array([0.0, 0.0, np.pi / 2]), joints_rad)
    return np.stack([p[1] - p[0], p[2] - p[0]], axis=-1), p[0]


def _sensor_frames(log: ScanLog) -> tuple[F64, F64]:
    """``(K, 3, 2)`` and ``(K, 3)`` sensor frames of every scan (vectorised for the THOR head)."""
    k = len(log)
    if log.joints_rad is not None and isinstance(log.robot, ThorHead):
        T = log.robot.T_body_lidar(log.joints_rad[:, 0], log.joints_rad[:, 1])
        return np.ascontiguousarray(T[:, :3, :2]), np.ascontiguousarray(T[:, :3, 3])
    if log.joints_rad is None:
        d, t = sensor_frame(log.robot, None)
        return np.broadcast_to(d, (k, 3, 2)), np.broadcast_to(t, (k, 3))
    frames = [sensor_frame(log.robot, j) for j in log.joints_rad]
    return np.stack([f[0] for f in frames]), np.stack([f[1] for f in frames])


def _classify(
    ranges_m: NDArray[np.floating],
    cos_a: F64,
    sin_a: F64,
    frame_d: F64,
    frame_t: F64,
    com_height_m: float,
    range_min_m: float,
    range_max_m: float,
    ground_height_m: float,
    no_return_clear_m: float,
) -> ScanPoints:
    r = np.asarray(ranges_m, dtype=np.float64)
    finite = np.isfinite(r)
    rr = np.where(finite, r, 0.0)
    hit = finite & (rr >= range_min_m) & (rr < range_max_m)
    no_ret = finite & (rr >= range_max_m) & (no_return_clear_m > 0)
    use = hit | no_ret
    rr = np.where(no_ret, no_return_clear_m, rr)[use]
    ca, sa = cos_a[use], sin_a[use]
    x = frame_t[0] + rr * (frame_d[0, 0] * ca + frame_d[0, 1] * sa)
    y = frame_t[1] + rr * (frame_d[1, 0] * ca + frame_d[1, 1] * sa)
    dz = frame_d[2, 0] * ca + frame_d[2, 1] * sa
    h0 = frame_t[2] + com_height_m
    height = h0 + rr * dz
    is_hit = hit[use]
    low = height < ground_height_m
    # a no-return beam tilted down clears free space only until it comes down to the ground height
    clip = low & ~is_hit
    if clip.any():
        f = (h0 - ground_height_m) / (h0 - height[clip])
        x[clip] = frame_t[0] + f * (x[clip] - frame_t[0])
        y[clip] = frame_t[1] + f * (y[clip] - frame_t[1])
    keep = ~low | clip
    good = ~low & is_hit
    verts = np.stack([x[keep], y[keep]], axis=-1)
    hits = np.stack([x[good], y[good]], axis=-1)
    return ScanPoints(hits, verts, np.array(frame_t[:2], dtype=np.float64))


def scan_points(
    ranges_m: NDArray[np.floating],
    angles_rad: F64,
    joints_rad: F64 | None,
    robot: Robot,
    range_min_m: float,
    range_max_m: float,
    ground_height_m: float,
    no_return_clear_m: float,
) -> ScanPoints:
    """Classify the beams of one scan and bring them to the body frame (see the module docstring).

    Parameters
    ----------
    ranges_m : (B,) ndarray of float
    angles_rad : (B,) ndarray of float64
    joints_rad : (2,) ndarray of float64 or None
        ``[neck_yaw_rad, head_pitch_rad]`` for a :class:`~pfslam.robot.ThorHead`.
    robot : ThorHead or PlanarLaser
    range_min_m, range_max_m, ground_height_m, no_return_clear_m : float

    Returns
    -------
    ScanPoints
        End points of hits, polygon vertices (hits and cleared no-return beams, in beam order) and the
        lidar origin, all ``[x_m, y_m]`` in the body frame.
    """
    a = np.asarray(angles_rad, dtype=np.float64)
    d, t = sensor_frame(robot, joints_rad)
    return _classify(
        ranges_m, np.cos(a), np.sin(a), d, t, robot.com_height_m,
        range_min_m, range_max_m, ground_height_m, no_return_clear_m,
    )  # fmt: skip


def estimate_heaviest(poses: F64, log_w: F64) -> F64:
    """The study's estimate: a copy of the particle with the largest weight ``(3,)``."""
    return poses[int(np.argmax(log_w))].copy()


def estimate_mean(poses: F64, log_w: F64) -> F64:
    """The weighted mean pose ``(3,)``; the heading averaged on the circle."""
    w = weights_from_log(log_w)
    x, y = float(w @ poses[:, 0]), float(w @ poses[:, 1])
    yaw = math.atan2(float(w @ np.sin(poses[:, 2])), float(w @ np.cos(poses[:, 2])))
    return np.array([x, y, yaw])


ESTIMATORS = {"heaviest": estimate_heaviest, "mean": estimate_mean}


def _to_world(pose: F64, xy: F64) -> F64:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    out = np.empty_like(xy)
    out[..., 0] = pose[0] + c * xy[..., 0] - s * xy[..., 1]
    out[..., 1] = pose[1] + s * xy[..., 0] + c * xy[..., 1]
    return out


class HitCounts:
    """End points seen per cell (uint16, saturating), on the same (growing) grid as a :class:`LogOddsMap`."""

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
        view[u] = np.minimum(view[u].astype(np.int64) + n, np.iinfo(np.uint16).max).astype(np.uint16)


def _match(
    poses: F64, log_w: F64, pts: F64, grid_map: LogOddsMap, hit_counts: HitCounts | None, cfg: SlamConfig, floor: float,
    hit_miss: HitMissCounts | None = None,
) -> tuple[F64, F64]:
    """The improved proposal: ``(moved poses (N, 3), scan log-likelihood (N,))`` (see ``SlamConfig.proposal``)."""
    occ = grid_map.occupied.view(bool) if hit_counts is None else hit_counts.counts >= 1
    if hit_counts is not None and cfg.match_cleared_logodds is not None:
        occ = occ & (grid_map.logodds > np.float32(cfg.match_cleared_logodds))
    best = int(np.argmax(log_w))
    if hit_miss is not None and cfg.match_min_hit_ratio is not None:  # the ratio on the window's cells only
        cells, win = local_window(grid_map.spec, poses[best, :2], cfg.match_max_range_m + 1.0)
        field_ = likelihood_field(hit_miss.occupied(cfg.match_min_hit_ratio, cfg.match_keep_hits, cells),
                                  grid_map.spec.resolution_m, cfg.match_sigma_m, cfg.match_max_dist_m)
    else:
        field_, win = local_field(occ, grid_map.spec, poses[best, :2], cfg.match_max_range_m + 1.0,
                                  cfg.match_sigma_m, cfg.match_max_dist_m)
    climb = (cfg.match_xy_step_m, cfg.match_yaw_step_rad, cfg.match_halvings, cfg.match_max_iters)
    p, ll = match_scan(poses[best], pts, field_, win, floor, cfg.match_search_xy_m, cfg.match_search_yaw_rad,
                       cfg.match_search_xy_step_m, cfg.match_search_yaw_step_rad, *climb,
                       prior_xy_m=cfg.prior_xy_m, prior_yaw_rad=cfg.prior_yaw_rad)
    if len(poses) == 1:
        return p[None], np.array([ll])
    out, lls = refine_poses(poses + (p - poses[best]), pts, field_, win, floor, *climb)
    return out, lls


def estimate_odometry_offset(log: ScanLog, cfg: SlamConfig) -> float:
    """The odometry time offset of ``SlamConfig.odom_time_offset_s = "auto"`` (seconds, a multiple of 0.01).

    Runs ``cfg`` without the offset and without loop closure on the first ``cfg.odom_time_offset_scans``
    scans, and returns the offset in −0.3 … 0.3 s that best explains its update poses' heading changes
    (:func:`~pfslam.timeoffset.estimate_time_offset`); 0 with fewer than 10 updates.
    """
    prefix = log.slice(0, min(len(log), cfg.odom_time_offset_scans))
    first = run(prefix, cfg.with_(odom_time_offset_s=None, loop_closure=False))
    scans = np.r_[0, first.update_scans]
    if len(scans) < 10:
        return 0.0
    candidates = np.round(np.arange(-30, 31) * 0.01, 2)
    offset, _ = estimate_time_offset(prefix.stamps_s, prefix.odom_pose, scans, first.pose[scans, 2], candidates)
    return offset


def _hits_from_graph(graph: GraphMapper, grid_map: LogOddsMap) -> HitCounts:
    """The hit counts of every node's end points at the nodes' current poses (the map grown to hold them)."""
    world = graph.world_hits()
    if len(world):
        grid_map.ensure_contains(world)
    counts = HitCounts(grid_map.spec)
    counts.add(world)
    return counts


def _logodds_from_graph(graph: GraphMapper, cfg: SlamConfig) -> LogOddsMap:
    """A log-odds map of every node's scan at the nodes' current poses (as the loop would have built it)."""
    grid_map = LogOddsMap(
        GridSpec.centred(cfg.resolution_m, cfg.map_half_width_m), step=cfg.logodds_step, logodds_min=cfg.logodds_min,
        logodds_max=cfg.logodds_max, occupied_threshold=cfg.occupied_threshold, chunk_m=cfg.map_chunk_m,
        margin_m=cfg.map_margin_m, free_step=cfg.logodds_free_step, sticky=cfg.logodds_sticky,
    )  # fmt: skip
    for i in range(graph.n):
        sp, pose = graph.extra[i], graph.poses[i]
        if len(sp.vertices_xy_m):
            grid_map.update(_to_world(pose, sp.origin_xy_m), _to_world(pose, sp.vertices_xy_m), _to_world(pose, sp.hits_xy_m))
    return grid_map


def run(
    log: ScanLog,
    config: SlamConfig | None = None,
    progress: bool = False,
    snapshot_scans: Iterable[int] | None = None,
) -> SlamResult:
    """Run the study's particle-filter SLAM (Algorithm 1) over a log.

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
    time_offset = 0.0
    t_offset0 = time.perf_counter()
    if cfg.odom_time_offset_s is not None:
        time_offset = estimate_odometry_offset(log, cfg) if cfg.odom_time_offset_s == "auto" else float(cfg.odom_time_offset_s)
        if time_offset != 0.0:
            log = replace(log, odom_pose=shift_odometry(log.stamps_s, log.odom_pose, time_offset))
    t_offset = time.perf_counter() - t_offset0
    k_scans = len(log)
    if not np.isfinite(log.ranges_m).any():
        raise ValueError(f"{log.name}: every range of every scan is NaN or infinite; nothing to map")
    rmin = log.range_min_m if cfg.range_min_m is None else cfg.range_min_m
    rmax = log.range_max_m if cfg.range_max_m is None else cfg.range_max_m
    if not (0 <= rmin < rmax):
        raise ValueError(f"bad range limits [{rmin}, {rmax})")
    n = cfg.particles
    rng = np.random.default_rng(cfg.seed)
    noise = noise_vector(cfg.noise)
    per_motion = None if cfg.noise_per_motion is None else noise_vector(cfg.noise_per_motion)
    additive = cfg.motion == "additive"
    increments = log.odom_delta() if additive else log.odom_increment_body()
    resample = RESAMPLERS[cfg.resampler]
    estimate = ESTIMATORS[cfg.estimate]
    offsets = None if cfg.search is None else offset_grid(*cfg.search)
    snaps_wanted = set() if snapshot_scans is None else {int(s) for s in snapshot_scans}
    angles = np.asarray(log.angles_rad, dtype=np.float64)  # (B,), or (K, B) when the geometry varies per scan
    cos_a, sin_a = np.cos(angles), np.sin(angles)
    per_scan = angles.ndim == 2
    frame_d, frame_t = _sensor_frames(log)
    com = log.robot.com_height_m
    scanmatch = cfg.proposal == "scanmatch"
    rmax_used = min(rmax, cfg.match_max_range_m) if scanmatch else rmax
    gated = cfg.gated
    travel = math.inf if cfg.update_travel_m is None else cfg.update_travel_m
    turn = math.inf if cfg.update_turn_rad is None else cfg.update_turn_rad
    if gated:
        increments = log.odom_increment_body()
    floor = field_floor(cfg.match_sigma_m, cfg.match_max_dist_m)
    loop = cfg.loop_closure
    graph = GraphMapper(cfg, k_scans) if loop else None
    inc_body = log.odom_increment_body() if loop else None
    scan_node = np.zeros(k_scans, dtype=np.int64)  # loop closure: the node each scan follows...
    scan_offset = np.zeros((k_scans, 3))  # ...and the odometry since it, in the node's body frame
    offset = np.zeros(3)

    def points(k: int) -> ScanPoints:
        return _classify(
            log.ranges_m[k], cos_a[k] if per_scan else cos_a, sin_a[k] if per_scan else sin_a, frame_d[k], frame_t[k],
            com, rmin, rmax_used, cfg.ground_height_m, cfg.no_return_clear_m,
        )  # fmt: skip

    grid_map = LogOddsMap(
        GridSpec.centred(cfg.resolution_m, cfg.map_half_width_m),
        step=cfg.logodds_step,
        logodds_min=cfg.logodds_min,
        logodds_max=cfg.logodds_max,
        occupied_threshold=cfg.occupied_threshold,
        chunk_m=cfg.map_chunk_m,
        margin_m=cfg.map_margin_m,
        free_step=cfg.logodds_free_step,
        sticky=cfg.logodds_sticky,
    )
    t = dict(predict_s=0.0, update_s=0.0, map_s=0.0, resample_s=0.0, scan_s=0.0)
    if cfg.odom_time_offset_s is not None:
        t["offset_s"] = t_offset
    t_start = time.perf_counter() - t_offset

    poses = np.zeros((n, 3))
    log_w = np.full(n, -math.log(n))
    pose_out = np.zeros((k_scans, 3))
    track: list[F64] = []
    snapshots: list[tuple[int, NDArray[np.float32], GridSpec]] = []
    u_scans: list[int] = []
    u_neff: list[float] = []
    u_wmax: list[float] = []
    u_corr: list[float] = []
    u_res: list[bool] = []
    skipped = 0

    # the first scan builds the first map, at [0, 0, 0]
    sp = points(0)
    if len(sp.vertices_xy_m):
        grid_map.update(sp.origin_xy_m, sp.vertices_xy_m, sp.hits_xy_m)
    hit_counts = HitCounts(grid_map.spec) if scanmatch and cfg.match_map == "hits" else None
    if hit_counts is not None:
        hit_counts.add(sp.hits_xy_m)
    hit_miss = None
    if hit_counts is not None and cfg.match_min_hit_ratio is not None:
        hit_miss = HitMissCounts(grid_map.spec, int(round(cfg.match_miss_margin_m / cfg.resolution_m)))
    if hit_miss is not None:
        hit_miss.add_scan(sp.origin_xy_m, sp.vertices_xy_m, sp.hits_xy_m)
    if graph is not None:
        graph.add_node(0, np.zeros(3), sp.hits_xy_m, sp)
    moved = np.zeros(3)  # gated: body-frame motion since the last update
    if 0 in snaps_wanted:
        snapshots.append((0, grid_map.logodds.copy(), grid_map.spec))

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=k_scans, unit="scan", desc=log.name, initial=1)
    try:
        for k in range(1, k_scans):
            track.append(pose_out[k - 1].copy())  # nothing changed since the end of the last iteration
            t0 = time.perf_counter()
            if gated:
                poses = se2_compose(poses, increments[k])
                moved = se2_compose(moved, increments[k])
                dist = math.hypot(moved[0], moved[1])
                due = dist >= travel or abs(moved[2]) >= turn
                if due:
                    if n > 1:
                        sig = noise if per_motion is None else noise + per_motion * np.array([dist, dist, abs(moved[2])])
                        poses = predict_se2(poses, np.zeros(3), sig, rng)
                    moved = np.zeros(3)
            else:
                if additive:
                    poses = predict_additive(poses, increments[k], noise, rng)
                else:
                    poses = predict_se2(poses, increments[k], noise, rng, per_motion)
                due = (k + 1) % cfg.downsample == 0
            if inc_body is not None:
                offset = se2_compose(offset, inc_body[k])
            t1 = time.perf_counter()
            t["predict_s"] += t1 - t0
            if due:
                sp = points(k)
                t2 = time.perf_counter()
                t["scan_s"] += t2 - t1
                if len(sp.hits_xy_m) == 0:
                    skipped += 1
                else:
                    pts = sp.hits_xy_m[:: cfg.beam_stride]
                    if scanmatch:
                        poses, ll = _match(poses, log_w, pts, grid_map, hit_counts, cfg, floor, hit_miss)
                        log_w = normalise_log_weights(log_w + ll / cfg.temperature)
                        corr: NDArray[np.floating] | NDArray[np.integer] = ll
                    elif offsets is None:
                        corr = map_correlation(pts, poses, grid_map.occupied_flat, grid_map.spec)
                        log_w = update_log_weights(log_w, corr, cfg.temperature)
                    else:
                        corr, shift = search_correlation(pts, poses, grid_map.occupied_flat, grid_map.spec, offsets)
                        poses = poses + shift
                        log_w = update_log_weights(log_w, corr, cfg.temperature)
                    best = int(np.argmax(log_w))
                    est = estimate(poses, log_w)
                    track.append(est)
                    t3 = time.perf_counter()
                    t["update_s"] += t3 - t2
                    if graph is None:
                        grid_map.update(_to_world(est, sp.origin_xy_m), _to_world(est, sp.vertices_xy_m), _to_world(est, sp.hits_xy_m))
                    else:  # the log-odds map is built from the corrected nodes at the end; only grow it here
                        grid_map.ensure_contains(np.concatenate([_to_world(est, sp.origin_xy_m)[None], _to_world(est, sp.vertices_xy_m)]))
                    if hit_counts is not None:
                        hit_counts.follow(grid_map.spec)
                        hit_counts.add(_to_world(est, sp.hits_xy_m))
                    if hit_miss is not None:
                        hit_miss.follow(grid_map.spec)
                        hit_miss.add_scan(_to_world(est, sp.origin_xy_m), _to_world(est, sp.vertices_xy_m),
                                          _to_world(est, sp.hits_xy_m))
                    t4 = time.perf_counter()
                    t["map_s"] += t4 - t3
                    if graph is not None and hit_counts is not None:
                        m = graph.add_node(k, est, sp.hits_xy_m, sp)
                        offset = np.zeros(3)
                        if graph.close_loops() and graph.optimise():
                            hit_counts = _hits_from_graph(graph, grid_map)
                            poses = graph.poses[m][None].copy()
                            est = poses[0].copy()
                            track[-1] = est
                        t4 = time.perf_counter()
                        t["loop_s"] = t.get("loop_s", 0.0) + t4 - t3
                    w = weights_from_log(log_w)
                    neff = float(1.0 / np.dot(w, w))
                    do_resample = neff < cfg.resample_threshold * n
                    if do_resample:
                        idx = resample(w, rng)
                        hit = np.flatnonzero(idx == best)
                        if len(hit):  # a copy of the heaviest particle first: the estimate stays put
                            idx[hit[0]], idx[0] = idx[0], idx[hit[0]]
                        poses = poses[idx]
                        log_w = np.full(n, -math.log(n))
                    t["resample_s"] += time.perf_counter() - t4
                    u_scans.append(k)
                    u_neff.append(neff)
                    u_wmax.append(float(w[best]))
                    u_corr.append(float(np.max(corr)))
                    u_res.append(do_resample)
            pose_out[k] = estimate(poses, log_w)
            if graph is not None:
                scan_node[k] = graph.n - 1
                scan_offset[k] = offset
            if k in snaps_wanted:
                if graph is None:
                    snapshots.append((k, grid_map.logodds.copy(), grid_map.spec))
                else:
                    snap = _logodds_from_graph(graph, cfg)
                    snapshots.append((k, snap.logodds, snap.spec))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    record = None
    if graph is not None:
        t0 = time.perf_counter()
        if graph.n and any(graph.edge_robust):
            graph.optimise()
        pose_out = compose_at_scans(graph.poses[: graph.n], scan_node, scan_offset)
        grid_map = _logodds_from_graph(graph, cfg)
        record = graph.record()
        t["loop_s"] = t.get("loop_s", 0.0) + time.perf_counter() - t0
    t["wall_s"] = time.perf_counter() - t_start
    return SlamResult(
        pose=pose_out,
        stamps_s=np.asarray(log.stamps_s, dtype=np.float64).copy(),
        track=np.array(track).reshape(-1, 3),
        logodds=grid_map.logodds,
        grid=grid_map.spec,
        update_scans=np.array(u_scans, dtype=np.int64),
        neff=np.array(u_neff, dtype=np.float64),
        max_weight=np.array(u_wmax, dtype=np.float64),
        corr_max=np.array(u_corr, dtype=np.float64),
        resampled=np.array(u_res, dtype=bool),
        skipped_updates=skipped,
        timings=t,
        snapshots=snapshots,
        config=cfg,
        graph=record,
        odom_time_offset_s=time_offset,
    )
