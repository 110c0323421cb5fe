"""End-to-end runs of `pfslam run` on a tiny THOR-like log: a box room, a straight walk, a level head."""

import argparse
import json

import numpy as np
import pytest

from pfslam.errors import InputError
from pfslam.export import read_map_pgm_yaml, read_tum
from pfslam.geometry import se2_relative
from pfslam.grid import GridSpec
from pfslam.logs.log import ScanLog
from pfslam.logs.thor import THOR_BEAM_ANGLES_RAD, THOR_RANGE_MAX_M, THOR_RANGE_MIN_M, write_joint_mat, write_lidar_mat
from pfslam.eval.metrics import Relations
from pfslam.robot import ThorHead
from pfslam.runner import add_arguments, config_from_args, load_inputs, main, read_log, run_and_report, truth_for_scans
from pfslam.sim.truth import Truth
from pfslam.slam import PROFILES, SlamConfig

BOX = (-2.0, 4.0, -1.5, 2.0)  # x_min, x_max, y_min, y_max of the room, map frame, metres
N_SCANS = 60


def _cast(pose, angles):
    """Ranges from a pose to the walls of BOX (exact, the lidar in the middle of the room)."""
    x0, x1, y0, y1 = BOX
    a = pose[2] + angles
    c, s = np.cos(a), np.sin(a)
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (x1 - pose[0]) / c, np.where(c < 0, (x0 - pose[0]) / c, np.inf))
        ty = np.where(s > 0, (y1 - pose[1]) / s, np.where(s < 0, (y0 - pose[1]) / s, np.inf))
    return np.minimum(tx, ty)


def _world():
    """True poses (a walk forward with a gentle turn) and ranges."""
    k = np.arange(N_SCANS)
    yaw = np.where(k < 30, 0.0, (k - 30) * 0.01)
    pose = np.zeros((N_SCANS, 3))
    for i in range(1, N_SCANS):
        pose[i, 2] = yaw[i]
        pose[i, :2] = pose[i - 1, :2] + 0.03 * np.array([np.cos(yaw[i]), np.sin(yaw[i])])
    ranges = np.stack([_cast(p, THOR_BEAM_ANGLES_RAD) for p in pose]).astype(np.float32)
    return pose, ranges


def _truth(pose, stamps):
    grid = GridSpec.covering(0.05, (BOX[0] - 0.5, BOX[2] - 0.5), (BOX[1] + 0.5, BOX[3] + 0.5))
    occ = np.zeros(grid.shape, bool)
    x0, x1, y0, y1 = BOX
    u = np.linspace(0, 1, 2000)
    for p, q in (((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))):
        pts = np.array(p) + u[:, None] * (np.array(q) - np.array(p))
        r, c = grid.world_to_cell(pts).T
        occ[r, c] = True
    return Truth(stamps_s=stamps, pose=pose, grid=grid, occupied=occ, observed=occ.copy())


@pytest.fixture(scope="module")
def tiny():
    pose, ranges = _world()
    stamps = 1000.0 + np.arange(N_SCANS) * 0.025
    log = ScanLog(
        stamps_s=stamps,
        ranges_m=ranges,
        angles_rad=THOR_BEAM_ANGLES_RAD,
        odom_pose=pose.copy(),  # perfect odometry
        range_min_m=THOR_RANGE_MIN_M,
        range_max_m=THOR_RANGE_MAX_M,
        robot=ThorHead(),
        joints_rad=np.zeros((N_SCANS, 2)),
        name="tiny",
    )
    return log, _truth(pose, stamps)


CONFIG = SlamConfig(particles=30, seed=0).with_({"motion.noise.std": 1e-3, "map.half_width_m": 6.0})


def test_run_and_report_writes_every_output_and_scores_against_truth(tiny, tmp_path):
    log, truth = tiny
    k = np.array([0, 20, 40])
    rel = Relations(log.stamps_s[k[:-1]], log.stamps_s[k[1:]], se2_relative(truth.pose[k[:-1]], truth.pose[k[1:]]))
    m = run_and_report(log, CONFIG, tmp_path, truth=truth, relations=rel, profile="test", snapshot_scans=[10])
    for name in ("map.png", "trajectory.tum", "map.pgm", "map.yaml", "metrics.json", "neff.png", "error.png",
                 "map_scan000010.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["scans"] == N_SCANS and on_disk["particles"] == 30 and on_disk["profile"] == "test"
    assert on_disk["config"]["particles"] == 30 and on_disk["config"]["motion"]["noise"]["std"] == 1e-3
    assert on_disk["log_info"] == {}
    assert on_disk["realtime_factor"] == pytest.approx(log.duration_s / on_disk["wall_s"])
    for key in ("ate_rmse_m", "ate_rmse_aligned_m", "final_pose_error_m", "map_precision", "map_recall", "map_f1",
                "dr_ate_rmse_m", "relations_trans_mean_m", "relations_trans_std_m", "relations_rot_mean_deg",
                "relations_rot_std_deg", "relations_used", "relations_trans_sq_mean_m2", "rpe_1m_trans_rmse_m",
                "dr_relations_trans_mean_m", "dr_relations_trans_std_m"):
        assert key in on_disk, key
    # perfect odometry in a box: dead reckoning is the truth, and the filter stays close to it
    assert on_disk["dr_ate_rmse_m"] == pytest.approx(0.0, abs=1e-12)
    assert on_disk["ate_rmse_m"] < 0.1
    assert on_disk["map_precision"] > 0.9 and on_disk["map_f1"] > 0.5
    assert on_disk["relations_used"] == 2 and on_disk["relations_trans_mean_m"] < 0.05
    assert on_disk["ate_rmse_m"] == m["ate_rmse_m"] and on_disk["map_f1"] == m["map_f1"]
    # the exports read back
    stamps, poses = read_tum(tmp_path / "trajectory.tum")
    assert stamps.tolist() == log.stamps_s.tolist() and poses.shape == (N_SCANS, 3)
    pixels, grid, _ = read_map_pgm_yaml(tmp_path / "map.yaml")
    assert pixels.shape == grid.shape and (pixels == 0).sum() > 100


def test_summary_reports_relation_counts():
    from pfslam.runner import _summary

    m = {"log": "x", "scans": 3, "particles": 2, "wall_s": 1.0, "realtime_factor": 2.0, "ate_rmse_m": float("nan"),
         "relations_trans_mean_m": 0.05, "relations_used": 4, "relations_missing": 1}
    text = _summary(m)
    assert "relations translational: 0.0500" in text and "relations used: 4 (missing: 1)" in text
    assert "ATE" not in text  # NaN is not printed


def test_truth_for_scans_follows_a_cut_log(tiny):
    log, truth = tiny
    short = log.slice(0, 10)
    assert np.array_equal(truth_for_scans(truth, short.stamps_s), truth.pose[:10])
    with pytest.raises(ValueError, match="no pose at scan 0"):
        truth_for_scans(truth, short.stamps_s + 0.01)


def _parse(argv):
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(argv)


def test_profile_and_explicit_options(tmp_path):
    args = _parse(["--log", "x.bag", "--out", str(tmp_path), "--profile", "study", "--particles", "7", "--seed", "0"])
    cfg, name = config_from_args(args)
    assert cfg == PROFILES["study"].with_(particles=7, seed=0) and name == "study"
    args = _parse(["--log", "x.bag", "--out", str(tmp_path), "--profile", "best"])
    assert config_from_args(args) == (PROFILES["best"], "best")
    with pytest.raises(InputError, match="unknown --profile"):
        config_from_args(_parse(["--log", "x.bag", "--out", str(tmp_path), "--profile", "nope"]))


def test_inputs_are_checked(tmp_path):
    with pytest.raises(InputError, match="exactly one"):
        load_inputs(_parse(["--out", str(tmp_path)]))
    with pytest.raises(InputError, match="exactly one"):
        load_inputs(_parse(["--log", "a.bag", "--lidar", "b.mat", "--out", str(tmp_path)]))
    with pytest.raises(InputError, match="needs --joint"):
        load_inputs(_parse(["--lidar", "b.mat", "--out", str(tmp_path)]))
    with pytest.raises(FileNotFoundError, match="pfslam simulate --dataset data_0"):
        load_inputs(_parse(["--dataset", "data_0", "--data-dir", str(tmp_path), "--out", str(tmp_path)]))
    with pytest.raises(ValueError, match="unknown log type '.txt'"):
        read_log(tmp_path / "log.txt")


def test_command_on_thor_files(tiny, tmp_path, capsys):
    log, _ = tiny
    delta = np.zeros((N_SCANS, 3))
    delta[1:] = np.diff(log.odom_pose, axis=0)
    lidar = write_lidar_mat(tmp_path / "train_lidar9.mat", log.stamps_s, log.ranges_m, delta)
    joint = write_joint_mat(tmp_path / "train_joint9.mat", np.linspace(999.0, 1003.0, 200), np.zeros((2, 200)))
    out = tmp_path / "out"
    argv = ["--lidar", str(lidar), "--joint", str(joint), "--out", str(out), "--profile", "study",
            "--particles", "20", "--noise", "0.001", "--max-scans", "40", "--no-progress"]
    assert main(_parse(argv)) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["scans"] == 40 and m["particles"] == 20 and m["profile"] == "study"
    assert m["config"]["motion"]["noise"]["std"] == 0.001 and "ate_rmse_m" not in m  # no truth for real THOR files
    captured = capsys.readouterr()
    assert "40 scans, 20 particles" in captured.out  # the summary line
    # the RGB-D frames were looked for beside the lidar file, and their absence said
    assert f"{tmp_path / 'DEPTH_9.mat'} does not exist" in m["texture"] and "no texture map" in captured.err
    assert not (out / "texture.png").exists()
    # the configuration written beside the metrics runs the same again with --config
    again = tmp_path / "again"
    argv2 = ["--lidar", str(lidar), "--joint", str(joint), "--out", str(again), "--config", str(out / "config.toml"),
             "--max-scans", "40", "--no-progress"]
    assert main(_parse(argv2)) == 0
    m2 = json.loads((again / "metrics.json").read_text())
    assert m2["config"] == m["config"] and m2["profile"] == "config.toml"
    assert (again / "trajectory.tum").read_text() == (out / "trajectory.tum").read_text()
    stamps, poses = read_tum(out / "trajectory.tum")
    assert len(stamps) == 40
    assert np.abs(poses[:, :2] - log.odom_pose[:40, :2]).max() < 0.2


@pytest.mark.slow
def test_command_on_a_simulated_data_set(tmp_path, capsys):
    from pfslam.sim.make import simulate

    simulate("data_0", tmp_path / "sim", seed=0, max_scans=200, overview=False)
    out = tmp_path / "out"
    argv = ["--dataset", "data_0", "--data-dir", str(tmp_path / "sim"), "--out", str(out), "--profile", "study",
            "--particles", "50", "--max-scans", "120", "--snapshots", "2", "--no-progress"]
    assert main(_parse(argv)) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["log"] == "data_0" and m["scans"] == 120 and m["profile"] == "study"
    assert m["log_info"]["joint_repair"]["glitches_dropped"] == 0  # the loader's report, as plain JSON
    for key in ("ate_rmse_m", "ate_rmse_aligned_m", "map_precision", "map_recall", "map_f1", "final_pose_error_m",
                "dr_ate_rmse_m"):
        assert isinstance(m[key], float), key
    assert 0.0 <= m["map_f1"] <= 1.0 and m["ate_rmse_aligned_m"] <= m["ate_rmse_m"] + 1e-12
    assert (out / "error.png").exists() and (out / "map_scan000000.png").exists() and (out / "map_scan000119.png").exists()
    text = capsys.readouterr().out
    assert "ATE RMSE" in text and "map F1" in text


def _rgbd_beside(folder, stamps, k=9):
    """RGB-D frames in the course layout for the tiny log: a camera looking down at a uniform floor."""
    from pfslam.logs.rgbd import Intrinsics, write_camera_params, write_depth_mat, write_rgb_mats

    cam = Intrinsics(30.0, 30.0, 19.5, 14.5, 40, 30)
    n = len(stamps)
    head = np.tile([0.0, np.pi / 2], (n, 1))  # head pitched down: the Kinect looks at the floor 1.26 m below
    write_depth_mat(folder / f"DEPTH_{k}.mat", stamps, np.arange(n), head, np.zeros((n, 3)),
                    np.full((n, cam.height_px, cam.width_px), 1260, np.uint16))
    write_rgb_mats(folder, k, stamps, np.arange(n), head, np.zeros((n, 3)),
                   np.full((n, cam.height_px, cam.width_px, 3), [200, 100, 50], np.uint8))
    write_camera_params(folder, cam.as_calib(), cam.as_calib(), np.eye(3), np.zeros(3))


def test_command_on_thor_files_maps_the_rgbd_frames_beside_them(tiny, tmp_path, capsys):
    log, _ = tiny
    delta = np.zeros((N_SCANS, 3))
    delta[1:] = np.diff(log.odom_pose, axis=0)
    lidar = write_lidar_mat(tmp_path / "train_lidar9.mat", log.stamps_s, log.ranges_m, delta)
    joint = write_joint_mat(tmp_path / "train_joint9.mat", np.linspace(999.0, 1003.0, 200), np.zeros((2, 200)))
    # ten frames inside the 40 scans' second, one after it (skipped and counted)
    _rgbd_beside(tmp_path, np.r_[1000.05 + 0.09 * np.arange(10), 1005.0])
    argv = ["--lidar", str(lidar), "--joint", str(joint), "--profile", "study", "--particles", "20",
            "--noise", "0.001", "--max-scans", "40", "--no-progress"]
    assert main(_parse(argv + ["--out", str(tmp_path / "out")])) == 0
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["texture"] == f"texture map from 11 RGB-D frames of {tmp_path}" and (tmp_path / "out" / "texture.png").exists()
    assert m["texture_info"]["frames_used"] == 10 and m["texture_info"]["skipped_outside_trajectory"] == 1
    assert "texture_psnr_db" not in m  # real THOR files have no true floor texture
    assert "texture.png" in capsys.readouterr().err
    # an unreadable DEPTH file: one clear warning, and the run's other outputs are kept
    d = tmp_path / "DEPTH_9.mat"
    d.write_bytes(d.read_bytes()[:500])
    assert main(_parse(argv + ["--out", str(tmp_path / "out2")])) == 0
    m2 = json.loads((tmp_path / "out2" / "metrics.json").read_text())
    assert "cannot read the depth frames" in m2["texture"] and m2["texture"] in m2["warnings"]
    assert (tmp_path / "out2" / "map.png").exists() and not (tmp_path / "out2" / "texture.png").exists()
    assert "pfslam: warning: data_9: RGB-D frames in" in capsys.readouterr().err
