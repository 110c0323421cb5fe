"""ROS 1 bags and ROS 2 bags (``.db3``, ``.mcap``) of a planar laser, read into one :class:`~pfslam.logs.log.ScanLog`.

Read with the pure-Python ``rosbags`` package (no ROS install): ROS 1 ``.bag`` files, and ROS 2 bags as
their folder (holding ``metadata.yaml``) or as a single ``.db3`` / ``.mcap`` storage file. Topics:

* the scans — ``sensor_msgs/LaserScan``, found by type when the bag has one such topic (``scan_topic``
  otherwise): ``header.stamp`` is the scan stamp (for the Freiburg bags the CARMEN ``ipc_timestamp``,
  the stamps the benchmark relations use), ``ranges``, ``angle_min``, ``angle_increment``,
  ``range_min``, ``range_max``. Scans may differ in ``angle_min`` and beam count (an interlaced laser):
  the log then keeps every scan's angles (``ScanLog.angles_rad`` of shape ``(K, B)``).
* the odometry — ``nav_msgs/Odometry``, found by type (``odom_topic`` otherwise): the pose (yaw from the
  quaternion) at ``header.stamp``, linearly interpolated at each scan stamp with the yaw unwrapped first
  (:func:`pfslam.logs.carmen.interpolate_odometry`). Without an Odometry topic, the ``/tf`` transform
  from the odometry frame to the robot's base frame (the parent of the laser frame) is used.
* ``/tf_static`` (then ``/tf``) — ``tf2_msgs/TFMessage``: the transform from the odometry's child frame
  (``base_link``) to the scan's frame (``laser``) gives the mount of the
  :class:`~pfslam.robot.PlanarLaser` (FR079: x = 0.04 m); absent, the mount is 0 and
  ``info["mount_source"]`` says so. ``TFMessage`` is not in rosbags' built-in ROS 1 store: every message
  type missing from it is registered from the definition in the bag's connection record.

Repairs (:mod:`pfslam.logs.repair`, counted in ``info["repairs"]``, one sentence each in
``info["warnings"]``): odometry out of order, repeated or jumping; scans outside the odometry's span
(clamped, also ``info["odom_clamped_scans"]``; in the Freiburg bags one scan of Intel and one of FR079,
each within 10 ms of the span); scan stamps that go back (dropped) and stamp gaps; NaN, infinite,
negative and zero ranges; a missing, zero or infinite ``range_max`` (inferred). Ranges that look like
millimetres, angles that look like degrees and a zero angle step are errors
(:class:`~pfslam.errors.InputError`).

A ROS 1 bag cut short (a recording that was not closed, a partial download) has no index: its records
are read in file order up to the last whole chunk, and ``info["warnings"]`` says where it stopped; when
nothing usable is left it is one clear error. A ROS 2 ``.mcap`` cut short has no footer: its records are
read the same way (:mod:`pfslam.logs.mcap_records`). A cut ``.db3`` is one clear error: SQLite refuses
to open a database whose pages are missing, so no part of it can be trusted. Other topics are not read; their message counts go to
``info["skipped_topics"]``.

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

from ..errors import InputError
from ..robot import PlanarLaser
from .carmen import ANGLE_CONVENTIONS, flaser_angles, interpolate_odometry
from .log import ScanLog
from .mcap_records import McapRecords
from .repair import (
    check_beam_angles,
    check_ranges_units,
    note,
    note_odometry_span,
    repair_odometry,
    repair_ranges,
    repair_scan_stamps,
    stack_beams,
)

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


SCAN_TYPE = "sensor_msgs/msg/LaserScan"
ODOM_TYPE = "nav_msgs/msg/Odometry"
ROS2_SUFFIXES = (".db3", ".mcap")


def is_ros2(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a ROS 2 bag: a ``.db3`` / ``.mcap`` file or a folder with ``metadata.yaml``."""
    p = Path(path)
    return p.suffix.lower() in ROS2_SUFFIXES or (p.is_dir() and (p / "metadata.yaml").exists())


def read_bag(
    path: str | os.PathLike[str],
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    angle_convention: str | None = None,
    range_max_m: float | None = None,
    name: str | None = None,
) -> ScanLog:
    """Read a ROS 1 or ROS 2 bag of planar laser scans and wheel odometry.

    Parameters
    ----------
    path : path-like
        A ROS 1 ``.bag``; a ROS 2 bag folder, or its ``.db3`` / ``.mcap`` file.
    scan_topic, odom_topic : str, optional
        Needed only when the bag has more than one ``LaserScan`` / ``Odometry`` topic. Without an
        Odometry topic the odometry comes from ``/tf``.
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
        ``info`` holds ``format``, ``topics``, ``skipped_topics`` (topic -> message count),
        ``odom_clamped_scans``, ``odom_reordered``, ``mount_source``, ``angle_convention``, ``frames``,
        ``geometries`` (distinct ``(angle_min, angle_increment, beams)``), ``repairs`` and ``warnings``.

    Raises
    ------
    InputError
        A file that is not a bag, a missing topic, nothing usable left after a cut, wrong units.
    """
    path = Path(path)
    if angle_convention is not None and angle_convention not in ANGLE_CONVENTIONS:
        raise InputError(f"angle_convention must be one of {ANGLE_CONVENTIONS} or None, got {angle_convention!r}")
    if not path.exists():
        raise InputError(f"{path}: no such file")
    options = (scan_topic, odom_topic, angle_convention, range_max_m, name)
    if is_ros2(path):
        return _read_ros2(path, *options)
    return _read_ros1(path, *options)


_READ_ERRORS = (struct.error, EOFError, OSError, IndexError, KeyError, TypeError, ValueError, AssertionError)


def _read_ros1(path: Path, *options: Any) -> ScanLog:
    from rosbags.rosbag1 import Reader, ReaderError

    reader = Reader(path)
    try:
        reader.open()
    except (ReaderError, *_READ_ERRORS) as e:  # no index (cut short) or a corrupt header: read what is whole
        first_error = f"{type(e).__name__}: {e}"
        recovered = _Ros1Records(path)
        store = _typestore_for(recovered.connections)
        stop = recovered.stopped_at or f"the end ({first_error})"
        return _read(recovered, path, store.deserialize_ros1, store, "rosbag1", stop, *options)
    try:
        store = _typestore_for(list(reader.connections))
        return _read(_Messages(reader), path, store.deserialize_ros1, store, "rosbag1", None, *options)
    finally:
        reader.close()


def _read_ros2(path: Path, *options: Any) -> ScanLog:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    try:
        reader = Reader(path)
        reader.open()
    except Exception as e:  # rosbags, sqlite3 and mcap raise their own errors for a cut or corrupt file
        if isinstance(e, FileNotFoundError):
            raise InputError(f"{path}: no such file") from e
        first_error = f"{type(e).__name__}: {e}"
        mcap = _mcap_file(path)
        if mcap is None:  # a cut .db3: SQLite cannot open it at all, so nothing of it is readable
            raise InputError(f"{path}: cannot read the ROS 2 bag (truncated or corrupt?): {first_error}") from e
        recovered = McapRecords(mcap)  # an .mcap cut short: read its whole records in file order
        _register_schemas(store, recovered.connections)
        stop = recovered.stopped_at or f"the end ({first_error})"
        return _read(recovered, path, store.deserialize_cdr, store, "rosbag2", stop, *options)
    try:
        _register_schemas(store, reader.connections)
        return _read(_Messages(reader, (Exception,)), path, store.deserialize_cdr, store, "rosbag2", None, *options)
    finally:
        reader.close()


def _mcap_file(path: Path) -> Path | None:
    """The ``.mcap`` storage file of a ROS 2 bag (the file itself, or the one in its folder), if any."""
    if path.is_file():
        return path if path.suffix == ".mcap" else None
    files = sorted(path.glob("*.mcap")) if path.is_dir() else []
    return files[0] if len(files) == 1 else None


def _register_schemas(store: Any, connections: list[Any]) -> None:
    """Register the message definitions (``.msg`` text) that a bag carries and ``store`` lacks."""
    from rosbags.typesys import get_types_from_msg

    missing: dict[str, Any] = {}
    for c in connections:
        if c.msgtype not in store.types and c.msgdef.data and c.msgdef.format.name == "MSG":
            missing.update(get_types_from_msg(c.msgdef.data, c.msgtype))
    if missing:
        store.register(missing)


class _Messages:
    """A rosbags reader seen as connections and messages; a failure while reading ends the messages."""

    def __init__(self, reader: Any, errors: tuple[type[BaseException], ...] = _READ_ERRORS) -> None:
        self.reader = reader
        self.errors = errors
        self.connections = list(reader.connections)
        self.stopped_at: str | None = None

    def messages(self, connections: list[Any]) -> Any:
        n = 0
        try:
            for item in self.reader.messages(connections=connections):
                yield item
                n += 1
        except self.errors as e:
            self.stopped_at = f"message {n} ({type(e).__name__}: {e})"


class _Msgdef:
    def __init__(self, data: str) -> None:
        self.data = data


class _Connection:
    def __init__(self, cid: int, topic: str, msgtype: str, msgdef: str) -> None:
        self.id, self.topic, self.msgtype, self.msgdef, self.msgcount = cid, topic, msgtype, _Msgdef(msgdef), 0


def _fields(header: bytes) -> dict[str, bytes]:
    out: dict[str, bytes] = {}
    i = 0
    while i + 4 <= len(header):
        (n,) = struct.unpack_from("<I", header, i)
        name, _, value = header[i + 4 : i + 4 + n].partition(b"=")
        out[name.decode("ascii", "replace")] = value
        i += 4 + n
    return out


def _records(data: bytes | memoryview, pos: int) -> Any:
    """``(start, header fields, data)`` of each whole record from ``pos``; stops at a cut one."""
    size = len(data)
    while pos + 4 <= size:
        (hlen,) = struct.unpack_from("<I", data, pos)
        if pos + 8 + hlen > size:
            return
        header = bytes(data[pos + 4 : pos + 4 + hlen])
        (dlen,) = struct.unpack_from("<I", data, pos + 4 + hlen)
        start = pos + 8 + hlen
        if start + dlen > size:
            return
        yield pos, _fields(header), data[start : start + dlen]
        pos = start + dlen


class _Ros1Records:
    """The whole records of a ROS 1 bag read in file order, for a bag whose index is missing (cut short).

    ``connections`` are connection records seen (in chunks or after them), ``stopped_at`` says where
    the whole records end (``None`` when the file ends on a whole record).
    """

    MAGIC = b"#ROSBAG V2.0\n"

    def __init__(self, path: Path) -> None:
        import bz2

        data = path.read_bytes()
        if not data.startswith(self.MAGIC):
            raise InputError(f"{path}: not a ROS 1 bag (no '#ROSBAG V2.0' header)")
        self.by_id: dict[int, _Connection] = {}
        self.msgs: list[tuple[int, int, bytes]] = []
        self.stopped_at: str | None = None
        pos = end = len(self.MAGIC)
        for pos, h, d in _records(data, len(self.MAGIC)):
            end = pos + 8 + len(d) + sum(4 + len(k) + 1 + len(v) for k, v in h.items())
            op = h.get("op", b"\x00")[0]
            if op == 0x05:
                comp = h.get("compression", b"none").decode()
                try:
                    if comp == "bz2":
                        inner: bytes | memoryview = bz2.decompress(d)
                    elif comp == "lz4":
                        import lz4.frame

                        inner = lz4.frame.decompress(bytes(d))
                    else:
                        inner = d
                except (OSError, ValueError, RuntimeError) as e:
                    self.stopped_at = f"byte {pos} of {len(data)} (a corrupt chunk: {e})"
                    return
                for _p, hh, dd in _records(inner, 0):
                    self._record(hh, dd)
            else:
                self._record(h, d)
        if end < len(data):
            self.stopped_at = f"byte {end} of {len(data)} (the last {len(data) - end} bytes are a cut record)"
        if not self.by_id:
            raise InputError(f"{path}: cannot read the bag (truncated or corrupt?): no whole connection record")

    def _record(self, h: dict[str, bytes], d: bytes | memoryview) -> None:
        op = h.get("op", b"\x00")[0]
        if op == 0x07:
            (cid,) = struct.unpack("<I", h["conn"])
            if cid not in self.by_id:
                f = _fields(bytes(d))
                pkg, _, msg = f["type"].decode().partition("/")
                self.by_id[cid] = _Connection(cid, h["topic"].decode(), f"{pkg}/msg/{msg}",
                                              f.get("message_definition", b"").decode())  # fmt: skip
        elif op == 0x02:
            (cid,) = struct.unpack("<I", h["conn"])
            sec, nsec = struct.unpack("<II", h["time"])
            self.msgs.append((cid, sec * 10**9 + nsec, bytes(d)))
            if cid in self.by_id:
                self.by_id[cid].msgcount += 1

    @property
    def connections(self) -> list[_Connection]:
        return list(self.by_id.values())

    def messages(self, connections: list[Any]) -> Any:
        ids = {c.id for c in connections}
        for cid, t, raw in self.msgs:
            if cid in ids:
                yield self.by_id[cid], t, raw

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


def _pick_topic(conns: list[Any], given: str | None, msgtype: str, option: str, path: Path) -> str | None:
    """The topic named by ``given``, else the one topic of ``msgtype`` (``None`` if there is none)."""
    topics = sorted({c.topic for c in conns})
    if given is not None:
        if given not in topics:
            raise InputError(f"{path}: no topic {given!r} (topics: {topics})")
        return given
    of_type = sorted({c.topic for c in conns if c.msgtype == msgtype})
    if len(of_type) > 1:
        raise InputError(f"{path}: topics {of_type} are all {msgtype.replace('/msg/', '/')}; choose one with {option}")
    return of_type[0] if of_type else None


def _read(
    reader: Any,
    path: Path,
    deserialize: Any,
    store: Any,
    fmt: str,
    stopped_at: str | None,
    scan_topic: str | None,
    odom_topic: str | None,
    angle_convention: str | None,
    range_max_m: float | None,
    name: str | None,
) -> ScanLog:
    conns = list(reader.connections)
    scan_topic = _pick_topic(conns, scan_topic, SCAN_TYPE, "--scan-topic", path)
    if scan_topic is None:
        raise InputError(f"{path}: no sensor_msgs/LaserScan topic (topics: {sorted({c.topic for c in conns})})")
    odom_topic = _pick_topic(conns, odom_topic, ODOM_TYPE, "--odom-topic", path)
    wanted = {scan_topic, odom_topic, *TF_TOPICS}
    skipped: dict[str, int] = {}
    for c in conns:
        if c.topic not in wanted:
            skipped[c.topic] = skipped.get(c.topic, 0) + c.msgcount

    # Scans and odometry in one pass over their connections.
    read_conns = [c for c in conns if c.topic in (scan_topic, odom_topic)]
    scan_stamps: list[float] = []
    scan_ranges: list[NDArray[np.float32]] = []
    scan_geom: list[tuple[float, float, float, float]] = []
    odom_rows: list[tuple[float, float, float, float, float, float, float]] = []
    laser_frame = base_frame = None
    n_read = 0
    try:
        for c, _t, raw in reader.messages(connections=read_conns):
            m = deserialize(raw, c.msgtype)
            n_read += 1
            if c.topic == scan_topic:
                scan_stamps.append(_stamp_s(m.header.stamp))
                scan_ranges.append(np.asarray(m.ranges, dtype=np.float32))
                scan_geom.append((m.angle_min, m.angle_increment, m.range_min, m.range_max))
                laser_frame = m.header.frame_id
            else:
                p, q = m.pose.pose.position, m.pose.pose.orientation
                odom_rows.append((_stamp_s(m.header.stamp), p.x, p.y, q.x, q.y, q.z, q.w))
                base_frame = m.child_frame_id
    except _READ_ERRORS as e:  # a message that does not deserialise: the file is cut or corrupt there
        stopped_at = f"message {n_read} of {scan_topic}/{odom_topic} ({type(e).__name__}: {e})"
    stopped_at = stopped_at or getattr(reader, "stopped_at", None)
    if stopped_at is not None and not scan_stamps:
        raise InputError(f"{path}: cannot read the bag (truncated or corrupt?): no whole {scan_topic} message before {stopped_at}")
    if not scan_stamps:
        raise InputError(f"{path}: topic {scan_topic!r} has no messages")
    what = f"{path} {scan_topic}"
    info: dict[str, Any] = {"format": fmt, "topics": {"scan": scan_topic, "odom": odom_topic}}
    if stopped_at is not None:
        note(info, {"scans_cut": 1, "stopped_at": f"{stopped_at}: {len(scan_stamps)} scans"}, str(path))

    stamps = np.asarray(scan_stamps, dtype=np.float64)
    geom = np.asarray(scan_geom, dtype=np.float64)
    widths = np.array([len(r) for r in scan_ranges])
    keep, counts = repair_scan_stamps(stamps)
    note(info, counts, what)
    if not keep.all():
        idx = np.flatnonzero(keep)
        stamps, geom, widths = stamps[idx], geom[idx], widths[idx]
        scan_ranges = [scan_ranges[i] for i in idx]
    for a0, inc, n in {(float(g[0]), float(g[1]), int(w)) for g, w in zip(geom, widths)}:
        check_beam_angles(a0, inc, n, what)
    if widths.max() < 2:
        raise InputError(f"{what}: the scans have {int(widths.max())} beam; at least 2 are needed")
    ranges, angles, geometries = stack_beams(scan_ranges, geom[:, 0], geom[:, 1])
    info["geometries"] = geometries
    if angle_convention is not None:
        if geometries["count"] > 1:
            raise InputError(f"{what}: the scans have {geometries['count']} beam geometries; angle_convention needs one")
        angles = flaser_angles(ranges.shape[1], angle_convention)
    rmin, rmax = _mode(geom[:, 2]), _mode(geom[:, 3])
    if range_max_m is not None:
        rmax = float(range_max_m)
    ranges, rmax, counts = repair_ranges(ranges, rmin, rmax)
    counts["ranges_nan"] -= geometries["padding"]  # the padding of shorter scans is no defect
    note(info, counts, what)
    check_ranges_units(ranges, what)

    odom_what = f"{path} {odom_topic}"
    if odom_rows:
        o = np.asarray(odom_rows, dtype=np.float64)
        o_t, o_p = o[:, 0], np.stack([o[:, 1], o[:, 2], yaw_from_quaternion(o[:, 3], o[:, 4], o[:, 5], o[:, 6])], axis=-1)
        odom_source = f"{odom_topic} (nav_msgs/Odometry)"
    else:
        base_frame, o_t, o_p, odom_source = _tf_odometry(reader, conns, deserialize, laser_frame, path)
        odom_what = f"{path} /tf"
    o_t, o_p, counts = repair_odometry(o_t, o_p)
    note(info, counts, odom_what)
    info["odom_messages"] = len(o_t)
    info["odom_rate_hz"] = (len(o_t) - 1) / float(o_t[-1] - o_t[0]) if len(o_t) > 1 else 0.0
    odom_pose, before, after = interpolate_odometry(o_t, o_p, stamps)
    note(info, {"odom_clamped_scans": before + after}, what)
    note_odometry_span(info, stamps, o_t, what)

    mount, mount_source = _mount(reader, conns, deserialize, base_frame, laser_frame)
    info.update({
        "angle_convention": "as stored" if angle_convention is None else angle_convention,
        "skipped_topics": dict(sorted(skipped.items())),
        "odometry_source": odom_source,
        "odom_clamped_scans": before + after,
        "odom_reordered": int(info["repairs"]["odom_reordered"]),
        "mount_source": mount_source,
        "frames": {"base": base_frame, "laser": laser_frame},
    })  # fmt: skip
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


def _mode(values: F64) -> float:
    u, n = np.unique(values, return_counts=True)
    return float(u[int(np.argmax(n))])


def _tf_odometry(
    reader: Any, conns: list[Any], deserialize: Any, laser_frame: str | None, path: Path
) -> tuple[str | None, F64, F64, str]:
    """``(base frame, (M,) stamps, (M, 3) poses, source)`` of the odometry in ``/tf``.

    The base frame is the parent of the laser frame in the transforms (or the laser frame itself);
    the odometry is the transform whose child is the base frame, from its most frequent parent.
    """
    tf_conns = [c for c in conns if c.topic == "/tf"]
    static_conns = [c for c in conns if c.topic in TF_TOPICS]
    if not tf_conns:
        raise InputError(f"{path}: no nav_msgs/Odometry topic and no /tf to take the odometry from")
    rows: dict[tuple[str, str], list[tuple[float, float, float, float]]] = {}
    for c, _t, raw in reader.messages(connections=static_conns):
        for tr in deserialize(raw, c.msgtype).transforms:
            t, q = tr.transform.translation, tr.transform.rotation
            key = (tr.header.frame_id.lstrip("/"), tr.child_frame_id.lstrip("/"))
            rows.setdefault(key, []).append((_stamp_s(tr.header.stamp), t.x, t.y, float(yaw_from_quaternion(q.x, q.y, q.z, q.w))))
    laser = (laser_frame or "").lstrip("/")
    parents = [p for (p, ch) in rows if ch == laser and len(rows[(p, ch)]) <= 2]  # a fixed mount
    base = parents[0] if parents else laser
    moving = [(len(v), key) for key, v in rows.items() if key[1] == base and len(v) > 2]
    if not moving:
        raise InputError(f"{path}: no nav_msgs/Odometry topic, and /tf has no moving transform to {base!r}")
    _, key = max(moving)
    o = np.asarray(rows[key], dtype=np.float64)
    return base, o[:, 0], o[:, 1:], f"/tf {key[0]} -> {key[1]}"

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
