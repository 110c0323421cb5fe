"""The texture map: the floor coloured from the head-mounted RGB-D camera, along a trajectory.

For each depth frame at stamp ``t`` (:class:`~pfslam.logs.rgbd.RgbdLog`):

1. the body pose at ``t`` is interpolated from a trajectory (the filter's, or the truth) — linear in
   ``x, y`` and in the unwrapped yaw; frames outside the trajectory's time span are skipped and counted;
2. each depth pixel ``(u, v)`` with a reading ``Z`` back-projects to ``p_d = Z K_d⁻¹ [u, v, 1]ᵀ``;
3. its colour is registered: ``p_rgb = R p_d + T`` (``exParams``) projects into the colour frame with the
   same ``id`` at ``K_rgb p_rgb``; the nearest pixel gives the colour (frames without a colour frame are
   skipped and counted);
4. the point moves to the world,
   ``p_w = T_world_body(x, y, yaw) · T_body_head(neck_yaw, head_pitch) · T_head_kinect · p_d``,
   with the joint angles the frame carries;
5. points with ``|z_w| <= floor_height_m`` are floor; each colours the grid cell under it.

The cell's colour is a **weighted mean** of its samples with weight ``1 / Z²``
(:attr:`TextureConfig.depth_power` = 2; 0 is the plain running mean).

*The error model.* A sample's colour is the floor's colour at a point displaced from the true one by
(i) the pixel's footprint on the floor, whose side grows like ``Z / f`` (area ``Z²``), (ii) the depth noise,
``σ_Z ∝ Z²`` along the ray, and (iii) the pose error of its frame, ``δ_xy + δθ · ρ`` (``ρ`` the point's
horizontal distance from the body). The weighted mean's optimal weight is the inverse of a sample's error
variance; (i) and the heading term of (iii) both grow like ``Z²`` (``ρ ≈ Z`` over the floor), so ``1 / Z²``
is that inverse (and the weight that makes every square metre of floor seen count alike). The translation
``δ_xy``, though, is the same for every pixel of a frame and, since the filter's error drifts slowly, for
the frames of the next tens of seconds: no per-sample weight can average it out, and a weight or a
selection rule can only help a cell also seen from a better pose.

*Measured* (``scripts/texture_study.py``, ``best`` with 2,000 particles, cached trajectories; PSNR from the
true / the filter's poses). data_0: plain mean 35.87 / 32.96 dB, ``1 / Z²`` 36.05 / 33.00, ``1 / Z⁴``
36.11 / 33.00, ``1 / Z⁸`` 36.05 / 32.93; the weighted median per channel (robust to outliers) 35.82 /
32.88; the nearest view only (per cell the samples within one cell of the smallest ``ρ``: the smallest
expected displacement) 34.22 / 31.93. None closes the 3.05 dB gap because the filter's error there is a
translation: heading rms 0.11° (under 1 cm at 4.5 m), translation rms 3.3 cm in two stretches of about
5 cm along a corridor; with the filter's heading and the true ``x, y`` the map reaches 36.01 dB, with the
true heading and the filter's ``x, y`` 32.82 dB. Of the 62.7 k floor cells seen from a frame with a
translation error of 2.5 cm or more, only 6.2 k are also seen from one under 1 cm, so even weighting each
frame by its *true* pose error (``Z⁻² / (e² + s²)``, s = 0.5–2 cm, an oracle) gives 33.04–33.05 dB. Over the
cells seen only from frames whose error is under 2.5 cm the gap is 0.73 dB (33.51 / 32.78 dB). The gap is
the filter's; it takes better poses (a smoother or a pose graph), not a cell rule. data_3 (filter
translation rms 7 mm): 31.01 / 30.85 dB with ``1 / Z²``, the other rules within 0.6 dB, none better than
0.11 dB. data_4 (the filter 0.2–1.4 m off after t ≈ 280 s): 35.03 / 18.10 dB, every rule 17.9–18.2 dB; over
the cells seen only from frames under 2.5 cm (5.4 % of the floor) 38.22 / 38.74 dB, under 10 cm (40 %)
35.37 / 30.65 dB. With the poses of ``rbpf-thor`` instead (30 particles, simulator seed 0; their
``trajectory.tum`` mapped by :func:`texture_map`, as ``scripts/texture_study.py --runs`` does; one run
each): the runs of ``sweeps/results/rbpf_thor/before_weigh_prior.md`` (ATE 0.050 and 0.055 m, against
``best``'s 0.033 and 0.83) give data_0 30.12 dB, data_4 29.67 dB; those of ``table.md`` (the weights with
the motion prior: 0.031 and 0.076 m) data_0 32.54 dB, data_4 27.49 dB. So on data_4 a filter that is not
lost clears 20 dB; on data_0 ``best``'s path still maps best (33.00 dB). Climbing every scan's pose of
``best``'s data_0 path on ``best``'s own final map (a scratch probe, as ``rbpf-thor``'s final refinement
does on its particle's map) made it worse: ATE 0.033 → 0.074 m, 33.00 → 31.82 dB.

Frames are projected :data:`FRAMES_PER_CHUNK` at a time by one numba kernel (:func:`floor_samples` returns
the samples themselves, for studies of the cell rule) and accumulated into per-cell weighted sums; the mean
is their ratio. data_0 (3,222 frames, 8.8 M floor samples): 0.5 s of CPU per map, 4 s to read the files.

Metrics (:func:`texture_metrics`) against the true floor texture on the same grid, over the observed
floor cells: PSNR (dB, on 0–255 RGB) and the mean CIE76 colour difference ΔE in CIELAB (D65); the
coverage is the observed share of the true floor cells.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .geometry import rot_z, transform
from .grid import GridSpec
from .robot import ThorHead

if TYPE_CHECKING:
    from .logs.log import ScanLog
    from .logs.rgbd import RgbdLog

F64 = NDArray[np.float64]

@dataclass(frozen=True)
class TextureConfig:
    """Options of :func:`texture_map`.

    Attributes
    ----------
    floor_height_m : float
        Points with ``|z_world| <= floor_height_m`` are floor (3 σ of the depth noise at 3 m is 6 cm).
    depth_power : float
        Each sample weighs ``Z^-depth_power``: 2 (default) is the ``1 / Z²`` rule of the module
        docstring, 0 the plain running mean.
    depth_min_m, depth_max_m : float
        Readings outside are ignored.
    """

    floor_height_m: float = 0.06
    depth_power: float = 2.0
    depth_min_m: float = 0.5
    depth_max_m: float = 4.5

    def __post_init__(self) -> None:
        if not self.floor_height_m > 0:
            raise ValueError(f"floor_height_m must be positive, got {self.floor_height_m}")
        if not self.depth_min_m > 0:
            raise ValueError(f"depth_min_m must be positive, got {self.depth_min_m}")


@dataclass(frozen=True, eq=False)
class TextureMap:
    """A texture map on a grid (map frame).

    Attributes
    ----------
    grid : GridSpec
    rgb : (rows, cols, 3) float32 — mean colour, 0–255; 0 where ``count == 0``
    weight : (rows, cols) float64 — sum of the weights
    count : (rows, cols) int64 — floor samples per cell
    info : dict — frames used and skipped (with reasons), points, wall time
    """

    grid: GridSpec
    rgb: NDArray[np.float32]
    weight: F64
    count: NDArray[np.int64]
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def observed(self) -> NDArray[np.bool_]:
        """``(rows, cols)`` cells with at least one floor sample."""
        return self.count > 0


def interpolate_poses(stamps_s: ArrayLike, pose: ArrayLike, query_s: ArrayLike) -> tuple[F64, NDArray[np.bool_]]:
    """Poses at ``query_s`` from a trajectory, and which queries lie inside its time span.

    Parameters
    ----------
    stamps_s : (K,) array_like of float — increasing
    pose : (K, 3) array_like of float — ``[x_m, y_m, yaw_rad]``
    query_s : (Q,) array_like of float

    Returns
    -------
    pose_q : (Q, 3) ndarray of float64
        Linear in ``x, y`` and in the unwrapped yaw (then wrapped); clamped outside.
    inside : (Q,) ndarray of bool
        ``stamps_s[0] <= q <= stamps_s[-1]``.

    Examples
    --------
    >>> p, ok = interpolate_poses([0.0, 1.0], [[0, 0, 3.0], [1, 0, -3.0]], [0.5, 2.0])
    >>> p.round(3).tolist(), ok.tolist()
    ([[0.5, 0.0, -3.142], [1.0, 0.0, -3.0]], [True, False])
    """
    t = np.asarray(stamps_s, dtype=np.float64)
    p = np.asarray(pose, dtype=np.float64).reshape(-1, 3)
    q = np.asarray(query_s, dtype=np.float64)
    yaw = np.interp(q, t, np.unwrap(p[:, 2]))
    out = np.stack([np.interp(q, t, p[:, 0]), np.interp(q, t, p[:, 1]), (yaw + np.pi) % (2 * np.pi) - np.pi], axis=1)
    return out, (q >= t[0]) & (q <= t[-1])


def camera_poses(pose: ArrayLike, joints_rad: ArrayLike, head: ThorHead | None = None) -> F64:
    """``(F, 4, 4)`` ``T_world_depth = T_world_body · T_body_head(joints) · T_head_kinect``.

    Parameters
    ----------
    pose : (F, 3) array_like of float — body poses ``[x_m, y_m, yaw_rad]`` (the body at ``com_height_m``)
    joints_rad : (F, 2) array_like of float — ``[neck_yaw_rad, head_pitch_rad]``
    """
    head = ThorHead() if head is None else head
    p = np.asarray(pose, dtype=np.float64).reshape(-1, 3)
    j = np.asarray(joints_rad, dtype=np.float64).reshape(-1, 2)
    T_world_body = transform(rot_z(p[:, 2]), np.stack([p[:, 0], p[:, 1], np.full(len(p), head.com_height_m)], axis=1))
    return T_world_body @ head.T_body_head(j[:, 0], j[:, 1]) @ head.T_head_kinect()


def floor_pixels(depth_m: ArrayLike, calib: dict[str, Any], T_world_depth: ArrayLike,
                 config: TextureConfig | None = None) -> NDArray[np.bool_]:
    """``(H, W)`` mask of the depth pixels of one frame that :func:`texture_map` keeps as floor.

    Parameters
    ----------
    depth_m : (H, W) array_like of float — depth along the optical axis, 0 = no reading
    calib : dict — :attr:`pfslam.logs.rgbd.RgbdLog.calib`
    T_world_depth : (4, 4) array_like of float — the frame's pose (:func:`camera_poses`)
    config : TextureConfig, optional
    """
    from .logs.rgbd import Intrinsics

    config = TextureConfig() if config is None else config
    d = np.asarray(depth_m, dtype=np.float64)
    rays = Intrinsics.from_calib(calib["depth"]).pixel_rays()
    z = d.ravel()
    T = np.asarray(T_world_depth, dtype=np.float64)
    world_z = (rays * z[:, None]) @ T[2, :3] + T[2, 3]
    ok = (z >= config.depth_min_m) & (z <= config.depth_max_m) & (np.abs(world_z) <= config.floor_height_m)
    return ok.reshape(d.shape)


@numba.njit(cache=True)
def _floor_samples(T_wd: np.ndarray, frames: np.ndarray, rgb_index: np.ndarray, depth: np.ndarray, rgb: np.ndarray,
                   rays: np.ndarray, A: np.ndarray, fxr: float, fyr: float, cxr: float, cyr: float,
                   zmin: float, zmax: float, floor_h: float, x0: float, y0: float, res: float, rows: int, cols: int,
                   cell: np.ndarray, colour: np.ndarray, z_out: np.ndarray, frame_out: np.ndarray,
                   height_out: np.ndarray) -> int:
    """The floor samples of ``frames`` into ``cell``, ``colour``, ``z_out``, ``frame_out`` and ``height_out``
    (``|z_world|``, which ``floor_h`` bounds); returns how many."""
    hr, wr = rgb.shape[1], rgb.shape[2]
    n = 0
    for f in frames:
        T = T_wd[f]
        g = rgb_index[f]
        d = depth[f]
        for p in range(rays.shape[0]):
            z = d[p]
            if z < zmin or z > zmax:
                continue
            xd = rays[p, 0] * z
            yd = rays[p, 1] * z
            wz = T[2, 0] * xd + T[2, 1] * yd + T[2, 2] * z + T[2, 3]
            if abs(wz) > floor_h:
                continue
            zr = A[2, 0] * xd + A[2, 1] * yd + A[2, 2] * z + A[2, 3]
            if zr <= 0.0:
                continue
            xr = A[0, 0] * xd + A[0, 1] * yd + A[0, 2] * z + A[0, 3]
            yr = A[1, 0] * xd + A[1, 1] * yd + A[1, 2] * z + A[1, 3]
            u = int(np.floor(fxr * xr / zr + cxr + 0.5))
            v = int(np.floor(fyr * yr / zr + cyr + 0.5))
            if u < 0 or v < 0 or u >= wr or v >= hr:
                continue
            wx = T[0, 0] * xd + T[0, 1] * yd + T[0, 2] * z + T[0, 3]
            wy = T[1, 0] * xd + T[1, 1] * yd + T[1, 2] * z + T[1, 3]
            c = int(np.floor((wx - x0) / res))
            r = int(np.floor((wy - y0) / res))
            if r < 0 or c < 0 or r >= rows or c >= cols:
                continue
            cell[n] = r * cols + c
            for ch in range(3):
                colour[n, ch] = rgb[g, v, u, ch]
            z_out[n] = z
            frame_out[n] = f
            height_out[n] = abs(wz)
            n += 1
    return n


@numba.njit(cache=True)
def _accumulate_heights(cell: np.ndarray, colour: np.ndarray, z: np.ndarray, height: np.ndarray, floor_h: np.ndarray,
                        power: float, sums: np.ndarray, wsum: np.ndarray, count: np.ndarray) -> None:
    """Add each sample with weight ``z^-power`` to the flat per-cell sums of every map ``k`` whose floor bound
    it is within (``height <= floor_h[k]``): one pass, each weight computed once, each map's additions in the
    order of the samples (bincount would take five passes a map)."""
    for i in range(cell.shape[0]):
        w = float(z[i]) ** -power
        c = cell[i]
        for k in range(floor_h.shape[0]):
            if height[i] > floor_h[k]:  # the kernel's test: floor is |z_world| <= floor_height_m
                continue
            for ch in range(3):
                sums[k, c, ch] += w * colour[i, ch]
            wsum[k, c] += w
            count[k, c] += 1


@dataclass(frozen=True, eq=False)
class FloorSamples:
    """Floor samples of RGB-D frames: one row per depth pixel kept as floor.

    Attributes
    ----------
    cell : (S,) int64 — flat cell index ``row * cols + col`` on the grid
    rgb : (S, 3) uint8 — registered colour
    depth_m : (S,) float32 — the pixel's depth ``Z``
    frame : (S,) int32 — index of the depth frame in the :class:`~pfslam.logs.rgbd.RgbdLog`
    """

    cell: NDArray[np.int64]
    rgb: NDArray[np.uint8]
    depth_m: NDArray[np.float32]
    frame: NDArray[np.int32]


#: Depth frames projected at a time: bounds the samples held in memory (256 reduced frames: 3.5 M samples, 66 MB).
FRAMES_PER_CHUNK = 256


def _frame_setup(rgbd: RgbdLog, stamps_s: ArrayLike, pose: ArrayLike, frames: ArrayLike | None,
                 head: ThorHead | None) -> tuple[F64, NDArray[np.int64], NDArray[np.bool_], dict[str, Any]]:
    """Camera poses, colour frame of each depth frame, which frames to use, and the skip counts."""
    pose_q, inside = interpolate_poses(stamps_s, pose, rgbd.depth_stamps_s)
    position = {int(i): n for n, i in enumerate(rgbd.rgb_ids)}
    rgb_index = np.array([position.get(int(i), -1) for i in rgbd.depth_ids], dtype=np.int64)
    has_colour = rgb_index >= 0
    wanted = np.ones(len(rgbd), dtype=bool)
    if frames is not None:
        wanted = np.zeros(len(rgbd), dtype=bool)
        wanted[np.asarray(frames)] = True
    use = inside & has_colour & wanted
    info: dict[str, Any] = {"frames": int(len(rgbd)), "frames_used": int(use.sum()),
                            "skipped_outside_trajectory": int(np.sum(wanted & ~inside)),
                            "skipped_without_colour": int(np.sum(wanted & inside & ~has_colour))}
    if not use.any():
        raise ValueError(f"texture_map: no usable RGB-D frame ({info['skipped_outside_trajectory']} outside the "
                         f"trajectory's {np.min(stamps_s):.3f} … {np.max(stamps_s):.3f} s, "
                         f"{info['skipped_without_colour']} without a colour frame)")
    T_wd = np.ascontiguousarray(camera_poses(pose_q, rgbd.depth_head_angles_rad, head))
    return T_wd, rgb_index, use, info


def _sample_chunks(rgbd: RgbdLog, T_wd: F64, rgb_index: NDArray[np.int64], use: NDArray[np.bool_], grid: GridSpec,
                   config: TextureConfig) -> Any:
    """Yield ``(FloorSamples, |z_world| (S,) float64)`` of :data:`FRAMES_PER_CHUNK` used frames at a time."""
    from .logs.rgbd import Intrinsics

    k_d = Intrinsics.from_calib(rgbd.calib["depth"])
    k_rgb = Intrinsics.from_calib(rgbd.calib["rgb"])
    A = np.zeros((4, 4))
    A[:3, :3] = rgbd.calib["R"]
    A[:3, 3] = rgbd.calib["T_m"]
    A[3, 3] = 1.0
    depth = rgbd.depth_m.reshape(len(rgbd), -1)
    rays = np.ascontiguousarray(k_d.pixel_rays())
    rgb = rgbd.rgb if len(rgbd.rgb) else np.zeros((1, k_rgb.height_px, k_rgb.width_px, 3), dtype=np.uint8)
    ids = np.flatnonzero(use)
    for i0 in range(0, len(ids), FRAMES_PER_CHUNK):
        chunk = ids[i0:i0 + FRAMES_PER_CHUNK]
        cap = len(chunk) * len(rays)
        cell = np.empty(cap, dtype=np.int64)
        colour = np.empty((cap, 3), dtype=np.uint8)
        z = np.empty(cap, dtype=np.float32)
        frame = np.empty(cap, dtype=np.int32)
        height = np.empty(cap, dtype=np.float64)
        n = _floor_samples(T_wd, chunk, np.maximum(rgb_index, 0), depth, rgb, rays, A,
                           k_rgb.fx_px, k_rgb.fy_px, k_rgb.cx_px, k_rgb.cy_px, config.depth_min_m, config.depth_max_m,
                           config.floor_height_m, grid.x_min_m, grid.y_min_m, grid.resolution_m, grid.rows, grid.cols,
                           cell, colour, z, frame, height)
        yield FloorSamples(cell[:n], colour[:n], z[:n], frame[:n]), height[:n]


def floor_samples(rgbd: RgbdLog, stamps_s: ArrayLike, pose: ArrayLike, grid: GridSpec,
                  config: TextureConfig | None = None, head: ThorHead | None = None,
                  frames: ArrayLike | None = None) -> FloorSamples:
    """Every floor sample of the frames of ``rgbd`` along a trajectory (what :func:`texture_map` averages).

    The arguments are those of :func:`texture_map`. Memory: 19 bytes a sample (data_0: 8.8 M samples, 170 MB);
    for studies of the cell rule, not for ``pfslam run``.
    """
    config = TextureConfig() if config is None else config
    T_wd, rgb_index, use, _ = _frame_setup(rgbd, stamps_s, pose, frames, head)
    parts = [p for p, _ in _sample_chunks(rgbd, T_wd, rgb_index, use, grid, config)]
    return FloorSamples(np.concatenate([p.cell for p in parts]), np.concatenate([p.rgb for p in parts]),
                        np.concatenate([p.depth_m for p in parts]), np.concatenate([p.frame for p in parts]))


def texture_map(rgbd: RgbdLog, stamps_s: ArrayLike, pose: ArrayLike, grid: GridSpec,
                config: TextureConfig | None = None, head: ThorHead | None = None,
                frames: ArrayLike | None = None) -> TextureMap:
    """Colour the floor cells of ``grid`` from the frames of ``rgbd`` along a trajectory.

    Parameters
    ----------
    rgbd : RgbdLog
    stamps_s : (K,) array_like of float
        Trajectory stamps (e.g. the scans').
    pose : (K, 3) array_like of float
        Body poses ``[x_m, y_m, yaw_rad]`` at ``stamps_s`` in the frame of ``grid``.
    grid : GridSpec
    config : TextureConfig, optional
    head : ThorHead, optional
    frames : (M,) array_like of int, optional
        Use only these depth frames (indices into ``rgbd``); default all.

    Returns
    -------
    TextureMap
        ``info`` counts ``frames``, ``frames_used``, ``skipped_outside_trajectory``,
        ``skipped_without_colour`` (of the frames asked for), ``floor_points`` and gives ``wall_s``.

    Raises
    ------
    ValueError
        When no frame can be used (every one outside the trajectory or without colour).
    """
    config = TextureConfig() if config is None else config
    return texture_maps(rgbd, stamps_s, pose, grid, [config.floor_height_m], config, head, frames)[0]


def texture_maps(rgbd: RgbdLog, stamps_s: ArrayLike, pose: ArrayLike, grid: GridSpec, floor_heights_m: Sequence[float],
                 config: TextureConfig | None = None, head: ThorHead | None = None,
                 frames: ArrayLike | None = None) -> list[TextureMap]:
    """:func:`texture_map` at several floor heights, from one projection of the frames.

    Each map is the one ``texture_map`` makes with ``floor_height_m`` replaced by that height, bit for
    bit: the frames are projected once with the largest height, and each map averages the samples whose
    ``|z_world|`` is within its own, in the same order. One map on data_4 is 55 % projection and 45 %
    accumulation (mostly the weights); both are done once here, whatever the number of heights (chapter
    10's explorer asks for 5 heights of 3 trajectories, its threshold sweep for 7 heights of one).

    Parameters
    ----------
    rgbd, stamps_s, pose, grid, head, frames
        As for :func:`texture_map`.
    floor_heights_m : sequence of float
        The heights, each positive.
    config : TextureConfig, optional
        Every other option (its ``floor_height_m`` is not used).

    Returns
    -------
    list of TextureMap
        One per height, in the order given; ``info["wall_s"]`` is the time of them all.
    """
    t_start = time.perf_counter()
    base = TextureConfig() if config is None else config
    configs = [replace(base, floor_height_m=float(h)) for h in floor_heights_m]  # checks each height
    if not configs:
        raise ValueError("texture_maps: no floor height given")
    T_wd, rgb_index, use, info = _frame_setup(rgbd, stamps_s, pose, frames, head)
    n_cells = grid.rows * grid.cols
    floor_h = np.array([c.floor_height_m for c in configs], dtype=np.float64)
    sums = np.zeros((len(configs), n_cells, 3), dtype=np.float64)
    wsum = np.zeros((len(configs), n_cells), dtype=np.float64)
    count = np.zeros((len(configs), n_cells), dtype=np.int64)
    for s, height in _sample_chunks(rgbd, T_wd, rgb_index, use, grid, replace(base, floor_height_m=float(floor_h.max()))):
        _accumulate_heights(s.cell, s.rgb, s.depth_m, height, floor_h, float(base.depth_power), sums, wsum, count)
    out = []
    for k in range(len(configs)):
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(wsum[k][:, None] > 0, sums[k] / wsum[k][:, None], 0.0).astype(np.float32)
        info_k = {**info, "floor_points": int(count[k].sum()), "wall_s": round(time.perf_counter() - t_start, 3)}
        out.append(TextureMap(grid, mean.reshape(grid.shape + (3,)), wsum[k].reshape(grid.shape),
                              count[k].reshape(grid.shape), info_k))
    return out


def srgb_to_lab(rgb: ArrayLike) -> NDArray[np.float32]:
    """CIELAB (D65) of sRGB colours ``(..., 3)`` on the 0–255 scale: ``L ∈ [0, 100]``, ``a``, ``b``.

    >>> srgb_to_lab([[255, 255, 255], [0, 0, 0]]).round(1).tolist()
    [[100.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    """
    a = np.asarray(rgb, dtype=np.float32)
    flat = (a.reshape(-1, 1, 3) / np.float32(255.0)).astype(np.float32)
    lab = cv2.cvtColor(flat, cv2.COLOR_RGB2Lab)
    return np.asarray(lab, dtype=np.float32).reshape(a.shape)


def texture_metrics(tmap: TextureMap, true_rgb: ArrayLike, true_floor: ArrayLike) -> dict[str, float | int]:
    """Colour error of a texture map against the true floor texture on the same grid.

    Parameters
    ----------
    tmap : TextureMap
    true_rgb : (rows, cols, 3) array_like of uint8
    true_floor : (rows, cols) array_like of bool

    Returns
    -------
    dict
        ``psnr_db`` (over the observed floor cells, 0–255 scale; ``inf`` for a perfect map),
        ``delta_e_mean`` (CIE76 in CIELAB), ``coverage`` (observed floor cells / floor cells),
        ``cells_observed_floor``, ``cells_observed_not_floor`` (colour put outside the floor, e.g. on
        walls). NaN metrics when no floor cell is observed.
    """
    truth = np.asarray(true_rgb, dtype=np.float64)
    floor = np.asarray(true_floor, dtype=bool)
    if truth.shape[:2] != tmap.grid.shape or floor.shape != tmap.grid.shape:
        raise ValueError(f"texture_metrics: truth of shape {truth.shape[:2]} for a map of {tmap.grid.shape}")
    sel = tmap.observed & floor
    n = int(sel.sum())
    out: dict[str, float | int] = {"cells_observed_floor": n, "cells_observed_not_floor": int(np.sum(tmap.observed & ~floor)),
                                   "coverage": n / max(int(floor.sum()), 1)}
    if n == 0:
        out.update(psnr_db=float("nan"), delta_e_mean=float("nan"))
        return out
    est = tmap.rgb[sel].astype(np.float64)
    ref = truth[sel]
    mse = float(np.mean((est - ref) ** 2))
    out["psnr_db"] = float("inf") if mse == 0 else float(10.0 * np.log10(255.0**2 / mse))
    out["delta_e_mean"] = float(np.mean(np.linalg.norm(srgb_to_lab(est) - srgb_to_lab(ref), axis=-1)))
    return out


# --- pfslam run ------------------------------------------------------------------------------------


def rgbd_place(log: ScanLog) -> tuple[Path | None, int | None]:
    """Where ``log``'s RGB-D frames would be: the folder and the data set number ``K`` of ``DEPTH_K.mat``.

    The folder is ``log.info["dataset_dir"]`` (a simulated data set, :func:`pfslam.sim.make.load_dataset`),
    else the folder of ``log.info["lidar_file"]`` (``pfslam run --lidar``: the course put ``DEPTH_K.mat``,
    ``RGB_K_j.mat`` and ``cameraParam/`` beside ``train_lidarK.mat``); ``K`` comes from the log's name
    ``data_K`` (:func:`pfslam.logs.thor.load_thor` names ``train_lidarK.mat`` so). Either is ``None``
    when unknown (a planar log; a lidar file named otherwise).
    """
    folder = log.info.get("dataset_dir")
    if folder is None and log.info.get("lidar_file") is not None:
        folder = str(Path(log.info["lidar_file"]).parent)
    k = None
    if log.name.startswith("data_") and log.name[len("data_"):].isdigit():
        k = int(log.name[len("data_"):])
    return (None if folder is None else Path(folder)), k


def find_rgbd(log: ScanLog) -> tuple[Path, int] | None:
    """The folder and data set number of ``log``'s RGB-D frames (:func:`rgbd_place`) when ``DEPTH_K.mat``
    is there, else ``None``."""
    from .logs.rgbd import has_rgbd

    folder, k = rgbd_place(log)
    if folder is None or k is None:
        return None
    return (folder, k) if has_rgbd(folder, k) else None


def no_rgbd_reason(log: ScanLog) -> str:
    """One sentence for ``metrics.json["texture"]`` saying why ``log`` has no texture map."""
    folder, k = rgbd_place(log)
    if folder is None:
        return f"{log.name}: no RGB-D frames (only THOR data sets have them: the study's data_0, data_3 and data_4); no texture map"
    if k is None:
        return (f"{log.name}: no RGB-D frames looked for: the lidar file is not named train_lidarK.mat, so the "
                f"DEPTH_K.mat beside it is unknown; no texture map")
    return (f"{log.name}: no RGB-D frames ({folder / f'DEPTH_{k}.mat'} does not exist; the study's data_0, data_3 and "
            f"data_4 have them); no texture map")


def write_texture_outputs(log: ScanLog, stamps_s: ArrayLike, pose: ArrayLike, out_dir: str | Path,
                          truth: Any = None, config: TextureConfig | None = None) -> dict[str, Any]:
    """``pfslam run``'s texture step: ``texture.png`` and the ``texture_*`` metrics, when the data set has RGB-D.

    Returns the entries for ``metrics.json``: without RGB-D only ``texture`` (a sentence saying why,
    :func:`no_rgbd_reason`); with it ``texture`` (what was used), ``texture_psnr_db``, ``texture_delta_e``,
    ``texture_coverage`` (filter's poses, when the folder has ``texture_truth.npz``),
    ``texture_true_pose_psnr_db``, ``texture_true_pose_delta_e``, ``texture_true_pose_coverage`` (the same
    frames on the true poses, when the data set has ground truth), ``texture_wall_s`` and ``texture_info``
    (frame counts, what the reader skipped). RGB-D files that cannot be used at all (no calibration, an
    unreadable ``DEPTH_K.mat``, no frame inside the trajectory or with colour) do not fail the run: ``texture``
    says why and ``texture_error`` holds the message (``pfslam run`` prints it as a warning).
    """
    found = find_rgbd(log)
    if found is None:
        return {"texture": no_rgbd_reason(log)}
    folder, k = found
    try:
        return _texture_outputs(log, folder, k, stamps_s, pose, out_dir, truth, config)
    except (OSError, ValueError) as e:  # one clear message; the SLAM outputs are kept
        msg = f"{log.name}: RGB-D frames in {folder} but no texture map: {e}"
        return {"texture": msg, "texture_error": msg}


def _texture_outputs(log: ScanLog, folder: Path, k: int, stamps_s: ArrayLike, pose: ArrayLike, out_dir: str | Path,
                     truth: Any, config: TextureConfig | None) -> dict[str, Any]:
    from .logs.rgbd import read_rgbd
    from .plotting_texture import plot_texture_map

    t0 = time.perf_counter()
    rgbd = read_rgbd(folder, k)
    t_read = time.perf_counter() - t0
    m: dict[str, Any] = {"texture": f"texture map from {len(rgbd)} RGB-D frames of {folder}"}
    ref = None
    if (folder / "texture_truth.npz").exists():
        from .sim.make import load_texture_truth

        ref = load_texture_truth(folder)
    grid = ref[0] if ref is not None else _grid_around(np.asarray(pose))
    tmap = texture_map(rgbd, stamps_s, pose, grid, config)
    m["texture_wall_s"] = round(t_read + tmap.info["wall_s"], 3)
    m["texture_info"] = {**tmap.info, "read_s": round(t_read, 3), "reader": rgbd.info}
    if ref is not None:
        s = texture_metrics(tmap, ref[1], ref[2])
        m.update(texture_psnr_db=s["psnr_db"], texture_delta_e=s["delta_e_mean"], texture_coverage=s["coverage"])
        if truth is not None:  # the true poses over the same time span as the run (e.g. --max-scans)
            st = np.asarray(stamps_s, dtype=np.float64)
            span = (truth.stamps_s >= st[0] - 1e-6) & (truth.stamps_s <= st[-1] + 1e-6)
            true_map = texture_map(rgbd, truth.stamps_s[span], truth.pose[span], grid, config)
            s_true = texture_metrics(true_map, ref[1], ref[2])
            m.update(texture_true_pose_psnr_db=s_true["psnr_db"], texture_true_pose_delta_e=s_true["delta_e_mean"],
                     texture_true_pose_coverage=s_true["coverage"])
    title = f"{log.name}: texture map" + (f", PSNR {m['texture_psnr_db']:.1f} dB" if "texture_psnr_db" in m else "")
    plot_texture_map(tmap, track=np.asarray(pose), title=title).savefig(Path(out_dir) / "texture.png", dpi=150)
    return m


def _grid_around(pose: F64, margin_m: float = 6.0, resolution_m: float = 0.05) -> GridSpec:
    lo = pose[:, :2].min(axis=0)
    hi = pose[:, :2].max(axis=0)
    return GridSpec.covering(resolution_m, lo, hi, margin_m=margin_m)
