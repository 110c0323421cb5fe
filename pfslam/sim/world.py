"""Indoor worlds of the simulator: read from the JSON data files in ``pfslam/sim/worlds/``.

A world file describes a building in a world frame (metres, x east, y north) with

``rooms``
    axis-aligned rectangles ``{"min": [x, y], "max": [x, y], "height_m": h, "doors": [...]}``; each door
    ``{"side": "S"|"N"|"W"|"E", "at": centre along the side, "width_m": w}`` is a gap in that side.
``walls``
    polylines ``{"points": [[x, y], ...], "height_m": h}`` (corridor walls, partitions, low walls).
``obstacles``
    ``{"kind": "box", "center": [x, y], "size": [sx, sy], "yaw_deg": a, "height_m": h}`` and
    ``{"kind": "pillar", "center": [x, y], "radius_m": r, "height_m": h}`` (an octagon); solid, so they
    fill the true occupancy grid.
``route``
    ``{"waypoints": [[x, y], ...], "mode": "loop" | "back_and_forth"}``: the walk follows it for as long as
    the recording lasts. The start pose is the first waypoint, facing the second.
``walk``
    optional gait parameters (:class:`pfslam.sim.walk.WalkConfig` field names).

Every wall is a vertical rectangle standing on the floor (``z ∈ [0, height_m]``) above its segment; the
segments have no thickness. :func:`load_world` expands a file into segment arrays, :meth:`World.in_frame`
moves a world into another frame (the map frame), :func:`rasterise` gives the true occupancy grid.

For the lidar, obstacles are by default their outlines' vertical faces, with no top: a tilted beam that
comes down over a box lower than the lidar passes through where its top would be and hits the inside of
its far face (data_4's box against the north wall, 1.2 m tall: 18–19 end points per scan inside its
footprint at 1.15–1.2 m, scans 16783–16850). A real box is hit on its top, at a distance that depends on
the head's pitch; the camera (:mod:`pfslam.sim.camera`) renders the tops, and ``pfslam simulate
--obstacle-tops`` gives them to the lidar too (:class:`pfslam.sim.lidar.ObstacleTops`). The default stays
without, so that the published THOR numbers keep their data; what the tops do to the filters is in
``sweeps/results/rbpf_thor/obstacle_tops/README.md``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import se2_compose, se2_inverse
from ..grid import GridSpec, fill_polygon

F64 = NDArray[np.float64]

WORLD_NAMES = ("data_0", "data_1", "data_2", "data_3", "data_4")
_SIDES = ("S", "E", "N", "W")


@dataclass(frozen=True, eq=False)
class World:
    """A world expanded to arrays.

    Attributes
    ----------
    name : str
    segments_m : (S, 4) ndarray of float64
        Wall segments ``[x0, y0, x1, y1]``.
    heights_m : (S,) ndarray of float64
        Height of the wall above each segment (its bottom is the floor, ``z = 0``).
    solids : list of (M, 2) ndarray of float64
        Closed obstacle outlines (boxes, pillars), filled in the occupancy grid.
    route_m : (W, 2) ndarray of float64
        Waypoints of the walk.
    route_mode : str
        ``"loop"`` (back to the first waypoint) or ``"back_and_forth"``.
    walk : dict
        Gait parameters from the file (may be empty).
    source : dict
        The parsed JSON document.
    """

    name: str
    segments_m: F64
    heights_m: F64
    solids: list[F64]
    route_m: F64
    route_mode: str
    walk: dict = field(default_factory=dict)
    source: dict = field(default_factory=dict)

    @property
    def solid_heights_m(self) -> F64:
        """``(M,)`` height of each obstacle of :attr:`solids`, in the same order."""
        return np.array([float(ob["height_m"]) for ob in self.source.get("obstacles", [])], dtype=np.float64)

    @property
    def start_pose(self) -> F64:
        """``(3,)`` first waypoint, facing the second."""
        d = self.route_m[1] - self.route_m[0]
        return np.array([self.route_m[0, 0], self.route_m[0, 1], np.arctan2(d[1], d[0])])

    def in_frame(self, pose_frame_in_world: ArrayLike) -> World:
        """The same world with every coordinate expressed in the frame whose pose in this world is given.

        Parameters
        ----------
        pose_frame_in_world : (3,) array_like of float
            ``[x_m, y_m, yaw_rad]`` of the new frame in the current one (e.g. the true body pose at the
            first scan, which makes the map frame).
        """
        inv = se2_inverse(np.asarray(pose_frame_in_world, dtype=np.float64))

        def move(xy: F64) -> F64:
            p = np.concatenate([xy, np.zeros((len(xy), 1))], axis=1)
            return se2_compose(inv, p)[:, :2]

        seg = self.segments_m.reshape(-1, 2)
        return World(
            name=self.name,
            segments_m=move(seg).reshape(-1, 4) if len(seg) else self.segments_m.copy(),
            heights_m=self.heights_m.copy(),
            solids=[move(s) for s in self.solids],
            route_m=move(self.route_m),
            route_mode=self.route_mode,
            walk=dict(self.walk),
            source=self.source,
        )

    def bounds_m(self) -> tuple[F64, F64]:
        """``(xy_min, xy_max)``, each ``(2,)``, of all segments."""
        p = self.segments_m.reshape(-1, 2)
        return p.min(axis=0), p.max(axis=0)


def world_file_bytes(dataset: str) -> bytes:
    """The bytes of the packaged world file of ``dataset`` (``data_0`` … ``data_4``)."""
    if dataset not in WORLD_NAMES:
        raise ValueError(f"no world for {dataset!r}; worlds: {', '.join(WORLD_NAMES)}")
    return resources.files("pfslam.sim").joinpath("worlds", f"{dataset}.json").read_bytes()


def world_sha256(dataset: str) -> str:
    """Hex sha256 of the packaged world file (part of the cache key)."""
    return hashlib.sha256(world_file_bytes(dataset)).hexdigest()


def load_world(dataset: str) -> World:
    """Load and expand the packaged world of ``dataset``."""
    return parse_world(json.loads(world_file_bytes(dataset)), name=dataset)


def _xy(value: Any, where: str, n: int | None = 2) -> F64:
    a = np.asarray(value, dtype=np.float64)
    if n is not None and a.shape != (n,):
        raise ValueError(f"{where}: expected {n} numbers, got {value!r}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{where}: non-finite value in {value!r}")
    return a


def _height(d: dict, where: str) -> float:
    if "height_m" not in d:
        raise ValueError(f"{where}: missing 'height_m'")
    h = float(d["height_m"])
    if not h > 0:
        raise ValueError(f"{where}: 'height_m' must be positive, got {h}")
    return h


def _room_segments(room: dict, where: str) -> list[tuple[float, float, float, float]]:
    lo, hi = _xy(room.get("min"), f"{where}.min"), _xy(room.get("max"), f"{where}.max")
    if not np.all(hi > lo):
        raise ValueError(f"{where}: 'max' must exceed 'min', got {room['min']} … {room['max']}")
    corners = {"S": ((lo[0], lo[1]), (hi[0], lo[1])), "E": ((hi[0], lo[1]), (hi[0], hi[1])),
               "N": ((lo[0], hi[1]), (hi[0], hi[1])), "W": ((lo[0], lo[1]), (lo[0], hi[1]))}
    doors: dict[str, list[tuple[float, float]]] = {s: [] for s in _SIDES}
    for j, door in enumerate(room.get("doors", [])):
        side = door.get("side")
        if side not in corners:
            raise ValueError(f"{where}.doors[{j}]: 'side' must be one of {_SIDES}, got {side!r}")
        w = float(door.get("width_m", 1.0))
        at = float(door["at"])
        doors[side].append((at - w / 2, at + w / 2))
    out = []
    for side, ((x0, y0), (x1, y1)) in corners.items():
        horizontal = side in ("S", "N")
        a, b = (x0, x1) if horizontal else (y0, y1)
        cuts = sorted(doors[side])
        pos = a
        pieces = []
        for c0, c1 in cuts:
            if not (a <= c0 < c1 <= b):
                raise ValueError(f"{where}: a door on side {side} at {c0:.2f} … {c1:.2f} is outside the wall {a} … {b}")
            if c0 > pos:
                pieces.append((pos, c0))
            pos = max(pos, c1)
        if pos < b:
            pieces.append((pos, b))
        for p0, p1 in pieces:
            out.append((p0, y0, p1, y1) if horizontal else (x0, p0, x1, p1))
    return out


def _obstacle_outline(ob: dict, where: str) -> F64:
    kind = ob.get("kind")
    c = _xy(ob.get("center"), f"{where}.center")
    if kind == "box":
        sx, sy = _xy(ob.get("size"), f"{where}.size")
        a = np.deg2rad(float(ob.get("yaw_deg", 0.0)))
        local = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]) / 2
    elif kind == "pillar":
        r = float(ob.get("radius_m", 0.25))
        a = np.pi / 8
        t = np.arange(8) * np.pi / 4
        local = r * np.stack([np.cos(t), np.sin(t)], axis=1)
    else:
        raise ValueError(f"{where}: 'kind' must be 'box' or 'pillar', got {kind!r}")
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return local @ rot.T + c


def parse_world(doc: dict, name: str = "world") -> World:
    """Expand a parsed world document (see the module docstring) into a :class:`World`.

    Examples
    --------
    >>> w = parse_world({"rooms": [{"min": [0, 0], "max": [4, 3], "height_m": 2.5,
    ...                             "doors": [{"side": "S", "at": 2, "width_m": 1}]}],
    ...                  "route": {"waypoints": [[1, 1], [3, 1]], "mode": "loop"}})
    >>> w.segments_m.tolist()[:2]
    [[0.0, 0.0, 1.5, 0.0], [2.5, 0.0, 4.0, 0.0]]
    >>> len(w.segments_m), w.start_pose.tolist()
    (5, [1.0, 1.0, 0.0])
    """
    segs: list[tuple[float, float, float, float]] = []
    heights: list[float] = []
    solids: list[F64] = []
    for i, room in enumerate(doc.get("rooms", [])):
        where = f"{name}: rooms[{i}]"
        h = _height(room, where)
        s = _room_segments(room, where)
        segs += s
        heights += [h] * len(s)
    for i, wall in enumerate(doc.get("walls", [])):
        where = f"{name}: walls[{i}]"
        h = _height(wall, where)
        pts = np.asarray(wall.get("points", []), dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError(f"{where}: 'points' must be a list of at least two [x, y]")
        for p, q in zip(pts[:-1], pts[1:]):
            segs.append((p[0], p[1], q[0], q[1]))
            heights.append(h)
    for i, ob in enumerate(doc.get("obstacles", [])):
        where = f"{name}: obstacles[{i}]"
        h = _height(ob, where)
        poly = _obstacle_outline(ob, where)
        solids.append(poly)
        for p, q in zip(poly, np.roll(poly, -1, axis=0)):
            segs.append((p[0], p[1], q[0], q[1]))
            heights.append(h)
    route = doc.get("route")
    if route is None:
        raise ValueError(f"{name}: missing 'route'")
    wp = np.asarray(route.get("waypoints", []), dtype=np.float64)
    if wp.ndim != 2 or wp.shape[1] != 2 or len(wp) < 2:
        raise ValueError(f"{name}: route.waypoints must be a list of at least two [x, y]")
    mode = route.get("mode", "loop")
    if mode not in ("loop", "back_and_forth"):
        raise ValueError(f"{name}: route.mode must be 'loop' or 'back_and_forth', got {mode!r}")
    if not segs:
        raise ValueError(f"{name}: the world has no walls")
    return World(
        name=name,
        segments_m=np.asarray(segs, dtype=np.float64).reshape(-1, 4),
        heights_m=np.asarray(heights, dtype=np.float64),
        solids=solids,
        route_m=wp,
        route_mode=mode,
        walk=dict(doc.get("walk", {})),
        source=doc,
    )


def distance_to_segments(xy_m: ArrayLike, segments_m: ArrayLike) -> F64:
    """Distance from each point to the nearest segment.

    Parameters
    ----------
    xy_m : (N, 2) array_like of float
    segments_m : (S, 4) array_like of float
        ``[x0, y0, x1, y1]``.

    Returns
    -------
    (N,) ndarray of float64

    Examples
    --------
    >>> distance_to_segments([[0.0, 1.0], [3.0, 0.0]], [[-1.0, 0.0, 1.0, 0.0]]).tolist()
    [1.0, 2.0]
    """
    p = np.asarray(xy_m, dtype=np.float64)
    s = np.asarray(segments_m, dtype=np.float64)
    best = np.full(len(p), np.inf)
    for chunk in range(0, len(s), 64):
        sc = s[chunk:chunk + 64]
        a, b = sc[:, :2], sc[:, 2:]
        ab = b - a
        ap = p[:, None, :] - a[None]
        u = np.clip(np.sum(ap * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-300), 0.0, 1.0)
        d = np.linalg.norm(ap - u[..., None] * ab, axis=-1)
        best = np.minimum(best, d.min(axis=1))
    return best


def rasterise(world: World, resolution_m: float = 0.05, margin_m: float = 1.0) -> tuple[GridSpec, NDArray[np.bool_]]:
    """The true occupancy grid of a world, in the world's own frame.

    A cell is occupied when its centre is within half a cell diagonal of a wall segment (so that every
    point of a wall, in particular every beam hit, falls in an occupied cell), or inside a solid obstacle.

    Returns
    -------
    spec : GridSpec
        Covers all segments plus ``margin_m``.
    occupied : (rows, cols) ndarray of bool
    """
    lo, hi = world.bounds_m()
    spec = GridSpec.covering(resolution_m, lo, hi, margin_m=margin_m)
    occ = np.zeros(spec.shape, dtype=bool)
    reach = resolution_m * np.sqrt(0.5) + 1e-9
    for seg in world.segments_m:
        a, b = seg[:2], seg[2:]
        c0 = spec.world_to_cell(np.minimum(a, b) - reach)
        c1 = spec.world_to_cell(np.maximum(a, b) + reach)
        r0, r1 = max(c0[0], 0), min(c1[0] + 1, spec.rows)
        k0, k1 = max(c0[1], 0), min(c1[1] + 1, spec.cols)
        if r0 >= r1 or k0 >= k1:
            continue
        rr, cc = np.meshgrid(np.arange(r0, r1), np.arange(k0, k1), indexing="ij")
        centres = spec.cell_to_world(np.stack([rr.ravel(), cc.ravel()], axis=1))
        near = distance_to_segments(centres, seg[None]) <= reach
        occ[rr.ravel()[near], cc.ravel()[near]] = True
    for poly in world.solids:
        occ |= fill_polygon(spec.shape, spec.world_to_cell(poly))
    return spec, occ
