"""CARMEN .clf reader: small hand-written logs with known answers, malformed input, and the real mit-csail.clf."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pfslam.errors import InputError
from pfslam.logs.carmen import flaser_angles, interpolate_odometry, read_clf


def flaser(ranges: list[float], odom: tuple[float, float, float], t: float) -> str:
    r = " ".join(f"{v:.2f}" for v in ranges)
    o = " ".join(f"{v:.6f}" for v in odom)
    return f"FLASER {len(ranges)} {r} {o} {o} {t:.6f} host {t - 100:.6f}"


def odom_line(x: float, y: float, yaw: float, t: float) -> str:
    return f"ODOM {x:.6f} {y:.6f} {yaw:.6f} 0.1 0.0 0.0 {t:.6f} host {t - 100:.6f}"


def rawlaser(ranges: list[float], t: float, start_rad: float = -np.pi / 2, step_rad: float | None = None) -> str:
    step = np.pi / (len(ranges) - 1) if step_rad is None else step_rad
    r = " ".join(f"{v:.2f}" for v in ranges)
    return f"RAWLASER1 0 {start_rad:.9f} {step * (len(ranges) - 1):.9f} {step:.9f} 80.0 0.01 0 {len(ranges)} {r} 0 {t:.6f} host {t - 100:.6f}"


def write(tmp_path: Path, lines: list[str], name: str = "tiny.clf") -> Path:
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def test_flaser_angles() -> None:
    assert np.allclose(np.rad2deg(flaser_angles(180, "degree")), np.arange(-90.0, 90.0))
    assert np.allclose(np.rad2deg(flaser_angles(180, "bag")), np.linspace(-90.0, 90.0, 180))
    assert np.allclose(np.rad2deg(flaser_angles(360, "degree")), np.arange(-90.0, 90.0, 0.5))
    assert np.array_equal(flaser_angles(361, "degree"), flaser_angles(361, "bag"))
    with pytest.raises(ValueError, match="angle_convention"):
        flaser_angles(180, "radian")


def test_interpolate_odometry_unwraps_and_clamps() -> None:
    t = [0.0, 1.0, 2.0]
    p = [[0.0, 0.0, 3.0], [1.0, 1.0, -3.0], [1.0, 3.0, -2.5]]
    out, before, after = interpolate_odometry(t, p, [-1.0, 0.25, 1.5, 3.0])
    u = 2 * np.pi - 6.0  # the turn from +3 to -3 rad through pi
    assert np.allclose(out, [[0, 0, 3.0], [0.25, 0.25, 3.0 + u / 4], [1.0, 2.0, 3.0 + u + 0.25], [1.0, 3.0, 3.0 + u + 0.5]])
    assert (before, after) == (1, 1)
    with pytest.raises(ValueError, match="increase strictly"):
        interpolate_odometry([0.0, 0.0], [[0, 0, 0], [1, 0, 0]], [0.0])


def test_flaser_with_odom_lines(tmp_path: Path) -> None:
    lines = [
        "# a comment",
        "PARAM robot_frontlaser_offset 0.05 host 0.0",
        "PARAM robot_length 0.6 host 0.0",
        odom_line(0.0, 0.0, 3.1, 10.0),
        flaser([1.0, 2.0, 81.91, 3.0], (9.0, 9.0, 9.0), 10.5),  # the line's own odometry is ignored here
        "SYNC 1 2 3",
        odom_line(2.0, 4.0, -3.1, 11.0),
        rawlaser([1.0, 2.0, 3.0], 10.9),
        flaser([1.5, 2.5, 3.5, 81.91], (9.0, 9.0, 9.0), 11.0),
        "SYNC 4 5 6",
        "",
    ]
    log = read_clf(write(tmp_path, lines))
    assert log.name == "tiny"
    assert log.stamps_s.tolist() == [10.5, 11.0]
    assert log.ranges_m.tolist() == [[1.0, 2.0, np.float32(81.91), 3.0], [1.5, 2.5, 3.5, np.float32(81.91)]]
    assert np.allclose(log.angles_rad, [-np.pi / 2, -np.pi / 6, np.pi / 6, np.pi / 2])
    u = 2 * np.pi - 6.2
    assert np.allclose(log.odom_pose, [[1.0, 2.0, 3.1 + u / 2], [2.0, 4.0, 3.1 + u]])
    assert log.robot.mount_x_m == 0.05
    assert (log.range_min_m, log.range_max_m) == (0.1, 80.0)
    assert log.info["skipped_messages"] == {"SYNC": 2} and log.info["unused_laser_lines"] == 1
    assert log.info["odometry_source"].startswith("ODOM")
    assert log.info["truncated_last_line"] == 0 and log.info["odom_clamped_scans"] == 0
    assert np.array_equal(read_clf(write(tmp_path, lines), angle_convention="degree").angles_rad, flaser_angles(4, "degree"))


def test_flaser_without_odom_uses_the_laser_odometry(tmp_path: Path) -> None:
    lines = [flaser([1.0, 2.0], (1.0, 2.0, 3.0), 5.0), flaser([1.0, 2.0], (1.5, 2.0, -3.0), 6.0)]
    log = read_clf(write(tmp_path, lines))
    assert np.allclose(log.odom_pose, [[1.0, 2.0, 3.0], [1.5, 2.0, 2 * np.pi - 3.0]])  # yaw unwrapped
    assert log.info["odometry_source"] == "odometry pose of the FLASER lines"


def test_robotlaser1(tmp_path: Path) -> None:
    # type start fov res maxrange acc remission n r1..r3 m e1 e2, laser pose, robot pose, tv rv fwd side turn, t host lt
    line = ("ROBOTLASER1 0 -1.0 2.0 1.0 50.0 0.01 0 3 1.0 2.0 60.0 2 7 8 "
            "1.1 2.0 0.5 1.0 2.0 0.5 0 0 0 0 0 20.000000 host 1.0")
    log = read_clf(write(tmp_path, [line, line.replace("20.000000", "21.000000")]))
    assert np.allclose(log.angles_rad, [-1.0, 0.0, 1.0])
    assert log.range_max_m == 50.0 and log.ranges_m[0].tolist() == [1.0, 2.0, 60.0]
    assert log.robot.mount_x_m == pytest.approx(0.1 * np.cos(0.5)) and log.robot.mount_y_m == pytest.approx(-0.1 * np.sin(0.5))
    assert np.allclose(log.odom_pose[0], [1.0, 2.0, 0.5])
    assert log.info["laser"] == "ROBOTLASER1"
    both = [line, flaser([1.0, 2.0], (1.0, 2.0, 3.0), 5.0), flaser([1.0, 2.0], (1.0, 2.0, 3.0), 6.0)]
    assert read_clf(write(tmp_path, both)).info["laser"] == "FLASER"
    assert read_clf(write(tmp_path, both), laser="ROBOTLASER1").info["unused_laser_lines"] == 2


def test_truncated_last_line_is_skipped_with_a_count(tmp_path: Path) -> None:
    good = [flaser([1.0, 2.0, 3.0], (0.0, 0.0, 0.0), float(t)) for t in range(3)]
    log = read_clf(write(tmp_path, good + [good[0][:30]]))
    assert len(log) == 3 and log.info["truncated_last_line"] == 1
    log = read_clf(write(tmp_path, good + ["FLASER"]))
    assert len(log) == 3 and log.info["truncated_last_line"] == 1
    log = read_clf(write(tmp_path, good + ["ODOM 1.0 2.0"]))
    assert log.info["truncated_last_line"] == 1


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (flaser([1.0, 2.0, 3.0], (0, 0, 0), 1.5)[:30], r"tiny\.clf:2: FLASER line has \d+ fields, expected 13"),
        (flaser([1.0, 2.0, 3.0], (0, 0, 0), 1.5).replace("2.00", "two"), r"tiny\.clf:2: FLASER field 2 is not a number: 'two'"),
        ("FLASER x 1 2", r"tiny\.clf:2: FLASER beam count \(field 1\) is not an integer"),
        ("RAWLASER1 0 -1.5 3.0 1.0 80 0.01 0 2 1.0 2.0 0 1.5", r"tiny\.clf:2: RAWLASER1 line has 12 fields, expected 14"),
        ("ODOM 1 2 3 4 5 6 7 host", r"tiny\.clf:2: ODOM line has 8 fields, expected 9"),
    ],
)
def test_malformed_lines_name_file_and_line(tmp_path: Path, bad: str, message: str) -> None:
    lines = [flaser([1.0, 2.0, 3.0], (0.0, 0.0, 0.0), 1.0), bad, flaser([1.0, 2.0, 3.0], (0.0, 0.0, 0.0), 2.0)]
    with pytest.raises(ValueError, match=message):
        read_clf(write(tmp_path, lines))


def test_no_laser_lines_and_bad_options(tmp_path: Path) -> None:
    path = write(tmp_path, ["# nothing", odom_line(0, 0, 0, 1.0)])
    with pytest.raises(ValueError, match="no FLASER lines"):
        read_clf(path)
    with pytest.raises(ValueError, match="laser must be one of"):
        read_clf(path, laser="LASER3")


@pytest.mark.realdata
def test_real_mit_csail_clf(freiburg_dir: Path) -> None:
    log = read_clf(freiburg_dir / "mit-csail.clf")
    assert log.ranges_m.shape == (1988, 361)
    assert log.duration_s == pytest.approx(424.0, abs=0.5)
    assert log.info["skipped_messages"] == {} and log.info["truncated_last_line"] == 0
    assert np.all(np.diff(log.stamps_s) > 0.2)  # no repeated or backward stamps in the real log
    no_return = log.ranges_m >= log.range_max_m
    assert np.all(log.ranges_m[no_return] == np.float32(81.91))
    assert float(log.ranges_m[~no_return].max()) < 52.0
    assert log.odom_pose[0].tolist() == [576.536523, 0.106594, -2.255213]


def test_rawlaser_lines_with_odom(tmp_path: Path) -> None:
    lines = [odom_line(0.0, 0.0, 0.0, 1.0), rawlaser([1.0, 2.0, 3.0], 1.5), rawlaser([2.0, 3.0, 4.0], 2.5),
             odom_line(1.0, 0.0, 0.0, 3.0)]
    log = read_clf(write(tmp_path, lines))
    assert log.info["laser"] == "RAWLASER" and log.stamps_s.tolist() == [1.5, 2.5]
    assert np.allclose(log.angles_rad, [-np.pi / 2, 0.0, np.pi / 2]) and log.range_max_m == 80.0
    assert np.allclose(log.odom_pose[:, 0], [0.25, 0.75])
    with pytest.raises(InputError, match="RAWLASER lines carry no odometry"):
        read_clf(write(tmp_path, lines[1:3]))


def test_scan_stamps_that_go_back_are_dropped_with_a_count(tmp_path: Path) -> None:
    lines = [flaser([1.0, 2.0, 3.0], (0, 0, 0), t) for t in (1.0, 2.0, 1.5, 2.0, 3.0)]
    log = read_clf(write(tmp_path, lines))
    assert log.stamps_s.tolist() == [1.0, 2.0, 3.0]
    assert log.info["repairs"]["scans_stamp_back"] == 2
    assert any("2 scans whose stamp does not follow" in w for w in log.info["warnings"])


def test_beam_count_varying_per_line_keeps_each_scans_angles(tmp_path: Path) -> None:
    lines = [flaser([1.0, 2.0, 3.0], (0, 0, 0), 1.0), flaser([1.0, 2.0], (0, 0, 0), 2.0)]
    log = read_clf(write(tmp_path, lines))
    assert log.per_scan_angles and log.angles_rad.shape == (2, 3)
    assert np.allclose(log.beam_angles(0), [-np.pi / 2, 0.0, np.pi / 2])
    assert np.allclose(log.beam_angles(1)[:2], [-np.pi / 2, np.pi / 2]) and np.isnan(log.beam_angles(1)[2])
    assert np.isnan(log.ranges_m[1, 2]) and log.info["repairs"]["ranges_nan"] == 0  # padding is no defect
    assert log.info["geometries"]["count"] == 2


def test_odometry_repairs_in_odom_lines(tmp_path: Path) -> None:
    lines = [odom_line(0.0, 0.0, 0.0, 1.0), odom_line(0.0, 0.0, 0.0, 1.0), odom_line(0.1, 0.0, 0.0, 2.0),
             flaser([1.0, 2.0, 3.0], (0, 0, 0), 2.5), odom_line(50.1, 0.0, 0.0, 2.1), odom_line(50.3, 0.0, 0.0, 3.0),
             flaser([1.0, 2.0, 3.0], (0, 0, 0), 2.9)]
    log = read_clf(write(tmp_path, lines))
    r = log.info["repairs"]
    assert (r["odom_repeated_stamps"], r["odom_jumps"]) == (1, 1)
    assert np.allclose(log.odom_pose[:, 0], [0.1 + 0.4 / 0.9 * 0.2, 0.1 + 0.8 / 0.9 * 0.2])  # the jump at 2.1 s removed


def test_range_repairs(tmp_path: Path) -> None:
    lines = [flaser([1.0, -1.0, 0.0, 3.0], (0, 0, 0), 1.0), flaser([1.0, 2.0, 81.91, 3.0], (0, 0, 0), 2.0)]
    log = read_clf(write(tmp_path, lines))
    r = log.info["repairs"]
    assert (r["ranges_negative"], r["ranges_zero"], r["ranges_no_return"]) == (1, 1, 1)
    assert np.isnan(log.ranges_m[0, 1:3]).all()


def test_millimetres_and_all_zero_ranges_are_errors(tmp_path: Path) -> None:
    mm = [flaser([1000.0, 2000.0, 3000.0], (0, 0, 0), t) for t in (1.0, 2.0)]
    with pytest.raises(InputError, match="look like millimetres"):
        read_clf(write(tmp_path, mm))
    zero = [flaser([0.0, 0.0, 0.0], (0, 0, 0), t) for t in (1.0, 2.0)]
    with pytest.raises(InputError, match="no range is a positive number"):
        read_clf(write(tmp_path, zero))
