"""ROS1 bag reader: a small bag written here, truncation, and the real Freiburg bags."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from pfslam.errors import InputError
from pfslam.logs.carmen import flaser_angles, read_clf
from pfslam.logs.rosbag import read_bag, yaw_from_quaternion

T0 = 1_000_000_000  # seconds


def _write_bag(path: Path, scan_stamps_s: list[float], odom: list[tuple[float, float, float, float]], extra: int = 2,
               mount: tuple[float, float, float] | None = (0.04, -0.01, 0.1)) -> None:
    """A bag with /scan (4 beams), /odom ``(t, x, y, yaw)``, /tf_static (the mount) and ``extra`` /chatter messages."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]

    def header(t: float, frame: str) -> object:
        sec = int(np.floor(t))
        return Header(seq=0, stamp=Time(sec=sec, nanosec=int(round((t - sec) * 1e9))), frame_id=frame)

    def quat(yaw: float) -> object:
        return T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=np.sin(yaw / 2), w=np.cos(yaw / 2))

    P, V3 = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Vector3"]
    with Writer(path) as w:
        c_scan = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=store)
        c_odom = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        c_tf = w.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=store)
        c_chat = w.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        if mount is not None:
            tr = T["geometry_msgs/msg/TransformStamped"](
                header=header(T0, "base_link"), child_frame_id="laser",
                transform=T["geometry_msgs/msg/Transform"](translation=V3(x=mount[0], y=mount[1], z=0.0), rotation=quat(mount[2])),
            )
            msg = T["tf2_msgs/msg/TFMessage"](transforms=[tr])
            w.write(c_tf, T0 * 10**9, store.serialize_ros1(msg, c_tf.msgtype))
        events = [(t, "scan", i) for i, t in enumerate(scan_stamps_s)] + [(o[0], "odom", i) for i, o in enumerate(odom)]
        for t, kind, i in sorted(events):
            ns = int(round(t * 1e9))
            if kind == "scan":
                msg = T["sensor_msgs/msg/LaserScan"](
                    header=header(t, "laser"), angle_min=-np.pi / 2, angle_max=np.pi / 2, angle_increment=np.pi / 3,
                    time_increment=0.0, scan_time=0.0, range_min=0.1, range_max=80.0,
                    ranges=np.array([1.0, 2.0, 81.91, i], dtype=np.float32), intensities=np.zeros(0, np.float32),
                )
                w.write(c_scan, ns, store.serialize_ros1(msg, c_scan.msgtype))
            else:
                _, x, y, yaw = odom[i]
                pose = T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](position=P(x=x, y=y, z=0.0), orientation=quat(yaw)), covariance=np.zeros(36))
                twist = T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=V3(x=0.0, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0)),
                    covariance=np.zeros(36))
                msg = T["nav_msgs/msg/Odometry"](header=header(t, "odom"), child_frame_id="base_link", pose=pose, twist=twist)
                w.write(c_odom, ns, store.serialize_ros1(msg, c_odom.msgtype))
        for k in range(extra):
            w.write(c_chat, (T0 + k) * 10**9, store.serialize_ros1(T["std_msgs/msg/String"](data="hi"), c_chat.msgtype))


@pytest.fixture
def small_bag(tmp_path: Path) -> Path:
    path = tmp_path / "small.orig.bag"
    odom = [(T0 + 0.0, 0.0, 0.0, 3.0), (T0 + 1.0, 1.0, 2.0, -3.0), (T0 + 2.0, 3.0, 2.0, -2.0)]
    _write_bag(path, [T0 + 0.5, T0 + 1.25, T0 + 2.5], odom)
    return path


def test_yaw_from_quaternion() -> None:
    yaw = np.array([-3.0, -1.0, 0.0, 2.5])
    assert np.allclose(yaw_from_quaternion(0, 0, np.sin(yaw / 2), np.cos(yaw / 2)), yaw)


def test_small_bag(small_bag: Path) -> None:
    log = read_bag(small_bag)
    assert log.name == "small"
    assert np.allclose(log.stamps_s - T0, [0.5, 1.25, 2.5], atol=1e-6)
    assert np.allclose(log.angles_rad, [-np.pi / 2, -np.pi / 6, np.pi / 6, np.pi / 2], atol=1e-6)
    assert log.ranges_m.dtype == np.float32
    assert np.isnan(log.ranges_m[0, 3]) and log.ranges_m[1:, 3].tolist() == [1.0, 2.0]  # a zero range is invalid
    assert log.info["repairs"]["ranges_zero"] == 1
    assert log.range_max_m == 80.0 and abs(log.range_min_m - 0.1) < 1e-7
    # yaw 3 -> -3 is +0.283 rad through pi, then -3 -> -2 is +1.
    u = 2 * np.pi - 6.0
    expected = [[0.5, 1.0, 3.0 + u / 2], [1.5, 2.0, 3.0 + u + 0.25], [3.0, 2.0, 3.0 + u + 1.0]]
    assert np.allclose(log.odom_pose, expected, atol=1e-9)
    assert log.info["odom_clamped_scans"] == 1  # the last scan is 0.5 s after the last odometry
    assert log.info["skipped_topics"] == {"/chatter": 2}
    assert log.robot.mount_x_m == pytest.approx(0.04) and log.robot.mount_y_m == pytest.approx(-0.01)
    assert log.robot.mount_yaw_rad == pytest.approx(0.1)
    assert log.info["mount_source"].startswith("/tf_static")


def test_bag_angle_conventions(small_bag: Path) -> None:
    assert np.array_equal(read_bag(small_bag, angle_convention="degree").angles_rad, flaser_angles(4, "degree"))
    assert read_bag(small_bag, range_max_m=50.0).range_max_m == 50.0
    with pytest.raises(ValueError, match="angle_convention"):
        read_bag(small_bag, angle_convention="rad")


def test_bag_without_mount_and_missing_topic(tmp_path: Path) -> None:
    path = tmp_path / "nomount.bag"
    _write_bag(path, [T0 + 0.5], [(T0, 0.0, 0.0, 0.0), (T0 + 1.0, 1.0, 0.0, 0.0)], extra=0, mount=None)
    log = read_bag(path)
    assert (log.robot.mount_x_m, log.robot.mount_y_m, log.robot.mount_yaw_rad) == (0.0, 0.0, 0.0)
    assert "assumed 0" in log.info["mount_source"]
    assert log.info["skipped_topics"] == {"/chatter": 0}
    with pytest.raises(ValueError, match="no topic '/laser'"):
        read_bag(path, scan_topic="/laser")


@pytest.mark.parametrize("keep", [0.2, 0.6, 0.95])
def test_truncated_bag_is_read_to_its_cut_or_one_clear_error(small_bag: Path, tmp_path: Path, keep: float) -> None:
    data = small_bag.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: int(len(data) * keep)])
    try:
        log = read_bag(cut)
    except InputError as e:
        assert "cut.bag: cannot read the bag" in str(e) and "\n" not in str(e)
    else:
        assert len(log) <= 3 and any("cut.bag: the file is cut; read up to byte" in w for w in log.info["warnings"])


def test_not_a_bag(tmp_path: Path) -> None:
    path = tmp_path / "text.bag"
    path.write_text("hello\n")
    with pytest.raises(InputError, match="not a ROS 1 bag"):
        read_bag(path)


@pytest.mark.realdata
def test_truncated_real_bag_yields_what_is_whole(freiburg_dir: Path, tmp_path: Path) -> None:
    data = (freiburg_dir / "mit-csail.orig.bag").read_bytes()
    cut = tmp_path / "mit-csail.orig.bag"
    cut.write_bytes(data[: len(data) // 2])
    log = read_bag(cut)
    whole = read_bag(freiburg_dir / "mit-csail.orig.bag")
    assert 800 < len(log) < 1100  # the bag's messages are in time order: its first half of the scans
    assert np.array_equal(log.ranges_m, whole.ranges_m[: len(log)], equal_nan=True)
    assert log.info["repairs"]["scans_cut"] == 1
    assert any(w.startswith(f"{cut}: the file is cut; read up to byte") for w in log.info["warnings"])


@pytest.mark.realdata
def test_mit_csail_clf_and_bag_are_the_same_log(freiburg_dir: Path) -> None:
    clf = read_clf(freiburg_dir / "mit-csail.clf")
    bag = read_bag(freiburg_dir / "mit-csail.orig.bag")
    assert clf.name == bag.name == "mit-csail"
    assert len(clf) == len(bag) == 1988 and clf.ranges_m.shape == bag.ranges_m.shape == (1988, 361)
    assert np.max(np.abs(clf.stamps_s - bag.stamps_s)) < 1e-6
    assert np.array_equal(clf.ranges_m, bag.ranges_m, equal_nan=True)
    assert np.max(np.abs(clf.angles_rad - bag.angles_rad)) < 1e-6
    assert np.max(np.abs(clf.odom_pose[:, :2] - bag.odom_pose[:, :2])) < 1e-6
    assert np.max(np.abs(clf.odom_pose[:, 2] - bag.odom_pose[:, 2])) < 1e-9
    assert clf.range_max_m == bag.range_max_m == 80.0
    assert clf.range_min_m == pytest.approx(bag.range_min_m)
    assert clf.robot.mount_x_m == bag.robot.mount_x_m == 0.0
    # "no return" (81.91 m) is at or above range_max in both
    assert int(np.sum(bag.ranges_m >= bag.range_max_m)) == int(np.sum(clf.ranges_m >= clf.range_max_m)) == 23711


@pytest.mark.realdata
def test_fr079_bag(freiburg_dir: Path) -> None:
    log = read_bag(freiburg_dir / "fr079.orig.bag")
    assert log.ranges_m.shape == (4934, 360)
    assert log.robot.mount_x_m == pytest.approx(0.04) and log.robot.mount_yaw_rad == 0.0
    assert log.info["odom_clamped_scans"] == 1 and log.info["skipped_topics"] == {}
    assert log.duration_s == pytest.approx(1061, abs=1)
    assert np.all(np.abs(np.diff(log.odom_pose[:, 2])) < 1.0)  # yaw unwrapped


@pytest.mark.realdata
@pytest.mark.slow
def test_intel_bag_loads_fast(freiburg_dir: Path) -> None:
    t = time.perf_counter()
    log = read_bag(freiburg_dir / "intel.orig.bag")
    elapsed = time.perf_counter() - t
    assert log.ranges_m.shape == (13631, 180)
    assert log.duration_s == pytest.approx(2691, abs=1)
    assert log.info["odom_clamped_scans"] == 1
    assert elapsed < 15.0, f"Intel took {elapsed:.1f} s to load"


@pytest.mark.realdata
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_ros2_copies_of_mit_csail_are_the_same_log(freiburg_dir: Path, tmp_path: Path, storage: str) -> None:
    from rosbags.convert.converter import convert

    from pfslam.logs import open_log

    src = freiburg_dir / "mit-csail.orig.bag"
    folder = tmp_path / f"mit-csail.{storage}"
    convert([src], folder, storage, 9, None, "file", None, None, [], [], [], [])  # rosbags' ROS 2 writer
    ros1 = read_bag(src)
    storage_file = next(p for p in folder.iterdir() if p.suffix in (".mcap", ".db3"))
    for path in (folder, storage_file):  # the bag folder, or its storage file alone
        ros2 = open_log(path)
        assert ros2.info["format"] == "rosbag2" and ros2.name == "mit-csail"
        assert np.array_equal(ros2.stamps_s, ros1.stamps_s)
        assert np.array_equal(ros2.ranges_m, ros1.ranges_m, equal_nan=True)
        assert np.array_equal(ros2.angles_rad, ros1.angles_rad)
        assert np.array_equal(ros2.odom_pose, ros1.odom_pose)
        assert ros2.robot == ros1.robot and (ros2.range_min_m, ros2.range_max_m) == (ros1.range_min_m, ros1.range_max_m)
        assert ros2.info["repairs"] == ros1.info["repairs"]


@pytest.mark.realdata
def test_a_cut_mcap_bag_yields_its_whole_records(freiburg_dir: Path, tmp_path: Path) -> None:
    """A ROS 2 .mcap cut halfway (no footer, no summary) is read up to its last whole chunk, and says so."""
    from rosbags.convert.converter import convert

    from pfslam.logs import open_log

    src = freiburg_dir / "mit-csail.orig.bag"
    folder = tmp_path / "whole"
    convert([src], folder, "mcap", 9, None, "file", None, None, [], [], [], [])
    whole_file = next(folder.glob("*.mcap"))
    data = whole_file.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    whole, part = open_log(folder), open_log(cut)
    n = len(part)
    assert 0.3 * len(whole) < n < 0.6 * len(whole)
    assert part.info["repairs"]["scans_cut"] == 1
    assert f"of {len(data) // 2}" in part.info["repairs"]["stopped_at"]
    assert np.array_equal(part.stamps_s, whole.stamps_s[:n])
    assert np.array_equal(part.ranges_m, whole.ranges_m[:n], equal_nan=True)
    # odometry is whole up to the cut; the last few scans may be past the last whole odometry message
    assert np.array_equal(part.odom_pose[: n - 10], whole.odom_pose[: n - 10])


def test_a_cut_db3_bag_is_one_clear_error(tmp_path: Path) -> None:
    from pfslam.errors import InputError
    from pfslam.logs import open_log

    db3 = tmp_path / "cut.db3"
    db3.write_bytes(b"SQLite format 3\x00" + b"\x00" * 200)
    with pytest.raises(InputError, match=r"cut.db3: cannot read the ROS 2 bag \(truncated or corrupt\?\)"):
        open_log(db3)


def test_a_file_with_mcap_suffix_that_is_not_mcap(tmp_path: Path) -> None:
    from pfslam.errors import InputError
    from pfslam.logs import open_log

    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not an mcap file at all")
    with pytest.raises(InputError, match="x.mcap"):
        open_log(bad)


def _zstd_chunks(mcap: bytes) -> bytes:
    """The same MCAP data section with every chunk's records compressed by zstd (footer dropped: a cut file)."""
    import struct

    from backports import zstd

    out, pos = [mcap[:8]], 8
    while pos + 9 <= len(mcap):
        op, n = mcap[pos], struct.unpack_from("<Q", mcap, pos + 1)[0]
        content = mcap[pos + 9 : pos + 9 + n]
        if op == 0x06:
            head = content[:28]
            (clen,) = struct.unpack_from("<I", content, 28)
            q = 32 + clen
            (rlen,) = struct.unpack_from("<Q", content, q)
            packed = zstd.compress(content[q + 8 : q + 8 + rlen])
            content = head + struct.pack("<I", 4) + b"zstd" + struct.pack("<Q", len(packed)) + packed
        elif op in (0x07, 0x08, 0x0A, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F, 0x02):  # indexes, summary, footer: stale now
            pos += 9 + n
            continue
        out.append(bytes([op]) + struct.pack("<Q", len(content)) + content)
        pos += 9 + n
    return b"".join(out)


@pytest.mark.realdata
def test_a_cut_mcap_with_zstd_chunks(freiburg_dir: Path, tmp_path: Path) -> None:
    from rosbags.convert.converter import convert

    from pfslam.logs import open_log

    src = freiburg_dir / "mit-csail.orig.bag"
    convert([src], tmp_path / "whole", "mcap", 9, None, "file", None, None, [], [], [], [])
    whole = open_log(tmp_path / "whole")
    zipped = _zstd_chunks(next((tmp_path / "whole").glob("*.mcap")).read_bytes())
    (tmp_path / "z.mcap").write_bytes(zipped)
    part = open_log(tmp_path / "z.mcap")  # no footer: read record by record, every chunk whole
    assert np.array_equal(part.ranges_m, whole.ranges_m, equal_nan=True)
    assert np.array_equal(part.odom_pose, whole.odom_pose)
