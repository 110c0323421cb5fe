import math

import numpy as np
import pytest

from pfslam.geometry import se2_compose, se2_relative, wrap_angle
from pfslam.grid import GridSpec
from pfslam.eval.metrics import (
    Relations,
    align_se2,
    apply_se2,
    ate_rmse,
    dead_reckoning,
    dead_reckoning_from_odometry,
    final_pose_error,
    map_scores,
    position_errors,
    read_relations,
    relation_errors,
    rpe,
)


def _square_path(n=40):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([3 * np.cos(t), 2 * np.sin(t), wrap_angle(t + np.pi / 2)], axis=-1)


# --- ATE ------------------------------------------------------------------------------------------


def test_ate_raw_is_rms_of_position_errors():
    true = np.zeros((4, 3))
    est = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    # squared errors 25, 0, 0, 1 -> sqrt(26 / 4)
    assert ate_rmse(est, true) == pytest.approx(math.sqrt(26 / 4), abs=1e-12)
    assert position_errors(est, true).tolist() == [5.0, 0.0, 0.0, 1.0]


def test_align_recovers_a_known_rigid_motion_exactly():
    true = _square_path()
    A = np.array([1.5, -2.0, 0.7])
    est = se2_compose(se2_compose(np.zeros(3), A)[None, :], true)  # est = A ⊕ true
    B = align_se2(est, true)
    # B must undo A: B ⊕ A = identity
    assert np.allclose(se2_compose(B, A), [0.0, 0.0, 0.0], atol=1e-12)
    assert ate_rmse(est, true) > 1.0
    assert ate_rmse(est, true, align=True) == pytest.approx(0.0, abs=1e-12)
    back = apply_se2(B, est)
    assert np.allclose(back[:, :2], true[:, :2], atol=1e-12)
    assert np.allclose(wrap_angle(back[:, 2] - true[:, 2]), 0.0, atol=1e-12)


def test_aligned_ate_never_exceeds_raw_and_keeps_shape_errors():
    rng = np.random.default_rng(0)
    true = _square_path()
    noisy = true + np.c_[rng.normal(0, 0.1, (len(true), 2)), np.zeros(len(true))]
    est = apply_se2([0.3, 0.1, 0.2], noisy)
    raw, aligned = ate_rmse(est, true), ate_rmse(est, true, align=True)
    assert aligned <= raw
    # alignment can't remove the noise: aligned error is about the noise level (0.1·√2)
    assert 0.08 < aligned <= ate_rmse(noisy, true) + 1e-12


def test_ate_shape_errors():
    with pytest.raises(ValueError, match="same shape"):
        ate_rmse(np.zeros((3, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"\(K, 3\)"):
        ate_rmse(np.zeros((3, 2)), np.zeros((3, 2)))


def test_final_pose_error_wraps_heading():
    est = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, np.pi - 0.01]])
    true = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, -np.pi + 0.01]])
    pos, rot = final_pose_error(est, true)
    assert pos == pytest.approx(1.0)
    assert rot == pytest.approx(math.degrees(0.02))


# --- RPE ------------------------------------------------------------------------------------------


def test_rpe_sees_a_heading_drift_per_window():
    # true: straight line, 0.5 m steps; est: the same steps but turning 1° per step
    n = 21
    true = np.c_[np.arange(n) * 0.5, np.zeros(n), np.zeros(n)]
    inc = np.tile([0.5, 0.0, math.radians(1.0)], (n - 1, 1))
    est = [np.zeros(3)]
    for d in inc:
        est.append(se2_compose(est[-1], d))
    est = np.array(est)
    r = rpe(est, true, distances_m=(1.0, 5.0, 100.0))
    assert r[1.0]["pairs"] == n - 2  # windows of two steps
    assert r[1.0]["rot_mean_deg"] == pytest.approx(2.0)
    assert r[1.0]["rot_rmse_deg"] == pytest.approx(2.0)
    assert r[5.0]["pairs"] == n - 10
    assert r[5.0]["rot_mean_deg"] == pytest.approx(10.0)
    # translation of a 10-step arc vs the 5 m chord: same for every window
    assert r[5.0]["trans_mean_m"] == pytest.approx(r[5.0]["trans_rmse_m"])
    assert r[5.0]["trans_mean_m"] > r[1.0]["trans_mean_m"] > 0
    assert r[100.0]["pairs"] == 0 and math.isnan(r[100.0]["trans_mean_m"])


def test_rpe_is_zero_for_a_rigidly_moved_estimate():
    true = _square_path()
    est = apply_se2([5.0, -1.0, 2.0], true)
    for v in rpe(est, true).values():
        if v["pairs"]:
            assert v["trans_rmse_m"] < 1e-9 and v["rot_rmse_deg"] < 1e-9


def test_rpe_rejects_bad_distance():
    with pytest.raises(ValueError, match="positive"):
        rpe(np.zeros((3, 3)), np.zeros((3, 3)), distances_m=(0.0,))


# --- maps -----------------------------------------------------------------------------------------


def test_map_scores_with_one_cell_tolerance():
    g = GridSpec(1.0, 0.0, 0.0, 6, 6)
    truth = np.zeros((6, 6), bool)
    truth[2, 1:5] = True  # a wall of 4 cells
    est = np.full((6, 6), -1.0)
    est[3, 1:4] = 2.0  # 3 cells one row off: all within tolerance
    est[5, 5] = 2.0  # a stray cell far from the wall
    s = map_scores(est, g, truth, g)
    assert s["precision"] == pytest.approx(3 / 4)
    # true cells (2,1)..(2,4): (2,4) is within 1 cell of (3,3) → all recalled
    assert s["recall"] == pytest.approx(1.0)
    assert s["f1"] == pytest.approx(2 * 0.75 / 1.75)
    assert (s["estimated_cells"], s["true_cells"]) == (4, 4)
    s0 = map_scores(est, g, truth, g, tolerance_cells=0)
    assert s0["precision"] == 0.0 and s0["recall"] == 0.0 and s0["f1"] == 0.0


def test_map_scores_restricts_recall_to_observed_walls():
    g = GridSpec(1.0, 0.0, 0.0, 5, 5)
    truth = np.zeros((5, 5), bool)
    truth[0, :] = True
    truth[4, :] = True
    seen = np.zeros((5, 5), bool)
    seen[0, :] = True
    est = np.full((5, 5), -1.0)
    est[0, :] = 1.0
    assert map_scores(est, g, truth, g)["recall"] == pytest.approx(0.5)
    assert map_scores(est, g, truth, g, truth_observed=seen)["recall"] == pytest.approx(1.0)


def test_map_scores_matches_cells_by_world_position_across_grids():
    # truth on a larger grid with another origin; the estimate covers part of it
    tg = GridSpec(0.5, -5.0, -5.0, 20, 20)
    truth = np.zeros(tg.shape, bool)
    wall_xy = np.array([[x, 1.25] for x in np.arange(-1.75, 2.0, 0.5)])  # 8 cells along y = 1.25
    r, c = tg.world_to_cell(wall_xy).T
    truth[r, c] = True
    eg = GridSpec(0.5, -2.0, 0.0, 4, 8)  # x ∈ [-2, 2), y ∈ [0, 2)
    est = np.full(eg.shape, -3.0)
    er, ec = eg.world_to_cell(wall_xy).T
    est[er, ec] = 3.0
    s = map_scores(est, eg, truth, tg, tolerance_cells=0)
    assert s["precision"] == 1.0 and s["recall"] == 1.0
    # a true wall outside the estimated grid counts as missed, not as an error
    truth2 = truth.copy()
    truth2[tg.world_to_cell([4.25, 4.25])[0], tg.world_to_cell([4.25, 4.25])[1]] = True
    assert map_scores(est, eg, truth2, tg, tolerance_cells=0)["recall"] == pytest.approx(8 / 9)


def test_map_scores_threshold_and_empty_estimate():
    g = GridSpec(1.0, 0.0, 0.0, 2, 2)
    truth = np.array([[True, False], [False, False]])
    est = np.array([[0.5, 0.0], [0.0, 0.0]])
    assert map_scores(est, g, truth, g, tolerance_cells=0)["precision"] == 1.0
    s = map_scores(est, g, truth, g, tolerance_cells=0, occupied_threshold=1.0)
    assert s["precision"] == 0.0 and s["recall"] == 0.0 and s["estimated_cells"] == 0


def test_map_scores_errors():
    g = GridSpec(1.0, 0.0, 0.0, 2, 2)
    occ = np.ones((2, 2), bool)
    with pytest.raises(ValueError, match="resolution"):
        map_scores(np.zeros((2, 2)), g, occ, GridSpec(0.5, 0.0, 0.0, 2, 2))
    with pytest.raises(ValueError, match="shape"):
        map_scores(np.zeros((3, 2)), g, occ, g)
    with pytest.raises(ValueError, match="no occupied cell"):
        map_scores(np.zeros((2, 2)), g, np.zeros((2, 2), bool), g)


# --- dead reckoning -------------------------------------------------------------------------------


def test_dead_reckoning_starts_at_origin_and_keeps_relative_motion():
    odom = apply_se2([10.0, -3.0, 1.0], _square_path())
    dr = dead_reckoning_from_odometry(odom)
    assert np.allclose(dr[0], 0.0)
    assert np.allclose(se2_relative(dr[:-1], dr[1:]), se2_relative(odom[:-1], odom[1:]), atol=1e-12)


def test_dead_reckoning_of_a_scan_log():
    from pfslam.logs.log import ScanLog
    from pfslam.robot import PlanarLaser

    odom = np.array([[1.0, 1.0, np.pi / 2], [1.0, 2.0, np.pi / 2], [0.0, 2.0, np.pi]])
    log = ScanLog(
        stamps_s=np.array([0.0, 1.0, 2.0]),
        ranges_m=np.ones((3, 2), np.float32),
        angles_rad=np.array([0.0, 0.1]),
        odom_pose=odom,
        range_min_m=0.1,
        range_max_m=10.0,
        robot=PlanarLaser(),
    )
    assert np.allclose(dead_reckoning(log), [[0, 0, 0], [1, 0, 0], [1, 1, np.pi / 2]], atol=1e-12)


# --- relations ------------------------------------------------------------------------------------


def test_read_relations_skips_comments_and_keeps_yaw(tmp_path):
    p = tmp_path / "r.relations"
    p.write_text("# a comment\n\n1.5 2.5 0.1 0.2 0 0 0 0.3\n2.5 4.0 -1 0 0 0.1 0.1 -0.5\n")
    rel = read_relations(p)
    assert len(rel) == 2
    assert rel.t1_s.tolist() == [1.5, 2.5] and rel.t2_s.tolist() == [2.5, 4.0]
    assert rel.delta.tolist() == [[0.1, 0.2, 0.3], [-1.0, 0.0, -0.5]]


@pytest.mark.parametrize(
    "line, match",
    [("1 2 3 4 5 6 7\n", "line|:2: expected 8"), ("1 2 3 4 5 6 7 x\n", ":2: not a number"), ("1 2 3 4 5 6 7 nan\n", ":2: non-finite")],
)
def test_read_relations_names_the_bad_line(tmp_path, line, match):
    p = tmp_path / "bad.relations"
    p.write_text("1 2 0 0 0 0 0 0\n" + line)
    with pytest.raises(ValueError, match=match) as e:
        read_relations(p)
    assert "bad.relations:2" in str(e.value)


def test_read_relations_empty_file(tmp_path):
    p = tmp_path / "empty.relations"
    p.write_text("# nothing\n")
    with pytest.raises(ValueError, match="no relations"):
        read_relations(p)


def test_relation_errors_on_hand_made_relations():
    stamps = np.array([10.0, 11.0, 12.0, 13.0])
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, np.pi / 2], [1.0, 1.0, np.pi / 2]])
    rel = Relations(
        t1_s=np.array([10.0, 11.0, 12.0, 10.0, 10.0]),
        t2_s=np.array([11.0, 12.0, 13.0, 13.0, 99.0]),
        delta=np.array(
            [
                [1.0, 0.0, 0.0],  # exact
                [0.0, 0.0, np.pi / 2 + math.radians(2.0)],  # rotation off by 2°
                [1.0, 0.3, 0.0],  # translation off by 0.3 m (in the frame of t1)
                [1.0, 1.0, np.pi / 2 - math.radians(1.0)] ,  # off by 1°
                [0.0, 0.0, 0.0],  # stamp 99 is not a scan: missing
            ]
        ),
    )
    err = relation_errors(stamps, poses, rel)
    assert err.used == 4 and err.missing == 1
    assert err.missing_stamps_s.tolist() == [99.0]
    assert np.allclose(err.trans_m, [0.0, 0.0, 0.3, 0.0], atol=1e-12)
    assert np.allclose(err.rot_deg, [0.0, 2.0, 0.0, 1.0], atol=1e-9)
    s = err.summary()
    assert s["relations_trans_mean_m"] == pytest.approx(0.075)
    assert s["relations_trans_std_m"] == pytest.approx(np.std([0, 0, 0.3, 0]))
    assert s["relations_rot_mean_deg"] == pytest.approx(0.75)
    assert s["relations_rot_std_deg"] == pytest.approx(np.std([0, 2, 0, 1]))
    assert s["relations_trans_sq_mean_m2"] == pytest.approx(0.09 / 4)
    assert s["relations_rot_sq_mean_deg2"] == pytest.approx(5 / 4)
    assert s["relations_used"] == 4 and s["relations_missing"] == 1


def test_relation_errors_are_frame_free_and_use_the_t1_frame():
    rng = np.random.default_rng(3)
    true = np.cumsum(rng.normal(0, 0.5, (30, 3)), axis=0)
    stamps = np.arange(30) * 0.1 + 100.0
    i, j = rng.integers(0, 30, 50), rng.integers(0, 30, 50)
    rel = Relations(stamps[i], stamps[j], se2_relative(true[i], true[j]))
    moved = apply_se2([7.0, -2.0, 2.5], true)
    err = relation_errors(stamps, moved, rel)
    assert err.used == 50 and err.trans_m.max() < 1e-9 and err.rot_deg.max() < 1e-9
    # a translation error in the t1 frame is the same size whatever the heading
    rel2 = Relations(stamps[:1], stamps[1:2], se2_relative(true[:1], true[1:2]) + [0.0, 0.25, 0.0])
    assert relation_errors(stamps, moved, rel2).trans_m[0] == pytest.approx(0.25)


def test_relations_of_a_laser_off_the_base_are_scored_on_the_laser_poses():
    # the relations move the laser, mounted 0.3 m ahead and 0.1 m left, turned 0.2 rad; the base turns a lot
    rng = np.random.default_rng(5)
    base = np.cumsum(rng.normal(0, [0.3, 0.3, 0.8], (40, 3)), axis=0)
    mount = np.array([0.3, 0.1, 0.2])
    laser = se2_compose(base, mount)
    stamps = np.arange(40) * 0.5
    i, j = rng.integers(0, 40, 60), rng.integers(0, 40, 60)
    rel = Relations(stamps[i], stamps[j], se2_relative(laser[i], laser[j]))
    on_laser = relation_errors(stamps, base, rel, mount=mount)
    assert on_laser.trans_m.max() < 1e-9 and on_laser.rot_deg.max() < 1e-9
    as_base = relation_errors(stamps, base, rel)  # the lever arm's motion counted as error
    assert as_base.rot_deg.max() < 1e-9 and as_base.trans_m.mean() > 0.1
    # a laser ahead of the base, not turned: a base pose's error is the lever arm's turn,
    # |(R(Δθ) - I) r| = 2 |r| sin(|Δθ| / 2)
    ahead = se2_compose(base, [0.3, 0.1, 0.0])
    rel = Relations(stamps[i], stamps[j], se2_relative(ahead[i], ahead[j]))
    d = wrap_angle(base[j, 2] - base[i, 2])
    assert np.allclose(relation_errors(stamps, base, rel).trans_m, 2 * np.hypot(0.3, 0.1) * np.abs(np.sin(d / 2)))
    with pytest.raises(ValueError, match="mount"):
        relation_errors(stamps, base, rel, mount=[0.3, np.nan, 0.0])


def test_relation_stamps_match_only_within_tolerance():
    stamps = np.array([1.0, 2.0, 3.0])
    poses = np.zeros((3, 3))
    rel = Relations(np.array([1.0 + 5e-5, 1.0]), np.array([2.0, 2.0 + 1e-3]), np.zeros((2, 3)))
    err = relation_errors(stamps, poses, rel)
    assert err.used == 1 and err.missing == 1
    assert err.missing_stamps_s.tolist() == [2.001]
    assert relation_errors(stamps, poses, rel, stamp_tol_s=1e-2).used == 2
    assert relation_errors(stamps, poses, rel, stamp_tol_s=1e-6).used == 0


def test_relation_stamps_take_the_nearest_scan_and_count_ambiguity():
    stamps = np.array([1.0, 1.0 + 6e-6, 2.0])  # two scans 6 µs apart, as in Intel
    poses = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    rel = Relations(np.array([1.0, 1.0 + 6e-6]), np.array([2.0, 2.0]), np.array([[1.0, 0, 0], [-4.0, 0, 0]]))
    err = relation_errors(stamps, poses, rel)
    assert err.used == 2 and err.ambiguous == 2
    assert np.allclose(err.trans_m, 0.0)
    assert relation_errors(stamps, poses, rel, stamp_tol_s=1e-6).ambiguous == 0


def test_relation_errors_with_nothing_used_gives_nan_not_a_crash():
    rel = Relations(np.array([5.0]), np.array([6.0]), np.zeros((1, 3)))
    s = relation_errors(np.array([1.0, 2.0]), np.zeros((2, 3)), rel).summary()
    assert s["relations_used"] == 0 and s["relations_missing"] == 1
    assert math.isnan(s["relations_trans_mean_m"])


def test_relation_errors_input_checks():
    rel = Relations(np.array([1.0]), np.array([2.0]), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="increase"):
        relation_errors(np.array([2.0, 1.0]), np.zeros((2, 3)), rel)
    with pytest.raises(ValueError, match="stamps_s has shape"):
        relation_errors(np.array([1.0]), np.zeros((2, 3)), rel)


# --- the published odometry-only scores (README of the benchmark data) --------------------------

ODOMETRY_SCORES = {  # relations trans mean ± std (m), all relations used
    "intel": (7.38, 14.35, 2984),
    "fr079": (6.50, 13.66, 1685),
    "mit-csail": (1.68, 5.29, 1172),
}


@pytest.mark.realdata
@pytest.mark.parametrize(
    "name", [pytest.param("intel", marks=pytest.mark.slow), "fr079", "mit-csail"]
)
def test_odometry_alone_scores_as_published(freiburg_dir, name):
    from pfslam.logs.rosbag import read_bag

    log = read_bag(freiburg_dir / f"{name}.orig.bag")
    rel = read_relations(freiburg_dir / f"{name}.relations")
    mean, std, n = ODOMETRY_SCORES[name]
    for poses in (log.odom_pose, dead_reckoning(log)):  # relations are frame-free: same score
        s = relation_errors(log.stamps_s, poses, rel).summary()
        assert s["relations_used"] == n and s["relations_missing"] == 0 and s["relations_ambiguous"] == 0
        assert round(s["relations_trans_mean_m"], 2) == mean
        assert round(s["relations_trans_std_m"], 2) == std
