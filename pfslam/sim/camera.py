"""The head-mounted RGB-D camera of the simulator (a Kinect v2, as the course's THOR carried).

The model
---------
Two pinhole cameras, no lens distortion:

* the **depth** (IR) camera, the reference of the sensor, with the course calibration's intrinsics
  (``IRcam_Calib_result``: ``fc = [364.46, 364.54]`` px, ``cc = [258.42, 202.49]`` px at 512 × 424);
* the **colour** camera (``RGBcamera_Calib_result``: ``fc = [1049.33, 1051.32]`` px,
  ``cc = [956.91, 533.45]`` px at 1920 × 1080), 52 mm to the side (``exParams``:
  ``p_rgb = R p_depth + T``, ``T ≈ [52.27, 1.52, -0.61]`` mm, ``R`` ≈ identity).

Both are simulated at a **reduced resolution** (:meth:`KinectModel.reduced`: depth / 4 = 128 × 106,
colour / 10 = 192 × 108, focal lengths and principal points scaled alike), because a full-size colour
image costs 2 M rays and 6 MB: data_0's 3,200 frames would take about 15 minutes and 20 GB. At the
reduced size a depth pixel covers 1–5 cm of floor at 1–4.5 m, the same order as the 5 cm map cell, so
the texture map loses little, and the images of data_0 take well under a minute.

Frames (``T_parent_child``, metres): the camera sits ``ThorHead.kinect_above_head_m = 0.07`` above the
head (the course's ``d_neck``) and turns with it (:meth:`pfslam.robot.ThorHead.T_head_kinect`)::

    T_world_depth = T_world_body @ T_body_head(neck_yaw, head_pitch) @ T_head_depth
    T_head_depth  = [R_head_optical | (0, 0, 0.07)]     R_head_optical = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
    T_depth_rgb   = inverse([R | T / 1000])

The optical frame has x right, y down, z forward (along the view). A depth pixel ``(u, v)`` with depth
``Z`` (along the optical axis, as the Kinect reports it) back-projects to
``Z · [(u - cx) / fx, (v - cy) / fy, 1]``.

The scene
---------
The world's walls and obstacle sides are vertical rectangles (as for the lidar, :mod:`~pfslam.sim.lidar`);
obstacles also have a flat top at their height. The floor of each room and corridor carries its own
structured texture (:func:`floor_textures`): checks, stripes, tiles with grout or diamonds, each with its
own colours, period and orientation, derived deterministically from the room's index in the world file
(no world file needs to say anything, and every room looks different, so a misplaced image shows).
A room entry may override it with ``"floor": {"kind": ..., "colours": [[r, g, b], [r, g, b]],
"period_m": p, "angle_deg": a}``. Walls get a pastel colour per segment with a dark skirting board
(``z < 0.1`` m), obstacles a saturated colour per obstacle.

Readings
--------
Colour: the albedo plus Gaussian noise (``rgb_sigma``, in 0–255 units), rounded to uint8. Depth:
``Z`` plus Gaussian noise ``σ(Z) = 0.0012 + 0.0019 (Z - 0.4)²`` m (the Kinect's axial noise model of
Nguyen, Izadi and Lovell, 2012), rounded to millimetres; **missing** (0) outside ``[0.5, 4.5]`` m, where
the surface is seen at a grazing angle (``cos < 0.1``), and at random (``dropout``).

The clock: ``rate_hz`` (10 Hz) from an offset of its own, with jitter; the frames are not synchronised
with the lidar scans, and the first and last frames may fall just outside the scans.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import se2_compose, transform, transform_inverse
from ..grid import GridSpec, fill_polygon
from ..logs.rgbd import Intrinsics
from ..robot import ThorHead
from .lidar import SegmentGrid, walk_ray
from .world import World

F64 = NDArray[np.float64]
U8 = NDArray[np.uint8]


#: The course's Kinect v2 calibration at full resolution.
KINECT_DEPTH = Intrinsics(364.457362486, 364.542810627, 258.422487562, 202.48713994, 512, 424)
KINECT_RGB = Intrinsics(1049.3317526, 1051.31847629, 956.910516428, 533.452032441, 1920, 1080)
KINECT_R_RGB_DEPTH: F64 = np.array([[0.99996855, 0.00589981, 0.00529992],
                                    [-0.00589406, 0.99998202, -0.00109998],
                                    [-0.00530632, 0.00106871, 0.99998535]])
KINECT_T_RGB_DEPTH_M: F64 = np.array([52.2682, 1.5192, -0.6059]) / 1000.0


@dataclass(frozen=True)
class KinectModel:
    """The RGB-D sensor: two cameras, their extrinsics, the mount, the clock and the reading model."""

    depth: Intrinsics = KINECT_DEPTH
    rgb: Intrinsics = KINECT_RGB
    R_rgb_depth: F64 = field(default_factory=lambda: KINECT_R_RGB_DEPTH.copy())
    t_rgb_depth_m: F64 = field(default_factory=lambda: KINECT_T_RGB_DEPTH_M.copy())
    rate_hz: float = 10.0
    jitter_s: float = 0.002
    depth_min_m: float = 0.5
    depth_max_m: float = 4.5
    grazing_cos: float = 0.1
    dropout: float = 0.01
    rgb_sigma: float = 2.0

    @classmethod
    def reduced(cls, depth_factor: int = 4, rgb_factor: int = 10) -> KinectModel:
        """The simulator's sensor: the Kinect at depth / 4 and colour / 10 resolution (see the module docstring)."""
        return cls(depth=KINECT_DEPTH.scaled(depth_factor), rgb=KINECT_RGB.scaled(rgb_factor))

    @property
    def T_rgb_depth(self) -> F64:
        """``(4, 4)`` depth-camera points to colour-camera points (``p_rgb = R p_depth + t``)."""
        return transform(self.R_rgb_depth, self.t_rgb_depth_m)

    @property
    def T_depth_rgb(self) -> F64:
        """``(4, 4)`` pose of the colour camera in the depth camera's frame."""
        return transform_inverse(self.T_rgb_depth)

    def depth_sigma_m(self, z_m: ArrayLike) -> F64:
        """Axial depth noise (std, metres) at depth ``z_m``."""
        z = np.asarray(z_m, dtype=np.float64)
        return 0.0012 + 0.0019 * (z - 0.4) ** 2


def camera_stamps(lidar_stamps_s: ArrayLike, rate_hz: float, jitter_s: float, rng: np.random.Generator) -> F64:
    """Frame stamps of the camera's own clock over the lidar's time span (see the module docstring).

    The first frame is up to one period before or after the first scan; the last may be up to half a
    period after the last scan (those frames lie outside the trajectory; the texture mapper skips them).
    """
    t = np.asarray(lidar_stamps_s, dtype=np.float64)
    period = 1.0 / float(rate_hz)
    t0 = float(t[0]) + rng.uniform(-0.5, 1.0) * period
    n = int(np.floor((float(t[-1]) + 0.5 * period - t0) / period)) + 1
    return t0 + np.arange(n) * period + rng.uniform(-jitter_s, jitter_s, n)


# --- the scene: textures and colours -------------------------------------------------------------

KIND_CHECKS, KIND_STRIPES, KIND_TILES, KIND_DIAMONDS = 0, 1, 2, 3
_KIND_NAMES = {"checks": KIND_CHECKS, "stripes": KIND_STRIPES, "tiles": KIND_TILES, "diamonds": KIND_DIAMONDS}
# colour pairs of floors (0-255): wood, slate, terracotta, teal, sand, plum, moss, steel
_FLOOR_PALETTE = np.array([
    [[190, 140, 90], [120, 80, 45]], [[70, 90, 120], [150, 165, 190]], [[200, 95, 60], [235, 190, 150]],
    [[40, 130, 125], [180, 220, 200]], [[220, 200, 150], [150, 120, 70]], [[130, 70, 120], [215, 170, 205]],
    [[95, 130, 60], [200, 215, 140]], [[110, 110, 115], [200, 200, 195]],
], dtype=np.float64)


@dataclass(frozen=True, eq=False)
class FloorTextures:
    """Floor texture per room, in the world frame (the last room containing a point wins).

    Attributes
    ----------
    rects_m : (R, 4) float64 — ``[x_min, y_min, x_max, y_max]`` of each room
    kind : (R,) int64 — :data:`KIND_CHECKS` … :data:`KIND_DIAMONDS`
    colours : (R, 2, 3) float64 — the pattern's two colours, 0–255
    period_m : (R,) float64;  angle_rad : (R,) float64
    """

    rects_m: F64
    kind: NDArray[np.int64]
    colours: F64
    period_m: F64
    angle_rad: F64

    def rgb(self, xy_world_m: ArrayLike) -> F64:
        """``(N, 3)`` floor colour (0–255, float) at ``(N, 2)`` world points; grey outside every room."""
        p = np.ascontiguousarray(np.asarray(xy_world_m, dtype=np.float64).reshape(-1, 2))
        out = np.empty((len(p), 3))
        _floor_rgb_many(p, self.rects_m, self.kind, self.colours, self.period_m, self.angle_rad, out)
        return out


def floor_textures(world: World) -> FloorTextures:
    """The floor textures of a world: one per entry of ``rooms`` (override with a room's ``floor``)."""
    rooms = world.source.get("rooms", [])
    rects, kinds, cols, periods, angles = [], [], [], [], []
    for i, room in enumerate(rooms):
        rects.append([*room["min"], *room["max"]])
        spec = room.get("floor", {})
        kinds.append(_KIND_NAMES[spec["kind"]] if "kind" in spec else i % 4)
        pair = np.asarray(spec["colours"], dtype=np.float64) if "colours" in spec else _FLOOR_PALETTE[(3 * i) % 8]
        cols.append(pair)
        periods.append(float(spec.get("period_m", 0.8 + 0.15 * ((5 * i) % 5))))
        angles.append(np.deg2rad(float(spec.get("angle_deg", (37.0 * i) % 90.0))))
    return FloorTextures(np.asarray(rects, dtype=np.float64).reshape(-1, 4), np.asarray(kinds, dtype=np.int64),
                         np.asarray(cols, dtype=np.float64).reshape(-1, 2, 3), np.asarray(periods, dtype=np.float64),
                         np.asarray(angles, dtype=np.float64))


@numba.njit(cache=True)
def _floor_rgb(x: float, y: float, rects: np.ndarray, kind: np.ndarray, cols: np.ndarray, period: np.ndarray,
               angle: np.ndarray, out: np.ndarray) -> None:
    r = -1
    for j in range(rects.shape[0]):
        if rects[j, 0] <= x < rects[j, 2] and rects[j, 1] <= y < rects[j, 3]:
            r = j
    if r < 0:
        out[0] = 128.0
        out[1] = 128.0
        out[2] = 128.0
        return
    c, s = np.cos(angle[r]), np.sin(angle[r])
    u = (c * x + s * y) / period[r]
    v = (-s * x + c * y) / period[r]
    k = kind[r]
    if k == KIND_CHECKS:
        w = 0.5 + 0.5 * np.tanh(2.5 * np.sin(np.pi * u) * np.sin(np.pi * v))
    elif k == KIND_STRIPES:
        w = 0.5 + 0.5 * np.tanh(2.5 * np.sin(2.0 * np.pi * u))
    elif k == KIND_TILES:
        fu = u - np.floor(u)
        fv = v - np.floor(v)
        grout = min(min(fu, 1.0 - fu), min(fv, 1.0 - fv))  # distance to the tile border, in periods
        parity = (int(np.floor(u)) + 2 * int(np.floor(v))) % 3
        w = 0.25 + 0.3 * parity
        w = w * (0.5 + 0.5 * np.tanh((grout - 0.06) * 40.0))  # dark grout lines
    else:
        fu = u - np.floor(u) - 0.5
        fv = v - np.floor(v) - 0.5
        w = 0.5 + 0.5 * np.tanh(12.0 * (abs(fu) + abs(fv) - 0.35))
    shade = 1.0 + 0.08 * np.sin(0.9 * x + 0.3) * np.sin(0.7 * y + 1.1)  # slow variation: no two places alike
    for ch in range(3):
        val = shade * ((1.0 - w) * cols[r, 0, ch] + w * cols[r, 1, ch])
        out[ch] = min(max(val, 0.0), 255.0)


@numba.njit(cache=True)
def _floor_rgb_many(p: np.ndarray, rects: np.ndarray, kind: np.ndarray, cols: np.ndarray, period: np.ndarray,
                    angle: np.ndarray, out: np.ndarray) -> None:
    for i in range(p.shape[0]):
        _floor_rgb(p[i, 0], p[i, 1], rects, kind, cols, period, angle, out[i])


@dataclass(frozen=True, eq=False)
class Scene:
    """What the camera sees, in the map frame (see :func:`build_scene`).

    Attributes
    ----------
    segments : SegmentGrid — walls and obstacle sides, map frame
    segment_rgb : (S, 3) float64 — albedo of each segment
    segment_solid : (S,) int64 — obstacle index of each segment, ``-1`` for a wall
    solid_grid : GridSpec;  solid_id : (rows, cols) int64 — obstacle covering each fine cell, ``-1`` none
    solid_height_m : (M,) float64;  solid_rgb : (M, 3) float64
    textures : FloorTextures — world frame
    frame : (3,) float64 — the map frame in the world frame (map points go to the world for the texture)
    """

    segments: SegmentGrid
    segment_rgb: F64
    segment_solid: NDArray[np.int64]
    solid_grid: GridSpec
    solid_id: NDArray[np.int64]
    solid_height_m: F64
    solid_rgb: F64
    textures: FloorTextures
    frame: F64


def build_scene(world: World, frame: ArrayLike, solid_resolution_m: float = 0.02) -> Scene:
    """The scene of ``world`` (world frame) seen from the map frame whose world pose is ``frame``."""
    frame = np.asarray(frame, dtype=np.float64)
    world_m = world.in_frame(frame)
    n_solid_segments = sum(len(s) for s in world_m.solids)
    n_walls = len(world_m.segments_m) - n_solid_segments
    seg_solid = np.full(len(world_m.segments_m), -1, dtype=np.int64)
    k = n_walls
    for j, s in enumerate(world_m.solids):
        seg_solid[k:k + len(s)] = j
        k += len(s)
    rng = np.random.default_rng(12345)  # fixed colours: part of the scene, not of the seed
    pastel = 170.0 + 70.0 * rng.random((n_walls, 3))
    solid_rgb = 40.0 + 180.0 * rng.random((len(world_m.solids), 3))
    seg_rgb = np.concatenate([pastel, solid_rgb[seg_solid[n_walls:]]]) if len(world_m.solids) else pastel
    heights = world.solid_heights_m
    lo, hi = world_m.bounds_m()
    spec = GridSpec.covering(solid_resolution_m, lo, hi, margin_m=1.0)
    sid = np.full(spec.shape, -1, dtype=np.int64)
    for j, poly in enumerate(world_m.solids):
        sid[fill_polygon(spec.shape, spec.world_to_cell(poly))] = j
    return Scene(SegmentGrid.build(world_m.segments_m, world_m.heights_m), seg_rgb, seg_solid, spec, sid,
                 heights, solid_rgb, floor_textures(world), frame)


# --- rendering ------------------------------------------------------------------------------------

HIT_NOTHING, HIT_FLOOR_PX, HIT_WALL_PX, HIT_TOP_PX = 0, 1, 2, 3


@numba.njit(cache=True)
def _solid_at(x: float, y: float, sx0: float, sy0: float, sres: float, sid: np.ndarray) -> int:
    c = int(np.floor((x - sx0) / sres))
    r = int(np.floor((y - sy0) / sres))
    if 0 <= r < sid.shape[0] and 0 <= c < sid.shape[1]:
        return sid[r, c]
    return -1


@numba.njit(cache=True)
def _render_kernel(origins: np.ndarray, rotations: np.ndarray, rays: np.ndarray, range_max: float,
                   seg: np.ndarray, hgt: np.ndarray, x0: float, y0: float, cell: float, nx: int, ny: int,
                   start: np.ndarray, index: np.ndarray,
                   seg_rgb: np.ndarray, seg_solid: np.ndarray, sx0: float, sy0: float, sres: float,
                   sid: np.ndarray, solid_h: np.ndarray, solid_rgb: np.ndarray,
                   rects: np.ndarray, kind: np.ndarray, cols: np.ndarray, period: np.ndarray, angle: np.ndarray,
                   fx: float, fy: float, fyaw: float, want_colour: bool,
                   z_out: np.ndarray, cos_out: np.ndarray, hit_out: np.ndarray, rgb_out: np.ndarray) -> None:
    n_px = rays.shape[0]
    cf, sf = np.cos(fyaw), np.sin(fyaw)
    tmp = np.empty(3)
    for i in range(origins.shape[0]):
        ox, oy, oz = origins[i, 0], origins[i, 1], origins[i, 2]
        R = rotations[i]
        for p in range(n_px):
            rx, ry, rz = rays[p, 0], rays[p, 1], rays[p, 2]
            norm = np.sqrt(rx * rx + ry * ry + rz * rz)
            dx = (R[0, 0] * rx + R[0, 1] * ry + R[0, 2] * rz) / norm
            dy = (R[1, 0] * rx + R[1, 1] * ry + R[1, 2] * rz) / norm
            dz = (R[2, 0] * rx + R[2, 1] * ry + R[2, 2] * rz) / norm
            t_end = range_max
            t_floor = np.inf
            if dz < 0.0:
                t_floor = -oz / dz
                if t_floor < t_end:
                    t_end = t_floor
            best, k = walk_ray(ox, oy, oz, dx, dy, dz, t_end, seg, hgt, x0, y0, cell, nx, ny, start, index)
            kind_hit = HIT_NOTHING
            t = np.inf
            cosi = 0.0
            if k >= 0 and best <= t_floor and best <= range_max:
                t = best
                kind_hit = HIT_WALL_PX
                ex = seg[k, 2] - seg[k, 0]
                ey = seg[k, 3] - seg[k, 1]
                el = np.sqrt(ex * ex + ey * ey)
                cosi = abs(dx * ey - dy * ex) / el
                j = seg_solid[k]
                if j >= 0 and dz < 0.0 and oz > solid_h[j]:  # seen from inside an obstacle: in over the top
                    tb = t - 0.05  # well inside (more than a cell of the solid grid)
                    if _solid_at(ox + tb * dx, oy + tb * dy, sx0, sy0, sres, sid) == j:
                        t = (oz - solid_h[j]) / -dz
                        kind_hit = HIT_TOP_PX
                        cosi = -dz
            elif t_floor <= range_max:
                t = t_floor
                kind_hit = HIT_FLOOR_PX
                cosi = -dz
                j = _solid_at(ox + t * dx, oy + t * dy, sx0, sy0, sres, sid)
                if j >= 0 and oz > solid_h[j]:
                    t = (oz - solid_h[j]) / -dz
                    kind_hit = HIT_TOP_PX
            hit_out[i, p] = kind_hit
            cos_out[i, p] = cosi
            z_out[i, p] = t * rz / norm if kind_hit != HIT_NOTHING else 0.0
            if not want_colour:
                continue
            if kind_hit == HIT_NOTHING:
                for ch in range(3):
                    rgb_out[i, p, ch] = 0.0
                continue
            hx, hy, hz = ox + t * dx, oy + t * dy, oz + t * dz
            if kind_hit == HIT_FLOOR_PX:
                wx = fx + cf * hx - sf * hy
                wy = fy + sf * hx + cf * hy
                _floor_rgb(wx, wy, rects, kind, cols, period, angle, tmp)
                for ch in range(3):
                    rgb_out[i, p, ch] = tmp[ch]
            elif kind_hit == HIT_TOP_PX:
                j = _solid_at(hx, hy, sx0, sy0, sres, sid)
                for ch in range(3):
                    rgb_out[i, p, ch] = min(255.0, 1.15 * solid_rgb[max(j, 0), ch])
            else:
                f = 0.35 if (hz < 0.1 and seg_solid[k] < 0) else 1.0 - 0.12 * hz / 3.0  # skirting board
                for ch in range(3):
                    rgb_out[i, p, ch] = f * seg_rgb[k, ch]


def render(T_map_camera: ArrayLike, camera: Intrinsics, scene: Scene, want_colour: bool = True,
           range_max_m: float = 8.0) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.int8], NDArray[np.float32]]:
    """Noise-free images of ``camera`` at poses ``T_map_camera`` (optical frame in the map frame).

    Parameters
    ----------
    T_map_camera : (F, 4, 4) array_like of float
    camera : Intrinsics
    scene : Scene
    want_colour : bool
        Also shade the pixels (the depth camera does not need it).
    range_max_m : float
        Rays end here (``nothing``).

    Returns
    -------
    z_m : (F, H, W) float32 — depth along the optical axis, 0 where nothing is hit
    cos_incidence : (F, H, W) float32 — cosine between the ray and the surface normal
    hit : (F, H, W) int8 — :data:`HIT_NOTHING`, :data:`HIT_FLOOR_PX`, :data:`HIT_WALL_PX`, :data:`HIT_TOP_PX`
    rgb : (F, H, W, 3) float32 — albedo 0–255 (zeros when ``want_colour`` is false)
    """
    T = np.ascontiguousarray(T_map_camera, dtype=np.float64).reshape(-1, 4, 4)
    f, h, w = len(T), camera.height_px, camera.width_px
    rays = np.ascontiguousarray(camera.pixel_rays())
    z = np.empty((f, h * w), dtype=np.float32)
    cosi = np.empty((f, h * w), dtype=np.float32)
    hit = np.empty((f, h * w), dtype=np.int8)
    rgb = np.zeros((f, h * w, 3) if want_colour else (1, 1, 3), dtype=np.float32)
    g, tx = scene.segments, scene.textures
    sg = scene.solid_grid
    _render_kernel(np.ascontiguousarray(T[:, :3, 3]), np.ascontiguousarray(T[:, :3, :3]), rays, float(range_max_m),
                   g.segments_m, g.heights_m, g.x0_m, g.y0_m, g.cell_m, g.nx, g.ny, g.start, g.index,
                   np.ascontiguousarray(scene.segment_rgb), scene.segment_solid, sg.x_min_m, sg.y_min_m,
                   sg.resolution_m, scene.solid_id, np.ascontiguousarray(scene.solid_height_m).reshape(-1),
                   np.ascontiguousarray(scene.solid_rgb).reshape(-1, 3), tx.rects_m, tx.kind, tx.colours, tx.period_m,
                   tx.angle_rad, float(scene.frame[0]), float(scene.frame[1]), float(scene.frame[2]), want_colour,
                   z, cosi, hit, rgb)
    shape = (f, h, w)
    return (z.reshape(shape), cosi.reshape(shape), hit.reshape(shape),
            rgb.reshape(shape + (3,)) if want_colour else np.zeros(shape + (3,), dtype=np.float32))


def measure_depth(z_m: NDArray[np.float32], cos_incidence: NDArray[np.float32], model: KinectModel,
                  rng: np.random.Generator) -> NDArray[np.uint16]:
    """Depth readings in millimetres (uint16, 0 = missing) from noise-free depth (see the module docstring).

    Single precision throughout (the reading is rounded to a millimetre anyway): a third of the time of
    double precision on data_0's 43 M pixels.
    """
    z = np.asarray(z_m, dtype=np.float32)
    sigma = np.float32(0.0012) + np.float32(0.0019) * (z - np.float32(0.4)) ** 2
    mm = z + rng.standard_normal(z.shape, dtype=np.float32) * sigma
    mm *= np.float32(1000.0)
    np.rint(mm, out=mm)
    bad = (z < model.depth_min_m) | (z > model.depth_max_m) | (cos_incidence < model.grazing_cos)
    bad |= rng.random(z.shape, dtype=np.float32) < model.dropout
    mm[bad] = 0.0
    np.clip(mm, 0, 65535, out=mm)
    return mm.astype(np.uint16)


def measure_rgb(rgb: NDArray[np.float32], model: KinectModel, rng: np.random.Generator) -> U8:
    """Colour readings (uint8) from the albedo ``(F, h, w, 3)``: Gaussian noise of ``model.rgb_sigma``, rounded.

    The noise of each frame is a window at a random offset into one table of 2²⁰ normal draws (a third
    of the cost of fresh draws for every pixel; neighbouring frames still get unrelated noise).
    """
    f = len(rgb)
    flat = rgb.reshape(f, -1)
    n = flat.shape[1]
    table = rng.standard_normal(2**20 + n, dtype=np.float32) * np.float32(model.rgb_sigma)
    offsets = rng.integers(0, 2**20, f)
    out = np.empty(flat.shape, dtype=np.uint8)
    for i in range(f):
        noisy = flat[i] + table[offsets[i]:offsets[i] + n]
        np.clip(np.rint(noisy, out=noisy), 0, 255, out=noisy)
        out[i] = noisy
    return out.reshape(rgb.shape)


def T_body_depth(head: ThorHead, joints_rad: ArrayLike) -> F64:
    """``(F, 4, 4)`` depth-camera optical frame in the body frame for ``(F, 2)`` ``[neck_yaw, head_pitch]``."""
    j = np.asarray(joints_rad, dtype=np.float64).reshape(-1, 2)
    return head.T_body_head(j[:, 0], j[:, 1]) @ head.T_head_kinect()


def true_floor_texture(textures: FloorTextures, frame: ArrayLike, spec: GridSpec, floor: NDArray[np.bool_],
                       supersample: int = 4) -> U8:
    """The true floor texture on the map grid: each floor cell's mean colour over ``supersample²`` points.

    Parameters
    ----------
    textures : FloorTextures
        World frame.
    frame : (3,) array_like of float
        The map frame in the world frame.
    spec : GridSpec
        Map frame.
    floor : (rows, cols) ndarray of bool
        Cells that are floor (others stay 0).

    Returns
    -------
    (rows, cols, 3) ndarray of uint8
    """
    rr, cc = np.nonzero(floor)
    n = supersample
    offs = (np.arange(n) + 0.5) / n - 0.5
    ou, ov = np.meshgrid(offs, offs)
    centres = spec.cell_to_world(np.stack([rr, cc], axis=1))
    pts = centres[:, None, :] + spec.resolution_m * np.stack([ou.ravel(), ov.ravel()], axis=1)[None]
    flat = pts.reshape(-1, 2)
    world = se2_compose(np.asarray(frame, dtype=np.float64), np.concatenate([flat, np.zeros((len(flat), 1))], axis=1))
    col = textures.rgb(world[:, :2]).reshape(len(rr), n * n, 3).mean(axis=1)
    out = np.zeros(spec.shape + (3,), dtype=np.uint8)
    out[rr, cc] = np.clip(np.rint(col), 0, 255).astype(np.uint8)
    return out


def floor_cells(world: World, frame: ArrayLike, spec: GridSpec, occupied: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``(rows, cols)`` cells of the map grid whose centre lies inside a room and that are not occupied."""
    rr, cc = np.mgrid[0:spec.rows, 0:spec.cols]
    centres = spec.cell_to_world(np.stack([rr.ravel(), cc.ravel()], axis=1))
    w = se2_compose(np.asarray(frame, dtype=np.float64), np.concatenate([centres, np.zeros((len(centres), 1))], axis=1))
    inside = np.zeros(len(w), dtype=bool)
    for room in world.source.get("rooms", []):
        lo, hi = room["min"], room["max"]
        inside |= (w[:, 0] >= lo[0]) & (w[:, 0] < hi[0]) & (w[:, 1] >= lo[1]) & (w[:, 1] < hi[1])
    return inside.reshape(spec.shape) & ~occupied


__all__ = ["KinectModel", "FloorTextures", "Scene", "build_scene", "render", "measure_depth",
           "measure_rgb", "camera_stamps", "floor_textures", "true_floor_texture", "floor_cells", "T_body_depth"]
