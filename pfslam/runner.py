"""``pfslam run``: particle-filter SLAM on a data set or a log, with figures, exports and metrics.

::

    pfslam run --dataset data_0 --data-dir build/sim --particles 2000 --out out/data_0
    pfslam run --lidar train_lidar0.mat --joint train_joint0.mat --out out/thor0
    pfslam run --log intel.orig.bag --relations intel.relations --profile best --out out/intel

Writes into ``--out``:

* ``map.png`` — the study's figure (log-odds map in gray, free black and occupied white, the
  estimated trajectory in green; dead reckoning and ground truth overlaid where known);
* ``trajectory.tum`` — the estimate after each scan (TUM format, for ``evo`` and ``pfslam evaluate``);
* ``map.pgm`` + ``map.yaml`` — the map for ROS ``map_server``;
* ``neff.png`` and, with ground truth, ``error.png`` (error over time);
* ``metrics.json`` — see :func:`write_report`.

:func:`run_and_report` is what the command calls; notebooks call it (or :func:`pfslam.slam.run`
followed by :func:`write_report`) too.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .evaluate import json_safe
from .export import write_map_pgm_yaml, write_tum
from .metrics import (
    Relations,
    ate_rmse,
    dead_reckoning,
    final_pose_error,
    map_scores,
    read_relations,
    relation_errors,
    rpe,
)

if TYPE_CHECKING:
    from .logs.log import ScanLog
    from .sim.truth import Truth
    from .slam import SlamConfig, SlamResult

#: Travelled-distance windows of the RPE written to ``metrics.json``, metres.
RPE_DISTANCES_M = (1.0, 5.0, 10.0)
DEFAULT_PROFILE = "best"


# --- inputs -------------------------------------------------------------------------------------


def read_log(path: str | Path, scan_topic: str | None = None, odom_topic: str | None = None) -> ScanLog:
    """A ``--log`` file read by :func:`pfslam.logs.open_log` (the reader for its suffix)."""
    from .logs import open_log

    return open_log(path, scan_topic=scan_topic, odom_topic=odom_topic)


def truth_for_scans(truth: Truth, stamps_s: np.ndarray, tol_s: float = 1e-6) -> np.ndarray:
    """``(K, 3)`` true poses at the given scan stamps (e.g. of a log cut by ``--max-scans``).

    Raises ``ValueError`` naming the first stamp that has no true pose.
    """
    st = np.asarray(stamps_s, dtype=np.float64)
    ts = np.asarray(truth.stamps_s, dtype=np.float64)
    if len(ts) == len(st) and np.allclose(ts, st, rtol=0.0, atol=tol_s):
        return np.asarray(truth.pose)
    i = np.clip(np.searchsorted(ts, st), 0, len(ts) - 1)
    j = np.clip(i - 1, 0, len(ts) - 1)
    best = np.where(np.abs(ts[j] - st) < np.abs(ts[i] - st), j, i)
    bad = np.abs(ts[best] - st) > tol_s
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"ground truth has no pose at scan {k} (stamp {st[k]!r} s)")
    return np.asarray(truth.pose)[best]


# --- the report ---------------------------------------------------------------------------------


def _plain(value: Any) -> Any:
    """A JSON-friendly copy of a config value (tuples → lists, NumPy scalars → Python)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist() if value.size <= 64 else f"array of shape {value.shape}"
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def config_dict(config: Any) -> dict[str, Any]:
    """The fields of a (dataclass) configuration as plain JSON values."""
    if dataclasses.is_dataclass(config) and not isinstance(config, type):
        return {f.name: _plain(getattr(config, f.name)) for f in dataclasses.fields(config)}
    return {"repr": repr(config)}


def write_report(
    result: SlamResult,
    log: ScanLog,
    out_dir: str | Path,
    truth: Truth | None = None,
    relations: Relations | None = None,
    profile: str | None = None,
) -> dict[str, Any]:
    """Write the figures, exports and ``metrics.json`` of a finished run; return the metrics.

    ``metrics.json`` holds ``log``, ``scans``, ``particles``, ``profile``, ``config``, ``wall_s``,
    ``duration_s`` (of the log), ``realtime_factor`` (log duration / wall time), ``scans_per_s``,
    ``updates``, ``resampled``, ``skipped_updates``, ``timings``, ``log_info`` (the reader's repairs and
    skips); with ground truth ``ate_rmse_m``,
    ``ate_rmse_aligned_m``, ``final_pose_error_m``, ``final_yaw_error_deg``, ``map_precision``,
    ``map_recall``, ``map_f1``, ``rpe_<d>m_trans_rmse_m`` / ``rpe_<d>m_rot_rmse_deg`` and the
    dead-reckoning ``dr_ate_rmse_m``, ``dr_ate_rmse_aligned_m``, ``dr_final_pose_error_m``; with
    relations ``relations_*`` (:meth:`RelationErrors.summary`) and the dead-reckoning
    ``dr_relations_trans_mean_m``, ``_trans_std_m``, ``_rot_mean_deg``, ``_rot_std_deg``. NaN is written as ``null``.
    """
    from .plotting import plot_error_over_time, plot_neff, plot_slam_map

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    est = np.asarray(result.pose)
    stamps = np.asarray(result.stamps_s)
    dr = dead_reckoning(log)
    if len(dr) != len(est):
        raise ValueError(f"the log has {len(dr)} scans but the result {len(est)} poses")
    wall = float(result.timings["wall_s"])
    m: dict[str, Any] = {
        "log": log.name,
        "scans": int(len(est)),
        "particles": int(result.config.particles),
        "profile": profile,
        "wall_s": wall,
        "duration_s": log.duration_s,
        "realtime_factor": log.duration_s / wall if wall > 0 else float("nan"),
        "scans_per_s": len(est) / wall if wall > 0 else float("nan"),
        "updates": int(len(result.update_scans)),
        "resampled": int(np.sum(result.resampled)),
        "skipped_updates": int(getattr(result, "skipped_updates", 0)),
        "timings": {k: float(v) for k, v in result.timings.items()},
        "config": config_dict(result.config),
        "log_info": _plain(dict(log.info)),  # what the reader repaired or skipped, with counts
    }

    true_pose = None
    if truth is not None:
        true_pose = truth_for_scans(truth, stamps)
        m["ate_rmse_m"] = ate_rmse(est, true_pose)
        m["ate_rmse_aligned_m"] = ate_rmse(est, true_pose, align=True)
        m["final_pose_error_m"], m["final_yaw_error_deg"] = final_pose_error(est, true_pose)
        scores = map_scores(
            result.logodds, result.grid, truth.occupied, truth.grid, truth_observed=truth.observed,
            occupied_threshold=float(getattr(result.config, "occupied_threshold", 0.0)),
        )  # fmt: skip
        m["map_precision"], m["map_recall"], m["map_f1"] = scores["precision"], scores["recall"], scores["f1"]
        for d, r in rpe(est, true_pose, RPE_DISTANCES_M).items():
            m[f"rpe_{d:g}m_trans_rmse_m"] = r["trans_rmse_m"]
            m[f"rpe_{d:g}m_rot_rmse_deg"] = r["rot_rmse_deg"]
        m["dr_ate_rmse_m"] = ate_rmse(dr, true_pose)
        m["dr_ate_rmse_aligned_m"] = ate_rmse(dr, true_pose, align=True)
        m["dr_final_pose_error_m"] = final_pose_error(dr, true_pose)[0]

    if relations is not None:
        m.update(relation_errors(stamps, est, relations).summary())
        drs = relation_errors(stamps, dr, relations).summary()
        for key in ("trans_mean_m", "trans_std_m", "rot_mean_deg", "rot_std_deg"):
            m["dr_relations_" + key] = drs["relations_" + key]

    write_tum(out / "trajectory.tum", stamps, est)
    write_map_pgm_yaml(out / "map", result.logodds, result.grid)
    title = f"{log.name}: {m['particles']} particles" + (f", profile {profile}" if profile else "")
    plot_slam_map(result.logodds, result.grid, track=est, dead_reckoning=dr, truth=true_pose, title=title).savefig(
        out / "map.png", dpi=200
    )
    if len(result.update_scans):
        plot_neff(result).savefig(out / "neff.png", dpi=120)
    if true_pose is not None:
        plot_error_over_time(stamps, est, true_pose, dead_reckoning=dr).savefig(out / "error.png", dpi=120)
    for k, lo, g in result.snapshots:
        plot_slam_map(lo, g, track=est[: k + 1], title=f"{log.name}: map after scan {k}").savefig(
            out / f"map_scan{k:06d}.png", dpi=100
        )
    (out / "metrics.json").write_text(json.dumps(json_safe(m), indent=2, allow_nan=False) + "\n")
    return m


def run_and_report(
    log: ScanLog,
    config: SlamConfig,
    out_dir: str | Path,
    truth: Truth | None = None,
    relations: Relations | None = None,
    progress: bool = False,
    profile: str | None = None,
    snapshot_scans: Iterable[int] | None = None,
) -> dict[str, Any]:
    """Run :func:`pfslam.slam.run` on ``log`` and :func:`write_report` into ``out_dir``; return the metrics."""
    from .slam import run

    result = run(log, config, progress=progress, snapshot_scans=snapshot_scans)
    return write_report(result, log, out_dir, truth=truth, relations=relations, profile=profile)


# --- the command --------------------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pfslam run``."""
    src = parser.add_argument_group("input (one of)")
    src.add_argument("--dataset", help="a simulated data set (data_0 ... data_4) under --data-dir, with ground truth")
    src.add_argument(
        "--data-dir", type=Path,
        help="folder written by `pfslam simulate --out DIR` (default: $PFSLAM_SIM_DIR, else ~/.cache/pfslam/sim)",
    )
    src.add_argument("--lidar", type=Path, help="a THOR train_lidarK.mat (with --joint); no ground truth")
    src.add_argument("--joint", type=Path, help="the matching train_jointK.mat")
    src.add_argument("--log", type=Path, help="a CARMEN .clf or ROS1 .bag log of a planar laser")
    parser.add_argument("--relations", type=Path, help="benchmark relations to score the estimate with")
    parser.add_argument("--profile", default=DEFAULT_PROFILE, help=f"named configuration (default {DEFAULT_PROFILE})")
    parser.add_argument("--particles", type=int, help="number of particles (overrides the profile)")
    parser.add_argument("--seed", type=int, help="random seed (overrides the profile)")
    parser.add_argument("--noise", type=float, help="prediction noise std per scan (overrides the profile)")
    parser.add_argument("--downsample", type=int, help="one update every N scans (overrides the profile)")
    parser.add_argument("--max-scans", type=int, help="use only the first N scans (quick runs)")
    parser.add_argument("--snapshots", type=int, default=0, help="also draw the map at N evenly spaced scans")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def config_from_args(args: argparse.Namespace) -> SlamConfig:
    """The profile's configuration with the explicitly given options replaced."""
    from .slam import PROFILES

    if args.profile not in PROFILES:
        raise SystemExit(f"pfslam run: unknown --profile {args.profile!r}; choose from {sorted(PROFILES)}")
    changes = {
        name: getattr(args, name)
        for name in ("particles", "seed", "noise", "downsample")
        if getattr(args, name) is not None
    }
    return dataclasses.replace(PROFILES[args.profile], **changes)


def load_inputs(args: argparse.Namespace) -> tuple[ScanLog, Truth | None]:
    """The log (and ground truth for a simulated data set) named by the options."""
    given = [name for name in ("dataset", "lidar", "log") if getattr(args, name) is not None]
    if len(given) != 1:
        raise SystemExit("pfslam run: give exactly one of --dataset, --lidar/--joint, --log")
    truth = None
    if args.dataset is not None:
        from .data import sim_dir
        from .sim.make import load_dataset

        log, truth = load_dataset(sim_dir(args.data_dir), args.dataset)
    elif args.lidar is not None:
        if args.joint is None:
            raise SystemExit("pfslam run: --lidar needs --joint")
        from .logs.thor import load_thor

        log = load_thor(args.lidar, args.joint)
    else:
        log = read_log(args.log)
    if args.max_scans is not None:
        if args.max_scans < 2:
            raise SystemExit(f"pfslam run: --max-scans must be at least 2, got {args.max_scans}")
        log = log.slice(0, args.max_scans)
    return log, truth


def _summary(m: dict[str, Any]) -> str:
    def f(key: str, fmt: str) -> str | None:
        v = m.get(key)
        return None if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)

    parts = [f"{m['log']}: {m['scans']} scans, {m['particles']} particles, {m['wall_s']:.1f} s "
             f"({m['realtime_factor']:.1f}x real time)"]
    for key, label, fmt in (
        ("ate_rmse_m", "ATE RMSE", ".3f"),
        ("dr_ate_rmse_m", "dead reckoning ATE RMSE", ".3f"),
        ("map_f1", "map F1", ".3f"),
        ("relations_trans_mean_m", "relations translational", ".4f"),
        ("relations_rot_mean_deg", "relations rotational (deg)", ".3f"),
    ):
        v = f(key, fmt)
        if v is not None:
            parts.append(f"  {label}: {v}")
    if "relations_used" in m:
        parts.append(f"  relations used: {m['relations_used']} (missing: {m['relations_missing']})")
    return "\n".join(parts)


def main(args: argparse.Namespace) -> int:
    """Run ``pfslam run``."""
    log, truth = load_inputs(args)
    config = config_from_args(args)
    relations = None if args.relations is None else read_relations(args.relations)
    snaps = None
    if args.snapshots > 0:
        snaps = np.unique(np.linspace(0, len(log) - 1, args.snapshots).round().astype(int)).tolist()
    m = run_and_report(
        log, config, args.out, truth=truth, relations=relations, progress=not args.no_progress,
        profile=args.profile, snapshot_scans=snaps,
    )  # fmt: skip
    print(_summary(m))
    print(f"wrote {args.out}/map.png, trajectory.tum, map.pgm, map.yaml, metrics.json", file=sys.stderr)
    return 0
