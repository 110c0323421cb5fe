"""THOR course .mat formats: the struct layout, round trips, load_thor, and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.io

from pfslam.logs.log import ScanLog
from pfslam.logs.thor import (
    THOR_BEAM_ANGLES_RAD,
    THOR_RANGE_MAX_M,
    THOR_RANGE_MIN_M,
    ThorFormatError,
    load_thor,
    read_lidar_mat,
    write_joint_mat,
    write_lidar_mat,
)
from pfslam.robot import ThorHead


def _sample(k: int = 5, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = 1.4e9 + 0.025 * np.arange(k) + rng.uniform(0, 1e-3, k)
    r = rng.uniform(0.1, 30.0, (k, 1081))
    r[0, 3] = np.nan
    d = rng.normal(0, 0.01, (k, 3))
    return t, r, d


def _course_struct(t: np.ndarray, r: np.ndarray, d: np.ndarray) -> np.ndarray:
    """A 1 × K struct array the way scipy (and MATLAB) store one: object cells of 2-D doubles."""
    k = len(t)
    lidar = np.empty((1, k), dtype=[("t", "O"), ("scan", "O"), ("delta_pose", "O")])
    for i in range(k):
        lidar[0, i] = (np.array([[t[i]]]), np.asarray(r[i], np.float64)[None, :], np.asarray(d[i])[None, :])
    return lidar


# --- constants -------------------------------------------------------------------------------------


def test_beam_angles_and_limits() -> None:
    assert THOR_BEAM_ANGLES_RAD.shape == (1081,)
    assert THOR_BEAM_ANGLES_RAD[0] == pytest.approx(np.deg2rad(-135.0), abs=1e-15)
    assert THOR_BEAM_ANGLES_RAD[540] == 0.0
    assert THOR_BEAM_ANGLES_RAD[-1] == pytest.approx(np.deg2rad(135.0), abs=1e-15)
    np.testing.assert_allclose(np.diff(THOR_BEAM_ANGLES_RAD), np.deg2rad(0.25), rtol=1e-12)
    # the course builds them as np.arange(-135, 135.25, 0.25) degrees
    np.testing.assert_allclose(THOR_BEAM_ANGLES_RAD, np.deg2rad(np.arange(-135, 135.25, 0.25)), atol=1e-14)
    assert (THOR_RANGE_MIN_M, THOR_RANGE_MAX_M) == (0.1, 30.0)


# --- writer: the course layout ---------------------------------------------------------------------


def test_written_file_has_course_layout(tmp_path: Path) -> None:
    t, r, d = _sample()
    write_lidar_mat(tmp_path / "l.mat", t, r, d)
    mat = scipy.io.loadmat(tmp_path / "l.mat")
    assert [k for k in mat if not k.startswith("__")] == ["lidar"]
    lidar = mat["lidar"]
    assert lidar.shape == (1, 5)
    assert lidar.dtype.names == ("t", "scan", "delta_pose")
    for i in range(5):
        e = lidar[0, i]
        assert e["t"].shape == (1, 1) and e["t"].dtype == np.float64 and e["t"][0, 0] == t[i]
        assert e["scan"].shape == (1, 1081) and e["scan"].dtype == np.float32
        np.testing.assert_array_equal(e["scan"][0], r[i].astype(np.float32))
        assert e["delta_pose"].shape == (1, 3) and e["delta_pose"].dtype == np.float64
        np.testing.assert_array_equal(e["delta_pose"][0], d[i])
    # the course code's access pattern: l0 = data["lidar"][0]; l0[i]["scan"][0, :]
    l0 = lidar[0]
    assert l0[2]["delta_pose"][0, 1] == d[2, 1]
    # and scipy's struct_as_record=False view (what MATLAB-style attribute access gives)
    obj = scipy.io.loadmat(tmp_path / "l.mat", struct_as_record=False, squeeze_me=True)["lidar"]
    assert obj.shape == (5,) and obj[4]._fieldnames == ["t", "scan", "delta_pose"] and obj[4].t == t[4]


def test_writers_are_deterministic(tmp_path: Path) -> None:
    t, r, d = _sample(3)
    a = write_lidar_mat(tmp_path / "a.mat", t, r, d).read_bytes()
    b = write_lidar_mat(tmp_path / "b.mat", t, r, d).read_bytes()
    assert a == b and a[:116].rstrip() == b"MATLAB 5.0 MAT-file, Platform: pfslam, written by pfslam.logs.thor"
    ang = np.stack([np.arange(3.0), -np.arange(3.0)])
    ja = write_joint_mat(tmp_path / "ja.mat", t, ang).read_bytes()
    jb = write_joint_mat(tmp_path / "jb.mat", t, ang).read_bytes()
    assert ja == jb and ja[:116] == a[:116]


def test_writer_rejects_bad_shapes(tmp_path: Path) -> None:
    t, r, d = _sample(3)
    with pytest.raises(ValueError, match="ranges_m must have shape"):
        write_lidar_mat(tmp_path / "l.mat", t, r[:, :1080], d)
    with pytest.raises(ValueError, match="delta_pose must have shape"):
        write_lidar_mat(tmp_path / "l.mat", t, r, d[:2])
    with pytest.raises(ValueError, match="t_s must have shape"):
        write_lidar_mat(tmp_path / "l.mat", t[None], r, d)
    with pytest.raises(ValueError, match="no scans"):
        write_lidar_mat(tmp_path / "l.mat", t[:0], r[:0], d[:0])


# --- reader ----------------------------------------------------------------------------------------


def test_round_trip(tmp_path: Path) -> None:
    t, r, d = _sample(7)
    write_lidar_mat(tmp_path / "l.mat", t, r, d)
    got = read_lidar_mat(tmp_path / "l.mat")
    assert len(got) == 7
    np.testing.assert_array_equal(got.t_s, t)
    assert got.ranges_m.dtype == np.float32 and got.ranges_m.shape == (7, 1081)
    np.testing.assert_array_equal(got.ranges_m, r.astype(np.float32))  # NaN in the same place
    assert np.isnan(got.ranges_m[0, 3])
    np.testing.assert_array_equal(got.delta_pose, d)


@pytest.mark.parametrize("compress", [False, True])
def test_reads_course_layout_written_by_scipy(tmp_path: Path, compress: bool) -> None:
    t, r, d = _sample(4, seed=1)
    scipy.io.savemat(tmp_path / "train_lidar0.mat", {"lidar": _course_struct(t, r, d)},
                     do_compression=compress)
    got = read_lidar_mat(tmp_path / "train_lidar0.mat")
    np.testing.assert_array_equal(got.t_s, t)
    np.testing.assert_array_equal(got.ranges_m, r.astype(np.float32))
    np.testing.assert_array_equal(got.delta_pose, d)


def test_reads_column_scans_and_any_consistent_beam_count(tmp_path: Path) -> None:
    t, r, d = _sample(3)
    lidar = _course_struct(t, r[:, :541], d)
    for i in range(3):
        lidar[0, i]["scan"] = lidar[0, i]["scan"].T  # 541 × 1 column vectors
    scipy.io.savemat(tmp_path / "l.mat", {"lidar": lidar})
    got = read_lidar_mat(tmp_path / "l.mat")
    assert got.ranges_m.shape == (3, 541)
    np.testing.assert_array_equal(got.ranges_m, r[:, :541].astype(np.float32))


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nope.mat"):
        read_lidar_mat(tmp_path / "nope.mat")


def test_truncated_and_foreign_files(tmp_path: Path) -> None:
    t, r, d = _sample(6)
    full = write_lidar_mat(tmp_path / "l.mat", t, r, d).read_bytes()
    for n in (60, 200, len(full) // 2, len(full) - 8):
        (tmp_path / "cut.mat").write_bytes(full[:n])
        with pytest.raises(ThorFormatError, match=r"cut\.mat: not a readable MATLAB \.mat file"):
            read_lidar_mat(tmp_path / "cut.mat")
    (tmp_path / "text.mat").write_text("t scan delta_pose\n1 2 3\n" * 20)
    with pytest.raises(ThorFormatError, match=r"text\.mat: not a readable"):
        read_lidar_mat(tmp_path / "text.mat")


def test_missing_variable_and_fields(tmp_path: Path) -> None:
    t, r, d = _sample(3)
    scipy.io.savemat(tmp_path / "a.mat", {"scans": r})
    with pytest.raises(ThorFormatError, match=r"a\.mat: no variable 'lidar' \(the file holds \['scans'\]\)"):
        read_lidar_mat(tmp_path / "a.mat")
    scipy.io.savemat(tmp_path / "b.mat", {"lidar": r})
    with pytest.raises(ThorFormatError, match=r"b\.mat: 'lidar' is not a struct array"):
        read_lidar_mat(tmp_path / "b.mat")
    lidar = np.empty((1, 3), dtype=[("t", "O"), ("scan", "O")])
    for i in range(3):
        lidar[0, i] = (np.array([[t[i]]]), r[i][None])
    scipy.io.savemat(tmp_path / "c.mat", {"lidar": lidar})
    with pytest.raises(ThorFormatError, match=r"c\.mat: lidar has no field 'delta_pose'"):
        read_lidar_mat(tmp_path / "c.mat")


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("scan", np.ones((1, 1080)), r"lidar\(2\)\.scan has 1080 values, expected 1081"),
        ("scan", np.ones((2, 1081)), r"lidar\(2\)\.scan has shape \(2, 1081\), expected a row vector"),
        ("delta_pose", np.ones((1, 2)), r"lidar\(2\)\.delta_pose has 2 values, expected 3"),
        ("t", np.ones((1, 2)), r"lidar\(2\)\.t has 2 values, expected 1"),
        ("t", np.array([[np.nan]]), r"lidar\(2\)\.t is not finite"),
        ("delta_pose", np.array([[0.0, np.inf, 0.0]]), r"lidar\(2\)\.delta_pose is not finite"),
        ("delta_pose", np.array([[1j, 0.0, 0.0]]), r"lidar\(2\)\.delta_pose is complex128, expected numbers"),
        ("t", np.array([[1.0]]), r"lidar time stamps must increase strictly; lidar\(2\)\.t = 1\.0 follows lidar\(1\)\.t .*index 1\)"),
    ],
)
def test_bad_fields(tmp_path: Path, field: str, value: np.ndarray, message: str) -> None:
    t, r, d = _sample(4)
    lidar = _course_struct(t, r, d)
    lidar[0, 1][field] = value
    scipy.io.savemat(tmp_path / "bad.mat", {"lidar": lidar})
    with pytest.raises(ThorFormatError, match=r"bad\.mat: " + message):
        read_lidar_mat(tmp_path / "bad.mat")


def test_equal_stamps_are_an_error(tmp_path: Path) -> None:
    t, r, d = _sample(4)
    t[3] = t[2]
    write_lidar_mat(tmp_path / "l.mat", t, r, d)
    with pytest.raises(ThorFormatError, match=r"lidar\(4\)\.t .* follows lidar\(3\)\.t .*index 3\)"):
        read_lidar_mat(tmp_path / "l.mat")


# --- load_thor -------------------------------------------------------------------------------------


def _pair(tmp_path: Path, k: int = 6) -> tuple[Path, Path, np.ndarray, np.ndarray]:
    """A lidar file at stamps 10.125 + 0.25 i and a joint file at 10 + 0.25 j with angles linear in t."""
    t = 10.125 + 0.25 * np.arange(k)
    rng = np.random.default_rng(3)
    r = rng.uniform(0.1, 30.0, (k, 1081))
    r[1, :10] = np.nan
    d = np.array([[9.0, 9.0, 9.0]] + [[0.5, -0.25, 0.125]] * (k - 1))
    lp = write_lidar_mat(tmp_path / "train_lidar3.mat", t, r, d)
    ts = 10.0 + 0.25 * np.arange(k + 2)
    ang = np.stack([2.0 * (ts - 10.0), -0.5 * (ts - 10.0) + 1.0])
    jp = write_joint_mat(tmp_path / "train_joint3.mat", ts, ang)
    return lp, jp, t, d


def test_load_thor_small_pair(tmp_path: Path) -> None:
    lp, jp, t, d = _pair(tmp_path)
    log = load_thor(lp, jp)
    assert isinstance(log, ScanLog) and isinstance(log.robot, ThorHead)
    assert log.name == "data_3" and len(log) == 6
    np.testing.assert_array_equal(log.stamps_s, t)
    expected_odom = np.array([[0.5 * i, -0.25 * i, 0.125 * i] for i in range(6)])
    np.testing.assert_array_equal(log.odom_pose, expected_odom)  # delta_pose[0] is not used
    assert log.info["delta_pose_0"] == [9.0, 9.0, 9.0]
    # stamps sit midway between joint samples: linear interpolation of linear angles is exact
    np.testing.assert_array_equal(log.joints_rad, np.stack([2.0 * (t - 10.0), -0.5 * (t - 10.0) + 1.0], axis=1))
    nearest = load_thor(lp, jp, name="x", joint_method="nearest")
    # exactly midway: the earlier sample
    np.testing.assert_array_equal(nearest.joints_rad[:, 0], 2.0 * (t - 10.125))
    assert nearest.name == "x"
    assert log.info["nan_beams"] == 10 and log.info["scans_joint_clamped"] == 0
    assert log.info["joint_repair"].n_in == 8 and not log.info["joint_repair"].repaired
    np.testing.assert_array_equal(log.angles_rad, THOR_BEAM_ANGLES_RAD)
    assert (log.range_min_m, log.range_max_m) == (0.1, 30.0)


def test_load_thor_wraps_delta_yaw(tmp_path: Path) -> None:
    t = np.arange(3) * 0.025
    d = np.array([[0, 0, 0], [0, 0, 2 * np.pi - 0.5], [0, 0, 0.25]], dtype=float)
    lp = write_lidar_mat(tmp_path / "l.mat", t, np.ones((3, 1081)), d)
    jp = write_joint_mat(tmp_path / "j.mat", np.array([0.0, 0.05]), np.zeros((2, 2)))
    log = load_thor(lp, jp)
    np.testing.assert_allclose(log.odom_pose[:, 2], [0.0, -0.5, -0.25], atol=1e-15)
    assert log.info["delta_yaw_wrapped"] == 1 and log.name == "l"


def test_load_thor_joint_coverage(tmp_path: Path) -> None:
    t = 5.0 + 0.025 * np.arange(5)  # 5.0 … 5.1
    lp = write_lidar_mat(tmp_path / "l.mat", t, np.ones((5, 1081)), np.zeros((5, 3)))
    ang = np.array([[1.0, 2.0], [3.0, 4.0]])
    ok = write_joint_mat(tmp_path / "ok.mat", np.array([5.05, 5.06]), ang)  # 0.05 s short at the start
    log = load_thor(lp, ok)
    assert log.info["scans_joint_clamped"] == 4  # 5.0, 5.025 before; 5.075, 5.1 after
    np.testing.assert_array_equal(log.joints_rad[0], [1.0, 3.0])
    np.testing.assert_array_equal(log.joints_rad[-1], [2.0, 4.0])
    short = write_joint_mat(tmp_path / "short.mat", np.array([5.2, 5.3]), ang)
    with pytest.raises(ThorFormatError, match=r"l\.mat: lidar stamps .* not covered by the joint recording .*short\.mat"):
        load_thor(lp, short)
    with pytest.raises(ThorFormatError, match="not covered"):
        load_thor(lp, ok, tolerance_s=0.01)


def test_load_thor_needs_1081_beams(tmp_path: Path) -> None:
    t, r, d = _sample(3)
    scipy.io.savemat(tmp_path / "l.mat", {"lidar": _course_struct(t, r[:, :541], d)})
    jp = write_joint_mat(tmp_path / "j.mat", np.array([t[0], t[-1]]), np.zeros((2, 2)))
    with pytest.raises(ThorFormatError, match=r"l\.mat: lidar\.scan has 541 beams; THOR scans have 1081"):
        load_thor(tmp_path / "l.mat", jp)
