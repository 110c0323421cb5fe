"""THOR course .mat formats: the struct layout, round trips, and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.io

from pfslam.logs.thor import (
    THOR_BEAM_ANGLES_RAD,
    ThorFormatError,
    read_lidar_mat,
    write_lidar_mat,
)


def _sample(k: int = 5, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = 1.4e9 + 0.025 * np.arange(k) + rng.uniform(0, 1e-3, k)
    r = rng.uniform(0.1, 30.0, (k, 1081))
    r[0, 3] = np.nan
    d = rng.normal(0, 0.01, (k, 3))
    return t, r, d


def test_beam_angles() -> None:
    assert THOR_BEAM_ANGLES_RAD.shape == (1081,)
    assert THOR_BEAM_ANGLES_RAD[0] == pytest.approx(np.deg2rad(-135.0), abs=1e-15)
    assert THOR_BEAM_ANGLES_RAD[540] == 0.0
    assert THOR_BEAM_ANGLES_RAD[-1] == pytest.approx(np.deg2rad(135.0), abs=1e-15)
    np.testing.assert_allclose(np.diff(THOR_BEAM_ANGLES_RAD), np.deg2rad(0.25), rtol=1e-12)


def test_written_file_has_course_layout(tmp_path: Path) -> None:
    t, r, d = _sample()
    write_lidar_mat(tmp_path / "l.mat", t, r, d)
    lidar = scipy.io.loadmat(tmp_path / "l.mat")["lidar"]
    assert lidar.shape == (1, 5)
    assert lidar.dtype.names == ("t", "scan", "delta_pose")
    for i in range(5):
        e = lidar[0, i]
        assert e["t"].shape == (1, 1) and e["t"].dtype == np.float64 and e["t"][0, 0] == t[i]
        assert e["scan"].shape == (1, 1081) and e["scan"].dtype == np.float32
        np.testing.assert_array_equal(e["scan"][0], r[i].astype(np.float32))
        assert e["delta_pose"].shape == (1, 3) and e["delta_pose"].dtype == np.float64
        np.testing.assert_array_equal(e["delta_pose"][0], d[i])


def test_round_trip(tmp_path: Path) -> None:
    t, r, d = _sample(7)
    write_lidar_mat(tmp_path / "l.mat", t, r, d)
    got = read_lidar_mat(tmp_path / "l.mat")
    np.testing.assert_array_equal(got.t_s, t)
    assert got.ranges_m.dtype == np.float32 and got.ranges_m.shape == (7, 1081)
    np.testing.assert_array_equal(got.ranges_m, r.astype(np.float32))  # NaN in the same place
    np.testing.assert_array_equal(got.delta_pose, d)
