"""A Rao-Blackwellized particle filter (GMapping's, Grisetti et al. 2007) on per-particle tiled maps.

Each particle carries its own trajectory and its own map (:class:`pfslam.maps.TiledMaps`: tiles shared
copy-on-write between particles that descend from one ancestor). One update, once the robot has moved
``update_travel_m`` or turned ``update_turn_rad`` since the last (GMapping's ``linearUpdate`` /
``angularUpdate``)::

    predict   x'_i = x_i ⊕ u                       u: odometry since the last update (body frame)
    search    an exhaustive window around the heaviest particle's start, on its map, scored by the
              posterior (sensor model + motion prior); half of the particles (the heaviest among
              them) take its correction (a mixture proposal)
    propose   match the scan against map i from x'_i (own map, own start):
              "optimum":  x_i ← hill-climb optimum from x'_i ⊕ e_i, e_i ~ N(0, Σ_u)   (GMapping)
              "gaussian": sample x_i ~ N(μ_i, Σ_i) of the likelihood × motion prior around the optimum,
                          log w_i += log η_i                               (Grisetti 2007, eqs. 9–12)
    weight    "optimum": log w_i += log p(z | x_i, m_i)   (the sensor model below, at the optimum)
    write     scan into map i at x_i (copy-on-write)
    resample  when N_eff < resample_threshold · N (selective resampling), ancestry kept

**Sensor model (no temperature).** An end point ``z_j`` placed at ``x`` has log-likelihood
``ℓ_j = −½ (min(d_j, d_max) / σ)²`` (``d_j``: distance to the nearest occupied cell of the particle's
map, a cell hit in at least ``min_hit_ratio`` of the beams that reached it;
``σ`` the end-point standard deviation; past ``d_max`` a point is a random measurement, the floor).
Independent points would give ``log p(z | x, m) = Σ_j ℓ_j``. Neighbouring end points are not
independent: they fall on the same stretch of wall, read the same map cells and share the pose error,
so their residuals move together. Model the residuals as fully correlated within a distance ``L``
(``correlation_m``) and independent beyond: a block of ``n`` fully correlated Gaussians with common
variance has the likelihood of one of them, so the scan's log-likelihood is the sum over one point per
``L × L`` box of the body frame (:func:`decorrelated_points`). Equivalently, each of the ``H`` points
weighs ``H_eff / H`` (an explicit beam-correlation factor, ``H_eff`` the number of boxes): a scan of 180
beams on a 10 m wall at ``L = 0.3`` m counts as about 33 measurements, not 180. ``σ`` and ``L`` are
physical quantities (metres), the same for every log, with nothing fitted to make ``N_eff`` behave.

The matcher climbs on the same field (``σ``, ``d_max``, stored in the tiles) with every end point
(``match_spacing_m = 0``); its exhaustive window is scored on the decorrelated points plus a motion
prior with heavy tails (:func:`robust_motion_log_prior`: the ``N(0, Σ_u)`` the particles are drawn from,
mixed with a uniform over the window at ``odometry_outlier_rate``): the window's choice is the
posterior's mode, not the likelihood's. A correction pays what the Gaussian says when small and at
most ~11 when large, so along-corridor ties (the window took 0.5–0.7 m jumps on Intel for gains of
5–10 in log-likelihood where all the points preferred none) stay put, while the genuine corrections
(the odometry's yaw off by 0.1–0.2 rad while turning in place, gains of hundreds) and loop closures
still win. A plain Gaussian prior vetoed Intel's last loop (seed 0: 0.12 m against 0.04 m).

**Scans that fit nowhere.** On Intel one seed in three broke (0.56–0.72 m), each time at the same
places: scans 9303–9305 and 11550–11555, where the robot turns in place and the log holds stale scans
(11552 and 11554 lie 44° behind their neighbours, scan to scan) and a scan out of step with the
odometry by one (9304: the scan has turned +35°, the odometry +5.8°, which it makes up at 9305). No
pose in the window fits such a scan; written into the maps at a wrong heading, it leaves every
particle on a corrupted map. ``RbpfConfig.min_fit_ratio`` skips the update instead (the odometry keeps
adding up until a scan fits again): 30 particles, seeds 0 / 1 / 2, Intel 0.0287 / 0.0287 / 0.0276 m
(without it 0.0277 / 0.715 / 0.0275), FR079 and MIT CSAIL within 2 % of their values without it. Not
every break is gone: with 100 particles seed 0 broke (0.828 m; ``sweeps/results/rbpf_particles``, before
the climb's box mended it), and the ``rbpf`` profile breaks Intel at one seed in nine (seeds 0–8; seed 5:
0.42 m, leaving a closing run at scan 11585, in the stretch 11437–11600 where the robot turns in place
among people and every pose fits 35–55 % of the points; ``sweeps/results/rbpf_particles/seeds_3_8.jsonl``).

**Output.** The estimate is the heaviest particle; :meth:`Rbpf.best_path` walks its ancestry back
through every update (each particle's whole path is recoverable), and :meth:`Rbpf.map` is its map.

:func:`run_log` is a thin driver over a :class:`~pfslam.logs.log.ScanLog` (the scan classification of
:mod:`pfslam.slam`) that returns the pose at every scan for scoring (:mod:`pfslam.eval.benchmark`).

**FR079's numbers in these docstrings** were measured before 2026-12-21 on the base's poses, 0.04 m
behind the laser whose motions the relations are (:func:`pfslam.eval.metrics.relation_errors`,
``mount``); scored on the laser, the same runs come out about 0.019 m lower (the profile's seeds 0 / 1 / 2:
0.0568 / 0.0558 / 0.0564 → 0.0374 / 0.0371 / 0.0377 m). Intel's and MIT CSAIL's lasers sit on the base.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .checks import non_negative, positive
from .geometry import se2_compose, se2_relative
from .grid import GridSpec
from .likelihood import normalise_log_weights, weights_from_log
from .logs.log import ScanLog
from .maps.tiles import TiledMaps, TileStats, robust_prior_log_terms
from .resample import RESAMPLERS

F64 = NDArray[np.float64]
#: The heights above the ground of one scan's lidar, its points ``(H,)`` and its ends ``(V,)`` (metres).
ScanHeights = tuple[float, ArrayLike, ArrayLike]
I64 = NDArray[np.int64]

#: :meth:`Rbpf.update` samples the live tiles every this many updates (for the peak memory).
STATS_EVERY = 50


@dataclass(frozen=True)
class SensorModelConfig:
    """The end-point sensor model (module docstring), shared by the matcher and the weights.

    Attributes
    ----------
    sigma_m : float
        End-point standard deviation around the nearest hit cell (metres).
    max_dist_m : float
        Distance beyond which an end point is a random measurement: its log-likelihood floors at
        ``−½ (max_dist_m / sigma_m)²``.
    max_range_m : float
        Hits at or beyond this range are no returns (for the matcher and the map).
    correlation_m : float
        End points closer than this are one measurement in the weights (:func:`decorrelated_points`).
    match_spacing_m : float
        The matcher uses one end point per box of this side (0: every end point, the default: on MIT
        CSAIL with one particle, 0.1 m boxes gave 0.25 m against 0.034 m for every point).
    skip_unknown : bool
        Leave out of the window, the climb and the weights the end points that fall, at the heaviest
        particle's prediction, where its map knows nothing (no beam hit or crossed the cell or its
        neighbours; needs ``RbpfConfig.trace_misses``). Where the map ends, the field reads the floor, so
        a scan that reaches past what earlier scans saw scores better moved back onto the known part: along
        a corridor whose end is out of sight (THOR's tilted lidar meets the floor at ~12 m) every update
        slid back by 5–10 cm and data_4 came out 17 m off. An end point in unexplored space is evidence of
        nothing about the pose, so it is left out, the same points for every pose compared. Unexplored
        means the point's own cell: no beam hit or crossed it (:meth:`pfslam.maps.TiledMaps.known` with
        ``margin_cells=0``). With the 3 × 3 margin of the fit gate, the wall cell just past the last one hit
        counted as known (the ground beams had cleared the floor beside it), read the distance back to that
        hit and pulled the pose back: data_4, simulator seed 0, with the odometry's scale estimated
        (:mod:`pfslam.frontend.odomscale`), the scale fell from 1.025 to 0.99 along the east and north
        corridors, where the matcher alone decides it, and the run ended 1.45 m off (a scratch patch, one
        seed); with the own cell, 1.016–1.030 all the way and 0.063 m (``sweeps/results/rbpf_thor/``).
    unknown_by_height : bool
        With ``skip_unknown``: a cell that beams only crossed *above* an end point's height is unknown to
        that point (the maps keep each cell's lowest crossing, :class:`pfslam.maps.TiledMaps` with
        ``heights``); a hit cell is known at any height. A tilted lidar's beams pass over a low obstacle
        and cross its cells high; later, pitched further down, they end on its top. In two dimensions those
        cells read free, so every top hit scored as far from any wall, and the matcher moved the pose back
        until the top hits fell on the cells earlier top hits had filled: a horizontal surface seen by a
        pitched beam moves with the robot, as the floor does. Needs the scan's heights
        (:class:`pfslam.scans.ScanPoints`). On a planar lidar every beam stays at the lidar's height, and
        the rule leaves out exactly the points the plain one does. Measured (``rbpf-thor``, 15 cells,
        ``sweeps/results/rbpf_thor/``): on data made with ``pfslam simulate --obstacle-tops``, data_4
        0.937 / 0.450 / 1.224 → 0.088 / 0.085 / 0.060 m (an oracle that removed the top hits gave 0.041 m
        at seed 0), mean of the 15 cells 0.235 → 0.077 m; on the default data, mean 0.057 → 0.052, worst
        0.174 → 0.100 m.
    weigh_unfit : bool
        Weigh the particles on a scan that fits no pose of the window (under
        :attr:`RbpfConfig.min_fit_ratio` at its best pose) and is taken all the same (not stale by
        ``stale_search_yaw_rad``'s comparison, or ``max_skips`` reached). The model says that the map
        explains each end point but for Gaussian noise; at a scan where most of the end points that fall
        on known cells are farther than 2σ from any wall (people, clutter, a stale scan) the map does not
        explain it, and the likelihood ratio between two particles' maps is then a ratio of how each
        happens to be wrong. ``False``: such an update moves the particles and writes their maps, but
        leaves their weights as they were, so the particles that disagree survive until a scan that fits
        decides. Without ``min_fit_ratio`` (or without the window) every scan is weighed. Intel, 30
        particles, around scans 11437–11600 (the robot turns in place among people; every pose fits
        35–55 % of the points): with the window ×2 (±1.2 m, ±0.4 rad) the update at 11437 took a pose 1.27 m away that fitted 49 % against
        38 % near the prediction, a gain of 48 in log-likelihood against the heavy-tailed prior's cost of
        12.5; all of the particles that did not jump were resampled away, and the run broke (seed 1,
        0.854 m). **Measured and rejected** (``sweeps/results/rbpf_unweighed_sensitivity/``, 30 particles):
        ``False`` mends that cell (seeds 0 / 1 / 2: 0.0282 / 0.0282 / 0.0274 m, against 0.0283 / 0.854 /
        0.0273) and leaves the profile's own runs within 1 % (seed 0: Intel 0.0291, FR079 0.0374, MIT
        CSAIL 0.0322, against 0.0288 / 0.0374 / 0.0320), but it breaks four other cells: σ ×0.5 on
        FR079 (0.496 m: the gate counts points within 2σ, so at half the σ many more scans go unweighed), the correlation length ×0.5 and ×2 on
        Intel (0.576 and 0.713 m, where the profile holds), and the window ×0.5 on FR079 at seeds 1 and 2
        (0.411 and 0.386 m, as the profile's). Keeping more hypotheses alive through scans that fit nowhere
        kept wrong ones as often as right ones. So ``True``, GMapping's.
    miss_margin_sigmas : float
        A beam counts no miss in the cells within this many ``sigma_m`` of its end cell (rounded up to
        whole cells, Chebyshev): the wall is there to within the noise, so the beam does not say those
        cells are free. A beam that meets a wall at a shallow angle runs along the wall's row of cells
        before its end cell; the cells it crosses there count as free, and with the hits of a far wall
        sparse (0.25° between beams is 9 cm along a wall 5 m away at 15°), a later, nearer scan's end
        points falling between them read the distance to the next hit.
        **Measured and rejected** for ``rbpf-thor`` at 2 and 4
        (``sweeps/results/rbpf_thor/rejected/``): the pull back along data_4's north corridor that it was
        meant to remove stayed; 2 moved the cells within their noise (mean ATE of 15 cells 0.057 → 0.058 m),
        and 4 broke data_4 at seed 2 (1.28 m).
    weigh_prior : bool
        With :attr:`ProposalConfig.mode` ``"optimum"``, weigh each particle by the sensor model at its
        optimum ``x*`` **and** the motion prior there, ``log p(z | x*, m) + log p(x* | x', u)``: the
        window's robust prior (:func:`robust_motion_log_prior`, with
        :attr:`ProposalConfig.odometry_outlier_rate` and the window's volume) of ``x*`` about the
        particle's prediction. The weight is the proposal's normaliser (Grisetti 2007, eq. 10),
        ``η = ∫ p(z | x, m) p(x | x', u) dx``; at its peak (Laplace's method) ``log η ≈ log p(z | x*, m) +
        log p(x* | x', u) + ½ log |2π Σ*|``, and the last term is about the same for every particle. Off
        (GMapping's practice), the weight is the likelihood alone: a particle that its climb carried far
        from its prediction, onto a fit no better than its neighbours', weighs as much as one that stayed
        where its odometry put it. Along a corridor, where the likelihood is flat, that happens: on data_4
        (simulator seed 0, with ``odometry_scale.min_window_m`` 5) particle 25 of 30 moved 0.52 m back at
        scan 13098; it weighed 0.22 of the heaviest then, was the heaviest four updates later, and its line
        was the best path to the end, 0.5 m off (ATE 0.41 m; 0.090 m with the prior in the weights).
        ``mode="gaussian"`` has the prior in ``η`` already. No constant of its own. On ``rbpf-thor``'s 15
        cells, simulator seeds 0–2 (``sweeps/results/rbpf_thor/README.md``): mean ATE 0.052 → 0.050 m,
        cells meeting issue 10's targets 10 → 12 (data_4 seed 1's map F1 0.839 → 0.947); with obstacle
        tops mean 0.088 → 0.058 m, worst 0.392 → 0.127 m (data_1 seed 0's 0.45 m jump gone).
        On the planar ``rbpf`` profile, a probe (``sweeps/results/rbpf_sensitivity/README.md``): its own
        runs do not move, Intel's break at seed 5 is mended (0.42 → 0.028 m), but the three cells of its
        sensitivity table that break the rule break as badly or worse: off there.
    """

    sigma_m: float = 0.05
    max_dist_m: float = 0.3
    max_range_m: float = 15.0
    correlation_m: float = 0.3
    match_spacing_m: float = 0.0
    skip_unknown: bool = False
    unknown_by_height: bool = False
    weigh_unfit: bool = True
    miss_margin_sigmas: float = 1.0
    weigh_prior: bool = False

    def __post_init__(self) -> None:
        positive(self, "sigma_m", "max_dist_m", "max_range_m", "correlation_m")
        non_negative(self, "match_spacing_m", "miss_margin_sigmas")


@dataclass(frozen=True)
class ProposalConfig:
    """The improved proposal: motion noise, the scan matcher, and how the new pose is drawn.

    Attributes
    ----------
    mode : {"optimum", "gaussian"}
        ``"optimum"``: each particle starts from its noisy prediction and takes the hill-climb optimum
        on its own map, weighted by the sensor model there (GMapping). ``"gaussian"``: start from the
        noiseless prediction, climb, then draw from the Gaussian fitted to likelihood × motion prior
        on a 3 × 3 × 3 grid of poses around the optimum (steps ``gaussian_xy_m``, ``gaussian_yaw_rad``),
        weighted by its normaliser ``η`` (Grisetti 2007, eqs. 9–12). Measured on MIT CSAIL (30
        particles, seed 0): 0.0439 m against 0.0345 m with ``"optimum"``, resampling at 746 of 1605
        updates (median ``N_eff`` 15.7): the draw around the optimum costs accuracy here.
    noise_xy_m, noise_yaw_rad : float
        Constant part of the motion noise standard deviation per update (body frame).
    noise_per_motion : float
        Its part proportional to the motion since the last update (metres per metre, radians per radian).
    search_xy_m, search_yaw_rad, search_xy_step_m, search_yaw_step_rad : float
        An exhaustive window around the heaviest particle's start on its own map, scored on the
        decorrelated points of the sensor model plus the motion prior (:func:`motion_log_prior`);
        the particles that take it are shifted by the correction it finds before climbing (0
        half-widths: no window). On Intel, ±0.3 m / ±0.1 rad is not enough
        (one particle: 0.75 m against 0.046 m with ±0.6 m / ±0.2 rad). The ``rbpf`` profile's ±0.6 m /
        ±0.2 rad is narrow on both sides: halved, FR079 breaks (0.316 m); doubled, Intel breaks one
        seed in three (0.854 m at seed 1; 0.508 m at seed 0 with the hit ratio 0.15).
    search_share : float
        The fraction of the particles (the heaviest always among them, the others drawn at random) that
        take the window's correction; the rest climb from their own prediction. A wrong correction
        (a jump to a similar-looking place) then leaves particles that did not jump, and the weights
        choose: on MIT CSAIL one particle taking every correction scored 0.034 m or 0.27 m depending
        on a 0.02 s change of the odometry offset.
    climb_xy_step_m, climb_yaw_step_rad : float
        First steps of the hill climb (:func:`pfslam.frontend.scanmatch.refine_poses`).
    climb_halvings, climb_max_iters : int
    gaussian_xy_m, gaussian_yaw_rad : float
        The sampling grid of ``mode="gaussian"``.
    odometry_outlier_rate : float
        The window's motion prior (:func:`robust_motion_log_prior`): the probability that an update's
        odometry is off by anything within the window (wheel slip, a bump, a stamp glitch) rather than
        by ``N(0, Σ_u)``. It caps what a large correction pays (about 12 in log-likelihood on
        the default window), so a loop closure or a real slip that fits far better still wins.
    search_covers_turn : bool
        Stretch the window's headings on to the pose as if the odometry had not turned since the last
        update (``−θ`` for a turn ``θ``, plus the half-width beyond it): odometry that says it turned
        by θ may not have turned at all. Off: measured both ways, it trades one log for another.
        Intel's odometry has back-and-forth heading spikes between scans a few ms apart (scan 9303:
        −31.8°, then +5.8° and +37.0°; seven such pairs in the log), and inside ±0.2 rad no correction
        can undo them: the scan goes into the maps 30° off and a run can break there (seed 1 with
        ``min_hit_ratio`` 0.3: 0.72 m). With the stretch on (30 particles, seeds 0–2, before
        ``refine_final``) Intel closed on every seed (0.0415 / 0.0414 / 0.0406 m), but MIT CSAIL,
        where 221 of 1573 updates turn more than 0.2 rad (up to 1.5), broke on every seed (0.509 /
        0.505 / 0.513 m against 0.0345): where the turn is real, the stretched window finds a wrong
        heading in the corridors. A window ±θ wide both ways (tried first) let a symmetric room pull Intel's
        seed 1 27° the other way at scan 11555.
    climb_prior : bool
        The climb goes up the posterior, not the likelihood: the score of the climb's points plus the
        window's robust motion prior about each particle's prediction, weighted by the climb's points per
        decorrelated point (``TiledMaps.climb(prior=...)``). Where the scan pins the pose down the score
        dominates; where it does not (along a featureless corridor) the likelihood is flat and, without
        the prior, any small bias (the end of the known wall) moves the pose; with it the odometry holds.
        GMapping climbs the likelihood; Cartographer's matcher weighs translation and rotation against it.
    climb_box : bool
        No climb step takes a pose farther from where its climb started than the window's half-widths
        (``search_xy_m`` in x and y, ``search_yaw_rad`` in heading): the window searches, the climb
        refines. Unbounded, 40 steps of 0.02 rad can carry a particle 0.8 rad round, onto a scan that is
        stale by that much.
    window_recentres : int
        When the window's optimum lies on its edge in ``x`` or ``y`` **and the scan fits under**
        :attr:`RbpfConfig.min_fit_ratio` **there** (its end points within 2σ of a wall where the map knows
        something: the criterion that skips an update; without ``min_fit_ratio``, on the edge alone),
        search the whole window again around that optimum, at most this many times: the optimum may lie
        beyond, and the window's half-width then only says where the search starts, not how far it
        reaches (up to ``(1 + window_recentres) · search_xy_m``). A pose on the edge that fits is taken;
        the window reaches further only for a scan that fits nowhere inside it. The prior stays the one
        about the prediction, so each step still pays for its distance. Only translation: on the heading
        edge, recentring followed Intel's stale scans (the odometry's heading spikes, which
        ``stale_search_yaw_rad`` deals with) and broke seed 0 (1.33 m, against 0.0285 m on ``x``, ``y``
        only). Measured, the ``rbpf`` profile with 2, 30 particles, seed 0, relation error: FR079 with the
        window at ±0.3 m / ±0.1 rad 0.316 m without, 0.0372 m with (3 windows recentred); Intel with σ ×2
        0.0285 m (1 recentred). Recentring on every edge optimum, fitting or not (commit 421ae9a, before
        the fit decided), mended FR079 too (0.0374 m) but made Intel break under σ ×2 (1.26 m, 34
        windows recentred: a far pose that fits no better won against the prior's capped cost),
        ``min_fit_ratio`` ×0.5 (0.69 m), ``stale_fit_gain`` ×2 (0.26 m) and the hit ratio ×2 (0.24 m)
        (``sweeps/results/rbpf_recentre_sensitivity/``). **Off in the profile**: gated, together with the
        hit ratio at 0.15 (``RbpfConfig.min_hit_ratio``), Intel's baseline broke (1.51 m, seed 0;
        ``sweeps/results/rbpf_candidate_sensitivity/``), so the two are not independent and this one has
        no table of its own yet.
    """

    mode: str = "optimum"
    noise_xy_m: float = 0.02
    noise_yaw_rad: float = 0.01
    noise_per_motion: float = 0.1
    search_xy_m: float = 0.6
    search_yaw_rad: float = 0.2
    search_xy_step_m: float = 0.1
    search_yaw_step_rad: float = 0.02
    search_share: float = 0.5
    climb_xy_step_m: float = 0.05
    climb_yaw_step_rad: float = 0.02
    climb_halvings: int = 4
    climb_max_iters: int = 40
    gaussian_xy_m: float = 0.02
    gaussian_yaw_rad: float = 0.01
    odometry_outlier_rate: float = 0.01
    search_covers_turn: bool = False
    climb_prior: bool = False
    climb_box: bool = False
    window_recentres: int = 0

    def __post_init__(self) -> None:
        if self.mode not in ("optimum", "gaussian"):
            raise ValueError(f"ProposalConfig.mode must be 'optimum' or 'gaussian', got {self.mode!r}")
        if not (0.0 < self.odometry_outlier_rate < 1.0):
            raise ValueError(f"ProposalConfig.odometry_outlier_rate must be in (0, 1), got {self.odometry_outlier_rate}")
        if not (0.0 < self.search_share <= 1.0):
            raise ValueError(f"ProposalConfig.search_share must be in (0, 1], got {self.search_share}")
        non_negative(self, "noise_xy_m", "noise_yaw_rad", "noise_per_motion", "search_xy_m", "search_yaw_rad",
                      "climb_halvings", "climb_max_iters", "window_recentres")
        positive(self, "search_xy_step_m", "search_yaw_step_rad", "climb_xy_step_m", "climb_yaw_step_rad",
                  "gaussian_xy_m", "gaussian_yaw_rad")

    @property
    def search_offsets(self) -> F64 | None:
        """``(M, 3)`` offsets of the window, nearest first (``None``: no window)."""
        return self.window()[0]

    def pose_grid(self, nx: int, yaw_lo: int, yaw_hi: int) -> F64:
        """``(M, 3)`` offsets ``[dx_m, dy_m, dyaw_rad]``: ``±nx`` steps of ``search_xy_step_m`` in x and y,
        headings ``yaw_lo … yaw_hi`` steps of ``search_yaw_step_rad`` (the window's lattice, unsorted)."""
        k = np.arange(-nx, nx + 1) * self.search_xy_step_m
        a = np.arange(yaw_lo, yaw_hi + 1) * self.search_yaw_step_rad
        g: F64 = np.stack(np.meshgrid(k, k, a, indexing="ij"), axis=-1).reshape(-1, 3)
        return g

    def window(self, undo_turn_rad: float = 0.0) -> tuple[F64 | None, float]:
        """The window's offsets ``(M, 3)`` (nearest first; ``None``: no window) and its volume (m² rad,
        for :func:`robust_motion_log_prior`).

        Headings span ``±search_yaw_rad`` and, with ``search_covers_turn``, reach on to ``undo_turn_rad``
        (``−θ`` for an odometry turn ``θ``: the pose as if it had not turned), in whole steps.
        """
        nx = int(round(self.search_xy_m / self.search_xy_step_m)) if self.search_xy_m > 0 else 0
        na = int(round(self.search_yaw_rad / self.search_yaw_step_rad)) if self.search_yaw_rad > 0 else 0
        lo, hi = -na, na
        if self.search_covers_turn and na > 0:
            u = undo_turn_rad / self.search_yaw_step_rad
            lo, hi = min(lo, int(math.floor(u + 1e-9)) - na), max(hi, int(math.ceil(u - 1e-9)) + na)
        volume = ((2 * nx + 1) * self.search_xy_step_m) ** 2 * (hi - lo + 1) * self.search_yaw_step_rad
        if not (nx or na):
            return None, volume
        g = self.pose_grid(nx, lo, hi)
        out: F64 = g[np.lexsort((np.abs(g[:, 2]), np.hypot(g[:, 0], g[:, 1])))]
        return out, volume


@dataclass(frozen=True)
class RbpfConfig:
    """The RBPF: particles, gating, resampling, maps, and its two components.

    Attributes
    ----------
    particles : int
    update_travel_m, update_turn_rad : float
        An update once the motion since the last reaches either (GMapping's linear/angularUpdate).
    resample_threshold : float
        Resample when ``N_eff < resample_threshold · N``.
    resampler : {"systematic", "stratified", "multinomial"}
    resolution_m : float
        Map cell side.
    tile_cells : int
        Tile side in cells (a power of two).
    map_half_width_m : float
        The first tile table covers ``±map_half_width_m``; it grows by whole tiles.
    no_return_clear_m : float
        :func:`run_log`: how far a no-return beam clears free space.
    ground_height_m : float
        :func:`run_log`: end points lower than this above the ground are dropped (THOR).
    trace_misses : bool
        Trace every beam into the maps' miss counts (free space) even without ``min_hit_ratio`` (then
        they only serve the output map; off, a write costs about half).
    min_hit_ratio : float or None
        The field (matcher and weights) keeps only the cells hit in at least this fraction of the
        beams that reached them (:class:`pfslam.maps.TiledMaps`): people walking by are forgotten once
        seen through. Needs the misses, so every beam is traced. ``None``: every cell ever hit. A beam
        counts no miss within ``sensor.sigma_m`` of its end (rounded up to whole cells): the end
        point's own uncertainty, so that walls at grazing angles are not seen through.
        Off by default: at 0.3 (the one-particle ``benchmark`` profile's value, per scan there, per
        beam here; measured with the window's plain Gaussian prior) FR079 seed 0 gained (0.071 →
        0.058 m) but Intel seed 1 broke (1.5 m; 1.9 m with the miss margin), its short relations
        too (0.075 m): per beam, walls lose more than people. Per scan (``count_per_scan``, with the
        heavy tails), seed 0 only: Intel 0.0433 m (the default: 0.563, its loop left open), FR079
        0.064 (0.0706), MIT CSAIL 0.0353 (0.0345): better on two logs, worse on one, one seed; off.
        (The ``rbpf`` profile sets 0.3.) 0.15 with ``proposal.window_recentres`` 2, tried as the middle
        of the profile's measured window (0.15 and 0.3 hold, 0.6 breaks Intel), seed 0: Intel 0.0263,
        FR079 0.0384, MIT CSAIL 0.0300, but Intel then broke under other constants' ×0.5 / ×2
        (``sensor.sigma_m`` ×2 0.41 m, ``stale_fit_gain`` ×0.5 0.77 m; ``stale_fit_gain`` ×2,
        ``min_fit_ratio`` ×0.5 and ``stale_search_yaw_rad`` ×0.5 0.074–0.075 m, against 0.026): not taken.
        0.15 alone, its whole table at seed 0 (``sweeps/results/rbpf_hit015_sensitivity/``): Intel
        0.0261, FR079 0.0384, MIT CSAIL 0.0300; 0.075 and 0.3 hold on every log, but the window ×0.5
        breaks FR079 (0.311 m, as at 0.3) and ×2 Intel (0.508 m; at 0.3 that cell breaks at seed 1,
        0.854 m); and with 5 particles Intel broke at seed 2 (1.52 m, ``sweeps/results/rbpf_hit015_particles/``),
        where 0.3 holds in all 36 particle runs: not taken.
    count_per_scan : bool
        The maps count a cell at most one hit or one miss per scan, and no miss where the scan hit it
        (as the one-particle ``benchmark`` profile's :class:`pfslam.frontend.hitmiss.HitMissCounts`);
        ``False``: per end point and per beam.
    refine_final : bool
        At the end, climb every scan's pose on the heaviest particle's final map
        (:meth:`Rbpf.refine_path`). The filter's pose at a scan knew only the scans before it, and
        between updates it is odometry; the final map knows the whole run. Keeping that map fixed and
        moving each pose uphill is one step of coordinate ascent on ``p(x_1:T, m | z, u)``, a cheap
        smoother: it moves poses within the climb's reach (~0.1 m), never across a loop. The scans
        are kept for it (float32, ~1.4 kB each for 180 beams). Relation error before → after, 30
        particles, ``min_hit_ratio`` 0.3, seeds 0 / 1 / 2 (``scripts/rbpf_freiburg.py``): Intel
        0.0433 → 0.0277, 0.725 → 0.715 (a broken run stays broken), 0.0435 → 0.0275; FR079 0.0640 →
        0.0566, 0.0639 → 0.0562, 0.0640 → 0.0561; MIT CSAIL 0.0353 → 0.0328, 0.0351 → 0.0323, 0.0352
        → 0.0326, for 0.4–1.9 s of CPU. Refining only the scans between updates gains less (Intel
        seed 0 0.0290): the updates' own poses gain too. Rebuilding a map from the refined poses and
        climbing again (three more rounds, seed 0) helps MIT CSAIL (0.0328 → 0.0308, 0.0298, 0.0291)
        and hurts FR079 (0.0566 → 0.0574, 0.0574, 0.0578): not done.
    min_fit_ratio : float or None
        Skip an update (no weights, no map write; the odometry keeps adding up) when, at the heaviest
        particle's best pose in the window, fewer than this fraction of the scan's end points that fall
        where its map knows something (:meth:`pfslam.maps.TiledMaps.known`) lie within ``2σ`` of an
        occupied cell; at most ``max_skips`` updates in a row. Intel has stale scans (11552, 11554: 44°
        behind their neighbours, scan to scan) and scans out of step with the odometry by one (9304):
        no pose in the window fits them, and written into the maps they broke one run in three.
        Needs the misses (``trace_misses`` or ``min_hit_ratio``). ``None``: every update is taken.
    max_skips : int
        The most updates in a row that ``min_fit_ratio`` may skip (a changed world must not stop the
        mapping).
    stale_search_yaw_rad : float
        0: ``min_fit_ratio`` alone decides. Above 0, an update whose window pose fits under
        ``min_fit_ratio`` is skipped only when some pose farther out fits at least ``stale_fit_gain``
        times its fraction of the points: the poses of the window's ``x`` and ``y`` with headings
        ``±stale_search_yaw_rad`` about the prediction, scored as the window is. A stale scan (Intel
        11552: 44° behind) or odometry out of step with the scan (9304: 29°) fits well *somewhere*,
        just not where the odometry says; a scan of a place the map knows badly (people, clutter) fits
        poorly everywhere, and then there is nothing to gain by skipping it. So "stale" is decided by a
        comparison, not by where one fraction falls against a threshold: around Intel scans
        11437–11455 and 11573–11600 every pose fits 35–55 % of the points, and the absolute rule
        flipped there, so that whether a run broke turned on the threshold's last digit (1 run in 12:
        Intel, 5 particles, seed 1, 0.445 m). Judging the fraction after the climb instead of at the
        window's coarse pose only moved that break (5 particles seed 1 0.445 → 0.032 m, 30 particles
        seed 0 0.029 → 0.517 m). With the comparison (±1.05 rad, gain 2; 30 particles, relation
        error, ``scripts/rbpf_freiburg.py``): Intel seeds 0 / 1 / 2 0.0288 / 0.0290 / 0.0281 m (0.0291 /
        0.0290 / 0.0282 without), Intel 5 particles seed 1 0.0344 (0.445), and, seed 0, three settings
        that broke a log now hold: ``min_fit_ratio`` 1.0 on FR079 0.0568 (1.37), the correlation
        length ×0.5 and ×2 on Intel 0.0285 and 0.0286 (0.56 and 0.62).
    stale_fit_gain : float
        How many times better the outer pose must fit (see ``stale_search_yaw_rad``).
    sensor : SensorModelConfig
    proposal : ProposalConfig
    """

    particles: int = 30
    update_travel_m: float = 0.2
    update_turn_rad: float = 0.1
    resample_threshold: float = 0.5
    resampler: str = "systematic"
    resolution_m: float = 0.05
    tile_cells: int = 32
    map_half_width_m: float = 20.0
    no_return_clear_m: float = 4.0
    ground_height_m: float = 0.1
    trace_misses: bool = False
    min_hit_ratio: float | None = None
    count_per_scan: bool = True
    refine_final: bool = True
    min_fit_ratio: float | None = None
    max_skips: int = 5
    stale_search_yaw_rad: float = 0.0
    stale_fit_gain: float = 2.0
    sensor: SensorModelConfig = field(default_factory=SensorModelConfig)
    proposal: ProposalConfig = field(default_factory=ProposalConfig)

    def __post_init__(self) -> None:
        if self.particles < 1:
            raise ValueError(f"RbpfConfig.particles must be at least 1, got {self.particles}")
        non_negative(self, "update_travel_m", "update_turn_rad", "no_return_clear_m")
        positive(self, "resolution_m", "map_half_width_m")
        if not (0.0 <= self.resample_threshold <= 1.0):
            raise ValueError(f"RbpfConfig.resample_threshold must be in [0, 1], got {self.resample_threshold}")
        if self.resampler not in RESAMPLERS:
            raise ValueError(f"RbpfConfig.resampler must be one of {sorted(RESAMPLERS)}, got {self.resampler!r}")
        if self.min_hit_ratio is not None and not (0.0 < self.min_hit_ratio <= 1.0):
            raise ValueError(f"RbpfConfig.min_hit_ratio must be in (0, 1] or None, got {self.min_hit_ratio}")
        if self.tile_cells < 2 or self.tile_cells & (self.tile_cells - 1):
            raise ValueError(f"RbpfConfig.tile_cells must be a power of two >= 2, got {self.tile_cells}")
        if self.min_fit_ratio is not None and not (0.0 < self.min_fit_ratio <= 1.0):
            raise ValueError(f"RbpfConfig.min_fit_ratio must be in (0, 1] or None, got {self.min_fit_ratio}")
        if self.min_fit_ratio is not None and not (self.trace_misses or self.min_hit_ratio is not None):
            raise ValueError("RbpfConfig: min_fit_ratio needs the misses (trace_misses or min_hit_ratio)")
        non_negative(self, "max_skips", "stale_search_yaw_rad")
        if self.stale_fit_gain < 1.0:
            raise ValueError(f"RbpfConfig.stale_fit_gain must be at least 1, got {self.stale_fit_gain}")
        if self.sensor.skip_unknown and not self.trace_misses:
            raise ValueError("RbpfConfig: sensor.skip_unknown needs trace_misses (what the map knows is where beams went)")
        if self.sensor.unknown_by_height and not self.sensor.skip_unknown:
            raise ValueError("RbpfConfig: sensor.unknown_by_height needs sensor.skip_unknown (it refines what is unknown)")


def decorrelated_points(points_body_m: ArrayLike, spacing_m: float) -> F64:
    """One end point per ``spacing_m × spacing_m`` box of the body frame: the first in beam order.

    Parameters
    ----------
    points_body_m : (H, 2) array_like of float
    spacing_m : float
        Box side; 0 keeps every point.

    Returns
    -------
    (H', 2) ndarray of float64, in beam order

    Examples
    --------
    >>> decorrelated_points([[0.01, 0.0], [0.02, 0.0], [0.5, 0.0]], 0.3).tolist()
    [[0.01, 0.0], [0.5, 0.0]]
    """
    p = np.asarray(points_body_m, dtype=np.float64).reshape(-1, 2)
    if spacing_m <= 0 or len(p) == 0:
        return p.copy()
    key = np.floor(p / spacing_m).astype(np.int64)
    _, first = np.unique(key[:, 0] * 1_000_003 + key[:, 1], return_index=True)
    out: F64 = p[np.sort(first)]
    return out


def motion_log_prior(error_body: ArrayLike, sigma: ArrayLike) -> F64:
    """The motion model's log-density (up to a constant) of a pose error from the odometry's prediction.

    ``−½ Σ_d (e_d / σ_d)²``, ``e`` the body-frame error ``[dx_m, dy_m, dyaw_rad]`` (the yaw wrapped to
    (−π, π]) and ``σ`` the motion noise of the update (:class:`ProposalConfig`); a zero ``σ_d`` is
    taken as 1e-9 (that axis pinned, not a division by zero).

    Parameters
    ----------
    error_body : (..., 3) array_like of float
    sigma : (3,) array_like of float

    Returns
    -------
    (...) ndarray of float64

    Examples
    --------
    >>> motion_log_prior([[0.0, 0.0, 0.0], [0.1, 0.0, 2 * np.pi]], [0.1, 0.1, 0.01]).tolist()
    [-0.0, -0.5]
    """
    e = np.asarray(error_body, dtype=np.float64)
    e = np.concatenate([e[..., :2], np.angle(np.exp(1j * e[..., 2:3]))], axis=-1)
    sg = np.maximum(np.asarray(sigma, dtype=np.float64).reshape(3), 1e-9)
    out: F64 = -0.5 * np.sum((e / sg) ** 2, axis=-1)
    return out


def robust_motion_log_prior(error_body: ArrayLike, sigma: ArrayLike, outlier_rate: float, volume: float) -> F64:
    """:func:`motion_log_prior` mixed with a uniform density over the search window (heavy tails).

    ``log((1 − ε) exp(ℓ) + ε · c)`` with ``ℓ`` the Gaussian term of :func:`motion_log_prior` and
    ``c = (2π)^{3/2} σ_x σ_y σ_yaw / volume`` the uniform density relative to the Gaussian's peak; so a
    small error costs what the Gaussian says and a large one at most ``−log(ε c)``.

    Parameters
    ----------
    error_body : (..., 3) array_like of float
    sigma : (3,) array_like of float
    outlier_rate : float
        ``ε`` in (0, 1).
    volume : float
        The window's volume (m² rad).

    Examples
    --------
    >>> p = robust_motion_log_prior([[0.0, 0, 0], [0.1, 0, 0], [5.0, 0, 0]], [0.05, 0.05, 0.02], 0.01, 0.6)
    >>> bool(p[0] > p[1] > p[2]), round(float(p[1]), 2), round(float(p[2]), 1)   # 5 m: capped
    (True, -2.01, -11.2)
    """
    log_1m_eps, log_eps_c = robust_prior_log_terms(sigma, outlier_rate, volume)
    out: F64 = np.logaddexp(log_1m_eps + motion_log_prior(error_body, sigma), log_eps_c)
    return out


@dataclass(frozen=True)
class RbpfStep:
    """What one :meth:`Rbpf.update` did.

    Attributes
    ----------
    updated : bool
        Whether the scan was used (the first scan, or the motion gate opened).
    pose : (3,) ndarray of float64
        The estimate after the scan (the heaviest particle, odometry since its last update included).
    neff : float or None
        ``N_eff`` after weighting (before any resampling); ``None`` without an update.
    resampled : bool
    """

    updated: bool
    pose: F64
    neff: float | None = None
    resampled: bool = False


class Rbpf:
    """The stateful filter: particles, log-weights, per-particle maps and their ancestry.

    Parameters
    ----------
    config : RbpfConfig
    rng : numpy.random.Generator

    Examples
    --------
    >>> f = Rbpf(RbpfConfig(particles=3), np.random.default_rng(0))
    >>> wall = np.c_[np.full(41, 2.0), np.linspace(-2, 2, 41)]
    >>> f.update(wall, np.zeros(2), np.zeros(3)).updated
    True
    >>> f.update(wall, np.zeros(2), np.array([0.05, 0.0, 0.0])).updated   # below the gate
    False
    >>> f.pose().round(2).tolist()
    [0.05, 0.0, 0.0]
    """

    def __init__(self, config: RbpfConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        n = config.particles
        s = config.sensor
        self.maps = TiledMaps(n, config.resolution_m, config.tile_cells, s.sigma_m, s.max_dist_m,
                              half_width_m=config.map_half_width_m, grow_m=config.map_half_width_m,
                              min_hit_ratio=config.min_hit_ratio,
                              miss_margin_cells=int(math.ceil(s.miss_margin_sigmas * s.sigma_m / config.resolution_m - 1e-9)),
                              per_scan=config.count_per_scan, heights=s.unknown_by_height)
        self.poses: F64 = np.zeros((n, 3))  # at the last update
        self.log_w: F64 = np.full(n, -math.log(n))
        self.moved: F64 = np.zeros(3)  # odometry since the last update, body frame
        self.best = 0
        self._resample = RESAMPLERS[config.resampler]
        self._windows: dict[int, tuple[F64 | None, float]] = {}  # by heading steps (search_covers_turn)
        self._outer: F64 | None = None  # the outer search of stale_search_yaw_rad, made once
        self._hist_pose: list[F64] = []
        self._hist_parent: list[I64] = []
        self.neff: list[float] = []
        self.resampled: list[bool] = []
        self.timings: dict[str, float] = dict(window_s=0.0, climb_s=0.0, weight_s=0.0, write_s=0.0, resample_s=0.0,
                                              update_s=0.0, refine_s=0.0)
        self._scans: list[NDArray[np.float32]] = []  # every scan's end points, for refine_path
        self.peak_tiles_live = 0  # the most live tiles seen (sampled every ``STATS_EVERY`` updates)
        self.skipped: list[int] = []  # update attempts skipped by min_fit_ratio (their scan numbers)
        self._skips_in_row = 0
        self._calls = 0  # scans given to update
        self.recentred = 0  # windows searched again around an optimum on the edge (window_recentres)
        self.unweighed = 0  # updates taken but not weighed (SensorModelConfig.weigh_unfit)

    @property
    def n_updates(self) -> int:
        """Updates so far (the first scan's included)."""
        return len(self._hist_pose)

    def pose(self) -> F64:
        """The estimate ``(3,)``: the heaviest particle composed with the odometry since its last update."""
        out: F64 = se2_compose(self.poses[self.best], self.moved)
        return out

    def map(self, layer: str = "hits") -> tuple[NDArray[np.generic], GridSpec]:
        """The heaviest particle's map layer (``"hits"``, ``"misses"``, ``"field"``) and its ``GridSpec``."""
        return self.maps.dense(self.best, layer)

    def stats(self) -> TileStats:
        """Tile statistics of the maps (:meth:`pfslam.maps.TiledMaps.stats`)."""
        return self.maps.stats()

    def best_path(self) -> F64:
        """``(U, 3)`` pose at every update of the heaviest particle's line of ancestors."""
        u = self.n_updates
        out = np.zeros((u, 3))
        b = self.best
        for k in range(u - 1, -1, -1):
            j = int(self._hist_parent[k][b])
            out[k] = self._hist_pose[k][j]
            b = j
        return out

    def refine_path(self, poses: ArrayLike, min_points: int = 10) -> F64:
        """Every scan's pose climbed on the heaviest particle's final map (``RbpfConfig.refine_final``).

        Parameters
        ----------
        poses : (K, 3) array_like of float
            The pose at every scan given to :meth:`update`, in order (e.g. :meth:`best_path` composed
            with the odometry since each update).
        min_points : int
            Scans with fewer end points keep their pose.

        Returns
        -------
        (K, 3) ndarray of float64
            Each pose moved uphill on the scan log-likelihood of the final map's field
            (:func:`pfslam.frontend.scanmatch.refine_poses`, the proposal's climb settings).
        """
        from .frontend.scanmatch import refine_poses

        p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        if not self.config.refine_final:
            raise ValueError("Rbpf.refine_path needs RbpfConfig.refine_final (the scans are kept only then)")
        if len(p) != len(self._scans):
            raise ValueError(f"Rbpf.refine_path: {len(p)} poses for {len(self._scans)} scans")
        t0 = time.perf_counter()
        fld, spec = self.maps.dense(self.best, "field")
        fld = np.ascontiguousarray(fld, dtype=np.float32)
        pc = self.config.proposal
        out = p.copy()
        for k, pts in enumerate(self._scans):
            if len(pts) >= min_points:
                out[k] = refine_poses(p[k : k + 1], pts.astype(np.float64), fld, spec, float(self.maps.floor),
                                      pc.climb_xy_step_m, pc.climb_yaw_step_rad, pc.climb_halvings, pc.climb_max_iters)[0][0]
        self.timings["refine_s"] += time.perf_counter() - t0
        return out

    def update(self, points_body_m: ArrayLike, origin_body_m: ArrayLike, odom_increment_body: ArrayLike,
               ends_body_m: ArrayLike | None = None, heights_m: ScanHeights | None = None) -> RbpfStep:
        """Take one scan and the odometry increment that led to it.

        Parameters
        ----------
        points_body_m : (H, 2) array_like of float
            End points of the beams that hit something (below ``sensor.max_range_m``), body frame.
        origin_body_m : (2,) array_like of float
            Lidar position in the body frame.
        odom_increment_body : (3,) array_like of float
            Odometry ``[dx_m, dy_m, dyaw_rad]`` since the previous scan, in the previous body frame.
        ends_body_m : (V, 2) array_like of float, optional
            Every beam end that clears free space (hits and no-return clearing points); default the hits.
        heights_m : (float, (H,) array_like, (V,) array_like), optional
            The heights above the ground of the lidar, of the points and of the ends (the ends default to
            the points'); needed with ``sensor.unknown_by_height``.

        Returns
        -------
        RbpfStep
        """
        cfg = self.config
        pts = np.asarray(points_body_m, dtype=np.float64).reshape(-1, 2)
        ends = pts if ends_body_m is None else np.asarray(ends_body_m, dtype=np.float64).reshape(-1, 2)
        z_kw: dict[str, Any] = {}  # the write's heights (sensor.unknown_by_height)
        pts_z: F64 | None = None
        if cfg.sensor.unknown_by_height:
            if heights_m is None:
                raise ValueError("Rbpf.update: sensor.unknown_by_height needs the scan's heights (heights_m)")
            pts_z = np.asarray(heights_m[1], dtype=np.float64).reshape(-1)
            ends_z = pts_z if ends_body_m is None else np.asarray(heights_m[2], dtype=np.float64).reshape(-1)
            if len(pts_z) != len(pts) or len(ends_z) != len(ends):
                raise ValueError(f"Rbpf.update: heights for {len(pts_z)} points and {len(ends_z)} ends, "
                                 f"expected {len(pts)} and {len(ends)}")
            z_kw = dict(origin_height_m=float(heights_m[0]), ends_height_m=ends_z)
        if not (cfg.trace_misses or cfg.min_hit_ratio is not None):
            ends = ends[:0]
            if z_kw:
                z_kw["ends_height_m"] = z_kw["ends_height_m"][:0]
        origin = np.asarray(origin_body_m, dtype=np.float64).reshape(2)
        self._calls += 1
        if cfg.refine_final:
            self._scans.append(pts.astype(np.float32))
        self.moved = se2_compose(self.moved, np.asarray(odom_increment_body, dtype=np.float64).reshape(3))
        if self.n_updates == 0:  # the first scan makes the first map, at [0, 0, 0], shared by all
            self.poses = se2_compose(self.poses, self.moved)
            self.moved = np.zeros(3)
            self.maps.write(self.poses[:1], origin, ends, pts, owner=[0], **z_kw)
            self.maps.resample(np.zeros(cfg.particles, dtype=np.int64))
            self._record(self.poses.copy(), np.arange(cfg.particles), None, False)
            return RbpfStep(True, self.pose())
        dist = math.hypot(self.moved[0], self.moved[1])
        turn = abs(float(self.moved[2]))
        if not (dist >= cfg.update_travel_m or turn >= cfg.update_turn_rad) or len(pts) == 0:
            return RbpfStep(False, self.pose())
        t0 = time.perf_counter()
        proposed = self._propose(pts, dist, turn, pts_z)  # times its window, climb and weights itself
        if proposed is None:  # the scan fits no pose in the window: skipped, the odometry adds up
            self.skipped.append(self._calls - 1)
            self._skips_in_row += 1
            self.timings["update_s"] += time.perf_counter() - t0
            return RbpfStep(False, self.pose())
        self._skips_in_row = 0
        new, lw = proposed
        t1 = time.perf_counter()
        self.log_w = normalise_log_weights(self.log_w + lw)
        w = weights_from_log(self.log_w)
        neff = float(1.0 / np.dot(w, w))
        best = int(np.argmax(self.log_w))
        t2 = time.perf_counter()
        self.maps.write(new, origin, ends, pts, **z_kw)
        t3 = time.perf_counter()
        resampled = neff < cfg.resample_threshold * cfg.particles
        parent = np.arange(cfg.particles)
        self.poses = new
        if resampled:
            parent = self._resample(w, self.rng)
            hit = np.flatnonzero(parent == best)
            if len(hit):  # a copy of the heaviest first: the estimate stays on its line
                parent[hit[0]], parent[0] = parent[0], parent[hit[0]]
            self.poses = new[parent]
            self.maps.resample(parent)
            self.log_w = np.full(cfg.particles, -math.log(cfg.particles))
            best = 0
        self.best = best
        self.moved = np.zeros(3)
        self._record(new, parent, neff, resampled)
        t4 = time.perf_counter()
        tm = self.timings
        tm["weight_s"] += t2 - t1
        tm["write_s"] += t3 - t2
        tm["resample_s"] += t4 - t3
        tm["update_s"] += t4 - t0
        if len(self.neff) % STATS_EVERY == 0:
            self.peak_tiles_live = max(self.peak_tiles_live, self.maps.stats().tiles_live)
        return RbpfStep(True, self.pose(), neff, resampled)

    def summary(self) -> dict[str, Any]:
        """What the filter did so far, JSON-ready: ``N_eff``, resampling, tiles and where the time went.

        Keys: ``particles``, ``updates`` (after the first scan's), ``resamples``, ``skipped`` (updates
        skipped by ``min_fit_ratio``), ``recentred`` (windows searched again, ``window_recentres``), ``unweighed``
        (updates taken but not weighed, ``sensor.weigh_unfit``), ``neff`` (``mean``,
        ``median``, ``min``, ``max``, ``p10``, ``below_threshold``: the fraction of updates with ``N_eff``
        under the resampling threshold), ``tiles`` (:class:`~pfslam.maps.tiles.TileStats` at the end, plus
        ``peak_tiles_live``, ``peak_bytes_per_particle``: the live tiles at their most, and ``pool_bytes``:
        the pool's slots ever used, what stays resident), ``timings`` (seconds per phase: ``window_s``
        the exhaustive window, ``climb_s`` the hill climbs, ``weight_s`` the weights (the sensor model at
        each optimum, or the Gaussian proposal's grid) and ``N_eff``, ``write_s`` the map writes (ray
        tracing, the field's discs and the copy-on-write detaches), ``resample_s`` the resampler, the
        tables' copy and the reference recount; ``update_s`` all of the updates, ``other_s`` what the
        phases leave of it: the prediction, the points' decorrelation, the history; ``refine_s``, after
        the updates and not in ``update_s``: :meth:`refine_path`).
        """
        cfg = self.config
        ne = np.asarray(self.neff, dtype=np.float64)
        st = self.maps.stats()
        peak = max(self.peak_tiles_live, st.tiles_live)
        neff: dict[str, float | None] = {k: None for k in ("mean", "median", "min", "max", "p10", "below_threshold")}
        if len(ne):
            neff = dict(mean=float(ne.mean()), median=float(np.median(ne)), min=float(ne.min()), max=float(ne.max()),
                        p10=float(np.percentile(ne, 10)),
                        below_threshold=float(np.mean(ne < cfg.resample_threshold * cfg.particles)))
        tiles: dict[str, float | int] = dict(vars(st))
        tiles.update(peak_tiles_live=peak, peak_bytes_per_particle=(peak * st.tile_bytes + st.table_bytes) / cfg.particles,
                     pool_bytes=st.tiles_high * st.tile_bytes)
        return dict(particles=cfg.particles, updates=len(ne), resamples=int(np.sum(self.resampled)),
                    skipped=len(self.skipped), recentred=self.recentred, unweighed=self.unweighed, neff=neff,
                    tiles=tiles, timings=dict(self.timings, other_s=self.timings["update_s"] - sum(
                        v for k, v in self.timings.items() if k not in ("update_s", "refine_s"))))

    def _record(self, poses: F64, parent: I64, neff: float | None, resampled: bool) -> None:
        self._hist_pose.append(poses)
        self._hist_parent.append(np.asarray(parent, dtype=np.int64))
        if neff is not None:
            self.neff.append(neff)
            self.resampled.append(resampled)

    def _propose(self, pts: F64, dist: float, turn: float, pts_z: F64 | None = None) -> tuple[F64, F64] | None:
        """New poses ``(N, 3)`` and their log-weight increments ``(N,)`` (see :class:`ProposalConfig`);
        ``None`` when ``min_fit_ratio`` skips the update."""
        pc, sc = self.config.proposal, self.config.sensor
        n = self.config.particles
        pred = se2_compose(self.poses, self.moved)
        if sc.skip_unknown:
            pts = pts[self.maps.known(pred[self.best], pts, self.best, margin_cells=0, heights_m=pts_z)]
        sig = np.array([pc.noise_xy_m, pc.noise_xy_m, pc.noise_yaw_rad]) + pc.noise_per_motion * np.array([dist, dist, turn])
        match_pts = decorrelated_points(pts, sc.match_spacing_m)
        weight_pts = decorrelated_points(pts, sc.correlation_m)
        start = pred
        if pc.mode == "optimum" and n > 1:
            start = se2_compose(pred, self.rng.normal(0.0, 1.0, size=(n, 3)) * sig)
        tm, t0 = self.timings, time.perf_counter()
        offsets, volume = self._window(float(self.moved[2]))
        unweighed = False  # SensorModelConfig.weigh_unfit
        if offsets is not None:  # the window is scored on the decorrelated points (3-4x fewer)
            b = self.best
            owner = np.full(len(offsets), b)

            def window_top(cand: F64) -> int:  # the posterior's best pose in the window, not the likelihood's
                s = self.maps.score(cand, weight_pts, owner=owner)
                s = s + robust_motion_log_prior(se2_relative(pred[b], cand), sig, pc.odometry_outlier_rate, volume)
                return int(np.argmax(s))

            acc = np.zeros(3)  # the recentred windows' shift so far
            cand = start[b] + offsets
            top = window_top(cand)
            if pc.window_recentres:
                half_xy = np.abs(offsets[:, :2]).max()  # the window's x, y edge (0: a heading-only window)
                for _ in range(pc.window_recentres):
                    if half_xy == 0 or np.abs(offsets[top, :2]).max() < half_xy:
                        break
                    if self.config.min_fit_ratio is not None and not self._fits_under(pts, cand[top]):
                        break  # the edge's pose fits the scan (or too little is known to tell): take it
                    acc = acc + offsets[top]  # the optimum is on the window's edge: search again around it
                    cand = cand[top] + offsets
                    top = window_top(cand)
                    self.recentred += 1
            fit = self._fit(pts, cand[top]) if self.config.min_fit_ratio is not None else None
            if self._unfit(pts, fit, start[b], weight_pts):
                tm["window_s"] += time.perf_counter() - t0
                return None
            unweighed = not sc.weigh_unfit and self._under_ratio(fit)
            take = self.rng.permutation(n)[: max(1, int(math.ceil(pc.search_share * n)))]
            take[0] = b  # the heaviest always; the others keep their own start (a mixture proposal)
            start = start.copy()
            start[take] += acc + offsets[top]
        t1 = time.perf_counter()
        climb_kw: dict[str, Any] = {}  # the climb's prior and box (ProposalConfig.climb_prior, climb_box)
        if pc.climb_prior and len(weight_pts):
            climb_kw.update(prior=pred, prior_sigma=sig, prior_weight=len(match_pts) / len(weight_pts),
                            outlier_rate=pc.odometry_outlier_rate, volume=volume)
        if pc.climb_box:
            climb_kw.update(box_xy_m=max(pc.search_xy_m, pc.climb_xy_step_m),
                            box_yaw_rad=max(pc.search_yaw_rad, pc.climb_yaw_step_rad))
        opt, _ = self.maps.climb(start, match_pts, pc.climb_xy_step_m, pc.climb_yaw_step_rad, pc.climb_halvings,
                                 pc.climb_max_iters, **climb_kw)
        t2 = time.perf_counter()
        tm["window_s"] += t1 - t0
        tm["climb_s"] += t2 - t1
        if pc.mode == "optimum":
            lw: F64 = self.maps.score(opt, weight_pts)
            if sc.weigh_prior:  # the proposal's normaliser at its peak, not the likelihood alone
                lw = lw + robust_motion_log_prior(se2_relative(pred, opt), sig, pc.odometry_outlier_rate, volume)
        else:
            opt, lw = self._sample_gaussian(opt, pred, sig, weight_pts)
        if unweighed:  # the scan fits nowhere: it moves the particles and writes their maps, but does not judge them
            lw = np.zeros(n)
            self.unweighed += 1
        tm["weight_s"] += time.perf_counter() - t2
        return opt, lw

    def _unfit(self, pts: F64, fit: float | None, centre: F64, weight_pts: F64) -> bool:
        """Whether ``min_fit_ratio`` skips an update whose heaviest particle's best window pose fits
        ``fit`` of the points (:meth:`_fit`; its window centred on ``centre``; ``weight_pts`` score the outer
        poses of ``stale_search_yaw_rad``)."""
        cfg = self.config
        if self._skips_in_row >= cfg.max_skips or fit is None or not self._under_ratio(fit):
            return False
        if cfg.stale_search_yaw_rad <= 0.0:
            return True
        outer = centre + self._outer_offsets()
        s = self.maps.score(outer, weight_pts, owner=np.full(len(outer), self.best))
        far = self._fit(pts, outer[int(np.argmax(s))])
        return far is not None and far >= cfg.stale_fit_gain * fit

    def _fits_under(self, pts: F64, pose: F64) -> bool:
        """Whether the scan at ``pose`` fits under ``min_fit_ratio`` (:meth:`_fit`, :meth:`_under_ratio`)."""
        return self._under_ratio(self._fit(pts, pose))

    def _under_ratio(self, fit: float | None) -> bool:
        """Whether a fit of :meth:`_fit` is under ``min_fit_ratio`` (``False`` without it, or when too little is known)."""
        ratio = self.config.min_fit_ratio
        return ratio is not None and fit is not None and fit < ratio

    def _fit(self, pts: F64, pose: F64) -> float | None:
        """The fraction of ``pts`` at ``pose`` that fall where the heaviest map knows something and lie
        within ``2σ`` of an occupied cell; ``None`` when under 10 such points (too little seen to judge)."""
        known, field = self.maps.probe(pose, pts, self.best)
        if known.sum() < 10:
            return None
        return float((field[known] > -2.0).mean())  # within 2σ of an occupied cell

    def _outer_offsets(self) -> F64:
        """The offsets of ``stale_search_yaw_rad``'s outer search: the window's ``x``, ``y``, wider headings."""
        if self._outer is None:
            pc = self.config.proposal
            nx = int(round(pc.search_xy_m / pc.search_xy_step_m))
            na = int(round(self.config.stale_search_yaw_rad / pc.search_yaw_step_rad))
            self._outer = pc.pose_grid(nx, -na, na)
        return self._outer

    def _window(self, turn_rad: float) -> tuple[F64 | None, float]:
        """The window's offsets and volume for an update whose odometry turned ``turn_rad`` (signed)."""
        pc = self.config.proposal
        key = int(round(-turn_rad / pc.search_yaw_step_rad)) if pc.search_covers_turn else 0
        if abs(key) * pc.search_yaw_step_rad <= pc.search_yaw_rad:
            key = 0  # within the half-width: the plain window
        if key not in self._windows:
            self._windows[key] = pc.window(key * pc.search_yaw_step_rad)
        return self._windows[key]

    def _sample_gaussian(self, opt: F64, pred: F64, sig: F64, weight_pts: F64) -> tuple[F64, F64]:
        """Grisetti 2007 eqs. 9–12 on a 3 × 3 × 3 grid around each optimum: ``(drawn poses, log η)``."""
        pc = self.config.proposal
        n = len(opt)
        g = np.stack(np.meshgrid([-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], indexing="ij"), -1).reshape(-1, 3)
        g = g * np.array([pc.gaussian_xy_m, pc.gaussian_xy_m, pc.gaussian_yaw_rad])
        cand = opt[:, None, :] + g[None]  # (N, K, 3)
        k = len(g)
        ll = self.maps.score(cand.reshape(-1, 3), weight_pts, owner=np.repeat(np.arange(n), k)).reshape(n, k)
        prior = motion_log_prior(se2_relative(pred[:, None, :], cand), sig)
        lt = ll + prior
        m = lt.max(axis=1, keepdims=True)
        tau = np.exp(lt - m)
        eta = tau.sum(axis=1)
        wk = tau / eta[:, None]
        mu = np.einsum("nk,nkd->nd", wk, cand)
        d = cand - mu[:, None, :]
        cov = np.einsum("nk,nkd,nke->nde", wk, d, d) + np.diag(np.array([1e-8, 1e-8, 1e-10]))
        out = mu.copy()
        z = self.rng.normal(size=(n, 3))
        for i in range(n):
            try:
                out[i] = mu[i] + np.linalg.cholesky(cov[i]) @ z[i]
            except np.linalg.LinAlgError:
                out[i] = opt[i]
        log_eta: F64 = np.log(eta) + m[:, 0]
        return out, log_eta


# --- the driver ------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RbpfResult:
    """What :func:`run_log` returns.

    Attributes
    ----------
    pose : (K, 3) ndarray of float64
        The heaviest final particle's path at every scan (its update poses composed with the odometry since).
    stamps_s : (K,) ndarray of float64
    update_scans : (U,) ndarray of int64
        Scan of each update after the first scan's.
    neff : (U,) ndarray of float64
    resampled : (U,) ndarray of bool
    timings : dict
        Seconds: ``wall_s``, ``scan_s`` (classification), and the phases of :meth:`Rbpf.summary`
        (``window_s``, ``climb_s``, ``weight_s``, ``write_s``, ``resample_s``).
    stats : TileStats
        At the end.
    max_tiles_live : int
        Most live tiles at any update.
    odom_time_offset_s : float
        The odometry time offset used (0 when off).
    filter : Rbpf or None
        The filter at the end (its maps, ancestry and timings), for inspection.
    """

    pose: F64
    stamps_s: F64
    update_scans: I64
    neff: F64
    resampled: NDArray[np.bool_]
    timings: dict[str, float]
    stats: TileStats
    max_tiles_live: int
    odom_time_offset_s: float = 0.0
    filter: Rbpf | None = None


def run_log(log: ScanLog, config: RbpfConfig | None = None, seed: int | None = 0,
            odom_time_offset_s: float | str | None = None, offset_scans: int = 600, progress: bool = False) -> RbpfResult:
    """Run the RBPF over a log: classify each scan (as :func:`pfslam.slam.run`), feed :meth:`Rbpf.update`.

    Parameters
    ----------
    log : ScanLog
    config : RbpfConfig, optional
    seed : int or None
        ``None``: nondeterministic; every integer (0 included) is deterministic.
    odom_time_offset_s : float or "auto" or None
        Read the odometry at each stamp plus this offset (:func:`pfslam.frontend.timeoffset.shift_odometry`);
        ``"auto"``: estimated first from a run on the first ``offset_scans`` scans
        (:func:`pfslam.frontend.timeoffset.estimate_time_offset`, −0.3 … 0.3 s by 0.01 s).
    """
    from dataclasses import replace

    from .config import ScanConfig
    from .frontend.timeoffset import estimate_time_offset, shift_odometry
    from .scans import ScanClassifier

    cfg = RbpfConfig() if config is None else config
    offset = 0.0
    if odom_time_offset_s == "auto":
        prefix = log.slice(0, min(len(log), offset_scans))
        first = run_log(prefix, cfg, seed)
        scans = np.r_[0, first.update_scans]
        if len(scans) >= 10:
            cands = np.round(np.arange(-30, 31) * 0.01, 2)
            offset, _ = estimate_time_offset(prefix.stamps_s, prefix.odom_pose, scans, first.pose[scans, 2], cands)
    elif odom_time_offset_s is not None:
        offset = float(odom_time_offset_s)
    if offset != 0.0:
        log = replace(log, odom_pose=shift_odometry(log.stamps_s, log.odom_pose, offset))
    t_start = time.perf_counter()
    f = Rbpf(cfg, np.random.default_rng(seed))
    k_scans = len(log)
    inc = log.odom_increment_body()
    scan_cfg = ScanConfig(max_hit_range_m=cfg.sensor.max_range_m, ground_height_m=cfg.ground_height_m,
                          no_return_clear_m=cfg.no_return_clear_m)  # fmt: skip
    classifier = ScanClassifier(scan_cfg, log.robot, log.beam_angles(0), (log.range_min_m, log.range_max_m))
    scan_update = np.zeros(k_scans, dtype=np.int64)
    scan_offset = np.zeros((k_scans, 3))
    u_scans: list[int] = []
    max_live = 0
    t_scan = 0.0
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=k_scans, unit="scan", desc=log.name)
    for k in range(k_scans):
        t0 = time.perf_counter()
        sp = classifier.classify(log.ranges_m[k], None if log.joints_rad is None else log.joints_rad[k],
                                 log.beam_angles(k) if log.per_scan_angles else None)  # fmt: skip
        t_scan += time.perf_counter() - t0
        step = f.update(sp.hits_xy_m, sp.origin_xy_m, inc[k] if k else np.zeros(3), sp.vertices_xy_m)
        if step.updated and k:
            u_scans.append(k)
            if len(u_scans) % 50 == 0:
                max_live = max(max_live, f.stats().tiles_live)
        scan_update[k] = f.n_updates - 1
        scan_offset[k] = f.moved
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    path = f.best_path()
    pose = se2_compose(path[scan_update], scan_offset)
    if cfg.refine_final:
        pose = f.refine_path(pose)
    st = f.stats()
    timings = dict(f.timings, scan_s=t_scan, wall_s=time.perf_counter() - t_start)
    return RbpfResult(pose=pose, stamps_s=np.asarray(log.stamps_s, dtype=np.float64).copy(),
                      update_scans=np.array(u_scans, dtype=np.int64), neff=np.array(f.neff),
                      resampled=np.array(f.resampled, dtype=bool), timings=timings, stats=st,
                      max_tiles_live=max(max_live, st.tiles_live), odom_time_offset_s=offset, filter=f)
