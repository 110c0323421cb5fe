"""Score the RBPF (pfslam.rbpf, the rbpf profile's filter) on the Freiburg logs: one JSON line per log and seed.

    PFSLAM_DATA_DIR=../shared/data NUMBA_NUM_THREADS=1 python scripts/rbpf_freiburg.py \
        --logs intel fr079 mit-csail --seeds 0 1 2 --particles 30 [--max-scans N] [--set sensor.sigma_m=0.1]
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from dataclasses import replace
from typing import Any

from pfslam.eval.benchmark import FREIBURG_LOGS, _freiburg_paths, load_log
from pfslam.eval.metrics import read_relations, relation_errors
from pfslam.profiles import PROFILES
from pfslam.rbpf import RbpfConfig, run_log
from pfslam.slam import rbpf_config


def configured(changes: list[str], particles: int) -> RbpfConfig:
    """The ``rbpf`` profile's filter with ``particles`` and the ``--set`` changes (``KEY=VALUE``, fields of
    :class:`pfslam.rbpf.RbpfConfig`, one level of nesting)."""
    cfg = replace(rbpf_config(PROFILES["rbpf"]), particles=particles)
    for item in changes:
        key, value = item.split("=", 1)
        parts = key.split(".")
        v: object = value if not value.replace(".", "", 1).replace("-", "", 1).replace("e", "", 1).isdigit() else (
            float(value) if any(ch in value for ch in ".e") else int(value))
        if value in ("None", "True", "False"):
            v = {"None": None, "True": True, "False": False}[value]
        if len(parts) == 1:
            cfg = replace(cfg, **{parts[0]: v})  # type: ignore[arg-type]
        else:
            sub: Any = getattr(cfg, parts[0])
            cfg = replace(cfg, **{parts[0]: replace(sub, **{parts[1]: v})})
    return cfg


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--logs", nargs="+", default=list(FREIBURG_LOGS), choices=list(FREIBURG_LOGS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0])
    p.add_argument("--particles", type=int, default=30)
    p.add_argument("--max-scans", type=int, default=None)
    p.add_argument("--offset", default="auto", help="odometry time offset: 'auto', a number, or 'none'")
    p.add_argument("--set", nargs="*", default=[], help="config changes, e.g. sensor.sigma_m=0.1")
    p.add_argument("--save-dir", default=None, help="write <log>_<seed>_pose.npy and _neff.npy there")
    p.add_argument("--killian", action="store_true", help="map MIT Killian (not scored): time, tiles, peak memory")
    p.add_argument("--map-png", default=None, help="with --killian: draw the map (ROS convention) and path there")
    a = p.parse_args()
    cfg = configured(a.set, a.particles)
    if a.killian:
        from pfslam.eval.benchmark import MAP_ONLY_LOGS
        from pfslam.data import data_dir

        root = data_dir(None)
        assert root is not None, "set PFSLAM_DATA_DIR"
        file, opts = MAP_ONLY_LOGS["mit-killian"]
        log = load_log(root / "freiburg" / file, range_max_m=opts["range_max_m"])
        if a.max_scans is not None:
            log = log.slice(0, a.max_scans)
        t0, c0 = time.perf_counter(), time.process_time()
        res = run_log(log, cfg, seed=a.seeds[0])
        print(json.dumps({"log": "mit-killian", "scans": len(log), "particles": a.particles,
                          "wall_s": round(time.perf_counter() - t0, 1), "cpu_s": round(time.process_time() - c0, 1),
                          "updates": len(res.update_scans), "tiles_live": res.stats.tiles_live,
                          "max_tiles_live": res.max_tiles_live, "tiles_high": res.stats.tiles_high,
                          "mb_per_particle": round(res.stats.bytes_per_particle / 2**20, 2),
                          "maxrss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)}), flush=True)
        if a.map_png is not None:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt

            from pfslam.eval.metrics import dead_reckoning
            from pfslam.plotting import plot_slam_map
            from pfslam.profiles import PROFILES
            from pfslam.scans import map_from_poses

            grid_map, _ = map_from_poses(log, res.pose, [0, *res.update_scans.tolist()], PROFILES["rbpf"])
            fig, ax = plt.subplots(figsize=(12, 12), layout="constrained")
            plot_slam_map(grid_map.logodds, grid_map.spec, track=res.pose, dead_reckoning=dead_reckoning(log), ax=ax,
                          title=f"MIT Killian: rbpf, {a.particles} particles, seed {a.seeds[0]}")
            fig.savefig(a.map_png, dpi=100)
        return 0
    offset: float | str | None = None if a.offset == "none" else (a.offset if a.offset == "auto" else float(a.offset))
    for name in a.logs:
        log_path, rel_path = _freiburg_paths(name, None)
        log = load_log(log_path)
        if a.max_scans is not None:
            log = log.slice(0, a.max_scans)
        for seed in a.seeds:
            t0, c0 = time.perf_counter(), time.process_time()
            res = run_log(log, cfg, seed=seed, odom_time_offset_s=offset)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            err = relation_errors(log.stamps_s, res.pose, read_relations(rel_path), mount=log.laser_mount()).summary()
            row = {"log": name, "seed": seed, "particles": a.particles, "set": a.set, "scans": len(log),
                   "trans_mean_m": round(float(err["relations_trans_mean_m"]), 4),
                   "rot_mean_deg": round(float(err["relations_rot_mean_deg"]), 3),
                   "relations_used": err["relations_used"], "wall_s": round(wall, 1),
                   "realtime": round(log.duration_s / wall, 1), "cpu_s": round(cpu, 1),
                   "realtime_cpu": round(log.duration_s / cpu, 1), "offset_s": res.odom_time_offset_s,
                   "updates": len(res.update_scans), "resampled": int(res.resampled.sum()),
                   "recentred": res.filter.recentred if res.filter is not None else None,
                   "unweighed": res.filter.unweighed if res.filter is not None else None,
                   "neff_median": round(float(sum(sorted(res.neff)[len(res.neff) // 2: len(res.neff) // 2 + 1])), 2),
                   "timings": {k: round(v, 1) for k, v in res.timings.items()},
                   "tiles_live": res.stats.tiles_live, "tiles_shared": res.stats.tiles_shared,
                   "max_tiles_live": res.max_tiles_live, "mb_per_particle": round(res.stats.bytes_per_particle / 2**20, 2),
                   "maxrss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)}
            print(json.dumps(row), flush=True)
            if a.save_dir is not None:
                import numpy as np

                np.save(f"{a.save_dir}/{name}_{seed}_pose.npy", res.pose)
                np.save(f"{a.save_dir}/{name}_{seed}_neff.npy", res.neff)
    return 0


if __name__ == "__main__":
    sys.exit(main())
