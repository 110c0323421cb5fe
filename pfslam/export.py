"""Trajectories and maps in the formats other tools read.

* TUM trajectories (``evo``, the TUM RGB-D tools): one pose per line, ``t x y z qx qy qz qw``;
  planar poses get ``z = 0`` and the quaternion of a rotation by ``yaw`` about z.
* ROS ``map_server`` maps: an 8-bit binary PGM (P5) and a YAML file. Pixels follow ``map_saver``:
  occupied 0 (black), free 254 (white), unknown 205; ``map_server`` reads a pixel as the occupancy
  probability ``(255 − pixel) / 255`` (``negate: 0``) and compares it with ``occupied_thresh`` and
  ``free_thresh``. The YAML ``origin`` is the world pose of the lower-left pixel. PGM rows run top to
  bottom, while pfslam's row 0 is the lowest ``y`` (:mod:`pfslam.grid`): the image is flipped vertically.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError
from .geometry import wrap_angle
from .grid import GridSpec

F64 = NDArray[np.float64]

PGM_OCCUPIED, PGM_FREE, PGM_UNKNOWN = 0, 254, 205


# --- TUM trajectories ---------------------------------------------------------------------------


def write_tum(path: str | Path, stamps_s: ArrayLike, poses: ArrayLike) -> Path:
    """Write planar poses as a TUM trajectory file.

    Parameters
    ----------
    path : str or Path
    stamps_s : (K,) array_like of float
        Time stamps, seconds.
    poses : (K, 3) array_like of float
        ``[x_m, y_m, yaw_rad]``.

    Returns
    -------
    Path
        The file written. Numbers are written with 17 significant digits, so :func:`read_tum` gives
        back the same floats (stamps included, which the benchmark matches to the microsecond).
    """
    t = np.asarray(stamps_s, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or t.shape != (len(p),):
        raise ValueError(f"write_tum needs stamps (K,) and poses (K, 3), got {t.shape} and {p.shape}")
    half = p[:, 2] / 2.0
    z = np.zeros(len(p))
    table = np.column_stack([t, p[:, 0], p[:, 1], z, z, z, np.sin(half), np.cos(half)])
    path = Path(path)
    np.savetxt(path, table, fmt="%.17g", header="timestamp x y z qx qy qz qw", comments="# ")
    return path


def read_tum(path: str | Path, report: dict | None = None) -> tuple[F64, F64]:
    """Read a TUM trajectory: ``(stamps_s (K,), poses (K, 3) [x_m, y_m, yaw_rad])``.

    Lines starting with ``#`` and blank lines are skipped. The yaw is the rotation about z of the
    quaternion (for a 3-D trajectory, the yaw of its roll-pitch-yaw decomposition); ``z`` is dropped.
    A quaternion whose norm is off 1 by more than 1e-3 is normalised first and counted in
    ``report["non_unit_quaternions"]`` (when a ``report`` dict is given). A missing file, a line without
    8 numbers, a non-finite value or a zero quaternion raises :class:`~pfslam.errors.InputError` (a
    ``ValueError``) naming the file and line.
    """
    path = Path(path)
    rows: list[list[float]] = []
    lines: list[int] = []
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read a TUM trajectory: {e}") from None
    for n, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        parts = s.replace(",", " ").split()
        if len(parts) != 8:
            raise InputError(f"{path}:{n}: expected 8 numbers 't x y z qx qy qz qw', got {len(parts)}")
        try:
            rows.append([float(x) for x in parts])
        except ValueError:
            raise InputError(f"{path}:{n}: not a number in {s!r}") from None
        lines.append(n)
    if not rows:
        raise InputError(f"{path}: no poses in the file")
    a = np.array(rows)
    if not np.all(np.isfinite(a)):
        raise InputError(f"{path}:{lines[int(np.argmin(np.isfinite(a).all(axis=1)))]}: non-finite values")
    q = a[:, 4:8]
    norm = np.linalg.norm(q, axis=1)
    if np.any(norm < 1e-9):
        raise InputError(f"{path}:{lines[int(np.argmax(norm < 1e-9))]}: the quaternion is zero (no rotation is given)")
    if report is not None:
        report["non_unit_quaternions"] = int(np.sum(np.abs(norm - 1.0) > 1e-3))
    qx, qy, qz, qw = (q / norm[:, None]).T
    yaw = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy**2 + qz**2))
    return a[:, 0], np.column_stack([a[:, 1], a[:, 2], wrap_angle(yaw)])


# --- ROS map_server maps ------------------------------------------------------------------------


def logodds_to_pixels(
    logodds: ArrayLike, occupied_thresh: float = 0.65, free_thresh: float = 0.196
) -> NDArray[np.uint8]:
    """``map_saver`` pixels for a log-odds map, rows as in pfslam (row 0 = lowest ``y``).

    With ``p = 1 / (1 + exp(−logodds))``: occupied (``p > occupied_thresh``) → 0, free
    (``p < free_thresh``) → 254, otherwise unknown → 205.

    >>> logodds_to_pixels([[5.0, -5.0, 0.0]]).tolist()
    [[0, 254, 205]]
    """
    if not 0.0 <= free_thresh < occupied_thresh <= 1.0:
        raise ValueError(f"need 0 <= free_thresh < occupied_thresh <= 1, got {free_thresh}, {occupied_thresh}")
    lo = np.asarray(logodds, dtype=np.float64)
    # Compare in log-odds, which cannot overflow: p > t  <=>  l > log(t / (1 - t)).
    def logit(q: float) -> float:
        return math.inf if q >= 1.0 else (-math.inf if q <= 0.0 else math.log(q / (1.0 - q)))

    out = np.full(lo.shape, PGM_UNKNOWN, dtype=np.uint8)
    out[lo > logit(occupied_thresh)] = PGM_OCCUPIED
    out[lo < logit(free_thresh)] = PGM_FREE
    return out


def write_pgm(path: str | Path, image: ArrayLike) -> Path:
    """Write an 8-bit binary PGM (P5), first image row at the top."""
    img = np.asarray(image)
    if img.ndim != 2 or img.dtype != np.uint8:
        raise ValueError(f"write_pgm needs a 2-D uint8 image, got {img.dtype} {img.shape}")
    path = Path(path)
    with path.open("wb") as f:
        f.write(f"P5\n# pfslam\n{img.shape[1]} {img.shape[0]}\n255\n".encode("ascii"))
        f.write(np.ascontiguousarray(img).tobytes())
    return path


def read_pgm(path: str | Path) -> NDArray[np.uint8]:
    """Read an 8-bit binary PGM (P5) written by any tool (comments in the header allowed)."""
    path = Path(path)
    data = path.read_bytes()
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos : pos + 1].isspace():
            pos += 1
        if pos >= len(data):
            raise ValueError(f"{path}: truncated PGM header")
        if data[pos : pos + 1] == b"#":
            end = data.find(b"\n", pos)
            pos = len(data) if end < 0 else end + 1
            continue
        start = pos
        while pos < len(data) and not data[pos : pos + 1].isspace():
            pos += 1
        tokens.append(data[start:pos])
    pos += 1  # the single whitespace byte after maxval
    if tokens[0] != b"P5":
        raise ValueError(f"{path}: not a binary PGM (magic {tokens[0]!r}, expected b'P5')")
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise ValueError(f"{path}: bad PGM header {tokens!r}") from None
    if maxval != 255:
        raise ValueError(f"{path}: only 8-bit PGM (maxval 255) is supported, got {maxval}")
    pixels = np.frombuffer(data, dtype=np.uint8, count=len(data) - pos, offset=pos)
    if len(pixels) < width * height:
        raise ValueError(f"{path}: truncated PGM: {len(pixels)} pixels, expected {width} x {height}")
    return pixels[: width * height].reshape(height, width).copy()


def write_map_pgm_yaml(
    stem: str | Path,
    logodds: ArrayLike,
    grid: GridSpec,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
) -> tuple[Path, Path]:
    """Write a log-odds map as ``<stem>.pgm`` + ``<stem>.yaml`` for ROS ``map_server``.

    Parameters
    ----------
    stem : str or Path
        Output path without suffix (``out/map`` → ``out/map.pgm``, ``out/map.yaml``).
    logodds : (R, C) array_like of float
        On ``grid`` (row 0 = lowest ``y``).
    grid : GridSpec
    occupied_thresh, free_thresh : float
        Occupancy-probability thresholds (``map_saver``'s defaults), also written into the YAML.

    Returns
    -------
    (pgm_path, yaml_path)
    """
    lo = np.asarray(logodds)
    if lo.shape != grid.shape:
        raise ValueError(f"logodds has shape {lo.shape}, but its grid is {grid.shape}")
    stem = Path(stem)
    pgm, yml = stem.with_name(stem.name + ".pgm"), stem.with_name(stem.name + ".yaml")
    write_pgm(pgm, np.flipud(logodds_to_pixels(lo, occupied_thresh, free_thresh)))
    yml.write_text(
        f"image: {pgm.name}\n"
        f"resolution: {grid.resolution_m!r}\n"
        f"origin: [{grid.x_min_m!r}, {grid.y_min_m!r}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {occupied_thresh!r}\n"
        f"free_thresh: {free_thresh!r}\n",
        encoding="utf-8",
    )
    return pgm, yml


def _yaml_value(text: str) -> object:
    t = text.strip()
    if t.startswith("[") and t.endswith("]"):
        return [float(x) for x in t[1:-1].split(",") if x.strip()]
    if len(t) >= 2 and t[0] == t[-1] and t[0] in "'\"":
        return t[1:-1]
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return t


def read_map_pgm_yaml(yaml_path: str | Path) -> tuple[NDArray[np.uint8], GridSpec, dict]:
    """Read a ``map_server`` map: ``(pixels (R, C) uint8 with row 0 = lowest y, GridSpec, yaml dict)``.

    Reads the flat ``key: value`` YAML that ``map_saver`` and :func:`write_map_pgm_yaml` write; the
    image path is relative to the YAML file. Missing keys raise ``ValueError`` naming the file and key.
    A map whose origin has a rotation is refused (GridSpec is axis-aligned).
    """
    yaml_path = Path(yaml_path)
    meta: dict = {}
    for n, line in enumerate(yaml_path.read_text(encoding="utf-8").splitlines(), start=1):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        if ":" not in s:
            raise ValueError(f"{yaml_path}:{n}: expected 'key: value', got {line!r}")
        key, value = s.split(":", 1)
        meta[key.strip()] = _yaml_value(value)
    for key in ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"):
        if key not in meta:
            raise ValueError(f"{yaml_path}: missing key {key!r}")
    origin = meta["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise ValueError(f"{yaml_path}: 'origin' must be [x, y, yaw], got {origin!r}")
    if origin[2] != 0.0:
        raise ValueError(f"{yaml_path}: rotated map origins (yaw {origin[2]}) are not supported")
    image = read_pgm(yaml_path.parent / str(meta["image"]))
    if int(meta["negate"]) != 0:
        image = 255 - image
    pixels = np.flipud(image).copy()
    grid = GridSpec(float(meta["resolution"]), float(origin[0]), float(origin[1]), pixels.shape[0], pixels.shape[1])
    return pixels, grid, meta
