"""Make a simulated THOR data set: ``pfslam simulate --dataset data_K --out DIR [--seed S] [--joint-dir DIR]``.

:func:`simulate` writes ``DIR/data_K/``:

=====================  ==================================================================================
``train_lidarK.mat``   the course's lidar file: 40 Hz scans, 1081 beams, drifting ``delta_pose``
``train_jointK.mat``   the head motion the lidar was simulated with (the real recording, repaired, or a
                       synthetic one), so that ``load_thor(lidar, joint)`` reproduces the simulation
``truth.npz``          :class:`~pfslam.sim.truth.Truth`: true poses, occupancy grid, observed cells
``world.json``         the world file, plus ``map_frame_in_world`` (the true pose at the first scan)
``manifest.json``      seed, head-motion source and sha256, version, cache key, timings, scan count,
                       dead-reckoning ATE, whether the lidar saw the obstacles' tops
``overview.png``       world, true path, dead-reckoning path
``DEPTH_K.mat``,       data_0, data_3 and data_4 only (:data:`RGBD_DATASETS`): the head-mounted Kinect's
``RGB_K_j.mat``,       depth and colour frames at 10 Hz and its calibration, in the course's layout
``cameraParam/*.pkl``  (:mod:`~pfslam.logs.rgbd`, :mod:`~pfslam.sim.camera`)
``texture_truth.npz``  with them: the true floor texture on the truth grid (:func:`load_texture_truth`)
=====================  ==================================================================================

The pipeline: head motion → lidar stamps (40 Hz inside the joint recording) → joint angles at the scans
→ walk (:mod:`~pfslam.sim.walk`) → map frame → 3-D ray casting (:mod:`~pfslam.sim.lidar`) → readings
→ odometry (:mod:`~pfslam.sim.odometry`) → files. Every random stage has its own generator derived from
``(seed, data set, stage)``, so the same seed gives byte-identical files. A data set whose manifest
holds the same cache key (world file, seed, joint file, simulator version and code, length options,
``-rgbd`` and ``-tops`` for the camera and the obstacle tops) is not made again unless ``force``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from collections.abc import Iterator
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..data import dataset_index, thor_joint_file
from ..geometry import rot_z, se2_compose, se2_inverse, transform
from ..logs.joints import joints_at
from ..logs.log import ScanLog
from ..logs.rgbd import RGB_FRAMES_PER_FILE, write_camera_params, write_depth_mat, write_rgb_mats
from ..logs.thor import THOR_BEAM_ANGLES_RAD, THOR_RANGE_MAX_M, load_thor, read_joint_mat, write_joint_mat, write_lidar_mat
from ..eval.metrics import ate_rmse
from ..grid import GridSpec
from ..robot import ThorHead
from .camera import KinectModel, T_body_depth, build_scene, camera_stamps, floor_cells, measure_depth, measure_rgb, render, true_floor_texture
from .head import synthetic_head_motion
from .lidar import LidarNoise, ObstacleTops, SegmentGrid, cast_scans, mark_wall_hits, measure
from .odometry import DriftDraw, OdometryErrors, integrate_delta_pose, simulate_odometry
from .truth import Truth
from .walk import WalkConfig, plan_walk, walk_poses
from .world import WORLD_NAMES, World, load_world, rasterise, world_file_bytes

F64 = NDArray[np.float64]

#: Bump when the simulator's output changes for the same inputs (part of the cache key).
SIM_VERSION = "2"
SCAN_RATE_HZ = 40.0
GRID_RESOLUTION_M = 0.05
_STAGES = {"head": 1, "stamps": 2, "walk": 3, "lidar": 4, "odometry": 5, "camera": 6}
#: The data sets with RGB-D frames (the study: "data_0, data_3 and data_4 contain RGB and depth information").
RGBD_DATASETS = ("data_0", "data_3", "data_4")


def _rng(seed: int | None, dataset: str, stage: str) -> np.random.Generator:
    """An independent generator per stage; ``seed=None`` is nondeterministic."""
    if seed is None:
        return np.random.default_rng()
    return np.random.default_rng([int(seed), dataset_index(dataset), _STAGES[stage]])


def _pfslam_version() -> str:
    try:
        return metadata.version("pfslam")
    except metadata.PackageNotFoundError:  # running from a source tree that is not installed
        return "unknown"


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


#: Modules whose code decides the simulator's output (their source is part of the cache key, so an
#: edited simulator never serves a stale data set).
_CODE_MODULES = ("world", "walk", "lidar", "odometry", "head", "make", "truth", "camera")


def simulator_code_sha256() -> str:
    """Hex sha256 of the simulator's source files and the THOR file writer."""
    h = hashlib.sha256()
    here = Path(__file__).parent
    for name in _CODE_MODULES:
        h.update((here / f"{name}.py").read_bytes())
    h.update((here.parent / "logs" / "thor.py").read_bytes())
    h.update((here.parent / "logs" / "rgbd.py").read_bytes())
    return h.hexdigest()


def cache_key(dataset: str, seed: int | None, joint_sha256: str | None, duration_s: float | None = None,
              max_scans: int | None = None) -> str:
    """Hex sha256 of everything the output depends on (``joint_sha256=None``: synthetic head motion).

    That is: the world file's bytes, the seed, the joint file's sha256, the simulator version and the
    sha256 of its code, and the length options.
    """
    doc = {
        "world_sha256": hashlib.sha256(world_file_bytes(dataset)).hexdigest(),
        "seed": seed,
        "joint_sha256": joint_sha256 if joint_sha256 is not None else "synthetic",
        "sim_version": SIM_VERSION,
        "sim_code_sha256": simulator_code_sha256(),
        "duration_s": duration_s,
        "max_scans": max_scans,
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def lidar_stamps(ts_s: F64, rng: np.random.Generator, duration_s: float | None = None,
                 max_scans: int | None = None) -> F64:
    """Scan stamps at 40 Hz with ±0.5 ms jitter, inside the joint recording ``[ts_s[0], ts_s[-1]]``."""
    t0 = float(ts_s[0]) + 1.0 / SCAN_RATE_HZ
    t1 = float(ts_s[-1]) - 1e-3
    if duration_s is not None:
        t1 = min(t1, t0 + float(duration_s))
    n = int(np.floor((t1 - t0) * SCAN_RATE_HZ)) + 1
    if max_scans is not None:
        n = min(n, int(max_scans))
    if n < 2:
        raise ValueError(f"the joint recording ({ts_s[-1] - ts_s[0]:.3f} s) is too short for two scans")
    return t0 + np.arange(n) / SCAN_RATE_HZ + rng.uniform(-5e-4, 5e-4, n)


def body_to_lidar_poses(pose_m: F64, joints_rad: F64, head: ThorHead) -> F64:
    """``(K, 4, 4)`` ``T_map_lidar = T_map_body · T_body_lidar(neck yaw, head pitch)``; floor at ``z = 0``."""
    z = np.full(len(pose_m), head.com_height_m)
    T_map_body = transform(rot_z(pose_m[:, 2]), np.stack([pose_m[:, 0], pose_m[:, 1], z], axis=1))
    return T_map_body @ head.T_body_lidar(joints_rad[:, 0], joints_rad[:, 1])


def true_walk(dataset: str, stamps_s: F64, seed: int | None) -> tuple[World, F64, F64]:
    """The walk of ``dataset`` at the scan stamps, in the map frame.

    Returns
    -------
    world_m : World
        The world in the map frame.
    pose_m : (K, 3) ndarray of float64
        True body poses in the map frame (row 0 is exactly ``[0, 0, 0]``).
    frame : (3,) ndarray of float64
        The map frame in the world frame (the true pose at the first scan).
    """
    world = load_world(dataset)
    cfg = WalkConfig.from_dict(world.walk, where=f"{dataset}: walk")
    rng_walk = _rng(seed, dataset, "walk")
    t_rel = np.asarray(stamps_s, dtype=np.float64) - stamps_s[0]
    plan = plan_walk(world.route_m, world.route_mode, float(t_rel[-1]) + 1.0, cfg, rng_walk)
    pose_w = walk_poses(plan, t_rel, cfg, phase_rad=float(rng_walk.uniform(0, 2 * np.pi)))
    frame = pose_w[0].copy()
    pose_m = se2_compose(se2_inverse(frame), pose_w)
    pose_m[0] = 0.0
    return world.in_frame(frame), pose_m, frame


def walk_at(dataset: str, stamps_s: F64, query_s: F64, seed: int | None, frame: F64) -> F64:
    """``(Q, 3)`` true body poses (map frame) at other times than the scans, e.g. camera frames.

    The walk is the one of :func:`true_walk` (same plan, same gait phase); the poses are computed on
    the union of the scan and query stamps, so that the gait phase integrates as densely as at the scans.
    ``frame`` is the map frame from :func:`true_walk`. Queries before the first scan take its pose.
    """
    world = load_world(dataset)
    cfg = WalkConfig.from_dict(world.walk, where=f"{dataset}: walk")
    rng_walk = _rng(seed, dataset, "walk")
    t_rel = np.asarray(stamps_s, dtype=np.float64) - stamps_s[0]
    plan = plan_walk(world.route_m, world.route_mode, float(t_rel[-1]) + 1.0, cfg, rng_walk)
    q = np.maximum(np.asarray(query_s, dtype=np.float64) - stamps_s[0], 0.0)
    both = np.concatenate([t_rel, q])
    order = np.argsort(both, kind="stable")
    pose_w = np.empty((len(both), 3))
    pose_w[order] = walk_poses(plan, both[order], cfg, phase_rad=float(rng_walk.uniform(0, 2 * np.pi)))
    return se2_compose(se2_inverse(frame), pose_w[len(t_rel):])


def _interp_pose(t_s: F64, pose: F64, query_s: F64) -> F64:
    """Poses at ``query_s`` by linear interpolation (yaw unwrapped first), clamped at the ends."""
    yaw = np.unwrap(pose[:, 2])
    return np.stack([np.interp(query_s, t_s, pose[:, 0]), np.interp(query_s, t_s, pose[:, 1]),
                     np.interp(query_s, t_s, yaw)], axis=1)


def simulate_rgbd(out: Path, dataset: str, seed: int | None, stamps: F64, ts: F64, ang: F64, frame: F64,
                  dr: F64, truth: Truth, model: KinectModel | None = None) -> dict[str, object]:
    """Write the RGB-D frames, calibration and ``texture_truth.npz`` of ``dataset`` into ``out``.

    Parameters
    ----------
    stamps : (K,) lidar stamps;  ts, ang : the joint recording ``(N,)``, ``(2, N)``
    frame : (3,) the map frame in the world frame;  dr : (K, 3) dead reckoning at the scans
    truth : the data set's ground truth (its grid and occupancy)

    Returns
    -------
    dict
        What the manifest records about the frames.
    """
    model = KinectModel.reduced() if model is None else model
    k = dataset_index(dataset)
    rng = _rng(seed, dataset, "camera")
    cam_t = camera_stamps(stamps, model.rate_hz, model.jitter_s, rng)
    pose = walk_at(dataset, stamps, cam_t, seed, frame)
    joints = joints_at(ts, ang, cam_t, method="interpolate")
    odom = _interp_pose(stamps, dr, cam_t)
    head = ThorHead()
    T_map_body = transform(rot_z(pose[:, 2]), np.stack([pose[:, 0], pose[:, 1], np.full(len(pose), head.com_height_m)], axis=1))
    T_map_depth = T_map_body @ T_body_depth(head, joints)
    world = load_world(dataset)
    scene = build_scene(world, frame)
    ids = np.arange(len(cam_t), dtype=np.int64)
    depth_mm = np.empty((len(cam_t), model.depth.height_px, model.depth.width_px), dtype=np.uint16)
    floor_px = 0
    chunk = RGB_FRAMES_PER_FILE  # render one colour file's frames at a time (memory stays small)
    for n, i0 in enumerate(range(0, len(cam_t), chunk)):
        sl = slice(i0, i0 + chunk)
        z, cosi, hit, _ = render(T_map_depth[sl], model.depth, scene, want_colour=False)
        depth_mm[sl] = measure_depth(z, cosi, model, rng)
        floor_px += int(np.sum(hit == 1))
        _, _, _, albedo = render(T_map_depth[sl] @ model.T_depth_rgb, model.rgb, scene, want_colour=True)
        write_rgb_mats(out, k, cam_t[sl], ids[sl], joints[sl], odom[sl], measure_rgb(albedo, model, rng),
                       first_file=n + 1)
    write_depth_mat(out / f"DEPTH_{k}.mat", cam_t, ids, joints, odom, depth_mm)
    write_camera_params(out, model.depth.as_calib(), model.rgb.as_calib(), model.R_rgb_depth, model.t_rgb_depth_m)
    floor = floor_cells(world, frame, truth.grid, truth.occupied)
    tex = true_floor_texture(scene.textures, frame, truth.grid, floor)
    g = truth.grid
    np.savez_compressed(out / "texture_truth.npz", rgb=tex, floor=floor,
                        grid=np.array([g.resolution_m, g.x_min_m, g.y_min_m, g.rows, g.cols], dtype=np.float64),
                        stamps_s=cam_t, pose=pose)
    n_files = (len(cam_t) + chunk - 1) // chunk
    return {"files": {"depth": f"DEPTH_{k}.mat", "rgb": [f"RGB_{k}_{j}.mat" for j in range(1, n_files + 1)],
                      "calibration": "cameraParam/", "texture_truth": "texture_truth.npz"},
            "frames": int(len(cam_t)), "rate_hz": model.rate_hz,
            "depth_px": [model.depth.width_px, model.depth.height_px], "rgb_px": [model.rgb.width_px, model.rgb.height_px],
            "depth_missing": round(float(np.mean(depth_mm == 0)), 4), "floor_pixels": round(floor_px / depth_mm.size, 4),
            "frames_before_first_scan": int(np.sum(cam_t < stamps[0])),
            "frames_after_last_scan": int(np.sum(cam_t > stamps[-1]))}


def _remove_rgbd_files(out: Path, k: int) -> None:
    import re

    pattern = re.compile(rf"^(DEPTH_{k}\.mat|RGB_{k}_\d+\.mat|texture_truth\.npz)$")
    for p in out.iterdir() if out.exists() else []:
        if pattern.match(p.name):
            p.unlink()


def load_texture_truth(folder: str | Path) -> tuple[GridSpec, NDArray[np.uint8], NDArray[np.bool_]]:
    """``texture_truth.npz`` of a data set folder: the grid (map frame), the true floor colours
    ``(rows, cols, 3)`` uint8 and the floor cells ``(rows, cols)`` bool."""
    with np.load(Path(folder) / "texture_truth.npz") as z:
        g = z["grid"]
        spec = GridSpec(float(g[0]), float(g[1]), float(g[2]), int(g[3]), int(g[4]))
        return spec, z["rgb"], z["floor"].astype(bool)


def odometry(dataset: str, pose_m: F64, seed: int | None) -> tuple[F64, DriftDraw]:
    """``delta_pose`` of ``dataset`` for the true path ``pose_m`` (its world file's odometry errors)."""
    world = load_world(dataset)
    errors = OdometryErrors.from_dict(world.source.get("odometry", {}), where=f"{dataset}: odometry")
    return simulate_odometry(pose_m, errors, _rng(seed, dataset, "odometry"))


def _files(dataset: str) -> dict[str, str]:
    k = dataset_index(dataset)
    return {"lidar": f"train_lidar{k}.mat", "joint": f"train_joint{k}.mat", "truth": "truth.npz",
            "world": "world.json", "manifest": "manifest.json", "overview": "overview.png"}


def simulate(dataset: str, out_dir: str | Path, seed: int | None = 0, joint_dir: str | Path | None = None,
             force: bool = False, duration_s: float | None = None, max_scans: int | None = None,
             overview: bool = True, verbose: bool = False, rgbd: bool = True, obstacle_tops: bool = False) -> Path:
    """Make (or find in the cache) the simulated data set ``dataset`` under ``out_dir``.

    Parameters
    ----------
    dataset : str
        ``data_0`` … ``data_4``.
    out_dir : path-like
        The data set goes to ``out_dir / dataset``.
    seed : int or None
        0 by default; ``None`` is nondeterministic.
    joint_dir : path-like, optional
        Folder holding the real ``train_jointK.mat``; default ``$PFSLAM_DATA_DIR/thor-joint``. Without
        either, a synthetic head motion (:func:`~pfslam.sim.head.synthetic_head_motion`) drives the data set.
    force : bool
        Make it again even if the cache key matches.
    duration_s, max_scans : optional
        Shorter data sets (tests).
    overview : bool
        Draw ``overview.png``.
    verbose : bool
        Print what happens.
    rgbd : bool
        Simulate the RGB-D camera too (data sets of :data:`RGBD_DATASETS` only).
    obstacle_tops : bool
        Let lidar beams end on the obstacles' tops (:class:`~pfslam.sim.lidar.ObstacleTops`), as the
        camera's rays do; off by default, as in the data sets the report is made from
        (:mod:`pfslam.sim.world`). Part of the cache key.

    Returns
    -------
    Path
        ``out_dir / dataset``.

    Notes
    -----
    Safe to call from several processes at once (the report executes chapters in parallel): an
    exclusive lock on ``out_dir/.<dataset>.lock`` makes the others wait, then find the cache.
    """
    if dataset not in WORLD_NAMES:
        raise ValueError(f"unknown data set {dataset!r}; choose one of {', '.join(WORLD_NAMES)}")
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    with _exclusive(Path(out_dir) / f".{dataset}.lock"):
        return _simulate(dataset, out_dir, seed, joint_dir, force, duration_s, max_scans, overview, verbose,
                         rgbd and dataset in RGBD_DATASETS, obstacle_tops)


@contextmanager
def _exclusive(lock_path: Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``lock_path`` (created if needed) for the ``with`` body."""
    import fcntl

    with open(lock_path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _simulate(dataset: str, out_dir: str | Path, seed: int | None, joint_dir: str | Path | None, force: bool,
              duration_s: float | None, max_scans: int | None, overview: bool, verbose: bool,
              rgbd: bool = False, obstacle_tops: bool = False) -> Path:
    clock = {"start": time.perf_counter()}
    timings: dict[str, float] = {}

    def lap(name: str) -> None:
        now = time.perf_counter()
        timings[name] = round(now - clock["start"], 3)
        clock["start"] = now

    out = Path(out_dir) / dataset
    names = _files(dataset)
    real = thor_joint_file(dataset, joint_dir)
    source_sha = _sha256(real) if real is not None else None
    key = cache_key(dataset, seed, source_sha, duration_s, max_scans) + ("-rgbd" if rgbd else "") + (
        "-tops" if obstacle_tops else "")
    manifest_path = out / names["manifest"]
    if not force and manifest_path.exists():
        try:
            old = json.loads(manifest_path.read_text())
        except (OSError, ValueError):
            old = {}
        needed = [names[n] for n in ("lidar", "joint", "truth", "world")]
        if rgbd:
            needed += [f"DEPTH_{dataset_index(dataset)}.mat", "texture_truth.npz"]
        if old.get("cache_key") == key and all((out / n).exists() for n in needed):
            if verbose:
                print(f"{dataset}: cached in {out} (same cache key {key[:12]}); use --force to make it again")
            return out
    out.mkdir(parents=True, exist_ok=True)

    # head motion
    if real is not None:
        rec, report = read_joint_mat(real, warn=False)
        ts, ang = rec.ts_s, rec.head_angles_rad
        head_source = {"kind": "real", "file": real.name, "source_sha256": source_sha,
                       "samples_in": report.n_in, "samples_kept": report.n_out,
                       "duplicates_dropped": report.duplicates_dropped, "glitches_dropped": report.glitches_dropped}
    else:
        head_dur = None if duration_s is None else float(duration_s) + 1.0
        ts, ang = synthetic_head_motion(dataset, _rng(seed, dataset, "head"), duration_s=head_dur)
        head_source = {"kind": "synthetic", "file": None, "source_sha256": None}
    lap("head_motion_s")
    stamps = lidar_stamps(ts, _rng(seed, dataset, "stamps"), duration_s, max_scans)
    joints = joints_at(ts, ang, stamps, method="interpolate")

    world = load_world(dataset)
    world_m, pose_m, frame = true_walk(dataset, stamps, seed)
    lap("walk_s")

    # lidar
    head = ThorHead()
    T = body_to_lidar_poses(pose_m, joints, head)
    seg_grid = SegmentGrid.build(world_m.segments_m, world_m.heights_m)
    tops = ObstacleTops.of_world(world_m) if obstacle_tops else None
    ranges, wall = cast_scans(T, THOR_BEAM_ANGLES_RAD, seg_grid, range_max_m=THOR_RANGE_MAX_M, tops=tops)
    lap("ray_casting_s")
    spec, occupied = rasterise(world_m, GRID_RESOLUTION_M)
    hits = mark_wall_hits(T, THOR_BEAM_ANGLES_RAD, ranges, wall, spec)
    observed = hits & occupied
    lap("truth_grid_s")
    noise = LidarNoise()
    readings = measure(ranges, noise, _rng(seed, dataset, "lidar"))
    lap("readings_s")

    delta, drift = odometry(dataset, pose_m, seed)
    dr = integrate_delta_pose(delta)
    ate = ate_rmse(dr, pose_m)
    lap("odometry_s")

    # files
    lidar_path = out / names["lidar"]
    joint_path = out / names["joint"]
    write_lidar_mat(lidar_path, stamps, readings, delta)
    write_joint_mat(joint_path, ts, ang)
    truth = Truth(stamps_s=stamps, pose=pose_m, grid=spec, occupied=occupied, observed=observed)
    truth.save(out / names["truth"])
    doc = dict(world.source)
    doc["map_frame_in_world"] = [float(v) for v in frame]
    (out / names["world"]).write_text(json.dumps(doc, indent=1) + "\n")
    lap("write_s")
    rgbd_doc = None
    _remove_rgbd_files(out, dataset_index(dataset))  # a data set made again must not keep old frames
    if rgbd:
        rgbd_doc = simulate_rgbd(out, dataset, seed, stamps, ts, ang, frame, dr, truth)
        lap("camera_s")
    if overview:
        from ..plotting import plot_overview

        fig = plot_overview(truth, dr, segments_m=world_m.segments_m,
                            title=f"{dataset}: {len(stamps)} scans, dead-reckoning ATE {ate:.2f} m")
        fig.savefig(out / names["overview"], dpi=110)
        lap("overview_s")

    n = readings.size
    dist = float(np.sum(np.hypot(*np.diff(pose_m[:, :2], axis=0).T)))
    manifest = {
        "dataset": dataset,
        "seed": seed,
        "cache_key": key,
        "sim_version": SIM_VERSION,
        "sim_code_sha256": simulator_code_sha256(),
        "pfslam_version": _pfslam_version(),
        "head_motion": {**head_source, "written_sha256": _sha256(joint_path)},
        "world_sha256": hashlib.sha256(world_file_bytes(dataset)).hexdigest(),
        "files": {k: v for k, v in names.items() if k != "overview" or overview},
        "scans": int(len(stamps)),
        "duration_s": round(float(stamps[-1] - stamps[0]), 3),
        "path_length_m": round(dist, 2),
        "dead_reckoning_ate_rmse_m": round(ate, 4),
        "odometry_drift": {"scale": drift.scale, "turn_scale": drift.turn_scale,
                           "yaw_bias_rad_per_m": drift.yaw_bias_rad_per_m},
        "readings": {
            "no_return_encoding": f"{noise.range_max_m} (>= range_max: no return)",
            "dropout_encoding": "0.0 (< range_min: invalid)",
            "wall_hits": round(float(wall.sum()) / n, 4),
            "floor_hits": round(float(np.sum(np.isfinite(ranges) & ~wall)) / n, 4),
            "no_return": round(float(np.sum(~np.isfinite(ranges))) / n, 4),
            "invalid": round(float(np.sum(readings < noise.range_min_m)) / n, 4),
        },
        "wall_hits_outside_occupied": int(np.sum(hits & ~occupied)),
        "rgbd": rgbd_doc,
        "lidar_obstacle_tops": bool(obstacle_tops),
        "timings_s": timings,
        "total_s": round(sum(timings.values()), 3),
    }
    manifest_path.write_text(json.dumps(manifest, indent=1) + "\n")
    if verbose:
        print(f"{dataset}: {manifest['scans']} scans, {manifest['path_length_m']} m walked, dead-reckoning ATE "
              f"{ate:.2f} m, head motion {head_source['kind']}, {manifest['total_s']:.1f} s -> {out}")
    return out


def load_dataset(root: str | Path, dataset: str) -> tuple[ScanLog, Truth]:
    """Read a simulated data set made by :func:`simulate`: its :class:`ScanLog` and :class:`Truth`."""
    d = Path(root) / dataset
    names = _files(dataset)
    for key in ("lidar", "joint", "truth"):
        if not (d / names[key]).exists():
            raise FileNotFoundError(f"{d / names[key]} does not exist; run `pfslam simulate --dataset {dataset} --out {root}`")
    log = load_thor(d / names["lidar"], d / names["joint"], name=dataset, warn=False)
    log.info["dataset_dir"] = str(d)  # where pfslam.texture finds the RGB-D frames, if any
    return log, Truth.load(d / names["truth"])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pfslam simulate``."""
    parser.add_argument("--dataset", required=True, choices=WORLD_NAMES, help="which data set to make")
    parser.add_argument("--out", required=True, type=Path, help="output folder (the data set goes to OUT/data_K)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--joint-dir", type=Path, default=None,
                        help="folder with the real train_jointK.mat (default: $PFSLAM_DATA_DIR/thor-joint; "
                             "synthetic head motion without either)")
    parser.add_argument("--force", action="store_true", help="make the data set again even if it is cached")
    parser.add_argument("--duration-s", type=float, default=None, help="simulate only this many seconds")
    parser.add_argument("--max-scans", type=int, default=None, help="simulate at most this many scans")
    parser.add_argument("--no-overview", action="store_true", help="do not draw overview.png")
    parser.add_argument("--no-rgbd", action="store_true",
                        help=f"do not simulate the RGB-D camera (made for {', '.join(RGBD_DATASETS)} by default)")
    parser.add_argument("--obstacle-tops", action="store_true",
                        help="let lidar beams end on the obstacles' tops, as the camera's do (off by default, "
                             "as in the data sets the report is made from)")


def main(args: argparse.Namespace) -> int:
    """Run ``pfslam simulate``."""
    simulate(args.dataset, args.out, seed=args.seed, joint_dir=args.joint_dir, force=args.force,
             duration_s=args.duration_s, max_scans=args.max_scans, overview=not args.no_overview, verbose=True,
             rgbd=not args.no_rgbd, obstacle_tops=args.obstacle_tops)
    return 0
