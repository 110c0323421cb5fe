"""The improved proposal (GMapping's, one shared map): move the particles to where the scan fits.

At each update the scan is matched against the likelihood field of a window of the map around the
heaviest particle (:func:`~pfslam.frontend.scanmatch.local_field`): the heaviest particle is moved to
its best match (:func:`~pfslam.frontend.scanmatch.match_scan`: window search, then hill climb); every
other particle is shifted by the same correction and then climbs on its own
(:func:`~pfslam.frontend.scanmatch.refine_poses`). The weights take ``log_w + ll / temperature``, with
``ll`` each particle's scan log-likelihood at its matched pose.

The field is built from what :class:`~pfslam.config.FieldConfig` names: the occupied cells of the
log-odds map, or the proposal's own hit counts (:class:`~pfslam.frontend.hitmiss.HitCounts`, optionally
faded by log-odds or by hits against misses, :class:`~pfslam.frontend.hitmiss.HitMissCounts`), which
the proposal keeps beside the map and updates in :meth:`ScanMatchProposal.observe`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..likelihood import normalise_log_weights
from .hitmiss import HitCounts, HitMissCounts
from .scanmatch import field_floor, likelihood_field, local_field, local_window, match_scan, refine_poses

if TYPE_CHECKING:
    from ..config import MatcherConfig
    from ..grid import GridSpec
    from ..mapping import LogOddsMap

F64 = NDArray[np.float64]


class ScanMatchProposal:
    """The scan-matching proposal of :class:`pfslam.slam.ParticleSlam` and the matcher's own map.

    Parameters
    ----------
    config : MatcherConfig
    temperature : float
        ``log_w += ll / temperature`` (:attr:`pfslam.config.WeightingConfig.temperature`).
    reach_m : float
        The farthest hit the matcher sees (:attr:`pfslam.config.ScanConfig.max_hit_range_m`); the field's
        window reaches 1 m beyond it.
    """

    def __init__(self, config: MatcherConfig, temperature: float, reach_m: float) -> None:
        self.config = config
        self.temperature = float(temperature)
        self.half_width_m = float(reach_m) + 1.0
        self.floor = field_floor(config.field.sigma_m, config.field.max_dist_m)
        self.climb = (config.climb.xy_step_m, config.climb.yaw_step_rad, config.climb.halvings, config.climb.max_iters)
        self.hit_counts: HitCounts | None = None
        self.hit_miss: HitMissCounts | None = None

    def start(self, grid_map: LogOddsMap, origin_xy_m: F64, ends_xy_m: F64, hits_xy_m: F64) -> None:
        """Make the matcher's map on ``grid_map``'s grid and count the first scan (map frame)."""
        f = self.config.field
        if f.source == "hits":
            self.hit_counts = HitCounts(grid_map.spec)
            if f.min_hit_ratio is not None:
                margin = int(round(f.miss_margin_m / grid_map.spec.resolution_m))
                self.hit_miss = HitMissCounts(grid_map.spec, margin)
        self.observe(grid_map, origin_xy_m, ends_xy_m, hits_xy_m)

    def observe(self, grid_map: LogOddsMap, origin_xy_m: F64, ends_xy_m: F64, hits_xy_m: F64) -> None:
        """Count one scan placed in the map frame (after ``grid_map`` has grown to hold it)."""
        if self.hit_counts is not None:
            self.hit_counts.follow(grid_map.spec)
            self.hit_counts.add(hits_xy_m)
        if self.hit_miss is not None:
            self.hit_miss.follow(grid_map.spec)
            self.hit_miss.add_scan(origin_xy_m, ends_xy_m, hits_xy_m)

    def rebuild(self, grid_map: LogOddsMap, hits_xy_m: F64) -> None:
        """Hit counts anew from every end point ``(P, 2)`` at corrected poses (after a pose-graph optimisation)."""
        if len(hits_xy_m):
            grid_map.ensure_contains(hits_xy_m)
        self.hit_counts = HitCounts(grid_map.spec)
        self.hit_counts.add(hits_xy_m)

    def _field(self, grid_map: LogOddsMap, centre_xy_m: F64) -> tuple[NDArray[np.float32], GridSpec]:
        f = self.config.field
        if self.hit_miss is not None and f.min_hit_ratio is not None:  # the ratio on the window's cells only
            cells, win = local_window(grid_map.spec, centre_xy_m, self.half_width_m)
            occ = self.hit_miss.occupied(f.min_hit_ratio, f.keep_hits, cells)
            return likelihood_field(occ, grid_map.spec.resolution_m, f.sigma_m, f.max_dist_m), win
        occ = grid_map.occupied.view(bool) if self.hit_counts is None else self.hit_counts.counts >= 1
        if self.hit_counts is not None and f.cleared_logodds is not None:
            occ = occ & (grid_map.logodds > np.float32(f.cleared_logodds))
        return local_field(occ, grid_map.spec, centre_xy_m, self.half_width_m, f.sigma_m, f.max_dist_m)

    def weigh(self, poses: F64, log_w: F64, points_body: F64, grid_map: LogOddsMap) -> tuple[F64, F64, float]:
        """``(matched poses (N, 3), normalised log-weights (N,), the largest scan log-likelihood)``."""
        best = int(np.argmax(log_w))
        field, win = self._field(grid_map, poses[best, :2])
        w = self.config.window
        p, ll = match_scan(poses[best], points_body, field, win, self.floor, w.xy_m, w.yaw_rad, w.xy_step_m,
                           w.yaw_step_rad, *self.climb, prior_xy_m=self.config.prior_xy_m,
                           prior_yaw_rad=self.config.prior_yaw_rad)  # fmt: skip
        if len(poses) == 1:
            out, lls = p[None], np.array([ll])
        else:
            out, lls = refine_poses(poses + (p - poses[best]), points_body, field, win, self.floor, *self.climb)
        return out, normalise_log_weights(log_w + lls / self.temperature), float(np.max(lls))
