"""THOR course data: ``train_lidarK.mat`` and ``train_jointK.mat`` (UCSD ECE 276A layout), read and written.

The lidar file holds a ``1 × K`` MATLAB struct array ``lidar`` whose fields are, in this order,

* ``t`` — ``1 × 1`` time stamp, seconds (Unix time in the course files);
* ``scan`` — ``1 × 1081`` ranges, metres, beams at −135° … +135° every 0.25° (:data:`THOR_BEAM_ANGLES_RAD`);
* ``delta_pose`` — ``1 × 3`` ``[Δx_m, Δy_m, Δyaw_rad]`` of the lidar odometry since the previous scan, in the
  odometry frame (the study's ``Δμ``: the odometry pose is ``μ + Δμ``, a cumulative sum).

``scipy.io.loadmat(path)["lidar"]`` is then a ``(1, K)`` structured array, each element's fields 2-D
arrays ``[[t]]``, ``(1, 1081)`` and ``(1, 3)``. The joint file holds ``ts`` (``1 × N`` seconds) and
``head_angles`` (``2 × N`` radians; row 0 neck yaw, row 1 head pitch).

pfslam writes ``scan`` as single precision (``mxSINGLE_CLASS``): float32 keeps 2 µm at 30 m, far below the
sensor's millimetre resolution, and halves the file (12,900 scans: 58 MB instead of 113 MB) and the write
time. ``t`` and ``delta_pose`` stay double. The writer builds the uncompressed MAT v5 byte stream
directly with one structured NumPy array (no per-scan Python objects), which ``scipy.io.loadmat`` and
MATLAB read like any struct array.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..geometry import wrap_angle
from ..robot import ThorHead
from .joints import JointRecording, JointRepairReport, joints_at, repair_joint_stamps, warn_repair
from .log import ScanLog

F64 = NDArray[np.float64]

THOR_N_BEAMS = 1081
#: ``(1081,)`` beam angles of the THOR lidar (Hokuyo UTM-30LX) in the lidar frame, −135° … +135° at 0.25°.
THOR_BEAM_ANGLES_RAD: F64 = np.deg2rad(np.linspace(-135.0, 135.0, THOR_N_BEAMS))
#: Valid range limits, metres. The course code keeps ranges in ``(0.1, 30)`` m (the UTM-30LX
#: specification is 0.1–30 m); ranges ``>= 30`` are "no return", as in :class:`~pfslam.logs.log.ScanLog`.
THOR_RANGE_MIN_M = 0.1
THOR_RANGE_MAX_M = 30.0

LIDAR_FIELDS = ("t", "scan", "delta_pose")

# --- MAT v5 constants (MathWorks "MAT-File Format", level 5) ---
_MI_INT8, _MI_INT32, _MI_UINT32, _MI_SINGLE, _MI_DOUBLE, _MI_MATRIX = 1, 5, 6, 7, 9, 14
_MX_STRUCT, _MX_DOUBLE, _MX_SINGLE = 2, 6, 7
_FIELD_NAME_LEN = 16  # bytes per field name, NUL padded (> len("delta_pose"))


def _mat_header() -> bytes:
    # no creation date (unlike scipy.io.savemat): the same data gives the same bytes, so generated
    # data sets are reproducible and can be cached by content
    text = b"MATLAB 5.0 MAT-file, Platform: pfslam, written by pfslam.logs.thor"
    return text.ljust(116, b" ") + b"\x00" * 8 + np.array([0x0100], "<u2").tobytes() + b"IM"


def _named_double_matrix(name: str, a: NDArray[np.float64]) -> bytes:
    """One uncompressed miMATRIX element: a named 2-D double matrix (column-major data, as MAT v5 wants)."""
    rows, cols = a.shape
    name_b = name.encode("ascii")
    data = np.asarray(a, dtype="<f8").tobytes(order="F")
    body = (
        np.array([_MI_UINT32, 8, _MX_DOUBLE, 0, _MI_INT32, 8, rows, cols, _MI_INT8, len(name_b)], "<u4").tobytes()
        + name_b.ljust(_pad8(len(name_b)), b"\x00")
        + np.array([_MI_DOUBLE, len(data)], "<u4").tobytes()
        + data
    )
    if len(body) >= 2**32:
        raise ValueError(f"variable {name!r} exceeds the 4 GiB limit of a MAT v5 variable")
    return np.array([_MI_MATRIX, len(body)], "<u4").tobytes() + body


def _pad8(n: int) -> int:
    return (n + 7) // 8 * 8


def _numeric_element_dtype(n: int, single: bool) -> np.dtype:
    """Structured dtype of one uncompressed ``1 × n`` numeric miMATRIX element (header + data + pad)."""
    item = 4 if single else 8
    data = n * item
    fields: list[tuple[str, str, tuple[int]]] = [
        ("hdr", "<u4", (12,)),  # matrix tag (2), flags (4), dims (4), empty name (2)
        ("data_tag", "<u4", (2,)),
        ("data", "<f4" if single else "<f8", (n,)),
    ]
    if _pad8(data) > data:
        fields.append(("pad", "u1", (_pad8(data) - data,)))
    return np.dtype(fields)


def _numeric_element_header(n: int, single: bool) -> NDArray[np.uint32]:
    item = 4 if single else 8
    content = 16 + 16 + 8 + 8 + _pad8(n * item)
    return np.array(
        [_MI_MATRIX, content,
         _MI_UINT32, 8, _MX_SINGLE if single else _MX_DOUBLE, 0,
         _MI_INT32, 8, 1, n,
         _MI_INT8, 0],
        dtype="<u4",
    )


def write_lidar_mat(path: str | os.PathLike[str], t_s: ArrayLike, ranges_m: ArrayLike, delta_pose: ArrayLike) -> Path:
    """Write a course-layout ``train_lidarK.mat``: a ``1 × K`` struct array ``lidar``.

    Parameters
    ----------
    path : path-like
        Output file (overwritten). Parent folders must exist.
    t_s : (K,) array_like of float
        Scan time stamps, seconds. Stored as double.
    ranges_m : (K, 1081) array_like of float
        Ranges in metres, beams at :data:`THOR_BEAM_ANGLES_RAD`. Stored as single (float32); ``NaN``
        (invalid beam) is allowed.
    delta_pose : (K, 3) array_like of float
        ``[Δx_m, Δy_m, Δyaw_rad]`` since the previous scan, odometry frame. Stored as double.

    Returns
    -------
    Path
        ``path``. Uncompressed MAT v5, no creation date: the same data gives the same bytes.

    Examples
    --------
    >>> import tempfile, scipy.io
    >>> p = Path(tempfile.mkdtemp()) / "lidar.mat"
    >>> _ = write_lidar_mat(p, [0.0, 0.025], np.full((2, 1081), 5.0), np.zeros((2, 3)))
    >>> lidar = scipy.io.loadmat(p)["lidar"]
    >>> lidar.shape, lidar.dtype.names, lidar[0, 1]["scan"].shape
    ((1, 2), ('t', 'scan', 'delta_pose'), (1, 1081))
    """
    path = Path(path)
    t = np.asarray(t_s, dtype=np.float64)
    r = np.asarray(ranges_m, dtype=np.float32)
    d = np.asarray(delta_pose, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"{path}: t_s must have shape (K,), got {t.shape}")
    k = t.shape[0]
    if r.shape != (k, THOR_N_BEAMS):
        raise ValueError(f"{path}: ranges_m must have shape ({k}, {THOR_N_BEAMS}), got {r.shape}")
    if d.shape != (k, 3):
        raise ValueError(f"{path}: delta_pose must have shape ({k}, 3), got {d.shape}")
    if k == 0:
        raise ValueError(f"{path}: no scans to write")

    el_t = _numeric_element_dtype(1, single=False)
    el_scan = _numeric_element_dtype(THOR_N_BEAMS, single=True)
    el_dp = _numeric_element_dtype(3, single=False)
    rec = np.zeros(k, dtype=np.dtype([("t", el_t), ("scan", el_scan), ("delta_pose", el_dp)]))
    for name, el, n, single, values in (
        ("t", el_t, 1, False, t[:, None]),
        ("scan", el_scan, THOR_N_BEAMS, True, r),
        ("delta_pose", el_dp, 3, False, d),
    ):
        sub = rec[name]
        sub["hdr"] = _numeric_element_header(n, single)
        sub["data_tag"] = (_MI_SINGLE if single else _MI_DOUBLE, n * (4 if single else 8))
        sub["data"] = values

    names = b"".join(f.encode("ascii").ljust(_FIELD_NAME_LEN, b"\x00") for f in LIDAR_FIELDS)
    var_name = b"lidar"
    head = np.array(
        [_MI_UINT32, 8, _MX_STRUCT, 0,
         _MI_INT32, 8, 1, k,
         _MI_INT8, len(var_name)],
        dtype="<u4",
    ).tobytes() + var_name.ljust(_pad8(len(var_name)), b"\x00")
    # field name length as a small data element: (nbytes << 16 | type), value
    head += np.array([(4 << 16) | _MI_INT32, _FIELD_NAME_LEN], dtype="<u4").tobytes()
    head += np.array([_MI_INT8, len(names)], dtype="<u4").tobytes() + names.ljust(_pad8(len(names)), b"\x00")
    total = len(head) + rec.nbytes
    if total >= 2**32:
        raise ValueError(f"{path}: {k} scans exceed the 4 GiB limit of a MAT v5 variable")
    with open(path, "wb") as f:
        f.write(_mat_header())
        f.write(np.array([_MI_MATRIX, total], dtype="<u4").tobytes())
        f.write(head)
        rec.tofile(f)
    return path


class ThorFormatError(InputError):
    """A THOR ``.mat`` file that cannot be read as the course layout; the message names file and field."""


@dataclass(frozen=True, eq=False)
class ThorLidar:
    """The content of a ``train_lidarK.mat``.

    Attributes
    ----------
    t_s : (K,) ndarray of float64
        Scan time stamps, seconds, finite, strictly increasing.
    ranges_m : (K, B) ndarray of float32
        Ranges in metres (``B = 1081`` for THOR). ``NaN`` marks an invalid beam and is kept as is.
    delta_pose : (K, 3) ndarray of float64
        ``[Δx_m, Δy_m, Δyaw_rad]`` since the previous scan, odometry frame, finite.
    """

    t_s: F64
    ranges_m: NDArray[np.float32]
    delta_pose: F64

    def __len__(self) -> int:
        return len(self.t_s)


def _loadmat(path: Path) -> dict:
    import scipy.io

    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    if not path.is_file():
        raise ThorFormatError(f"{path}: not a file")
    try:
        return scipy.io.loadmat(path)
    except Exception as e:  # scipy raises IndexError, OSError, ValueError... for a bad stream
        raise ThorFormatError(
            f"{path}: not a readable MATLAB .mat file (truncated, or another format): {type(e).__name__}: {e}"
        ) from e


def _stack_field(path: Path, lidar: np.ndarray, field_name: str, width: int | None) -> np.ndarray:
    """``(K, width)`` float64 stack of one struct field; every element must be a vector of one length."""
    cells = lidar[field_name].ravel()
    if all(isinstance(a, np.ndarray) for a in cells):
        shapes = {a.shape for a in cells}
        kinds = {a.dtype.kind for a in cells}
        if len(shapes) == 1 and kinds <= {"f", "i", "u", "b"}:
            (shape,) = shapes
            n = int(np.prod(shape))
            if len(shape) <= 2 and n == max(shape, default=1) and n > 0 and width in (None, n):
                # fast path: every cell the same vector shape; one concatenation, no per-cell checks
                return np.concatenate([a.reshape(1, n) for a in cells])
    # slow path: find the first bad element and say which
    arrays = []
    for i, a in enumerate(cells):
        a = np.asarray(a)
        if a.ndim > 2 or a.size != max(a.shape, default=1) or a.size == 0:
            raise ThorFormatError(f"{path}: lidar({i + 1}).{field_name} has shape {a.shape}, expected a row vector")
        if width is None:
            width = a.size
        if a.size != width:
            raise ThorFormatError(
                f"{path}: lidar({i + 1}).{field_name} has {a.size} values, expected {width} like the "
                f"{'first scan' if field_name == 'scan' else 'course layout'}"
            )
        if a.dtype.kind not in "fiub":
            raise ThorFormatError(f"{path}: lidar({i + 1}).{field_name} is {a.dtype}, expected numbers")
        arrays.append(a.reshape(-1))
    return np.stack(arrays)


def read_lidar_mat(path: str | os.PathLike[str]) -> ThorLidar:
    """Read a ``train_lidarK.mat``: the course's files and what :func:`write_lidar_mat` writes.

    The struct array ``lidar`` may be ``1 × K`` (the course) or ``K × 1``; its fields are found by name
    (order does not matter here). Each ``scan`` may be a row or column vector; all scans must have the
    same number of beams ``B`` (any ``B >= 1``; :func:`load_thor` then requires 1081). ``NaN`` ranges are
    allowed (invalid beams, dropped when the scan is used); so are ``inf`` and out-of-limit values, which
    :class:`~pfslam.logs.log.ScanLog` treats as no return / invalid.

    Parameters
    ----------
    path : path-like
        The ``.mat`` file.

    Returns
    -------
    ThorLidar

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    ThorFormatError
        Not a ``.mat`` file or truncated; no variable ``lidar`` or it is not a struct array; a field
        missing; a field of the wrong size; non-finite ``t`` or ``delta_pose``; time stamps that do not
        increase strictly. The message names the file, the field and (MATLAB, 1-based) the scan.
    """
    path = Path(path)
    mat = _loadmat(path)
    if "lidar" not in mat:
        keys = sorted(k for k in mat if not k.startswith("__"))
        raise ThorFormatError(f"{path}: no variable 'lidar' (the file holds {keys})")
    lidar = mat["lidar"]
    if not isinstance(lidar, np.ndarray) or lidar.dtype.names is None:
        raise ThorFormatError(f"{path}: 'lidar' is not a struct array (got {type(lidar).__name__})")
    if lidar.ndim != 2 or min(lidar.shape) != 1 and lidar.size > 0:
        raise ThorFormatError(f"{path}: 'lidar' has shape {lidar.shape}, expected 1 × K")
    if lidar.size == 0:
        raise ThorFormatError(f"{path}: 'lidar' has no scans")
    for name in LIDAR_FIELDS:
        if name not in lidar.dtype.names:
            raise ThorFormatError(f"{path}: lidar has no field '{name}' (fields: {list(lidar.dtype.names)})")
    t = _stack_field(path, lidar, "t", 1)[:, 0].astype(np.float64)
    ranges = _stack_field(path, lidar, "scan", None).astype(np.float32)
    delta = _stack_field(path, lidar, "delta_pose", 3).astype(np.float64)
    for name, values in (("t", t), ("delta_pose", delta)):
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.flatnonzero(bad.reshape(len(values), -1).any(axis=1))[0])
            raise ThorFormatError(f"{path}: lidar({i + 1}).{name} is not finite ({values[i].tolist()!r})")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise ThorFormatError(
            f"{path}: lidar time stamps must increase strictly; lidar({i + 1}).t = {float(t[i])!r} "
            f"follows lidar({i}).t = {float(t[i - 1])!r} (0-based index {i})"
        )
    return ThorLidar(t_s=t, ranges_m=ranges, delta_pose=delta)


def write_joint_mat(path: str | os.PathLike[str], ts_s: ArrayLike, head_angles_rad: ArrayLike) -> Path:
    """Write a course-layout ``train_jointK.mat``: ``ts`` (``1 × N``) and ``head_angles`` (``2 × N``), double.

    Parameters
    ----------
    path : path-like
        Output file (overwritten).
    ts_s : (N,) array_like of float
        Time stamps, seconds. Written as given (not repaired or sorted), so a recording with the real
        files' defects can be written too; values must be finite.
    head_angles_rad : (2, N) array_like of float
        Row 0 neck yaw, row 1 head pitch, radians; finite.

    Returns
    -------
    Path
        ``path``. Uncompressed MAT v5, no creation date: the same data gives the same bytes.
    """
    path = Path(path)
    ts = np.asarray(ts_s, dtype=np.float64)
    ang = np.asarray(head_angles_rad, dtype=np.float64)
    if ts.ndim != 1 or ts.size == 0:
        raise ValueError(f"{path}: ts_s must have shape (N,) with N >= 1, got {ts.shape}")
    if ang.shape != (2, ts.size):
        raise ValueError(f"{path}: head_angles_rad must have shape (2, {ts.size}), got {ang.shape}")
    if not (np.all(np.isfinite(ts)) and np.all(np.isfinite(ang))):
        raise ValueError(f"{path}: ts_s and head_angles_rad must be finite")
    with open(path, "wb") as f:
        f.write(_mat_header())
        f.write(_named_double_matrix("ts", ts[None, :]))
        f.write(_named_double_matrix("head_angles", ang))
    return path


def read_joint_mat(
    path: str | os.PathLike[str], repair: bool = True, warn: bool = True
) -> tuple[JointRecording, JointRepairReport]:
    """Read a ``train_jointK.mat`` (``ts`` 1 × N, ``head_angles`` 2 × N; other variables are ignored).

    Parameters
    ----------
    path : path-like
        The ``.mat`` file.
    repair : bool
        Drop samples off the time line with :func:`~pfslam.logs.joints.repair_joint_stamps` (the real
        files 2, 3 and 4 need it). With ``False``, stamps that do not increase strictly are an error.
    warn : bool
        Emit one ``UserWarning`` summarising the repair when anything was dropped.

    Returns
    -------
    recording : JointRecording
        Strictly increasing stamps.
    report : JointRepairReport
        What was dropped, and the gaps (kept).

    Raises
    ------
    FileNotFoundError, ThorFormatError
        Missing file; not a ``.mat`` or truncated; a missing variable; wrong shapes; non-finite values;
        unsorted stamps with ``repair=False``; a repair that would drop too much.
    """
    path = Path(path)
    mat = _loadmat(path)
    for name in ("ts", "head_angles"):
        if name not in mat:
            keys = sorted(k for k in mat if not k.startswith("__"))
            raise ThorFormatError(f"{path}: no variable '{name}' (the file holds {keys})")
    ts_raw, ang_raw = mat["ts"], mat["head_angles"]
    for name, arr in (("ts", ts_raw), ("head_angles", ang_raw)):
        if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "fiub":
            raise ThorFormatError(f"{path}: '{name}' is not a numeric array")
    if ts_raw.ndim != 2 or min(ts_raw.shape) != 1 or ts_raw.size == 0:
        raise ThorFormatError(f"{path}: 'ts' has shape {ts_raw.shape}, expected 1 × N")
    ts = ts_raw.reshape(-1).astype(np.float64)
    if ang_raw.shape != (2, ts.size):
        raise ThorFormatError(f"{path}: 'head_angles' has shape {ang_raw.shape}, expected (2, {ts.size}) to match 'ts'")
    ang = ang_raw.astype(np.float64)
    for name, arr in (("ts", ts[None, :]), ("head_angles", ang)):
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.flatnonzero(bad.any(axis=0))[0])
            raise ThorFormatError(f"{path}: '{name}' is not finite at sample {i} (0-based)")
    if not repair and ts.size > 1 and not np.all(np.diff(ts) > 0):
        i = int(np.flatnonzero(np.diff(ts) <= 0)[0]) + 1
        raise ThorFormatError(
            f"{path}: 'ts' must increase strictly; sample {i} ({float(ts[i])!r}) follows {float(ts[i - 1])!r} "
            "(read with repair=True to drop samples off the time line)"
        )
    try:
        ts_ok, ang_ok, report = repair_joint_stamps(ts, ang, what=str(path))
    except ValueError as e:
        raise ThorFormatError(str(e)) from e
    if np.median(np.abs(ang_ok).max(axis=0)) > 2 * np.pi:  # a THOR head turns under ±90°; beyond a turn is degrees
        raise ThorFormatError(f"{path}: 'head_angles' reach {float(np.abs(ang_ok).max()):.4g}: they look like degrees; "
                              "pfslam reads radians")  # fmt: skip
    if warn:
        warn_repair(report, str(path))
    return JointRecording(ts_s=ts_ok, head_angles_rad=ang_ok), report


def _dataset_name(lidar_path: Path) -> str:
    stem = lidar_path.stem
    prefix = "train_lidar"
    if stem.startswith(prefix) and stem[len(prefix):].isdigit():
        return f"data_{int(stem[len(prefix):])}"
    return stem


def load_thor(
    lidar_path: str | os.PathLike[str],
    joint_path: str | os.PathLike[str],
    name: str | None = None,
    joint_method: str = "interpolate",
    tolerance_s: float = 0.1,
    warn: bool = True,
) -> ScanLog:
    """Load a THOR data set (``train_lidarK.mat`` + ``train_jointK.mat``) as a :class:`ScanLog`.

    * ``odom_pose`` is the cumulative sum of ``delta_pose`` (odometry frame, the study's ``μ + Δμ``),
      zero at scan 0: ``odom_pose[k] = Σ_{j=1..k} delta_pose[j]``; ``delta_pose[0]`` (motion before the
      first scan) is not used and is kept in ``info["delta_pose_0"]``. A ``Δyaw`` outside ``[-π, π]``
      (a difference of wrapped yaws) is wrapped first, so the summed yaw is continuous; the count is
      ``info["delta_yaw_wrapped"]``.
    * ``joints_rad`` are the joint angles at each scan stamp by :func:`~pfslam.logs.joints.joints_at`
      (``joint_method``: ``"interpolate"`` or ``"nearest"``) on the repaired joint recording. Scans up to
      ``tolerance_s`` outside the joint recording take its end sample (counted in
      ``info["scans_joint_clamped"]``); further out is an error.
    * ``info["joint_repair"]`` is the :class:`~pfslam.logs.joints.JointRepairReport`;
      ``info["nan_beams"]`` counts ``NaN`` ranges (invalid beams, kept as ``NaN``).

    Parameters
    ----------
    lidar_path, joint_path : path-like
        The two course files.
    name : str, optional
        Log name; default ``data_K`` for ``train_lidarK.mat``, else the file stem.
    joint_method : {"interpolate", "nearest"}
        How joint angles are looked up at the scan stamps.
    tolerance_s : float
        Allowed overhang of the scans beyond the joint recording at either end, seconds.
    warn : bool
        Warn (once) when the joint recording was repaired.

    Returns
    -------
    ScanLog
        ``robot = ThorHead()``, beam angles :data:`THOR_BEAM_ANGLES_RAD`, limits 0.1–30 m.
    """
    lidar_path, joint_path = Path(lidar_path), Path(joint_path)
    lidar = read_lidar_mat(lidar_path)
    if lidar.ranges_m.shape[1] != THOR_N_BEAMS:
        raise ThorFormatError(
            f"{lidar_path}: lidar.scan has {lidar.ranges_m.shape[1]} beams; THOR scans have {THOR_N_BEAMS} "
            "(−135° … +135° at 0.25°)"
        )
    joints, report = read_joint_mat(joint_path, warn=warn)
    j0, j1 = float(joints.ts_s[0]), float(joints.ts_s[-1])
    t0, t1 = float(lidar.t_s[0]), float(lidar.t_s[-1])
    if t0 < j0 - tolerance_s or t1 > j1 + tolerance_s:
        raise ThorFormatError(
            f"{lidar_path}: lidar stamps [{t0!r}, {t1!r}] s are not covered by the joint recording "
            f"{joint_path} [{j0!r}, {j1!r}] s (tolerance {tolerance_s} s at either end: "
            f"{max(j0 - t0, 0.0):.3f} s missing at the start, {max(t1 - j1, 0.0):.3f} s at the end)"
        )
    joints_rad = joints_at(joints.ts_s, joints.head_angles_rad, lidar.t_s, method=joint_method,
                           tolerance_s=tolerance_s)
    delta = lidar.delta_pose.copy()
    delta[0] = 0.0
    big = np.abs(delta[:, 2]) > np.pi
    delta[big, 2] = wrap_angle(delta[big, 2])
    odom = np.cumsum(delta, axis=0)
    info = {
        "lidar_file": str(lidar_path),
        "joint_file": str(joint_path),
        "joint_repair": report,
        "joint_method": joint_method,
        "scans_joint_clamped": int(np.sum((lidar.t_s < j0) | (lidar.t_s > j1))),
        "delta_yaw_wrapped": int(big.sum()),
        "delta_pose_0": lidar.delta_pose[0].tolist(),
        "nan_beams": int(np.isnan(lidar.ranges_m).sum()),
    }
    return ScanLog(
        stamps_s=lidar.t_s,
        ranges_m=lidar.ranges_m,
        angles_rad=THOR_BEAM_ANGLES_RAD.copy(),
        odom_pose=odom,
        range_min_m=THOR_RANGE_MIN_M,
        range_max_m=THOR_RANGE_MAX_M,
        robot=ThorHead(),
        joints_rad=joints_rad,
        name=_dataset_name(lidar_path) if name is None else name,
        info=info,
    )
