"""Odometry of the simulator: exact without errors, drift of the promised size with them."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.data import dataset_index
from pfslam.geometry import wrap_angle
from pfslam.eval.metrics import ate_rmse
from pfslam.sim.head import HEAD_STATS, synthetic_head_motion
from pfslam.sim.make import lidar_stamps, odometry, true_walk
from pfslam.sim.odometry import OdometryErrors, chain_steps, integrate_delta_pose, simulate_odometry
from pfslam.sim.world import WORLD_NAMES

NO_ERRORS = OdometryErrors(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def _true_path(name: str, seed: int = 0) -> np.ndarray:
    ts, _ = synthetic_head_motion(name, np.random.default_rng(0))
    stamps = lidar_stamps(ts, np.random.default_rng(0))
    return true_walk(name, stamps, seed)[1]


def test_error_free_odometry_integrates_to_the_truth() -> None:
    pose = _true_path("data_3")[:4000]
    delta, drift = simulate_odometry(pose, NO_ERRORS, np.random.default_rng(1))
    assert drift.scale == 1.0 and drift.turn_scale == 1.0 and drift.yaw_bias_rad_per_m == 0.0
    assert np.all(delta[0] == 0.0)
    dr = integrate_delta_pose(delta)
    np.testing.assert_allclose(dr[:, :2], pose[:, :2], atol=1e-9)
    np.testing.assert_allclose(wrap_angle(dr[:, 2] - pose[:, 2]), 0.0, atol=1e-9)


def test_chain_steps_is_the_inverse_of_relative_steps() -> None:
    rng = np.random.default_rng(2)
    steps = rng.normal(0, [0.1, 0.05, 0.2], (50, 3))
    steps[0] = 0
    from pfslam.geometry import se2_relative

    p = chain_steps(steps)
    np.testing.assert_allclose(se2_relative(p[:-1], p[1:]), steps[1:], atol=1e-12)


@pytest.mark.parametrize("name", WORLD_NAMES)
def test_dead_reckoning_is_wrong_by_metres_but_not_absurdly(name: str) -> None:
    pose = _true_path(name)
    delta, drift = odometry(name, pose, 0)
    dr = integrate_delta_pose(delta)
    ate = ate_rmse(dr, pose)
    assert ate >= (3.0 if name == "data_4" else 1.0)
    assert ate < 12.0
    assert abs(drift.scale - 1.0) <= 0.05 and abs(drift.turn_scale - 1.0) <= 0.05
    # per-scan error far below the filter's predict noise (3e-2)
    from pfslam.geometry import se2_relative

    err = se2_relative(dr[:-1], dr[1:]) - se2_relative(pose[:-1], pose[1:])
    assert float(np.max(np.abs(err[:, :2]))) < 3e-3
    assert float(np.max(np.abs(wrap_angle(err[:, 2])))) < 3e-3
    assert dataset_index(name) in range(5)
    assert len(pose) == pytest.approx(HEAD_STATS[name].duration_s * 40, abs=2)
