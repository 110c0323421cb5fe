"""Odometry time offset: shifting is exact at the samples, and a known lag is found."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.frontend.timeoffset import estimate_time_offset, shift_odometry


def test_shift_round_trip_and_clamping() -> None:
    t = np.arange(0.0, 5.0, 0.5)
    odom = np.stack([t**2, np.sin(t), 0.3 * t], axis=-1)
    assert np.array_equal(shift_odometry(t, odom, 0.0), odom)
    half = shift_odometry(t, odom, 0.25)
    assert np.allclose(half[:-1], 0.5 * (odom[:-1] + odom[1:]))
    assert np.array_equal(half[-1], odom[-1])  # beyond the end: the last pose
    with pytest.raises(ValueError, match="shape"):
        shift_odometry(t, odom[:-1], 0.1)


@pytest.mark.parametrize("lag_s", [-0.12, 0.0, 0.07])
def test_a_known_lag_is_recovered(lag_s: float) -> None:
    t = np.cumsum(np.random.default_rng(0).uniform(0.18, 0.24, 400))

    def heading(s: np.ndarray) -> np.ndarray:  # smooth turns
        return np.sin(0.7 * s) + 0.5 * np.sin(1.9 * s + 1.0)

    yaw_true = heading(t)
    odom_yaw = heading(t + lag_s)  # the odometry shows each heading lag_s early
    odom = np.stack([t, 0 * t, odom_yaw], axis=-1)
    k = np.arange(0, 400, 2)
    cand = np.round(np.arange(-30, 31) * 0.01, 2)
    tau, rms = estimate_time_offset(t, odom, k, yaw_true[k], cand)
    assert tau == pytest.approx(-lag_s, abs=0.011) and rms.shape == cand.shape
    with pytest.raises(ValueError, match="at least 3"):
        estimate_time_offset(t, odom, k[:2], yaw_true[k[:2]], cand)
