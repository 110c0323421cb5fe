from dataclasses import replace

import numpy as np
import pytest

from pfslam.sim.room import ROOM_SEGMENTS, _room_path, synthetic_log
from pfslam.geometry import se2_compose
from pfslam.robot import PlanarLaser, ThorHead
from pfslam.scans import scan_points
from pfslam.slam import PROFILES, SlamConfig, SlamResult, run


@pytest.fixture(scope="module")
def room():
    return synthetic_log(scans=240, seed=0)


def _distance_to_walls(xy):
    a, b = ROOM_SEGMENTS[:, :2], ROOM_SEGMENTS[:, 2:]
    ab = b - a
    t = np.clip(np.einsum("psk,sk->ps", xy[:, None, :] - a, ab) / np.sum(ab * ab, axis=1), 0, 1)
    return np.min(np.linalg.norm(xy[:, None, :] - (a + t[..., None] * ab), axis=-1), axis=1)


def _ate(pose, true):
    return float(np.sqrt(np.mean(np.sum((pose[:, :2] - true[:, :2]) ** 2, axis=1))))


def test_public_api():
    import pfslam
    assert pfslam.run is run and pfslam.SlamConfig is SlamConfig and pfslam.SlamResult is SlamResult
    assert set(pfslam.PROFILES) >= {"study", "best"}
    assert PROFILES["study"] == SlamConfig()


def test_study_defaults_are_the_papers():
    c = PROFILES["study"]
    assert (c.particles, c.gating.every_scans, c.motion.model, c.motion.noise.std, c.resample.threshold) == (2000, 2, "additive", 3e-2, 0.25)
    assert (c.resample.method, c.map.resolution_m, c.weighting.temperature, c.weighting.search) == ("stratified", 0.05, 1.0, None)
    assert c.map.logodds_step == pytest.approx(np.log(4)) and c.estimate.method == "heaviest"


@pytest.mark.parametrize("profile", ["study", "best"])
def test_end_to_end_beats_dead_reckoning_within_an_ate_bound(room, profile):
    log, true = room
    res = run(log, PROFILES[profile].with_(particles=300))
    dr = log.odom_pose - log.odom_pose[0]
    assert _ate(dr, true) > 0.07  # the odometry drifts...
    assert _ate(res.pose, true) < 0.06  # ...and the filter corrects it
    assert res.pose.shape == (len(log), 3) and np.array_equal(res.pose[0], [0.0, 0.0, 0.0])
    assert res.logodds.dtype == np.float32 and res.logodds.shape == res.grid.shape
    # the occupied cells lie on the room's walls (within two cells)
    rr, cc = np.nonzero(res.occupied)
    assert len(rr) > 300
    xy_map = res.grid.cell_to_world(np.stack([rr, cc], axis=-1))
    first = _room_path(len(log), 1 / 40.0)[0]
    xy_world = se2_compose(first, np.c_[xy_map, np.zeros(len(xy_map))])[:, :2]
    assert np.mean(_distance_to_walls(xy_world) < 0.1) > 0.9


def test_course_style_search_runs_and_tracks(room):
    log, true = room
    log = log.slice(0, 80)
    res = run(log, SlamConfig(particles=40).with_({"motion.noise.std": 0.005, "weighting.search": (0.05, 1, 0.01, 1)}))
    assert _ate(res.pose, true[:80]) < 0.06
    assert res.corr_max.max() > 500


def test_loop_bookkeeping(room):
    log, _ = room
    log = log.slice(0, 41)
    res = run(log, SlamConfig(particles=50).with_({"gating.every_scans": 2}), snapshot_scans=[0, 10, 40])
    # updates on the study's "it % 2 == 0" with it = k + 1: scans 1, 3, 5, ...
    assert res.update_scans.tolist() == list(range(1, 41, 2))
    # one estimate per iteration plus one per update
    assert len(res.track) == 40 + 20
    assert len(res.neff) == len(res.max_weight) == len(res.corr_max) == len(res.resampled) == 20
    assert np.all((res.neff >= 1 - 1e-9) & (res.neff <= 50 + 1e-9))
    assert np.all(res.resampled == (res.neff < 0.25 * 50))
    assert [s[0] for s in res.snapshots] == [0, 10, 40]
    assert not np.array_equal(res.snapshots[0][1], res.snapshots[2][1])
    assert {"wall_s", "predict_s", "update_s", "map_s", "resample_s"} <= set(res.timings)
    res1 = run(log, SlamConfig(particles=10).with_({"gating.every_scans": 1}))
    assert res1.update_scans.tolist() == list(range(1, 41))


def test_same_seed_same_track_other_seed_other_track(room):
    log, _ = room
    log = log.slice(0, 60)
    cfg = SlamConfig(particles=100, seed=0)
    a, b = run(log, cfg), run(log, cfg)
    assert np.array_equal(a.pose, b.pose) and np.array_equal(a.track, b.track)
    assert np.array_equal(a.logodds, b.logodds)
    c = run(log, cfg.with_(seed=1))
    assert not np.array_equal(a.pose, c.pose)


def test_thor_head_with_zero_joints_matches_the_planar_laser(room):
    log, _ = room
    log = log.slice(0, 30)
    thor = replace(log, robot=ThorHead(), joints_rad=np.zeros((len(log), 2)))
    cfg = SlamConfig(particles=64)
    a, b = run(log, cfg), run(thor, cfg)
    assert np.allclose(a.pose, b.pose, atol=1e-9)


def test_scan_points_drop_invalid_beams_and_floor_hits_and_keep_no_returns_as_free_space():
    robot = ThorHead()
    angles = np.array([-0.1, 0.0, 0.1, 0.2, 0.3])
    # head pitched down 0.5 rad: beams come down to the floor about 2.9 m ahead
    pitch = 0.5
    h_lidar = 0.93 + 0.33 + 0.15 * np.cos(pitch)
    r_floor = h_lidar / np.sin(pitch)  # this range reaches the floor
    ranges = np.array([np.nan, 0.05, r_floor, 1.0, 40.0])
    sp = scan_points(ranges, angles, np.array([0.0, pitch]), robot, 0.1, 30.0, 0.1, 4.0)
    assert len(sp.hits_xy_m) == 1  # only the 1 m beam: NaN, too short and the floor hit are dropped
    # ...plus the no-return beam, which clears free space only until it comes down to 0.1 m
    assert len(sp.vertices_xy_m) == 2
    assert np.allclose(sp.origin_xy_m, [0.15 * np.sin(pitch), 0.0])
    a = 0.3
    d = (h_lidar - 0.1) / (np.cos(a) * np.sin(pitch))  # range at which the beam is 0.1 m above the ground
    o = sp.origin_xy_m
    assert np.allclose(sp.vertices_xy_m[1], o + d * np.array([np.cos(a) * np.cos(pitch), np.sin(a)]))
    flat = scan_points(ranges, angles, None, PlanarLaser(), 0.1, 30.0, 0.1, 4.0)
    assert len(flat.hits_xy_m) == 2 and len(flat.vertices_xy_m) == 3
    assert np.allclose(flat.vertices_xy_m[-1], 4.0 * np.array([np.cos(0.3), np.sin(0.3)]))


def test_the_loop_classifies_beams_like_scan_points(room):
    from pfslam.scans import ScanClassifier, ScanConfig

    log, _ = room
    rng = np.random.default_rng(0)
    joints = np.c_[rng.uniform(-0.5, 0.5, len(log)), rng.uniform(0.0, 0.7, len(log))]
    thor = replace(log, robot=ThorHead(), joints_rad=joints)
    classifier = ScanClassifier(ScanConfig(range_min_m=0.1, range_max_m=30.0), thor.robot, thor.angles_rad)
    a = thor.angles_rad
    for k in (0, 17, 200):
        ref = scan_points(thor.ranges_m[k], a, joints[k], thor.robot, 0.1, 30.0, 0.1, 4.0)
        got = classifier.classify(thor.ranges_m[k], joints[k])
        assert np.array_equal(ref.hits_xy_m, got.hits_xy_m) and np.array_equal(ref.vertices_xy_m, got.vertices_xy_m)
        # and both agree with the robot's own chain for the hits
        body = thor.robot.scan_to_body(thor.ranges_m[k], a, joints[k])
        keep = body[:, 2] + 0.93 >= 0.1
        assert np.allclose(got.hits_xy_m, body[keep & (thor.ranges_m[k] < 30.0), :2])


def test_scans_without_valid_beams_are_skipped_and_counted(room):
    log, _ = room
    log = log.slice(0, 21)
    r = log.ranges_m.copy()
    r[5] = np.nan  # an update scan (k = 5)
    r[7] = 0.0  # too short everywhere
    res = run(replace(log, ranges_m=r), SlamConfig(particles=20))
    assert res.skipped_updates == 2
    assert 5 not in res.update_scans and 7 not in res.update_scans


def test_clear_errors():
    log, _ = synthetic_log(scans=5)
    with pytest.raises(ValueError, match="particles"):
        SlamConfig(particles=0)
    for path, value, word in [("motion.noise.std", -0.1, "noise"), ("motion.noise.std", (0.1, 0.1), "noise"),
                              ("gating.every_scans", 0, "every_scans"), ("motion.model", "bicycle", "model"),
                              ("resample.method", "residual", "method"), ("weighting.temperature", 0.0, "temperature"),
                              ("resample.threshold", 1.5, "threshold")]:
        with pytest.raises(ValueError, match=word):
            SlamConfig().with_({path: value})
    with pytest.raises(ValueError, match="NaN"):
        run(replace(log, ranges_m=np.full_like(log.ranges_m, np.nan)), SlamConfig(particles=5))
    with pytest.raises(ValueError, match="range limits"):
        run(log, SlamConfig(particles=5).with_({"scan.range_min_m": 5.0, "scan.range_max_m": 1.0}))


def test_progress_bar_counts_scans(room, capsys):
    log, _ = room
    run(log.slice(0, 12), SlamConfig(particles=8), progress=True)
    err = capsys.readouterr().err
    assert "12/12" in err and "scan/s" in err
