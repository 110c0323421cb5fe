"""ROS1 bags (``sensor_msgs/LaserScan`` + ``nav_msgs/Odometry`` + tf), read into one :class:`~pfslam.logs.log.ScanLog`.

Read with the pure-Python ``rosbags`` package (no ROS install). Topics:

* ``/scan`` — ``sensor_msgs/LaserScan``: ``header.stamp`` is the scan stamp (for the Freiburg bags the
  CARMEN ``ipc_timestamp``, the stamps the benchmark relations use), ``ranges``, ``angle_min``,
  ``angle_increment``, ``range_min``, ``range_max``.
* ``/odom`` — ``nav_msgs/Odometry``: the pose (yaw from the quaternion) at ``header.stamp``, linearly
  interpolated at each scan stamp with the yaw unwrapped first
  (:func:`pfslam.logs.carmen.interpolate_odometry`). Scans outside the odometry span get the first / last
  odometry pose (clamped, counted in ``info["odom_clamped_scans"]``; in the Freiburg bags one scan of
  Intel and one of FR079, each within 10 ms of the span). Odometry messages out of stamp order are sorted
  (counted in ``info["odom_reordered"]``; none in the Freiburg bags); a repeated odometry stamp is an error.
  Scan stamps that do not increase strictly are an error naming the message.
* ``/tf_static`` (then ``/tf`` if needed) — ``tf2_msgs/TFMessage``: the transform from the odometry's
  child frame (``base_link``) to the scan's frame (``laser``) gives the mount of the
  :class:`~pfslam.robot.PlanarLaser` (FR079: x = 0.04 m); absent, the mount is 0 and
  ``info["mount_source"]`` says so. ``TFMessage`` is not in rosbags' built-in ROS1 store: every message
  type missing from it is registered from the definition in the bag's connection record.

Other topics are not read; their message counts go to ``info["skipped_topics"]``. A bag that cannot be
read to its end (truncated, corrupt chunk) raises ``ValueError`` naming the file.

"No return": the Freiburg bags store ``range_max = 80`` m and write no-return beams as 81.91 or 81.83 m, so
the stored ``range_max`` is the :class:`ScanLog` limit (readings ``>=`` it are "no return").
(MIT Killian writes no return as about 51.1 m; pass ``range_max_m=51.0`` to treat it so.)
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..robot import PlanarLaser
from .carmen import ANGLE_CONVENTIONS, flaser_angles, interpolate_odometry
from .log import ScanLog

F64 = NDArray[np.float64]

TF_TOPICS = ("/tf_static", "/tf")


def yaw_from_quaternion(x: Any, y: Any, z: Any, w: Any) -> F64:
    """Yaw (rotation about z), radians, of unit quaternions ``(x, y, z, w)``; arrays broadcast.

    >>> float(np.round(yaw_from_quaternion(0.0, 0.0, np.sin(0.5), np.cos(0.5)), 12))
    1.0
    """
    x, y, z, w = (np.asarray(v, dtype=np.float64) for v in (x, y, z, w))
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _stamp_s(stamp: Any) -> float:
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def read_bag(
    path: str | os.PathLike[str],
    scan_topic: str = "/scan",
    odom_topic: str = "/odom",
    angle_convention: str | None = None,
    range_max_m: float | None = None,
    name: str | None = None,
) -> ScanLog:
    """Read a ROS1 bag of planar laser scans and wheel odometry.

    Parameters
    ----------
    path : path-like
    scan_topic, odom_topic : str
    angle_convention : {"bag", "degree"} or None
        ``None`` (default) keeps the angles the bag stores (``angle_min + i·angle_increment``);
        ``"bag"`` / ``"degree"`` recompute them as for a CARMEN FLASER line
        (:func:`pfslam.logs.carmen.flaser_angles`), to compare the two readings of the old logs.
    range_max_m : float, optional
        Override the stored ``range_max`` (readings ``>=`` it are "no return").
    name : str, optional
        Default: the file name up to its first dot (``intel`` for ``intel.orig.bag``).

    Returns
    -------
    ScanLog
        ``info`` holds ``skipped_topics`` (topic -> message count), ``odom_clamped_scans``,
        ``mount_source``, ``angle_convention``, ``frames``.
    """
    from rosbags.rosbag1 import Reader, ReaderError

    path = Path(path)
    if angle_convention is not None and angle_convention not in ANGLE_CONVENTIONS:
        raise ValueError(f"angle_convention must be one of {ANGLE_CONVENTIONS} or None, got {angle_convention!r}")
    try:
        with Reader(path) as reader:
            return _read(reader, path, scan_topic, odom_topic, angle_convention, range_max_m, name)
    except ReaderError as e:
        raise ValueError(f"{path}: cannot read the bag (truncated or corrupt?): {e}") from e
    except (struct.error, EOFError, OSError, IndexError, KeyError, TypeError) as e:
        if isinstance(e, FileNotFoundError):
            raise
        raise ValueError(f"{path}: cannot read the bag (truncated or corrupt?): {type(e).__name__}: {e}") from e


def _typestore_for(connections: list[Any]) -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    missing: dict[str, Any] = {}
    for c in connections:
        if c.msgtype not in store.types and c.msgtype not in missing:
            missing.update(get_types_from_msg(c.msgdef.data, c.msgtype))
    if missing:
        store.register(missing)
    return store


def _read(
    reader: Any,
    path: Path,
    scan_topic: str,
    odom_topic: str,
    angle_convention: str | None,
    range_max_m: float | None,
    name: str | None,
) -> ScanLog:
    conns = list(reader.connections)
    topics = {c.topic for c in conns}
    for needed in (scan_topic, odom_topic):
        if needed not in topics:
            raise ValueError(f"{path}: no topic {needed!r} (topics: {sorted(topics)})")
    wanted = {scan_topic, odom_topic, *TF_TOPICS}
    skipped: dict[str, int] = {}
    for c in conns:
        if c.topic not in wanted:
            skipped[c.topic] = skipped.get(c.topic, 0) + c.msgcount
    store = _typestore_for([c for c in conns if c.topic in wanted])
    deserialize = store.deserialize_ros1

    # Scans and odometry in one pass over their connections.
    read_conns = [c for c in conns if c.topic in (scan_topic, odom_topic)]
    scan_stamps: list[float] = []
    scan_ranges: list[NDArray[np.float32]] = []
    scan_geom: list[tuple[float, float, float, float]] = []
    odom_rows: list[tuple[float, float, float, float, float, float, float]] = []
    laser_frame = base_frame = None
    for c, _t, raw in reader.messages(connections=read_conns):
        m = deserialize(raw, c.msgtype)
        if c.topic == scan_topic:
            scan_stamps.append(_stamp_s(m.header.stamp))
            scan_ranges.append(m.ranges)
            scan_geom.append((m.angle_min, m.angle_increment, m.range_min, m.range_max))
            laser_frame = m.header.frame_id
        else:
            p, q = m.pose.pose.position, m.pose.pose.orientation
            odom_rows.append((_stamp_s(m.header.stamp), p.x, p.y, q.x, q.y, q.z, q.w))
            base_frame = m.child_frame_id
    if not scan_stamps:
        raise ValueError(f"{path}: topic {scan_topic!r} has no messages")
    if not odom_rows:
        raise ValueError(f"{path}: topic {odom_topic!r} has no messages")

    widths = {len(r) for r in scan_ranges}
    if len(widths) > 1:
        bad = next(i for i, r in enumerate(scan_ranges) if len(r) != len(scan_ranges[0]))
        raise ValueError(f"{path}: {scan_topic} message {bad} has {len(scan_ranges[bad])} beams, the first has {len(scan_ranges[0])}")
    ranges = np.stack(scan_ranges).astype(np.float32, copy=False)
    stamps = np.asarray(scan_stamps, dtype=np.float64)
    if len(stamps) > 1 and not np.all(np.diff(stamps) > 0):
        k = int(np.flatnonzero(np.diff(stamps) <= 0)[0])
        raise ValueError(
            f"{path}: {scan_topic} message {k + 1} has stamp {float(stamps[k + 1])!r}, not after {float(stamps[k])!r}; "
            "scan stamps must increase strictly"
        )
    geom = np.asarray(scan_geom, dtype=np.float64)
    if not np.all(geom == geom[0]):
        bad = int(np.flatnonzero(np.any(geom != geom[0], axis=1))[0])
        raise ValueError(f"{path}: {scan_topic} message {bad} changes angle_min/angle_increment/range_min/range_max")
    angle_min, angle_inc, rmin, rmax = (float(v) for v in geom[0])
    n = ranges.shape[1]
    if angle_convention is None:
        angles = angle_min + angle_inc * np.arange(n, dtype=np.float64)
    else:
        angles = flaser_angles(n, angle_convention)
    if range_max_m is not None:
        rmax = float(range_max_m)

    o = np.asarray(odom_rows, dtype=np.float64)
    order = np.argsort(o[:, 0], kind="stable")
    o = o[order]
    if len(o) > 1 and not np.all(np.diff(o[:, 0]) > 0):
        raise ValueError(f"{path}: {odom_topic} has repeated time stamps")
    yaw = yaw_from_quaternion(o[:, 3], o[:, 4], o[:, 5], o[:, 6])
    odom_pose, before, after = interpolate_odometry(o[:, 0], np.stack([o[:, 1], o[:, 2], yaw], axis=-1), stamps)

    mount, mount_source = _mount(reader, conns, deserialize, base_frame, laser_frame)
    info = {
        "format": "rosbag1",
        "angle_convention": "as stored" if angle_convention is None else angle_convention,
        "skipped_topics": dict(sorted(skipped.items())),
        "odom_clamped_scans": before + after,
        "odom_reordered": int(np.sum(order != np.arange(len(order)))),
        "mount_source": mount_source,
        "frames": {"base": base_frame, "laser": laser_frame},
    }
    return ScanLog(
        stamps_s=stamps,
        ranges_m=ranges,
        angles_rad=angles,
        odom_pose=odom_pose,
        range_min_m=rmin,
        range_max_m=rmax,
        robot=PlanarLaser(mount_x_m=mount[0], mount_y_m=mount[1], mount_yaw_rad=mount[2]),
        name=path.name.split(".")[0] if name is None else name,
        info=info,
    )


def _mount(
    reader: Any, conns: list[Any], deserialize: Any, base_frame: str | None, laser_frame: str | None
) -> tuple[tuple[float, float, float], str]:
    """``(x_m, y_m, yaw_rad)`` of ``base_frame -> laser_frame`` from /tf_static, else /tf; else zeros."""
    if base_frame is None or laser_frame is None:
        return (0.0, 0.0, 0.0), "no frame names; mount assumed 0"
    for topic in TF_TOPICS:
        tf_conns = [c for c in conns if c.topic == topic]
        if not tf_conns:
            continue
        for c, _t, raw in reader.messages(connections=tf_conns):
            for tr in deserialize(raw, c.msgtype).transforms:
                if tr.header.frame_id.lstrip("/") == base_frame.lstrip("/") and tr.child_frame_id.lstrip("/") == laser_frame.lstrip("/"):
                    t, q = tr.transform.translation, tr.transform.rotation
                    yaw = float(yaw_from_quaternion(q.x, q.y, q.z, q.w))
                    return (float(t.x), float(t.y), yaw), f"{topic} {base_frame} -> {laser_frame}"
    return (0.0, 0.0, 0.0), f"no {base_frame} -> {laser_frame} transform; mount assumed 0"
