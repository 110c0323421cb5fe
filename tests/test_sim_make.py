"""pfslam simulate end to end on short data sets: files, determinism, cache, loading back, truth."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from pfslam.cli import main as cli_main
from pfslam.data import DATA_ENV
from pfslam.logs.thor import load_thor, read_joint_mat
from pfslam.eval.metrics import ate_rmse, dead_reckoning
from pfslam.sim.make import load_dataset, simulate
from pfslam.sim.truth import Truth

SHORT = 120  # scans (3 s)


@pytest.fixture(scope="module")
def short_set(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("sim")
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv(DATA_ENV, raising=False)  # the synthetic head motion of a fresh machine
        simulate("data_3", root, seed=7, max_scans=SHORT, overview=True)
    return root


def test_writes_the_course_files_and_the_truth(short_set: Path) -> None:
    d = short_set / "data_3"
    for name in ("train_lidar3.mat", "train_joint3.mat", "truth.npz", "world.json", "manifest.json", "overview.png"):
        assert (d / name).exists(), name
    lidar = scipy.io.loadmat(d / "train_lidar3.mat")["lidar"]
    assert lidar.shape == (1, SHORT) and lidar.dtype.names == ("t", "scan", "delta_pose")
    assert lidar[0, 5]["scan"].shape == (1, 1081) and lidar[0, 5]["delta_pose"].shape == (1, 3)
    joint = scipy.io.loadmat(d / "train_joint3.mat")
    assert joint["ts"].shape[0] == 1 and joint["head_angles"].shape == (2, joint["ts"].shape[1])
    m = json.loads((d / "manifest.json").read_text())
    assert m["seed"] == 7 and m["scans"] == SHORT and m["head_motion"]["kind"] == "synthetic"
    assert m["wall_hits_outside_occupied"] == 0
    world = json.loads((d / "world.json").read_text())
    assert len(world["map_frame_in_world"]) == 3 and "rooms" in world


def test_loads_back_as_a_scan_log_whose_odometry_is_the_dead_reckoning(short_set: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        log, truth = load_dataset(short_set, "data_3")
    assert len(log) == SHORT and log.ranges_m.shape == (SHORT, 1081)
    assert log.range_max_m == 30.0 and log.joints_rad is not None
    np.testing.assert_array_equal(log.stamps_s, truth.stamps_s)
    assert np.all(np.diff(log.stamps_s) > 0.02) and np.all(np.diff(log.stamps_s) < 0.03)
    m = json.loads((short_set / "data_3" / "manifest.json").read_text())
    dr = dead_reckoning(log)
    assert ate_rmse(dr, truth.pose) == pytest.approx(m["dead_reckoning_ate_rmse_m"], abs=1e-4)
    lidar = scipy.io.loadmat(short_set / "data_3" / "train_lidar3.mat")["lidar"]
    delta = np.concatenate([e["delta_pose"] for e in lidar[0]])
    np.testing.assert_allclose(log.odom_pose, np.cumsum(delta, axis=0), atol=1e-12)
    # readings: mostly hits within range, exactly 30 for no return, 0 for dropouts
    r = log.ranges_m
    assert np.mean((r > 0.1) & (r < 30.0)) > 0.9
    assert np.all((r == 0.0) | (r >= 0.1))


def test_truth_round_trip(short_set: Path) -> None:
    truth = Truth.load(short_set / "data_3" / "truth.npz")
    assert truth.pose.shape == (SHORT, 3) and np.all(truth.pose[0] == 0.0)
    assert truth.grid.resolution_m == 0.05
    assert truth.observed.sum() > 500 and not np.any(truth.observed & ~truth.occupied)
    out = short_set / "again.npz"
    truth.save(out)
    back = Truth.load(out)
    np.testing.assert_array_equal(back.pose, truth.pose)
    np.testing.assert_array_equal(back.occupied, truth.occupied)
    assert back.grid == truth.grid


def test_same_seed_same_bytes_other_seed_other_data(tmp_path: Path) -> None:
    def make(sub: str, seed: int) -> Path:
        return simulate("data_2", tmp_path / sub, seed=seed, max_scans=60, overview=False)

    a, b, c = make("a", 3), make("b", 3), make("c", 4)
    for name in ("train_lidar2.mat", "train_joint2.mat", "truth.npz"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert (a / "train_lidar2.mat").read_bytes() != (c / "train_lidar2.mat").read_bytes()
    # no creation time in the MAT headers (two runs a second apart would differ otherwise)
    for name in ("train_lidar2.mat", "train_joint2.mat"):
        head = (a / name).read_bytes()[:116]
        assert head.startswith(b"MATLAB 5.0 MAT-file") and b"Created on" not in head


def test_cache_hit_skips_and_force_remakes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = simulate("data_1", tmp_path, seed=0, max_scans=40, overview=False)
    stamp = (out / "train_lidar1.mat").stat().st_mtime_ns
    simulate("data_1", tmp_path, seed=0, max_scans=40, overview=False, verbose=True)
    assert "cached" in capsys.readouterr().out
    assert (out / "train_lidar1.mat").stat().st_mtime_ns == stamp
    simulate("data_1", tmp_path, seed=1, max_scans=40, overview=False, verbose=True)  # other key
    assert "cached" not in capsys.readouterr().out
    simulate("data_1", tmp_path, seed=1, max_scans=40, overview=False, force=True, verbose=True)
    assert "cached" not in capsys.readouterr().out


def test_obstacle_tops_are_an_option_of_their_own_cache_key_and_end_beams_earlier(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(DATA_ENV, raising=False)  # the synthetic head motion: the same scans on every machine
    plain = simulate("data_3", tmp_path / "plain", seed=0, max_scans=400, overview=False, rgbd=False)
    tops = simulate("data_3", tmp_path / "tops", seed=0, max_scans=400, overview=False, rgbd=False,
                    obstacle_tops=True)
    mp, mt = (json.loads((d / "manifest.json").read_text()) for d in (plain, tops))
    assert mp["lidar_obstacle_tops"] is False and mt["lidar_obstacle_tops"] is True
    assert mt["cache_key"] == mp["cache_key"] + "-tops"
    rp, rt = (scipy.io.loadmat(d / "train_lidar3.mat", squeeze_me=True)["lidar"] for d in (plain, tops))
    a = np.stack([rp[i]["scan"][()] for i in range(len(rp))])
    b = np.stack([rt[i]["scan"][()] for i in range(len(rt))])
    changed = a != b
    assert changed.any(axis=1).sum() > 20  # scans 328 on look down at a box lower than the lidar
    assert np.all(b[changed] < a[changed] + 0.1)  # ends earlier (up to the reading noise), never later
    assert (plain / "truth.npz").read_bytes() != (tops / "truth.npz").read_bytes()  # the tops are observed


def test_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = cli_main(["simulate", "--dataset", "data_0", "--out", str(tmp_path), "--max-scans", "30", "--no-overview",
                   "--seed", "2"])
    assert rc == 0 and "data_0: 30 scans" in capsys.readouterr().out
    assert json.loads((tmp_path / "data_0" / "manifest.json").read_text())["seed"] == 2


@pytest.mark.realdata
def test_real_head_motion_is_written_repaired_and_reproduced(thor_joint_dir: Path, tmp_path: Path) -> None:
    out = simulate("data_4", tmp_path, seed=0, joint_dir=thor_joint_dir, duration_s=20.0, overview=False)
    m = json.loads((out / "manifest.json").read_text())
    assert m["head_motion"]["kind"] == "real"
    assert m["head_motion"]["samples_kept"] < m["head_motion"]["samples_in"]  # file 4 needs repair
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the written joint file needs no repair
        rec, report = read_joint_mat(out / "train_joint4.mat")
        log = load_thor(out / "train_lidar4.mat", out / "train_joint4.mat")
    assert report.n_in == report.n_out
    real, _ = read_joint_mat(thor_joint_dir / "train_joint4.mat", warn=False)
    np.testing.assert_array_equal(rec.ts_s, real.ts_s)
    assert log.joints_rad is not None
    assert m["scans"] == len(log) == pytest.approx(20.0 * 40, abs=2)
    assert log.stamps_s[0] >= real.ts_s[0] and log.stamps_s[-1] <= real.ts_s[-1]


@pytest.mark.slow
def test_processes_making_the_same_data_set_at_once_make_it_once(tmp_path: Path) -> None:
    # the report executes chapters in parallel, and each chapter calls simulate() for its data set
    code = ("import sys; from pfslam.sim.make import simulate; "
            "simulate('data_2', sys.argv[1], seed=0, max_scans=40, overview=False, verbose=True)")
    procs = [subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True,
                              env={k: v for k, v in os.environ.items() if k != DATA_ENV})
             for _ in range(3)]
    outs = [p.communicate(timeout=300)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert sum("cached" in o for o in outs) == 2, outs  # one made it, the two others waited and found it
    log, _ = load_dataset(tmp_path, "data_2")
    assert len(log) == 40
