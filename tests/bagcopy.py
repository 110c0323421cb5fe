"""Copies of the shared logs re-written in the test: a log as a ROS 1 or ROS 2 bag (rosbags' writers).

``write_bag(log, path)`` writes ``/scan`` (one LaserScan a scan, each with its own ``angle_min`` and
beam count), ``/odom`` (the log's odometry at the scan stamps) and ``/tf_static`` (the mount), with
``edit`` hooks to corrupt what is written; ``interlaced(log)`` is the log as an interlaced laser would
have recorded it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from pfslam.logs.log import ScanLog


def _store(ros2: bool) -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
    if not ros2:
        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    return store


def write_bag(
    log: ScanLog,
    path: Path,
    storage: str = "ros1",
    odom: tuple[np.ndarray, np.ndarray] | None = None,
    scan_stamps_s: np.ndarray | None = None,
    range_max_m: float | None = None,
    angle_scale: tuple[float, float] = (1.0, 1.0),
    tf_odometry: bool = False,
    scan_topic: str = "/scan",
    odom_write_s: np.ndarray | None = None,
) -> Path:
    """Write ``log`` as a bag: ``storage`` is ``"ros1"`` (a ``.bag``), ``"db3"`` or ``"mcap"`` (ROS 2 folders).

    ``odom`` = ``(stamps (M,), poses (M, 3))`` replaces the odometry (default: the log's at its scan
    stamps); ``scan_stamps_s`` replaces the scan stamps; ``range_max_m`` the stored range_max;
    ``angle_scale`` multiplies angle_min and angle_increment (180/π writes degrees); ``tf_odometry``
    writes the odometry as ``/tf odom -> base_link`` instead of ``/odom``.
    """
    ros2 = storage != "ros1"
    store = _store(ros2)
    T = store.types
    Time = T["builtin_interfaces/msg/Time"]
    serialize = store.serialize_cdr if ros2 else store.serialize_ros1

    def header(t: float, frame: str) -> Any:
        sec = int(np.floor(t))
        stamp = Time(sec=sec, nanosec=min(int(round((t - sec) * 1e9)), 999_999_999))
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame) if ros2 else T["std_msgs/msg/Header"](
            seq=0, stamp=stamp, frame_id=frame)

    def quat(yaw: float) -> Any:
        return T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=float(np.sin(yaw / 2)), w=float(np.cos(yaw / 2)))

    V3 = T["geometry_msgs/msg/Vector3"]

    def transform(t: float, parent: str, child: str, x: float, y: float, yaw: float) -> Any:
        return T["geometry_msgs/msg/TransformStamped"](
            header=header(t, parent), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](translation=V3(x=x, y=y, z=0.0), rotation=quat(yaw)))

    if ros2:
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        writer: Any = Writer(path, version=9, storage_plugin=plugin)
    else:
        from rosbags.rosbag1 import Writer as Writer1

        writer = Writer1(path)
        writer.chunk_threshold = 64 * 1024  # small chunks, bz2 as in the Freiburg bags: a cut copy keeps most
        writer.set_compression(Writer1.CompressionFormat.BZ2)
    stamps = log.stamps_s if scan_stamps_s is None else np.asarray(scan_stamps_s)
    o_t, o_p = (log.stamps_s, log.odom_pose) if odom is None else odom
    rmax = log.range_max_m if range_max_m is None else range_max_m
    with writer as w:
        c_scan = w.add_connection(scan_topic, "sensor_msgs/msg/LaserScan", typestore=store)
        c_odom = None if tf_odometry else w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        c_static = w.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=store)
        c_tf = w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=store) if tf_odometry else None
        t0 = float(min(stamps[0], o_t[0]))
        r = log.robot
        msg = T["tf2_msgs/msg/TFMessage"](transforms=[transform(t0, "base_link", "laser", r.mount_x_m, r.mount_y_m, r.mount_yaw_rad)])
        w.write(c_static, int(t0 * 1e9), serialize(msg, c_static.msgtype))
        o_w = o_t if odom_write_s is None else np.asarray(odom_write_s)
        events = sorted([(float(t), 0, i) for i, t in enumerate(stamps)] + [(float(t), 1, i) for i, t in enumerate(o_w)])
        for tw, kind, i in events:
            ns = int(round(tw * 1e9))
            t = float(stamps[i]) if kind == 0 else float(o_t[i])
            if kind == 0:
                a = log.beam_angles(i)
                n = int(np.sum(np.isfinite(a)))
                inc = float(a[1] - a[0])
                msg = T["sensor_msgs/msg/LaserScan"](
                    header=header(t, "laser"), angle_min=float(a[0]) * angle_scale[0],
                    angle_max=float(a[n - 1]) * angle_scale[0], angle_increment=inc * angle_scale[1], time_increment=0.0,
                    scan_time=0.0, range_min=log.range_min_m, range_max=rmax,
                    ranges=np.asarray(log.ranges_m[i, :n], dtype=np.float32), intensities=np.zeros(0, np.float32),
                )  # fmt: skip
                w.write(c_scan, ns, serialize(msg, c_scan.msgtype))
            elif c_tf is not None:
                x, y, yaw = (float(v) for v in o_p[i])
                msg = T["tf2_msgs/msg/TFMessage"](transforms=[transform(t, "odom", "base_link", x, y, yaw)])
                w.write(c_tf, ns, serialize(msg, c_tf.msgtype))
            else:
                assert c_odom is not None
                x, y, yaw = (float(v) for v in o_p[i])
                pose = T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                                                     orientation=quat(yaw)), covariance=np.zeros(36))  # fmt: skip
                twist = T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=V3(x=0.0, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0)),
                    covariance=np.zeros(36))  # fmt: skip
                msg = T["nav_msgs/msg/Odometry"](header=header(t, "odom"), child_frame_id="base_link", pose=pose, twist=twist)
                w.write(c_odom, ns, serialize(msg, c_odom.msgtype))
    return path


def interlaced(log: ScanLog, shift_beams: float = 0.25, first: int = 1) -> ScanLog:
    """``log`` as an interlaced laser would record it: every other scan ``shift_beams`` of a beam on, one beam fewer.

    The scans ``first, first + 2, ...`` have their beams at ``angle + shift_beams * increment``
    (``B - 1`` of them); their ranges are interpolated between the two neighbouring beams where both
    are valid and within 0.1 m of each other, else the nearer beam's range is kept.
    """
    from dataclasses import replace

    a = np.asarray(log.angles_rad, dtype=np.float64)
    assert a.ndim == 1 and 0.0 <= shift_beams < 1.0
    k, b = log.ranges_m.shape
    inc = float(a[1] - a[0])
    ranges = log.ranges_m.copy()
    angles = np.tile(a, (k, 1))
    rows = np.arange(first, k, 2)
    r0, r1 = log.ranges_m[rows, :-1].astype(np.float64), log.ranges_m[rows, 1:].astype(np.float64)
    ok = (r0 < log.range_max_m) & (r1 < log.range_max_m) & (np.abs(r1 - r0) < 0.1)
    near = r0 if shift_beams <= 0.5 else r1
    ranges[rows, :-1] = np.where(ok, (1 - shift_beams) * r0 + shift_beams * r1, near).astype(np.float32)
    ranges[rows, -1] = np.nan
    angles[rows, :-1] = a[:-1] + shift_beams * inc
    angles[rows, -1] = np.nan
    return replace(log, ranges_m=ranges, angles_rad=angles)
