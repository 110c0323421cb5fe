"""Named configurations, each a composition of sections of :class:`pfslam.config.SlamConfig`.

* ``study`` — the paper as it means it: additive motion, noise 3e-2 on every axis, the untempered
  softmax of the map correlation, stratified resampling below 25 %, the heaviest particle;
* ``best`` — what reaches the accuracy targets on the simulated THOR sets (measured on data_0 with
  2000 particles; see each setting's comment);
* ``scanmatch`` — the Freiburg logs, first round: motion-gated updates and GMapping's improved
  proposal on hit counts, one particle;
* ``benchmark`` — that, with the odometry's time offset estimated and moving objects faded from the
  matcher's map;
* ``rbpf`` — the Rao-Blackwellized filter: 30 particles, each with its own map (the default of
  ``pfslam run --log``).

``pfslam profiles`` lists them, ``pfslam profiles NAME`` prints one as TOML.
"""

from __future__ import annotations

import argparse

from .config import (
    EstimateConfig,
    FieldConfig,
    GatingConfig,
    MapConfig,
    MatcherConfig,
    MotionConfig,
    NoiseConfig,
    ProposalConfig,
    RbpfSection,
    ResampleConfig,
    ScanConfig,
    SlamConfig,
    TimeOffsetConfig,
    WeightingConfig,
    to_toml,
)
from .mapping import LOG4

STUDY = SlamConfig()

BEST = SlamConfig(
    # each particle moves along its own heading; per scan, body frame: ~3x the simulated odometry's
    # per-scan error, plus 5 % of the motion (scale and turn errors ~2 %)
    motion=MotionConfig(model="se2", noise=NoiseConfig(std=(0.001, 0.001, 0.001), per_motion=(0.05, 0.05, 0.05))),
    # tempered softmax: N_eff stays ~830 instead of collapsing to 1 (T=15 breaks data_0, T=20-60 data_1)
    weighting=WeightingConfig(temperature=17.0),
    resample=ResampleConfig(method="systematic"),
    estimate=EstimateConfig(method="mean"),  # weighted mean: the heaviest particle jumps and smears the map
    map=MapConfig(sticky=2 * LOG4),  # walls seen twice survive level beams passing over low obstacles
)

# the Freiburg benchmark, first round (issue 4): one configuration for all three logs (Intel 0.0412,
# FR079 0.0744, MIT CSAIL 0.0367 m); the base of the benchmark's ablation
SCANMATCH = SlamConfig(
    particles=1,  # the scan matcher does the work: 5 or 20 (one shared map) measured no better on MIT
    # CSAIL and FR079, and 5 broke Intel (0.7-0.8 m, two seeds) — the report of issue 4
    scan=ScanConfig(max_hit_range_m=15.0),  # farther hits are no returns, for the matcher and the map
    # at each update (N > 1 only): body frame, plus 10 % of the motion since the last update
    motion=MotionConfig(model="se2", noise=NoiseConfig(std=(0.02, 0.02, 0.01), per_motion=(0.1, 0.1, 0.1)), noise_at="update"),
    gating=GatingConfig(travel_m=0.2, turn_rad=0.1),  # GMapping's linearUpdate / angularUpdate
    weighting=WeightingConfig(temperature=20.0),  # scan log-likelihoods are in the hundreds: tempered
    proposal=ProposalConfig(kind="scanmatch", matcher=MatcherConfig(field=FieldConfig(source="hits"))),
    resample=ResampleConfig(method="systematic", threshold=0.5),
)

# the Freiburg benchmark (issue 4): the same, one configuration for all three logs, plus (measured with
# python -m pfslam.eval.ablation, each switched off alone):
BENCHMARK = SCANMATCH.with_({
    # the odometry is ~0.1 s ahead of the scans on FR079 and MIT CSAIL, on time on Intel: estimated
    # from a first run over 600 scans (-0.13 / -0.10 / 0.00 s)
    "time_offset": TimeOffsetConfig(offset_s="auto"),
    # hits and misses: cells hit in under 30 % of the scans that saw them (people walking by) leave the
    # matcher's field; 0.15 and 0.3 keep Intel, 0.35-0.45 break it, while FR079 gains up to 0.45
    "proposal.matcher.field.min_hit_ratio": 0.3,
})

# the Rao-Blackwellized filter (issue 10): 30 particles, each matched against its own map (copy-on-write
# tiles), weights from the end-point sensor model (σ 5 cm, one measurement per 0.3 m of wall), selective
# resampling below N/2, every scan's pose climbed on the final map at the end (rbpf.refine_final), the
# benchmark profile's hit ratio (cells hit in under 30 % of the scans that saw them leave the field), and
# updates skipped whose scan fits no pose in the window (rbpf.min_fit_ratio: Intel's stale scans) when a
# pose out to ±60° fits it twice as well (rbpf.stale_search_yaw_rad: "stale" by comparison), and each
# particle's climb kept inside the window's box about its start (rbpf.proposal.climb_box).
# Relation error, 30 particles, seeds 0 / 1 / 2 (scripts/rbpf_freiburg.py), scored on the laser's poses:
#   Intel 0.0288 / 0.0290 / 0.0281   FR079 0.0374 / 0.0371 / 0.0377   MIT CSAIL 0.0320 / 0.0327 / 0.0326
# and at more seeds (2026-12-22, sweeps/results/rbpf_particles/seeds_3_8.jsonl): Intel seeds 3-8 0.0285 /
# 0.0281 / 0.4217 / 0.0296 / 0.0282 / 0.0294, FR079 seeds 3-4 0.0375 / 0.0379, MIT CSAIL 0.0334 / 0.0327:
# Intel breaks at one seed in nine (seed 5 leaves a closing run by over 1 m at scan 11585, where the
# robot turns in place among people and no pose fits the scans well).
# FR079's numbers below (and every FR079 number measured before 2026-12-21) score the base's poses, 0.04 m
# behind the laser whose motions the relations are (pfslam.eval.metrics.relation_errors, mount): the
# same runs scored on the laser give 0.0568 / 0.0558 / 0.0564 -> 0.0374 / 0.0371 / 0.0377. Intel's and MIT
# CSAIL's lasers sit on the base: their numbers are the same either way.
#   by the fraction alone (before the comparison): Intel 0.0291 / 0.0290 / 0.0282, FR079 0.0568 / 0.0558 /
#   0.0564, MIT CSAIL 0.0322 / 0.0327 / 0.0337; and Intel broke 1 run in 12 (5 particles, seed 1: 0.445 m;
#   with the comparison 0.0344)
#   the climb unbounded (before 2026-12-15): Intel 0.0287 / 0.0287 / 0.0276, FR079 0.0565 / 0.0562 /
#   0.0561, MIT CSAIL 0.0333 / 0.0329 / 0.0326, and 100 particles broke Intel on seed 0 (0.828 m; boxed:
#   0.0283): at the stale scan 11552 the cloud's climbs spread 0.34 rad in heading, some onto the stale
#   scan's fit, and took the weight
#   without min_fit_ratio (unbounded): Intel 0.0277 / 0.715 / 0.0275 (seed 1 broke at scans 9303-9305),
#   FR079 0.0566 / 0.0562 / 0.0561, MIT CSAIL 0.0328 / 0.0323 / 0.0326; without the hit ratio too: Intel
#   0.547 / 0.0247 / 0.0240, FR079 0.0643 / 0.0631 / 0.0631 (above benchmark's 0.061)
# Medians beat `benchmark` (0.046 / 0.043 / 0.036, the report's chapter 8 on 2026-12-21; FR079 0.061 as the
# base) on all three, so it is the default of `pfslam run --log`.
# Speed: Intel, 30 particles, two threads, quiet machine, three runs back to back: 38.3 / 39.7 / 43.8 s of
# wall time for its 2691 s (68x real time, median); writes 17 s, climb 10, window 7 (the maps of a scan
# written at once, pfslam.maps.TiledMaps.parallel_writes: back to back on a loaded machine, the writes took
# 39.0 s one map after the other and 22.5 s at once).
# Issue 10's targets (Intel <= 0.040, FR079 <= 0.055, MIT CSAIL <= 0.035 m) are met on the medians.
# Particles 1 / 5 / 30 / 100 and each constant at x0.5 / x2:
# sweeps/rbpf_particles.toml and sweeps/rbpf_sensitivity.toml, read in sweeps/results/*/README.md.
RBPF = SlamConfig(
    particles=30,
    scan=ScanConfig(max_hit_range_m=15.0),
    motion=MotionConfig(model="se2", noise=NoiseConfig(std=0.0), noise_at="update"),  # the proposal carries the noise
    gating=GatingConfig(travel_m=0.2, turn_rad=0.1),
    resample=ResampleConfig(method="systematic", threshold=0.5),
    time_offset=TimeOffsetConfig(offset_s="auto"),
    rbpf=RbpfSection(enabled=True, min_hit_ratio=0.3, min_fit_ratio=0.5, stale_search_yaw_rad=1.05),
).with_({"rbpf.proposal.climb_box": True})

# the RBPF on THOR's head-mounted lidar (issue 10): the same filter, with what its maps know, and a climb
# that keeps the odometry where the scan says nothing. The lidar, tilted down, meets the floor ~12 m
# ahead, so along a corridor every scan reaches a little past what the map has seen, and end points there
# read the field's floor: moved back onto the known wall they scored better, every update slid back 5-10 cm
# and data_4 came out 17 m off (dead reckoning 6.9 m). End points where no beam has been are left out
# (rbpf.sensor.skip_unknown, which needs the misses traced): on data_4's first 5000 scans 1.36 -> 0.39 m,
# but whole, seeds 0-2, still 16.9 / 14.1 / 18.4 m, the position no longer advancing in the long
# corridors. The climb then goes up the posterior, not the likelihood (rbpf.proposal.climb_prior): along
# a corridor the scan fixes the heading and the distance to the walls, and the motion prior the rest.
# data_4, simulator seed 0: first 15000 scans 1.32 -> 0.19 m, whole 16.9 -> 0.25 m (final pose 3 cm
# off), in 116 s instead of ~1000 (a lost filter had kept opening tiles). On the planar logs the prior
# costs: Intel seed 0 0.0287 -> 0.0341 m alone and broke it with the box (1.07 m), so `rbpf` climbs
# the likelihood. data_0 still came out 1.2-1.4 m off: its corridors short. The field then keeps every
# cell ever hit (rbpf.min_hit_ratio None, `rbpf`'s 0.3 off): the tilted lidar meets the world at 0.1-1.5 m,
# and beams that pass over a low obstacle (data_0's 0.6 m wall along its right-hand corridor) counted
# misses on the cells lower beams hit, so the field lost it, and two end points on it pulled the window
# 0.4 m back per update (a gain of 28 against the motion prior's cap of ~12). All five sets x simulator
# seeds 0-2 (sweeps/results/rbpf_thor/), ATE (m): data_0 0.033 / 0.122 / 0.040 (before 1.41 / 1.38 /
# 1.19), data_1 0.038 / 0.084 / 0.100 (0.53 / 0.34 / 0.65), data_2 0.031 / 0.024 / 0.032, data_3 0.065 /
# 0.026 / 0.034 (2.82 / 0.037 / 0.036), data_4 0.471 / 0.295 / 0.054 (0.250 / 0.338 / 1.47; target 0.15,
# F1 0.85): 9 of issue 10's 15 cells met, against 5. Experimental, not a default.
# Then data_4 lost 0.3 m along its 36 m east corridor, where nothing but the odometry fixes the distance
# and the odometry reads 2.5 % short, and the lag turned into a 0.8° heading error where the corridor met
# one mapped before. The odometry's distances are now corrected by a scale estimated from the best path
# (odometry_scale.enabled; pfslam.frontend.odomscale), and skip_unknown leaves out the end points whose
# own cell no beam reached (the 3 x 3 margin let the wall cell past the last hit pull every update back,
# so the scale alone fell to 0.99 and data_4 ended 1.45 m off). Seeds 0-2, ATE (m): data_4 0.063 / 0.174 /
# 0.077, data_0 0.054 / 0.065 / 0.046, data_1 0.043 / 0.087 / 0.044, data_2 0.031 / 0.025 / 0.044, data_3
# 0.043 / 0.025 / 0.027: mean of the 15 cells 0.097 -> 0.057, worst 0.471 -> 0.174, 9 cells met (data_0
# seed 0 went 0.033 -> 0.054). sweeps/results/rbpf_thor/README.md, with the scale's constants at x0.5 / x2.
# The output map (no effect on the path): every scan along the best path, with `best`'s sticky walls
# (map.sticky 2 log 4, for the reason given there: level beams pass over the low obstacles pitched beams
# hit), instead of the update scans without. The 15 cells again, every path the same: data_4 map F1
# 0.813 / 0.702 / 0.807 -> 0.940 / 0.838 / 0.928, so seeds 0 and 2 meet both data_4 targets; every cell's
# F1 rises (sweeps/results/rbpf_thor/README.md, with map.sticky at x0.5 / x2 and off, and the update scans
# alone). The map from the true poses scores 0.985 on data_4 (0.866 was the old settings', not a ceiling).
# Then obstacles with tops (pfslam simulate --obstacle-tops): rbpf-thor broke on them (data_4 0.94 / 0.45 /
# 1.22 m), and an oracle that turned every top hit into a no-return mended data_4 seed 0 (0.041 m): a beam
# pitched down onto a box's top ends a fixed distance ahead of the robot, as on the floor, in cells that
# beams passing over the box had crossed, so they read free and every update was pulled back. The tiles now
# keep each cell's lowest crossing height, and a cell that beams crossed only above an end point is unknown
# to it (rbpf.sensor.unknown_by_height; no constant). 15 cells, seeds 0-2, ATE (m), before -> now:
#   with tops: data_4 0.937 / 0.450 / 1.224 -> 0.088 / 0.085 / 0.060, data_0 0.092 / 0.208 / 0.192 ->
#   0.054 / 0.102 / 0.036, data_1 0.041 / 0.091 / 0.041 -> 0.392 / 0.089 / 0.069 (seed 0 jumps 0.45 m in a
#   corridor; with the filter's seed 1, 0.035), data_3 0.053 / 0.045 / 0.047 -> 0.026 / 0.028 / 0.024;
#   mean 0.235 -> 0.077, worst 1.224 -> 0.392
#   default data: data_4 0.063 / 0.174 / 0.077 -> 0.055 / 0.084 / 0.067, data_0 0.054 / 0.065 / 0.046 ->
#   0.050 / 0.100 / 0.034, data_1 0.043 / 0.087 / 0.044 -> 0.051 / 0.090 / 0.073 (aligned 0.016 / 0.036 /
#   0.016 -> 0.021 / 0.039 / 0.016: a rigid offset), data_2 0.031 / 0.025 / 0.044 -> 0.021 / 0.036 / 0.045,
#   data_3 0.043 / 0.025 / 0.027 -> 0.025 / 0.025 / 0.017; mean 0.057 -> 0.052, worst 0.174 -> 0.100, cells
#   meeting their targets 11 -> 10 (sweeps/results/rbpf_thor/README.md and obstacle_tops/). The two data
#   sets that lost, again at the filter's seed 1 (by_height_seed1/): data_0 mean 0.056 -> 0.050, data_1
#   with tops 0.063 -> 0.054 (data_0 seed 1 0.067 -> 0.068, data_1 seed 0 0.073 -> 0.035).
# Then the weights took the motion prior at each particle's optimum (rbpf.sensor.weigh_prior; no
# constant): the proposal's normaliser at its peak, not the likelihood alone, so that a particle whose climb
# carried it along a corridor, onto a fit no better than the others', pays for the distance. 15 cells,
# seeds 0-2, ATE (m), before -> now:
#   default data: data_4 0.055 / 0.084 / 0.067 -> 0.076 / 0.058 / 0.077 (F1 0.952 / 0.839 / 0.941 ->
#   0.903 / 0.947 / 0.911: seed 1 now meets both targets), data_0 0.050 / 0.100 / 0.034 -> 0.031 / 0.103 /
#   0.034, data_1 0.051 / 0.090 / 0.073 -> 0.053 / 0.089 / 0.040, data_2 0.021 / 0.036 / 0.045 -> 0.033 /
#   0.037 / 0.043, data_3 0.025 / 0.025 / 0.017 -> 0.028 / 0.025 / 0.028; mean 0.052 -> 0.050, worst 0.100
#   -> 0.103, cells meeting their targets 10 -> 12
#   with tops: data_4 0.088 / 0.085 / 0.060 -> 0.087 / 0.127 / 0.074, data_0 0.054 / 0.102 / 0.036 -> 0.054
#   / 0.067 / 0.034, data_1 0.392 / 0.089 / 0.069 -> 0.041 / 0.089 / 0.040 (seed 0's 0.45 m jump is gone),
#   data_3 0.026 / 0.028 / 0.024 -> 0.024 / 0.029 / 0.025; mean 0.088 -> 0.058, worst 0.392 -> 0.127,
#   cells meeting their targets (data_2's three with them) 8 -> 10 (sweeps/results/rbpf_thor/README.md)
#   at the filter's seed 1, default data (weigh_prior_seed1/): mean 0.107 -> 0.059, worst 0.921 -> 0.114
#   (data_4 seed 2 broke without it), cells met 9 -> 8 (data_0 seeds 0-1 and data_1 seed 1 lose 2-4 cm).
#   No break (> 0.3 m) in the 42 cells run with it, three without: taken for that, at a few cm in some cells.
RBPF_THOR = RBPF.with_({"rbpf.trace_misses": True, "rbpf.sensor.skip_unknown": True,
                        "rbpf.sensor.unknown_by_height": True, "rbpf.proposal.climb_prior": True,
                        "rbpf.sensor.weigh_prior": True,
                        "rbpf.min_hit_ratio": None, "odometry_scale.enabled": True,
                        "rbpf.map_scans": "all", "map.sticky": 2 * LOG4})
# rbpf-thor decides "stale" by comparison as rbpf does (rbpf.stale_search_yaw_rad 1.05): its 15 cells were
# first measured with the fraction alone (0); rerun with 1.05 (2026-12-21, scripts/rbpf_thor.py --config),
# every cell came out the same in every column (ATE, F1, N_eff, resamples, tiles), no update skipped.

PROFILES: dict[str, SlamConfig] = {"study": STUDY, "best": BEST, "scanmatch": SCANMATCH, "benchmark": BENCHMARK, "rbpf": RBPF,
                                   "rbpf-thor": RBPF_THOR}
"""The named configurations (see the module docstring)."""

_MOTION_SE2 = "each particle moves by the odometry in its own body frame (SE(2) composition), so a heading error turns the step with it"
_GATING = "an update once the robot has moved 0.2 m or turned 0.1 rad (GMapping's linearUpdate / angularUpdate)"
_NOISE_AT_UPDATE = "with motion gating: the odometry moves the particles at every scan, the noise of the motion since the last update is added once, at the update"
_HIT_RANGE = "hits farther than 15 m count as no returns, for the matcher and the map (the matcher's window reaches that far)"
_SCANMATCH = {
    "particles": "the scan matcher does the work: 5 or 20 particles (one shared map) measured no better on MIT CSAIL and FR079, and 5 broke Intel",
    "scan.max_hit_range_m": _HIT_RANGE,
    "motion.model": _MOTION_SE2,
    "motion.noise.std": "per update, body frame (used only with more than one particle)",
    "motion.noise.per_motion": "plus 10 % of the motion since the last update",
    "motion.noise_at": _NOISE_AT_UPDATE,
    "gating.travel_m": _GATING,
    "gating.turn_rad": _GATING,
    "weighting.temperature": "matched scan log-likelihoods are in the hundreds: untempered, one particle would take every weight",
    "proposal.kind": "GMapping's improved proposal: each particle is matched against the map before it is weighted",
    "proposal.matcher.field.source": "the matcher's likelihood field is built from hit counts, not from the log-odds",
    "resample.method": "one uniform draw for all particles (chapter 5)",
    "resample.threshold": "selective resampling below N/2, GMapping's rule",
}

REASONS: dict[str, dict[str, str]] = {
    "study": {},
    "best": {
        "motion.model": _MOTION_SE2 + "; the study adds the odometry-frame increment and the noise to the pose as they are",
        "motion.noise.std": "per scan, body frame: about 3x the simulated odometry's per-scan error (the study's 3 cm on every axis spreads the cloud far wider)",
        "motion.noise.per_motion": "plus 5 % of the motion: the simulated scale and turn errors are about 2 %",
        "map.sticky": "cells at or above 2 log 4 (walls seen twice) are no longer cleared: level beams passing over low obstacles would erase them",
        "weighting.temperature": "the study's untempered softmax of correlations (hundreds of hits) gives one particle all the weight; at T = 17 N_eff stays near 830 of 2000 (T = 15 broke data_0, T = 20-60 data_1)",
        "resample.method": "one uniform draw for all particles instead of one per stratum (chapter 5)",
        "estimate.method": "the weighted mean: the heaviest particle jumps between hypotheses from update to update and smears the map it draws",
    },
    "scanmatch": _SCANMATCH,
    "benchmark": {
        **_SCANMATCH,
        "proposal.matcher.field.min_hit_ratio": "cells hit in under 30 % of the scans that saw them (people walking by) leave the matcher's field",
        "time_offset.offset_s": "the odometry runs about 0.1 s ahead of the scans on FR079 and MIT CSAIL: estimated from a first pass over 600 scans",
    },
    "rbpf": {
        "particles": "30 particles, each with its own map (copy-on-write tiles): memory grows with N",
        "scan.max_hit_range_m": "hits farther than 15 m count as no returns (the sensor model's range)",
        "motion.model": _MOTION_SE2,
        "motion.noise.std": "zero here: the RBPF's own proposal (rbpf.proposal) carries the motion noise",
        "motion.noise_at": _NOISE_AT_UPDATE,
        "gating.travel_m": _GATING,
        "gating.turn_rad": _GATING,
        "resample.method": "one uniform draw for all particles (chapter 5)",
        "resample.threshold": "selective resampling below N/2, GMapping's rule: resampling less often loses fewer hypotheses",
        "time_offset.offset_s": "the odometry's time offset is estimated from a first pass over 600 scans",
        "rbpf.enabled": "every particle keeps and matches against its own map; weights from the end-point sensor model",
        "rbpf.min_hit_ratio": "cells hit in under 30 % of the scans that saw them (people walking by) leave each particle's field, as in the benchmark profile",
        "rbpf.proposal.climb_box": "each particle's climb stays inside the window's box about its start: unbounded, particles climbed 0.3 rad round onto Intel's stale scans and 100 particles broke it",
        "rbpf.min_fit_ratio": "an update whose scan fits no pose in the window (most of its end points where the map knows something farther than 2σ from a wall: stale or out-of-step scans) is skipped, not written into the maps",
        "rbpf.stale_search_yaw_rad": "... but only when a pose out to ±60° fits twice the points (a stale or out-of-step scan fits somewhere; a scan of a badly known place fits nowhere, and is taken): the fraction alone flipped on Intel's 35-55 % scans and broke 1 run in 12",
    },
}
REASONS["rbpf-thor"] = {
    **REASONS["rbpf"],
    "rbpf.trace_misses": "the tiles trace each beam's free cells, so the map knows where no beam has been",
    "rbpf.sensor.skip_unknown": "end points where no beam has been are left out: the tilted lidar reaches past the map along corridors, and there the field pulled every update back",
    "rbpf.sensor.unknown_by_height": "a cell that beams crossed only above an end point is unknown to it: beams that passed over a box say nothing about its top, where pitched beams later end (obstacles with tops: data_4 0.45-1.22 -> 0.06-0.09 m)",
    "rbpf.proposal.climb_prior": "the climb goes up the posterior (scan score plus the robust motion prior): along a corridor the odometry holds what the walls leave free (data_4 16.9 -> 0.25 m)",
    "rbpf.sensor.weigh_prior": "each particle is weighed by the scan score plus the motion prior at its optimum (the proposal's normaliser at its peak), so a particle that its climb carried along a corridor pays for the distance (no break in 42 cells, three without; cells met 10 -> 12 at filter seed 0, 9 -> 8 at seed 1)",
    "odometry_scale.enabled": "the odometry's distances are corrected by a scale estimated from the best path: along a corridor nothing else fixes the distance, and THOR's odometry is 2-3 % off",
    "rbpf.map_scans": "the output map is made from every scan along the best path, not only the update scans (the path is the same)",
    "map.sticky": "in the output map, cells at or above 2 log 4 (walls seen twice) are no longer cleared, as in best: level beams passing over low obstacles would erase them",
}
del REASONS["rbpf-thor"]["rbpf.min_hit_ratio"]  # every cell ever hit stays in the field (the comment above RBPF_THOR)
"""Why each profile departs from the study, setting by setting (dotted path → reason): what
:func:`pfslam.config.describe` writes beside each departure. ``tests/test_config.py`` checks that every
departure of every profile has a reason here, and nothing else does."""

SUMMARIES: dict[str, str] = {
    "study": "the paper as it means it (additive motion, map correlation, heaviest particle)",
    "best": "the simulated THOR sets (SE(2) motion, tempered weights, weighted mean, sticky walls)",
    "scanmatch": "planar logs, first round (motion-gated updates, scan-matching proposal on hit counts)",
    "benchmark": "planar logs (scanmatch with the odometry time offset and moving objects faded)",
    "rbpf": "Rao-Blackwellized: 30 particles, each with its own map (the default for planar logs)",
    "rbpf-thor": "rbpf for THOR's tilted lidar: unknown end points left out (by height), every cell ever hit kept, the climb held by the odometry and the weights paying for it, its scale estimated, the output map from every scan with sticky walls (experimental)",
}
"""One line per profile, for ``pfslam profiles``."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pfslam profiles``."""
    parser.add_argument("name", nargs="?", choices=sorted(PROFILES), help="print this profile as TOML (default: list them)")
    parser.add_argument("--against", choices=sorted(PROFILES), help="print only the settings that differ from this profile")


def main(args: argparse.Namespace) -> int:
    """``pfslam profiles [NAME [--against BASE]]``: list the profiles, or print one as TOML."""
    if args.name is None:
        width = max(map(len, PROFILES))
        for name in PROFILES:
            print(f"{name:<{width}}  {SUMMARIES[name]}")
        return 0
    print(to_toml(PROFILES[args.name], base=args.against), end="")
    return 0
