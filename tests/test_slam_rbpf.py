"""The RBPF as a component of ParticleSlam: the ``rbpf`` profile runs through ``run`` and ``update``."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.profiles import PROFILES
from pfslam.rbpf import run_log
from pfslam.sim.room import synthetic_log
from pfslam.slam import ParticleSlam, rbpf_config, run


@pytest.fixture(scope="module")
def room():
    return synthetic_log(scans=240, seed=0, beams=361)


def test_the_profile_through_run_is_the_rbpf_driver_bit_for_bit(room) -> None:
    log, true = room
    cfg = PROFILES["rbpf"].with_({"time_offset.offset_s": None}, particles=10)
    ours, theirs = run(log, cfg), run_log(log, rbpf_config(cfg), seed=cfg.seed)
    assert np.array_equal(ours.pose, theirs.pose)
    assert np.array_equal(ours.update_scans, theirs.update_scans) and np.array_equal(ours.neff, theirs.neff)
    ate = float(np.sqrt(np.mean(np.sum((ours.pose[:, :2] - true[:, :2]) ** 2, axis=1))))
    dr = log.odom_pose - log.odom_pose[0]
    assert ate < 0.03 < float(np.sqrt(np.mean(np.sum((dr[:, :2] - true[:, :2]) ** 2, axis=1))))
    assert ours.logodds.max() > 0 > ours.logodds.min()  # the study's map along the best path


def test_online_the_map_is_the_heaviest_particles(room) -> None:
    log, _ = room
    cfg = PROFILES["rbpf"].with_({"time_offset.offset_s": None, "rbpf.trace_misses": True}, particles=5)
    slam = ParticleSlam.for_log(log, cfg)
    for k in range(120):
        step = slam.update(log.ranges_m[k], log.odom_pose[k])
    m = slam.map()
    assert step.scan == 119 and np.array_equal(slam.pose(), step.pose)
    assert m.occupied.any() and (m.logodds < 0).any()  # walls and the free space the beams crossed
    assert m.logodds.shape == m.spec.shape


@pytest.mark.parametrize(
    "change, word",
    [
        ({"weighting.temperature": 20.0}, "weighting"),
        ({"motion.noise.std": 0.01}, "motion.noise"),
        ({"gating.turn_rad": None}, "turn_rad"),
        ({"scan.max_hit_range_m": 20.0}, "max_range_m"),
        ({"estimate.method": "mean"}, "heaviest"),
        ({"rbpf.tile_cells": 48}, "power of two"),
    ],
)
def test_what_the_rbpf_reads_from_the_other_sections_is_checked(change, word) -> None:
    with pytest.raises(ValueError, match=word):
        PROFILES["rbpf"].with_(change)
