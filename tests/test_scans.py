from dataclasses import replace

import numpy as np
import pytest

from pfslam.sim.room import synthetic_log
from pfslam.geometry import body_to_map_xy
from pfslam.grid import GridSpec
from pfslam.logs.log import ScanLog
from pfslam.mapping import LogOddsMap
from pfslam.robot import ThorHead
from pfslam.scans import map_from_poses, scan_points_at, valid_hits_in_body
from pfslam.scans import scan_points
from pfslam.slam import SlamConfig, run


@pytest.fixture(scope="module")
def thor():
    """A short room log seen by the THOR head (pitch up to 0.7 rad: floor hits), with NaN and no-return beams."""
    log, true = synthetic_log(scans=40, beams=181, seed=0)
    rng = np.random.default_rng(0)
    joints = np.c_[rng.uniform(-0.5, 0.5, len(log)), rng.uniform(0.0, 0.7, len(log))]
    ranges = log.ranges_m.copy()
    ranges[:, ::17] = np.nan
    ranges[:, 5::23] = log.range_max_m
    return replace(log, robot=ThorHead(), joints_rad=joints, ranges_m=ranges), true


def _same_points(a, b):
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("hits_xy_m", "vertices_xy_m", "origin_xy_m"))


def test_scan_points_at_is_scan_points_with_the_logs_fields_and_the_config(thor):
    log, _ = thor
    for k in (0, 17, -1):
        ref = scan_points(log.ranges_m[k], log.angles_rad, log.joints_rad[k], log.robot, log.range_min_m,
                          log.range_max_m, 0.1, 4.0)
        assert _same_points(scan_points_at(log, k), ref)
    cfg = SlamConfig().with_({"scan": {"range_min_m": 0.5, "range_max_m": 3.0, "ground_height_m": 0.2, "no_return_clear_m": 2.0}})
    ref = scan_points(log.ranges_m[9], log.angles_rad, log.joints_rad[9], log.robot, 0.5, 3.0, 0.2, 2.0)
    assert _same_points(scan_points_at(log, 9, cfg), ref)
    # the matcher's range limit, as the filter applies it
    cfg = SlamConfig().with_({"scan.max_hit_range_m": 2.5})
    ref = scan_points(log.ranges_m[9], log.angles_rad, log.joints_rad[9], log.robot, log.range_min_m, 2.5, 0.1, 4.0)
    assert _same_points(scan_points_at(log, 9, cfg), ref)
    # a planar laser has no joints
    flat, _ = synthetic_log(scans=3, beams=31, seed=1)
    ref = scan_points(flat.ranges_m[2], flat.angles_rad, None, flat.robot, flat.range_min_m, flat.range_max_m, 0.1, 4.0)
    assert _same_points(scan_points_at(flat, 2), ref)


def test_valid_hits_in_body_keeps_floor_hits_and_their_heights():
    # one scan, head pitched down 0.5 rad: NaN, too short, a floor hit, a 1 m hit, a no return
    pitch = 0.5
    h_lidar = 0.93 + 0.33 + 0.15 * np.cos(pitch)
    angles = np.array([-0.1, 0.0, 0.1, 0.2, 0.3])
    r_floor = h_lidar / (np.cos(0.1) * np.sin(pitch))  # the 0.1 rad beam reaches the floor there
    log = ScanLog(stamps_s=np.zeros(1), ranges_m=np.array([[np.nan, 0.05, r_floor, 1.0, 40.0]], np.float32),
                  angles_rad=angles, odom_pose=np.zeros((1, 3)), range_min_m=0.1, range_max_m=30.0,
                  robot=ThorHead(), joints_rad=np.array([[0.0, pitch]]))
    points, height = valid_hits_in_body(log, 0)
    r = log.ranges_m[0, 2:4].astype(np.float64)
    assert np.array_equal(points, log.robot.scan_to_body(r, angles[2:4], [0.0, pitch]))
    assert np.allclose(height, h_lidar - r * np.cos(angles[2:4]) * np.sin(pitch), atol=1e-12)
    assert abs(height[0]) < 1e-6 and np.array_equal(height, points[:, 2] + 0.93)
    # what the ground removal keeps are the filter's hits
    assert np.array_equal(points[height >= 0.1, :2], scan_points_at(log, 0).hits_xy_m)


def test_valid_hits_in_body_of_a_longer_log(thor):
    log, _ = thor
    k = int(np.argmax(log.joints_rad[:, 1]))
    points, height = valid_hits_in_body(log, k)
    r = log.ranges_m[k]
    ok = np.isfinite(r) & (r >= log.range_min_m) & (r < log.range_max_m)
    assert points.shape == (ok.sum(), 3) and height.shape == (ok.sum(),) and ok.sum() < len(r)
    assert np.allclose(points[height >= 0.1, :2], scan_points_at(log, k).hits_xy_m)


def _reference_loop(log, poses, scans, cfg, snapshot_scans=()):
    # the glue the chapters had: LogOddsMap updates at known poses, points placed with se2_compose
    def in_world(pose, xy):
        return body_to_map_xy(pose, xy)

    m = LogOddsMap(GridSpec.centred(cfg.map.resolution_m, cfg.map.half_width_m), step=cfg.map.logodds_step,
                   logodds_min=cfg.map.logodds_min, logodds_max=cfg.map.logodds_max)
    snaps = []
    for k in scans:
        sp = scan_points(log.ranges_m[k], log.angles_rad, log.joints_rad[k], log.robot, log.range_min_m,
                         log.range_max_m, cfg.scan.ground_height_m, cfg.scan.no_return_clear_m)
        p = poses[k]
        m.update(in_world(p, sp.origin_xy_m[None])[0], in_world(p, sp.vertices_xy_m), in_world(p, sp.hits_xy_m))
        if k in snapshot_scans:
            snaps.append((k, m.logodds.copy(), m.spec))
    return m, snaps


@pytest.mark.parametrize("cfg", [SlamConfig(), SlamConfig().with_({"map": {"logodds_step": 1.0, "logodds_min": -2.0, "logodds_max": 30.0,
                                                                               "half_width_m": 2.0}})])
def test_map_from_poses_equals_the_loop_it_replaces_cell_for_cell(thor, cfg):
    log, true = thor
    scans = range(0, len(log), 3)
    got, snaps = map_from_poses(log, true, scans, cfg, snapshot_scans=[0, 9, 38])
    ref, ref_snaps = _reference_loop(log, true, scans, cfg, snapshot_scans=(0, 9))
    assert got.spec == ref.spec and got.grow_count == ref.grow_count
    assert np.array_equal(got.logodds, ref.logodds) and np.array_equal(got.occupied_flat, ref.occupied_flat)
    assert got.logodds.max() > 0 > got.logodds.min()
    assert [s[0] for s in snaps] == [0, 9]  # 38 is not among the scans applied
    for (k, lo, spec), (k_ref, lo_ref, spec_ref) in zip(snaps, ref_snaps):
        assert k == k_ref and spec == spec_ref and np.array_equal(lo, lo_ref)
    assert not np.array_equal(snaps[0][1], got.logodds) or snaps[0][2] != got.spec


def test_map_from_poses_at_the_filters_estimates_is_the_filters_map(thor):
    log, _ = thor
    cfg = SlamConfig(particles=20)
    res = run(log, cfg)
    got, _ = map_from_poses(log, res.pose, [0, *res.update_scans.tolist()], cfg)
    assert got.spec == res.grid
    # one classifier and one body-to-map transform: the same map, cell for cell
    assert np.array_equal(got.logodds, res.logodds)


def test_map_from_poses_needs_one_pose_per_scan(thor):
    log, true = thor
    with pytest.raises(ValueError, match=r"poses must have shape \(40, 3\)"):
        map_from_poses(log, true[:10], [0])


def test_a_cached_map_from_poses_is_the_same_map_and_a_change_of_input_is_another(thor, tmp_path):
    log, true = thor
    cfg = SlamConfig()
    scans = range(0, len(log), 3)
    ref, _ = map_from_poses(log, true, scans, cfg)
    made, _ = map_from_poses(log, true, scans, cfg, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 1
    read, _ = map_from_poses(log, true, scans, cfg, cache_dir=tmp_path)
    for m in (made, read):
        assert m.spec == ref.spec and m.grow_count == ref.grow_count
        assert np.array_equal(m.logodds, ref.logodds) and np.array_equal(m.occupied_flat, ref.occupied_flat)
    # each thing the map depends on makes another entry, not a stale hit
    moved = true.copy()
    moved[5, 0] += 0.01
    other_ranges = replace(log, ranges_m=np.where(np.arange(log.ranges_m.shape[1]) == 3, np.nan, log.ranges_m).astype(np.float32))
    for args in ((log, moved, scans, cfg), (log, true, range(0, len(log), 2), cfg), (other_ranges, true, scans, cfg),
                 (log, true, scans, cfg.with_({"map": {"logodds_step": 1.0}}))):
        got, _ = map_from_poses(*args, cache_dir=tmp_path)
        fresh, _ = map_from_poses(*args)
        assert np.array_equal(got.logodds, fresh.logodds)
    assert len(list(tmp_path.glob("*.npz"))) == 5
    with pytest.raises(ValueError, match="not snapshots"):
        map_from_poses(log, true, scans, cfg, snapshot_scans=[0], cache_dir=tmp_path)
