"""The improved proposal inside the SLAM loop (issue 4): motion gating, scan matching, hit counts."""

import math

import numpy as np
import pytest

from pfslam.sim.room import synthetic_log
from pfslam.geometry import se2_compose
from pfslam.grid import GridSpec
from pfslam.frontend.hitmiss import HitCounts
from pfslam.slam import PROFILES, SlamConfig, run


@pytest.fixture(scope="module")
def room():
    return synthetic_log(scans=240, seed=0, beams=361)


def _ate(pose, true):
    return float(np.sqrt(np.mean(np.sum((pose[:, :2] - true[:, :2]) ** 2, axis=1))))


def test_defaults_leave_the_study_alone():
    c = SlamConfig()
    assert (c.gating.travel_m, c.gating.turn_rad, c.proposal.kind, c.proposal.matcher.field.source) == (None, None, "motion", "logodds")
    assert not c.gating.by_motion and PROFILES["study"] == c
    assert not PROFILES["best"].gating.by_motion and PROFILES["best"].proposal.kind == "motion"
    b = PROFILES["benchmark"]
    assert b.gating.by_motion and b.proposal.kind == "scanmatch" and b.proposal.matcher.field.source == "hits"


@pytest.mark.parametrize("particles", [1, 5])
def test_the_proposal_beats_the_study_on_a_drifting_log(room, particles):
    log, true = room
    dr = log.odom_pose - log.odom_pose[0]
    study = run(log, PROFILES["study"].with_(particles=300))
    ours = run(log, PROFILES["benchmark"].with_(particles=particles))
    assert _ate(dr, true) > 0.1
    assert _ate(ours.pose, true) < 0.02 < _ate(study.pose, true)
    assert ours.pose.shape == (len(log), 3) and np.array_equal(ours.pose[0], [0.0, 0.0, 0.0])


def test_several_noise_free_particles_track_exactly_like_one(room):
    log, _ = room
    log = log.slice(0, 120)
    one = run(log, PROFILES["benchmark"])
    five = run(log, PROFILES["benchmark"].with_({"motion.noise.std": 0.0, "motion.noise.per_motion": None}, particles=5))
    assert np.array_equal(one.pose, five.pose) and np.array_equal(one.logodds, five.logodds)
    assert np.allclose(five.neff, 5.0)


def test_gating_updates_exactly_when_the_odometry_has_moved_enough(room):
    log, _ = room
    cfg = PROFILES["benchmark"].with_({"gating.travel_m": 0.3, "gating.turn_rad": 0.15})
    res = run(log.slice(0, 120), cfg)
    inc = log.odom_increment_body()
    moved, want = np.zeros(3), []
    for k in range(1, 120):
        moved = se2_compose(moved, inc[k])
        if math.hypot(moved[0], moved[1]) >= 0.3 or abs(moved[2]) >= 0.15:
            want.append(k)
            moved = np.zeros(3)
    assert len(want) > 10 and res.update_scans.tolist() == want
    # between updates one particle follows the odometry exactly
    k0, k1 = want[3], want[4]
    for k in range(k0 + 1, k1):
        step = se2_compose(res.pose[k - 1], inc[k])
        assert np.allclose(res.pose[k], step, atol=1e-12)


def test_several_particles_are_deterministic_and_seeded(room):
    log, _ = room
    log = log.slice(0, 100)
    cfg = PROFILES["benchmark"].with_(particles=5, seed=3)
    a, b, c = run(log, cfg), run(log, cfg), run(log, cfg.with_(seed=4))
    assert np.array_equal(a.pose, b.pose) and np.array_equal(a.logodds, b.logodds)
    assert not np.array_equal(a.pose, c.pose)
    assert np.all(np.isfinite(a.neff)) and np.all((a.neff >= 1 - 1e-9) & (a.neff <= 5 + 1e-9))


@pytest.mark.slow
def test_the_logodds_map_can_feed_the_matcher_but_the_hit_counts_do_better(room):
    log, true = room
    logodds = run(log, PROFILES["benchmark"].with_({"proposal.matcher.field.source": "logodds", "proposal.matcher.field.min_hit_ratio": None}))
    hits = run(log, PROFILES["benchmark"])
    dr = log.odom_pose - log.odom_pose[0]
    assert _ate(hits.pose, true) < 0.5 * _ate(logodds.pose, true) < 0.5 * _ate(dr, true)


def test_hit_counts_grow_with_the_map_and_saturate():
    spec = GridSpec(1.0, 0.0, 0.0, 2, 3)
    h = HitCounts(spec)
    h.add(np.array([[0.5, 0.5], [0.5, 0.5], [2.5, 1.5], [9.0, 9.0]]))  # the last is off the grid
    assert h.counts.tolist() == [[2, 0, 0], [0, 0, 1]]
    h.follow(spec.grown(1, 0, 2, 1))
    assert h.spec.shape == (3, 6) and h.counts[1, 2] == 2 and h.counts[2, 4] == 1 and h.counts.sum() == 3
    h.add(np.repeat([[0.5, 0.5]], 70000, axis=0))  # the cell at world (0.5, 0.5) again
    assert h.counts[1, 2] == np.iinfo(np.uint16).max


@pytest.mark.parametrize(
    "change, word",
    [
        ({"proposal.kind": "gmapping"}, "kind"),
        ({"proposal.matcher.field.source": "counts"}, "source"),
        ({"gating.travel_m": -0.1}, "travel_m"),
        ({"gating.turn_rad": math.inf}, "turn_rad"),
        ({"proposal.matcher.field.sigma_m": 0.0}, "sigma_m"),
        ({"proposal.matcher.climb.max_iters": -1}, "max_iters"),
        ({"gating.travel_m": 0.2}, "noise_at"),  # gating without the noise at updates
        ({"proposal.kind": "scanmatch"}, "max_hit_range_m"),  # the matcher's reach
    ],
)
def test_clear_errors(change, word):
    with pytest.raises(ValueError, match=word):
        SlamConfig().with_(change)
