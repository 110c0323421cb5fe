"""THOR RGB-D files in the course's layout (the Kinect of data_0, data_3 and data_4), written and read.

The course shipped, beside ``train_lidarK.mat`` and ``train_jointK.mat``:

=================================  ================================================================
``DEPTH_K.mat``                    a ``1 × F`` cell array ``DEPTH`` of ``1 × 1`` structs, one per depth frame
``RGB_K_1.mat``, ``RGB_K_2.mat``…  cell arrays ``RGB`` of at most 300 colour frames each, in order
``cameraParam/IRcam_Calib_result.pkl``    depth (IR) camera intrinsics: ``fc``, ``cc``, ``kc``, ``alpha_c``, ``nx``, ``ny``
``cameraParam/RGBcamera_Calib_result.pkl`` colour camera intrinsics, the same keys
``cameraParam/exParams.pkl``       ``R`` (3 × 3) and ``T`` (3, millimetres): ``p_rgb = R p_depth + T``
=================================  ================================================================

Each frame's struct has the 16 fields the public student loaders index by position, in this order:
``t, width, imu_rpy, id, odom, head_angles, c, sz, vel, rsz, body_height, tr, bpp, name, height`` and
last ``image`` (``height × width × 3`` uint8, RGB order) or ``depth`` (``height × width`` uint16,
millimetres, 0 = no reading). ``t`` is the stamp in seconds, ``id`` the frame number (a depth frame
and the colour frame taken with it share it), ``head_angles`` ``[neck_yaw_rad, head_pitch_rad]`` at
``t``, ``odom`` the odometry pose ``[x_m, y_m, yaw_rad]``, ``body_height`` 0.93 m; ``imu_rpy`` and
``vel`` are zeros, ``c`` the encoding (``"raw"``), ``sz``/``rsz`` the bytes of the image, ``bpp`` bytes
per pixel, ``name`` ``"rgb"`` or ``"depth"``, ``tr`` unused (0).

:func:`read_rgbd` reads a folder back into an :class:`RgbdLog`. It is forgiving where a partial data
set is still useful and strict where nothing would be: an unreadable (missing, truncated) ``RGB_K_j.mat``
or a frame of the wrong shape is skipped and counted in ``info``; a missing ``DEPTH_K.mat`` or
calibration is one clear error. pfslam writes the calibration pickles with plain lists and numbers; they are
read with an unpickler that admits nothing but NumPy arrays (as in the course's own files), so a foreign
file cannot run code.
"""

from __future__ import annotations

import io
import os
import pickle
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]

FRAME_FIELDS = ("t", "width", "imu_rpy", "id", "odom", "head_angles", "c", "sz", "vel", "rsz", "body_height",
                "tr", "bpp", "name", "height")
RGB_FRAMES_PER_FILE = 300
CALIB_DIR = "cameraParam"
CALIB_FILES = {"depth": "IRcam_Calib_result.pkl", "rgb": "RGBcamera_Calib_result.pkl", "extrinsics": "exParams.pkl"}


@dataclass(frozen=True)
class Intrinsics:
    """A pinhole camera: focal lengths and principal point in pixels, image size.

    Examples
    --------
    >>> k = Intrinsics(100.0, 100.0, 49.5, 39.5, 100, 80)
    >>> k.project(np.array([[0.0, 0.0, 2.0]])).tolist()
    [[49.5, 39.5]]
    >>> k.scaled(2).width_px, k.scaled(2).cx_px
    (50, 24.5)
    """

    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    width_px: int
    height_px: int

    def scaled(self, factor: int) -> Intrinsics:
        """The same camera with pixels ``factor`` times larger (pixel centres kept consistent)."""
        f = float(factor)
        return Intrinsics(self.fx_px / f, self.fy_px / f, (self.cx_px + 0.5) / f - 0.5, (self.cy_px + 0.5) / f - 0.5,
                          int(self.width_px // factor), int(self.height_px // factor))

    def pixel_rays(self) -> F64:
        """``(H·W, 3)`` rays ``[(u - cx) / fx, (v - cy) / fy, 1]`` of every pixel, row-major (``v`` then ``u``)."""
        v, u = np.mgrid[0:self.height_px, 0:self.width_px].astype(np.float64)
        return np.stack([(u.ravel() - self.cx_px) / self.fx_px, (v.ravel() - self.cy_px) / self.fy_px,
                         np.ones(u.size)], axis=1)

    def project(self, points_optical: ArrayLike) -> F64:
        """``(N, 2)`` pixel coordinates ``[u, v]`` of ``(N, 3)`` points in the optical frame (``z > 0``)."""
        p = np.asarray(points_optical, dtype=np.float64)
        return np.stack([self.fx_px * p[:, 0] / p[:, 2] + self.cx_px, self.fy_px * p[:, 1] / p[:, 2] + self.cy_px], axis=1)

    def as_calib(self) -> dict[str, Any]:
        """The course's calibration dictionary (``fc``, ``cc``, ``kc``, ``alpha_c``, ``nx``, ``ny``), plain floats."""
        return {"fc": [self.fx_px, self.fy_px], "cc": [self.cx_px, self.cy_px], "kc": [0.0] * 5,
                "alpha_c": 0.0, "nx": self.width_px, "ny": self.height_px}

    @classmethod
    def from_calib(cls, d: dict[str, Any]) -> Intrinsics:
        """Inverse of :meth:`as_calib`."""
        return cls(float(d["fc"][0]), float(d["fc"][1]), float(d["cc"][0]), float(d["cc"][1]), int(d["nx"]), int(d["ny"]))


def rgbd_files(k: int) -> dict[str, str]:
    """File names of data set ``k``: ``depth`` and the ``rgb`` pattern (``{j}`` = 1, 2, …)."""
    return {"depth": f"DEPTH_{k}.mat", "rgb": f"RGB_{k}_{{j}}.mat"}


def _frames_cell(name: str, t_s: F64, ids: NDArray[np.int64], head_rad: F64, odom: F64, images: np.ndarray,
                 last: str) -> np.ndarray:
    cell = np.empty((1, len(t_s)), dtype=object)
    for i in range(len(t_s)):
        img = images[i]
        bpp = img.dtype.itemsize * (img.shape[2] if img.ndim == 3 else 1)
        cell[0, i] = {
            "t": np.array([[float(t_s[i])]]), "width": np.array([[img.shape[1]]], dtype=np.float64),
            "imu_rpy": np.zeros((1, 3)), "id": np.array([[int(ids[i])]], dtype=np.float64),
            "odom": np.asarray(odom[i], dtype=np.float64).reshape(1, 3),
            "head_angles": np.asarray(head_rad[i], dtype=np.float64).reshape(1, 2),
            "c": "raw", "sz": np.array([[img.nbytes]], dtype=np.float64), "vel": np.zeros((1, 3)),
            "rsz": np.array([[img.nbytes]], dtype=np.float64), "body_height": np.array([[0.93]]),
            "tr": np.zeros((1, 1)), "bpp": np.array([[bpp]], dtype=np.float64), "name": name,
            "height": np.array([[img.shape[0]]], dtype=np.float64), last: img,
        }
    return cell


def write_depth_mat(path: str | os.PathLike[str], t_s: ArrayLike, ids: ArrayLike, head_angles_rad: ArrayLike,
                    odom: ArrayLike, depth_mm: NDArray[np.uint16]) -> None:
    """Write ``DEPTH_K.mat``.

    Parameters
    ----------
    t_s : (F,) array_like of float — stamps, seconds
    ids : (F,) array_like of int — frame numbers
    head_angles_rad : (F, 2) array_like of float — ``[neck_yaw, head_pitch]`` at the stamps
    odom : (F, 3) array_like of float — odometry pose at the stamps
    depth_mm : (F, H, W) ndarray of uint16 — 0 = no reading
    """
    cell = _frames_cell("depth", np.asarray(t_s, dtype=np.float64), np.asarray(ids), np.asarray(head_angles_rad),
                        np.asarray(odom), np.asarray(depth_mm, dtype=np.uint16), "depth")
    scipy.io.savemat(path, {"DEPTH": cell}, do_compression=False)


def write_rgb_mats(folder: str | os.PathLike[str], k: int, t_s: ArrayLike, ids: ArrayLike,
                   head_angles_rad: ArrayLike, odom: ArrayLike, rgb: NDArray[np.uint8], first_file: int = 1) -> list[Path]:
    """Write ``RGB_K_j.mat`` files of at most :data:`RGB_FRAMES_PER_FILE` frames, from ``j = first_file``.

    ``rgb`` is ``(G, h, w, 3)`` uint8 in RGB order; the other arguments as in :func:`write_depth_mat`.
    Returns the files written.
    """
    t = np.asarray(t_s, dtype=np.float64)
    ids_a, head, od = np.asarray(ids), np.asarray(head_angles_rad), np.asarray(odom)
    out = []
    pattern = rgbd_files(k)["rgb"]
    for n, i0 in enumerate(range(0, len(t), RGB_FRAMES_PER_FILE)):
        sl = slice(i0, i0 + RGB_FRAMES_PER_FILE)
        path = Path(folder) / pattern.format(j=first_file + n)
        scipy.io.savemat(path, {"RGB": _frames_cell("rgb", t[sl], ids_a[sl], head[sl], od[sl], rgb[sl], "image")},
                         do_compression=False)
        out.append(path)
    return out


def write_camera_params(folder: str | os.PathLike[str], depth_calib: dict[str, Any], rgb_calib: dict[str, Any],
                        R_rgb_depth: ArrayLike, t_rgb_depth_m: ArrayLike) -> None:
    """Write ``cameraParam/*.pkl`` (plain lists and floats; ``T`` in millimetres as in the course)."""
    d = Path(folder) / CALIB_DIR
    d.mkdir(parents=True, exist_ok=True)
    ex = {"R": np.asarray(R_rgb_depth, dtype=np.float64).tolist(),
          "T": (np.asarray(t_rgb_depth_m, dtype=np.float64) * 1000.0).tolist()}
    for key, doc in (("depth", depth_calib), ("rgb", rgb_calib), ("extrinsics", ex)):
        (d / CALIB_FILES[key]).write_bytes(pickle.dumps(doc, protocol=2))


#: The only globals a calibration pickle may name: what NumPy arrays and scalars pickle to (the course's
#: own files hold arrays). Anything else — the way a pickle runs code — is refused.
_PICKLE_ALLOWED = {
    ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "scalar"),
    ("numpy", "ndarray"), ("numpy", "dtype"),
    ("_codecs", "encode"),  # how protocol 2 spells a bytes object (the array's data) in Python 3
}


class _PlainUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:  # noqa: D102 - only NumPy's array reconstruction
        if (module, name) in _PICKLE_ALLOWED:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f"refusing {module}.{name}: calibration files hold only numbers and arrays")


def read_calib_pickle(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A calibration pickle of numbers, lists and NumPy arrays (keys ``str`` or Python 2 ``bytes``),
    read without importing any other class."""
    doc = _PlainUnpickler(io.BytesIO(Path(path).read_bytes()), encoding="latin1").load()
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: expected a dictionary, got {type(doc).__name__}")
    return {k.decode() if isinstance(k, bytes) else str(k): v for k, v in doc.items()}


@dataclass(frozen=True, eq=False)
class RgbdLog:
    """RGB-D frames of one data set as read by :func:`read_rgbd`.

    Attributes
    ----------
    depth_stamps_s : (F,) float64;  depth_ids : (F,) int64
    depth_m : (F, H, W) float32 — metres along the optical axis, 0 = no reading
    depth_head_angles_rad : (F, 2) float64
    rgb_stamps_s : (G,) float64;  rgb_ids : (G,) int64
    rgb : (G, h, w, 3) uint8
    calib : dict — ``depth`` and ``rgb`` calibration dictionaries, ``R`` (3, 3) and ``T_m`` (3,)
    info : dict — counts of what was skipped, and why
    """

    depth_stamps_s: F64
    depth_ids: NDArray[np.int64]
    depth_m: NDArray[np.float32]
    depth_head_angles_rad: F64
    rgb_stamps_s: F64
    rgb_ids: NDArray[np.int64]
    rgb: NDArray[np.uint8]
    calib: dict[str, Any]
    info: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.depth_stamps_s)


def _read_cell(path: Path, var: str, last: str) -> list[dict[str, Any]]:
    cell = scipy.io.loadmat(path, variable_names=[var])[var]
    out = []
    for m in cell.ravel():
        rec = m[0, 0] if isinstance(m, np.ndarray) and m.dtype.names is None and m.size == 1 else m
        if isinstance(rec, np.ndarray) and rec.dtype.names is not None:
            rec = rec.ravel()[0]
        out.append({"t": float(np.asarray(rec["t"]).ravel()[0]), "id": int(np.asarray(rec["id"]).ravel()[0]),
                    "head_angles": np.asarray(rec["head_angles"], dtype=np.float64).ravel(),
                    "data": np.asarray(rec[last])})
    return out


def _depth_m(frames_mm: list[np.ndarray]) -> NDArray[np.float32]:
    out = np.empty((len(frames_mm),) + frames_mm[0].shape, dtype=np.float32)
    for i, f in enumerate(frames_mm):
        np.divide(f, np.float32(1000.0), out=out[i], dtype=np.float32)
    return out


def has_rgbd(folder: str | os.PathLike[str], k: int) -> bool:
    """Whether ``folder`` holds ``DEPTH_K.mat`` (the RGB-D part of data set ``k``)."""
    return (Path(folder) / rgbd_files(k)["depth"]).exists()


def read_rgbd(folder: str | os.PathLike[str], k: int) -> RgbdLog:
    """Read the RGB-D files of data set ``k`` in ``folder`` (see the module docstring for what is skipped).

    Raises
    ------
    FileNotFoundError
        No ``DEPTH_K.mat`` or no calibration.
    ValueError
        ``DEPTH_K.mat`` cannot be read, or no depth frame has the calibration's image size.
    """
    d = Path(folder)
    names = rgbd_files(k)
    depth_path = d / names["depth"]
    if not depth_path.exists():
        raise FileNotFoundError(f"{depth_path} does not exist: {d} has no RGB-D frames")
    calib: dict[str, Any] = {}
    for key in ("depth", "rgb", "extrinsics"):
        p = d / CALIB_DIR / CALIB_FILES[key]
        if not p.exists():
            raise FileNotFoundError(f"{p} does not exist: the RGB-D frames of {d} have no calibration")
        calib[key] = read_calib_pickle(p)
    calib["R"] = np.asarray(calib["extrinsics"]["R"], dtype=np.float64).reshape(3, 3)
    calib["T_m"] = np.asarray(calib["extrinsics"]["T"], dtype=np.float64).reshape(3) / 1000.0
    info: dict[str, Any] = {"depth_frames_in": 0, "depth_frames_bad_shape": 0, "rgb_files": 0,
                            "rgb_files_unreadable": [], "rgb_frames_in": 0, "rgb_frames_bad_shape": 0}
    try:
        dep = _read_cell(depth_path, "DEPTH", "depth")
    except Exception as e:  # truncated or foreign file: nothing to map from
        raise ValueError(f"{depth_path}: cannot read the depth frames ({type(e).__name__}: {e})") from e
    dh, dw = int(calib["depth"]["ny"]), int(calib["depth"]["nx"])
    info["depth_frames_in"] = len(dep)
    good = [f for f in dep if f["data"].shape == (dh, dw)]
    info["depth_frames_bad_shape"] = len(dep) - len(good)
    if not good:
        raise ValueError(f"{depth_path}: no depth frame of {dh} x {dw} pixels (the calibration's size)")
    rh, rw = int(calib["rgb"]["ny"]), int(calib["rgb"]["nx"])
    pat = re.compile(rf"^RGB_{k}_(\d+)\.mat$")
    files = sorted((int(m.group(1)), p) for p in d.iterdir() if (m := pat.match(p.name)))
    rgb: list[dict[str, Any]] = []
    rgb_blocks: list[np.ndarray] = []
    for _, p in files:
        info["rgb_files"] += 1
        try:
            frames = _read_cell(p, "RGB", "image")
        except Exception as e:  # a missing or truncated file loses its frames, not the data set
            info["rgb_files_unreadable"].append(f"{p.name}: {type(e).__name__}")
            continue
        info["rgb_frames_in"] += len(frames)
        ok = [f for f in frames if f["data"].shape == (rh, rw, 3) and f["data"].dtype == np.uint8]
        info["rgb_frames_bad_shape"] += len(frames) - len(ok)
        if ok:
            rgb_blocks.append(np.stack([f.pop("data") for f in ok]))  # one array per file, not per frame
        rgb += ok
    order = np.argsort([f["t"] for f in good], kind="stable")
    good = [good[i] for i in order]
    return RgbdLog(
        depth_stamps_s=np.array([f["t"] for f in good], dtype=np.float64),
        depth_ids=np.array([f["id"] for f in good], dtype=np.int64),
        depth_m=_depth_m([f["data"] for f in good]),
        depth_head_angles_rad=np.stack([f["head_angles"][:2] for f in good]),
        rgb_stamps_s=np.array([f["t"] for f in rgb], dtype=np.float64),
        rgb_ids=np.array([f["id"] for f in rgb], dtype=np.int64),
        rgb=np.concatenate(rgb_blocks) if rgb_blocks else np.zeros((0, rh, rw, 3), dtype=np.uint8),
        calib=calib,
        info=info,
    )
