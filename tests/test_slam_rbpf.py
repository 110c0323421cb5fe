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


def test_the_output_map_is_made_from_the_best_path_at_its_updates_or_at_every_scan(room) -> None:
    from pfslam.mapping import LOG4
    from pfslam.scans import map_from_poses

    log, _ = room
    cfg = PROFILES["rbpf"].with_({"time_offset.offset_s": None}, particles=5)
    nodes, every = run(log, cfg), run(log, cfg.with_({"rbpf.map_scans": "all", "map.sticky": 2 * LOG4}))
    assert np.array_equal(nodes.pose, every.pose) and np.array_equal(nodes.neff, every.neff)  # the filter is the same
    by_nodes = map_from_poses(log, nodes.pose, [0, *nodes.update_scans], cfg)[0]
    by_every = map_from_poses(log, every.pose, range(len(log)), every.config)[0]
    assert np.array_equal(nodes.logodds, by_nodes.logodds) and np.array_equal(every.logodds, by_every.logodds)
    assert len(nodes.update_scans) < len(log) // 2 and not np.array_equal(nodes.logodds, every.logodds)
    assert "output_map_s" in every.timings
    with pytest.raises(ValueError, match="map_scans"):
        cfg.with_({"rbpf.map_scans": "some"})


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


def test_the_report_of_an_rbpf_run_has_neff_tiles_and_phases(room, tmp_path) -> None:
    import json

    from pfslam.runner import write_report

    log, _ = room
    cfg = PROFILES["rbpf"].with_({"time_offset.offset_s": None}, particles=10)
    res = run(log, cfg)
    m = write_report(res, log, tmp_path, profile="rbpf")
    assert (tmp_path / "neff.png").stat().st_size > 0
    rb = json.loads((tmp_path / "metrics.json").read_text())["rbpf"]
    assert rb == json.loads(json.dumps(m["rbpf"]))
    assert rb["updates"] == len(res.neff) == m["updates"] and rb["resamples"] == int(res.resampled.sum()) == m["resampled"]
    assert rb["resamples"] > 0  # else the copies below prove nothing
    ne = rb["neff"]
    assert ne["median"] == pytest.approx(float(np.median(res.neff))) and 1.0 <= ne["min"] <= ne["p10"] <= ne["median"] <= 10.0
    assert ne["below_threshold"] == pytest.approx(float(np.mean(res.neff < 5.0)))
    assert ne["below_threshold"] * rb["updates"] >= rb["resamples"]  # every resampling had N_eff < N/2
    t = rb["tiles"]
    assert 0 < t["tiles_shared"] <= t["tiles_live"] <= t["peak_tiles_live"] <= t["tiles_high"]
    assert t["tiles_copied"] > 0 and t["tiles_fresh"] >= t["tiles_high"] - t["tiles_copied"]  # each used slot came from one
    assert t["bytes_per_particle"] == pytest.approx((t["tiles_live"] * t["tile_bytes"] + t["table_bytes"]) / 10)
    assert t["bytes_per_particle"] <= t["peak_bytes_per_particle"]
    tm = rb["timings"]
    phases = ("window_s", "climb_s", "weight_s", "write_s", "resample_s")
    assert all(tm[k] > 0 for k in phases) and tm["other_s"] >= 0
    assert sum(tm[k] for k in phases) + tm["other_s"] == pytest.approx(tm["update_s"])
    assert tm["update_s"] <= res.timings["update_s"] <= res.timings["wall_s"]


def test_a_run_without_the_rbpf_has_no_rbpf_section(room, tmp_path) -> None:
    from pfslam.runner import write_report

    log, _ = room
    res = run(log.slice(0, 20), PROFILES["scanmatch"])
    assert res.rbpf is None and "rbpf" not in write_report(res, log.slice(0, 20), tmp_path)


def test_by_height_on_a_planar_lidar_is_the_plain_unknown_rule_bit_for_bit(room) -> None:
    # every beam of a planar lidar stays at the lidar's height, so no cell is crossed above a point: the
    # height rule (rbpf.sensor.unknown_by_height) leaves out exactly the points the plain rule does
    log, _ = room
    cfg = PROFILES["rbpf-thor"].with_({"time_offset.offset_s": None, "odometry_scale.enabled": False,
                                      "rbpf.map_scans": "updates"}, particles=5)
    assert cfg.rbpf.sensor.unknown_by_height  # the profile's
    plain, by_height = run(log, cfg.with_({"rbpf.sensor.unknown_by_height": False})), run(log, cfg)
    assert np.array_equal(plain.pose, by_height.pose) and np.array_equal(plain.neff, by_height.neff)
    assert by_height.rbpf["tiles"]["tile_bytes"] == plain.rbpf["tiles"]["tile_bytes"] + 2 * 32 * 32
    with pytest.raises(ValueError, match="heights"):
        from pfslam.rbpf import Rbpf

        Rbpf(rbpf_config(cfg), np.random.default_rng(0)).update(
            [[1.0, 0.0]], [0.0, 0.0], [0.0, 0.0, 0.0])
