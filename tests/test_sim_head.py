"""Synthetic head motion: the statistics of the real recordings, per data set."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.sim.head import HEAD_STATS, SAMPLE_PERIOD_S, synthetic_head_motion

# (neck yaw range, head pitch range) of the real recordings (thor-joint/README.md), radians
REAL = {
    "data_0": ((0.0, 0.0), (0.013, 0.711)),
    "data_1": ((-0.022, 0.001), (-0.001, 0.032)),
    "data_2": ((0.0, 0.0), (0.0, 0.0)),
    "data_3": ((-0.436, 0.436), (0.191, 0.628)),
    "data_4": ((-1.302, 1.134), (0.105, 0.629)),
}


@pytest.mark.parametrize("name", sorted(HEAD_STATS))
def test_synthetic_head_motion_resembles_the_real_one(name: str) -> None:
    ts, ang = synthetic_head_motion(name, np.random.default_rng(0))
    assert np.all(np.diff(ts) > 0)
    assert ts[-1] - ts[0] == pytest.approx(HEAD_STATS[name].duration_s, abs=0.05)
    assert np.median(np.diff(ts)) == pytest.approx(SAMPLE_PERIOD_S, rel=0.05)
    (y0, y1), (p0, p1) = REAL[name]
    slack = 0.03
    assert y0 - slack - 0.6 * abs(y0) <= ang[0].min() and ang[0].max() <= y1 + slack + 0.6 * abs(y0)
    assert p0 - slack <= ang[1].min() and ang[1].max() <= p1 + slack
    # the head holds still most of the time
    rate = np.abs(np.diff(ang, axis=1)) / np.diff(ts)
    assert np.mean(rate.max(axis=0) < 0.1) > 0.8


def test_synthetic_head_motion_is_seeded() -> None:
    a = synthetic_head_motion("data_4", np.random.default_rng(5), duration_s=30.0)
    b = synthetic_head_motion("data_4", np.random.default_rng(5), duration_s=30.0)
    c = synthetic_head_motion("data_4", np.random.default_rng(6), duration_s=30.0)
    assert np.array_equal(a[1], b[1]) and not np.array_equal(a[1], c[1])


def test_data_0_looks_down_to_the_floor() -> None:
    _, ang = synthetic_head_motion("data_0", np.random.default_rng(0))
    assert ang[1].max() > 0.65
