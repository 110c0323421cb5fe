"""CARMEN ``.clf`` logs (the Freiburg benchmark's text format), read into one :class:`~pfslam.logs.log.ScanLog`.

A ``.clf`` file is one message a line, the first token naming the message. pfslam reads:

* ``FLASER n r_1 … r_n x y θ odom_x odom_y odom_θ ipc_timestamp host logger_timestamp`` — the front
  laser (old format: no beam angles, no range limit on the line); ``x y θ`` is the laser pose and
  ``odom_x odom_y odom_θ`` the robot's odometry pose at the scan, both in the odometry frame.
* ``ROBOTLASER1 type start_angle fov resolution max_range accuracy remission_mode n r_1 … r_n m e_1 … e_m
  laser_x laser_y laser_θ robot_x robot_y robot_θ tv rv forward_safety side_safety turn_axis
  ipc_timestamp host logger_timestamp`` — a laser with its angles, its maximum range and the laser and
  robot poses (their difference is the laser mount).
* ``RAWLASER1 … RAWLASER4 type start_angle fov resolution max_range accuracy remission_mode n r_1 … r_n
  m e_1 … e_m ipc_timestamp host logger_timestamp`` — a laser with its angles and maximum range and no
  pose (the odometry comes from ODOM lines, which the file must then have).
* ``ODOM x y θ tv rv accel ipc_timestamp host logger_timestamp`` — wheel odometry.

Lines starting with ``#`` and ``PARAM`` lines are skipped (``PARAM robot_frontlaser_offset X`` gives the
FLASER mount offset when present); every other message type is skipped and counted in
``log.info["skipped_messages"]``; a line that is not a CARMEN message at all is skipped, counted in
``info["unreadable_lines"]`` and warned about. The laser used is FLASER if the file has any, else
ROBOTLASER1, else RAWLASER (``laser=`` chooses). Lines whose beam count or angles differ keep their
own angles (``ScanLog.angles_rad`` of shape ``(K, B)``).

Conventions (the same as :func:`pfslam.logs.rosbag.read_bag`, so that ``mit-csail.clf`` and
``mit-csail.orig.bag`` load to the same log):

* **Stamps** are the ``ipc_timestamp`` of each laser line (the stamps the benchmark relations use).
* **Odometry at a scan**: when the file has ``ODOM`` lines, their pose is linearly interpolated at the scan
  stamps with the yaw unwrapped first (what the bags' ``/odom`` holds); a file without ``ODOM`` lines
  (``mit-csail.clf``) uses the odometry pose carried by each laser line. Scans outside the span of the
  ODOM lines get the first / last ODOM pose (clamped; counted in ``info["odom_clamped_scans"]``).
* **Beam angles** of FLASER (:func:`flaser_angles`): ``"bag"`` (default) is ``angle_min = −π/2``,
  ``increment = π/(n−1)``, as the bags store them; ``"degree"`` is ``−90°`` upwards at ``180°/n`` for an
  even ``n`` (180 beams: −90° … +89° at exactly 1°), identical to ``"bag"`` for an odd ``n`` (361 beams).
* **Range limits**: ``[0.1, 80.0)`` m for FLASER, the limits the bags store. "No return" is written
  81.91 m (mit-csail, fr079) or 81.83 m (intel), and no real return in these logs is above 52 m, so a
  reading ``>= 80 m`` is "no return" under the :class:`ScanLog` rule. ROBOTLASER1 uses its own
  ``max_range`` field.
* **Repairs** (:mod:`pfslam.logs.repair`; ``info["repairs"]`` and one sentence each in
  ``info["warnings"]``): laser stamps that go back or repeat (the line dropped), ODOM lines out of order,
  repeated or jumping, invalid ranges, an unusable ``max_range``; a truncated *last* line (a log cut
  while writing) is skipped, counted in ``info["truncated_last_line"]`` and warned about with the line
  where the whole file stops.
* **Errors** (:class:`~pfslam.errors.InputError`): a line with a wrong field count or a field that is not
  a number, naming the file, the line number and the field; ranges in millimetres, angles in degrees.
"""

from __future__ import annotations

import os
from collections import Counter
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..geometry import se2_relative
from ..robot import PlanarLaser
from .log import ScanLog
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

#: Range limits of the FLASER lines (they carry none): those the Freiburg bags store.
FLASER_RANGE_MIN_M = 0.1
FLASER_RANGE_MAX_M = 80.0
ANGLE_CONVENTIONS = ("bag", "degree")
LASER_MESSAGES = ("FLASER", "ROBOTLASER1", "RAWLASER")

# Field counts after the message name.
_FLASER_TAIL = 9  # x y θ odom_x odom_y odom_θ ipc_timestamp host logger_timestamp
_ODOM_FIELDS = 9  # x y θ tv rv accel ipc_timestamp host logger_timestamp
_RL1_HEAD = 7  # type start_angle fov resolution max_range accuracy remission_mode
_RL1_TAIL = 14  # laser x y θ, robot x y θ, tv rv fwd side turn, ipc_timestamp host logger_timestamp
_RAW_TAIL = 3  # ipc_timestamp host logger_timestamp (RAWLASER1 ... RAWLASER4)


def flaser_angles(n_beams: int, angle_convention: str = "bag") -> F64:
    """Beam angles of an ``n_beams`` FLASER scan, radians, counter-clockwise from the laser's x axis.

    Parameters
    ----------
    n_beams : int
    angle_convention : {"bag", "degree"}
        ``"bag"``: ``−π/2 + i·π/(n−1)``, from −90° to +90° inclusive (the Freiburg bags).
        ``"degree"``: ``−π/2 + i·π/n`` for an even ``n`` (−90° … +89° at exactly 1° for 180 beams);
        the same as ``"bag"`` for an odd ``n``, whose beams include both ends.

    Returns
    -------
    (n_beams,) ndarray of float64

    Examples
    --------
    >>> np.rad2deg(flaser_angles(180, "degree"))[[0, 1, -1]].round(6).tolist()
    [-90.0, -89.0, 89.0]
    >>> np.rad2deg(flaser_angles(180, "bag"))[[0, -1]].round(6).tolist()
    [-90.0, 90.0]
    >>> bool(np.allclose(flaser_angles(361, "degree"), flaser_angles(361, "bag")))
    True
    """
    if angle_convention not in ANGLE_CONVENTIONS:
        raise ValueError(f"angle_convention must be one of {ANGLE_CONVENTIONS}, got {angle_convention!r}")
    if n_beams < 2:
        raise ValueError(f"a scan needs at least 2 beams to define its angles, got {n_beams}")
    i = np.arange(n_beams, dtype=np.float64)
    if angle_convention == "degree" and n_beams % 2 == 0:
        return -np.pi / 2 + i * (np.pi / n_beams)
    return -np.pi / 2 + i * (np.pi / (n_beams - 1))


def interpolate_odometry(
    stamps_odom_s: ArrayLike, poses_odom: ArrayLike, stamps_s: ArrayLike
) -> tuple[F64, int, int]:
    """Odometry poses linearly interpolated at the given stamps, the yaw unwrapped before interpolating.

    Parameters
    ----------
    stamps_odom_s : (M,) array_like of float
        Odometry time stamps, seconds, strictly increasing.
    poses_odom : (M, 3) array_like of float
        ``[x_m, y_m, yaw_rad]`` in the odometry frame; the yaw may be wrapped.
    stamps_s : (K,) array_like of float
        Where to interpolate (scan stamps), seconds.

    Returns
    -------
    poses : (K, 3) ndarray of float64
        Interpolated poses, yaw continuous (unwrapped). Stamps before the first or after the last
        odometry stamp get the first or last pose (clamped).
    n_before, n_after : int
        How many stamps were clamped at each end.

    Examples
    --------
    >>> p, a, b = interpolate_odometry([0.0, 1.0], [[0.0, 0.0, 3.0], [1.0, 0.0, -3.0]], [0.5, 2.0])
    >>> p.round(4).tolist(), a, b  # the yaw turns through pi (+0.14 rad), not through 0 (-6 rad)
    ([[0.5, 0.0, 3.1416], [1.0, 0.0, 3.2832]], 0, 1)
    """
    t = np.asarray(stamps_odom_s, dtype=np.float64)
    p = np.asarray(poses_odom, dtype=np.float64)
    q = np.asarray(stamps_s, dtype=np.float64)
    if t.ndim != 1 or len(t) == 0 or p.shape != (len(t), 3):
        raise ValueError(f"odometry needs (M,) stamps and (M, 3) poses, got {t.shape} and {p.shape}")
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("odometry stamps must increase strictly")
    yaw = np.unwrap(p[:, 2])
    out = np.stack([np.interp(q, t, p[:, 0]), np.interp(q, t, p[:, 1]), np.interp(q, t, yaw)], axis=-1)
    return out, int(np.sum(q < t[0])), int(np.sum(q > t[-1]))


def _floats(tokens: list[str], path: Path, lineno: int, what: str) -> F64:
    try:
        return np.array(tokens, dtype=np.float64)
    except ValueError:
        for k, tok in enumerate(tokens):
            try:
                float(tok)
            except ValueError:
                raise InputError(f"{path}:{lineno}: {what} field {k + 1} is not a number: {tok!r}") from None
        raise


def read_clf(
    path: str | os.PathLike[str],
    laser: str | None = None,
    angle_convention: str = "bag",
    range_max_m: float | None = None,
    name: str | None = None,
) -> ScanLog:
    """Read a CARMEN ``.clf`` log.

    Parameters
    ----------
    path : path-like
    laser : {"FLASER", "ROBOTLASER1"} or None
        Which laser messages make the scans; ``None`` takes FLASER if the file has any, else ROBOTLASER1.
    angle_convention : {"bag", "degree"}
        Beam angles of FLASER lines (:func:`flaser_angles`); ROBOTLASER1 lines carry their own.
    range_max_m : float, optional
        Override the range maximum (readings ``>=`` it are "no return"); default 80 m for FLASER
        (:data:`FLASER_RANGE_MAX_M`), the line's ``max_range`` for ROBOTLASER1.
    name : str, optional
        The log's short name; default the file name up to its first dot (``mit-csail``).

    Returns
    -------
    ScanLog
        With ``robot = PlanarLaser(mount)`` and ``info`` holding ``laser``, ``odometry_source``,
        ``angle_convention``, ``skipped_messages`` (type -> count), ``truncated_last_line``,
        ``odom_clamped_scans``.
    """
    path = Path(path)
    if laser is not None and laser not in LASER_MESSAGES:
        raise InputError(f"laser must be one of {LASER_MESSAGES} or None, got {laser!r}")
    if angle_convention not in ANGLE_CONVENTIONS:
        raise InputError(f"angle_convention must be one of {ANGLE_CONVENTIONS}, got {angle_convention!r}")
    try:
        with open(path, encoding="ascii", errors="replace") as f:
            lines = f.read().splitlines()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (IsADirectoryError, PermissionError) as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from None
    last = len(lines)
    while last > 0 and not lines[last - 1].strip():
        last -= 1

    # per laser line: (line, n, angle_min, angle_increment, range_max or NaN, ranges, laser pose, robot pose, stamp)
    scans: dict[str, list[_LaserRow]] = {k: [] for k in LASER_MESSAGES}
    odom: list[tuple[int, F64]] = []
    skipped: Counter[str] = Counter()
    unreadable: list[int] = []
    truncated = 0
    frontlaser_offset_m = 0.0
    nan3 = np.full(3, np.nan)
    for lineno, line in enumerate(lines[:last], start=1):
        tok = line.split()
        if not tok or tok[0].startswith("#"):
            continue
        kind = tok[0]
        is_last = lineno == last
        if kind == "PARAM":
            if len(tok) >= 3 and tok[1] == "robot_frontlaser_offset":
                frontlaser_offset_m = float(_floats(tok[2:3], path, lineno, "PARAM robot_frontlaser_offset")[0])
            continue
        if kind == "FLASER":
            n = _beam_count(tok, 1, path, lineno, kind, is_last)
            want = 2 + n + _FLASER_TAIL
            if n < 0 or len(tok) != want:
                if is_last and (n < 0 or len(tok) < want):
                    truncated += 1
                    continue
                raise InputError(f"{path}:{lineno}: FLASER line has {len(tok) - 1} fields, expected {want - 1} for {n} beams")
            # ranges, x y θ, odom x y θ, ipc_timestamp (host and logger_timestamp are not needed)
            v = _floats(tok[2 : 2 + n + 7], path, lineno, "FLASER")
            a0, inc = _flaser_geometry(n, angle_convention, path, lineno)
            scans[kind].append(_LaserRow(lineno, n, a0, inc, np.nan, v[:n], v[n : n + 3], v[n + 3 : n + 6], v[n + 6]))
        elif kind == "ROBOTLASER1":
            n = _beam_count(tok, 1 + _RL1_HEAD, path, lineno, kind, is_last)
            m = -1 if n < 0 else _beam_count(tok, 2 + _RL1_HEAD + n, path, lineno, kind, is_last)
            want = 3 + _RL1_HEAD + n + m + _RL1_TAIL
            if n < 0 or m < 0 or len(tok) != want:
                if is_last and (n < 0 or m < 0 or len(tok) < want):
                    truncated += 1
                    continue
                raise InputError(f"{path}:{lineno}: ROBOTLASER1 line has {len(tok) - 1} fields, expected {want - 1}")
            head = _floats(tok[1 : 1 + _RL1_HEAD], path, lineno, "ROBOTLASER1")
            beam_r = _floats(tok[2 + _RL1_HEAD : 2 + _RL1_HEAD + n], path, lineno, "ROBOTLASER1")
            tail = _floats(tok[3 + _RL1_HEAD + n + m : want - 2], path, lineno, "ROBOTLASER1")
            check_beam_angles(float(head[1]), float(head[3]), n, f"{path}:{lineno}: ROBOTLASER1")
            scans[kind].append(_LaserRow(lineno, n, head[1], head[3], head[4], beam_r, tail[0:3], tail[3:6], tail[11]))
        elif kind.startswith("RAWLASER") and kind[8:] in ("1", "2", "3", "4"):
            n = _beam_count(tok, 1 + _RL1_HEAD, path, lineno, kind, is_last)
            m = -1 if n < 0 else _beam_count(tok, 2 + _RL1_HEAD + n, path, lineno, kind, is_last)
            want = 3 + _RL1_HEAD + n + m + _RAW_TAIL
            if n < 0 or m < 0 or len(tok) != want:
                if is_last and (n < 0 or m < 0 or len(tok) < want):
                    truncated += 1
                    continue
                raise InputError(f"{path}:{lineno}: {kind} line has {len(tok) - 1} fields, expected {want - 1}")
            head = _floats(tok[1 : 1 + _RL1_HEAD], path, lineno, kind)
            beam_r = _floats(tok[2 + _RL1_HEAD : 2 + _RL1_HEAD + n], path, lineno, kind)
            stamp = _floats(tok[3 + _RL1_HEAD + n + m : 4 + _RL1_HEAD + n + m], path, lineno, kind)[0]
            check_beam_angles(float(head[1]), float(head[3]), n, f"{path}:{lineno}: {kind}")
            scans["RAWLASER"].append(_LaserRow(lineno, n, head[1], head[3], head[4], beam_r, nan3, nan3, stamp))
        elif kind == "ODOM":
            if len(tok) != 1 + _ODOM_FIELDS:
                if is_last and len(tok) < 1 + _ODOM_FIELDS:
                    truncated += 1
                    continue
                raise InputError(f"{path}:{lineno}: ODOM line has {len(tok) - 1} fields, expected {_ODOM_FIELDS}")
            v = _floats(tok[1:8], path, lineno, "ODOM")
            odom.append((lineno, v[[0, 1, 2, 6]]))
        elif kind.isidentifier() and kind.isupper():
            skipped[kind] += 1
        else:
            unreadable.append(lineno)

    if laser is None:
        laser = next((k for k in LASER_MESSAGES if scans[k]), "FLASER")
    rows = scans[laser]
    if not rows:
        raise InputError(f"{path}: no {laser} lines" + (f" (nor {', '.join(LASER_MESSAGES[1:])})" if laser == "FLASER" else ""))
    what = f"{path} {laser}"
    info: dict[str, Any] = {"format": "carmen"}
    if truncated:
        note(info, {"scans_cut": 1, "stopped_at": f"line {last - 1} (line {last} is cut)"}, str(path))
    if unreadable:
        info.setdefault("warnings", []).append(
            f"{path}: {len(unreadable)} lines are not CARMEN messages, skipped (the first: line {unreadable[0]})"
        )

    stamps = np.array([r.stamp for r in rows])
    keep, counts = repair_scan_stamps(stamps)
    note(info, counts, what)
    rows = [r for r, k in zip(rows, keep) if k]
    stamps = stamps[keep]
    ranges, angles, geometries = stack_beams([r.ranges for r in rows], [r.angle_min for r in rows],
                                             [r.angle_increment for r in rows])  # fmt: skip
    info["geometries"] = geometries
    laser_pose = np.stack([r.laser_pose for r in rows])
    robot_pose = np.stack([r.robot_pose for r in rows])
    if laser == "FLASER":
        rmin, rmax = FLASER_RANGE_MIN_M, FLASER_RANGE_MAX_M
        robot = PlanarLaser(mount_x_m=frontlaser_offset_m)
    else:
        rmin, rmax = 0.0, float(np.nanmedian([r.range_max for r in rows]))
        if laser == "ROBOTLASER1":
            mount = se2_relative(robot_pose[0], laser_pose[0])
            robot = PlanarLaser(mount_x_m=float(mount[0]), mount_y_m=float(mount[1]), mount_yaw_rad=float(mount[2]))
        else:
            robot = PlanarLaser()
    if range_max_m is not None:
        rmax = float(range_max_m)
    ranges, rmax, counts = repair_ranges(ranges, rmin, rmax)
    counts["ranges_nan"] -= geometries["padding"]
    note(info, counts, what)
    check_ranges_units(ranges, what)

    clamped = 0
    if odom:
        o = np.stack([r[1] for r in odom])
        o_t, o_p, counts = repair_odometry(o[:, 3], o[:, :3])
        note(info, counts, f"{path} ODOM")
        info["odom_messages"] = len(o_t)
        info["odom_rate_hz"] = (len(o_t) - 1) / float(o_t[-1] - o_t[0]) if len(o_t) > 1 else 0.0
        odom_pose, before, after = interpolate_odometry(o_t, o_p, stamps)
        clamped = before + after
        note(info, {"odom_clamped_scans": clamped}, what)
        note_odometry_span(info, stamps, o_t, what)
        source = "ODOM lines interpolated at the scan stamps"
    elif laser == "RAWLASER":
        raise InputError(f"{path}: RAWLASER lines carry no odometry and the file has no ODOM lines")
    else:
        _t, odom_pose, counts = repair_odometry(stamps, robot_pose)
        note(info, counts, what)
        odom_pose[:, 2] = np.unwrap(odom_pose[:, 2])
        source = f"odometry pose of the {laser} lines"

    info.update({
        "laser": laser,
        "odometry_source": source,
        "angle_convention": angle_convention if laser == "FLASER" else f"from {laser} lines",
        "skipped_messages": dict(sorted(skipped.items())),
        "unreadable_lines": len(unreadable),
        "unused_laser_lines": sum(len(v) for k, v in scans.items() if k != laser),
        "truncated_last_line": truncated,
        "odom_clamped_scans": clamped,
    })  # fmt: skip
    return ScanLog(
        stamps_s=np.ascontiguousarray(stamps),
        ranges_m=ranges,
        angles_rad=angles,
        odom_pose=odom_pose,
        range_min_m=rmin,
        range_max_m=rmax,
        robot=robot,
        name=path.name.split(".")[0] if name is None else name,
        info=info,
    )


class _LaserRow(NamedTuple):
    line: int
    n: int
    angle_min: float
    angle_increment: float
    range_max: float
    ranges: F64
    laser_pose: F64
    robot_pose: F64
    stamp: float


def _flaser_geometry(n: int, angle_convention: str, path: Path, lineno: int) -> tuple[float, float]:
    """``(angle_min, angle_increment)`` of an ``n``-beam FLASER line (:func:`flaser_angles`)."""
    if n < 2:
        raise InputError(f"{path}:{lineno}: FLASER line has {n} beams; at least 2 are needed")
    if angle_convention == "degree" and n % 2 == 0:
        return -np.pi / 2, np.pi / n
    return -np.pi / 2, np.pi / (n - 1)


def _beam_count(tok: list[str], index: int, path: Path, lineno: int, kind: str, is_last: bool) -> int:
    """The integer count at ``tok[index]``; ``-1`` if the last line was cut before it."""
    if index >= len(tok):
        if is_last:
            return -1
        raise InputError(f"{path}:{lineno}: {kind} line ends before its beam count (field {index})")
    try:
        n = int(tok[index])
    except ValueError:
        raise InputError(f"{path}:{lineno}: {kind} beam count (field {index}) is not an integer: {tok[index]!r}") from None
    if n < 0:
        raise InputError(f"{path}:{lineno}: {kind} beam count (field {index}) is negative: {n}")
    return n
