"""``pfslam run``: particle-filter SLAM on a data set or a log, with figures, exports and metrics.

::

    pfslam run --dataset data_0 --data-dir build/sim --particles 2000 --out out/data_0
    pfslam run --lidar train_lidar0.mat --joint train_joint0.mat --out out/thor0
    pfslam run --log intel.orig.bag --relations intel.relations --out out/intel     # profile benchmark

Writes into ``--out``:

* ``map.png`` — the map in the ROS convention (free white, occupied black, unknown gray, as RViz
  shows ``map.pgm``), cropped to what was seen, with the estimated trajectory in green and dead reckoning and
  ground truth overlaid where known (:func:`pfslam.plotting.plot_slam_map`);
* ``trajectory.tum`` — the estimate after each scan (TUM format, for ``evo`` and ``pfslam evaluate``);
* ``map.pgm`` + ``map.yaml`` — the map for ROS ``map_server``;
* ``neff.png`` and, with ground truth, ``error.png`` (error over time);
* ``texture.png`` when the data set has RGB-D frames: a simulated data_0, data_3 or data_4, or
  ``DEPTH_K.mat``, ``RGB_K_j.mat`` and ``cameraParam/`` beside ``--lidar train_lidarK.mat`` (the course's
  layout; :func:`pfslam.texture.write_texture_outputs`); the command says where it looked;
* ``metrics.json`` — see :func:`write_report`.

The options and ``--out`` are checked before the log is read (:func:`config_from_args`,
:func:`pfslam.outdir.check_out`): ``--out`` must be new, empty or an earlier result, which the new one
replaces whole (written to a temporary folder beside it, then moved into place). ``--log`` defaults to
the profile :data:`PLANAR_PROFILE`; the reader's repairs and the run's sanity warnings are printed once
each (``pfslam: warning: ...``) and kept in ``metrics.json["warnings"]``.

:func:`run_and_report` is what the command calls; notebooks call it (or :func:`pfslam.slam.run`
followed by :func:`write_report`) too.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .config import to_toml
from .errors import InputError
from .eval.evaluate import json_safe
from .export import write_map_pgm_yaml, write_tum
from .eval.metrics import (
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
#: The profile of ``pfslam run --log`` (planar logs) when ``--profile`` is not given: the RBPF, whose
#: medians of three seeds beat the one-particle ``benchmark`` on all three scored logs (see
#: :data:`pfslam.profiles.RBPF`; ``best`` stays at odometry level on planar logs).
PLANAR_PROFILE = "rbpf"
#: Memory a particle takes in the loop (poses, weights, their copies and per-particle scores), bytes.
BYTES_PER_PARTICLE = 256
#: The same with ``rbpf.enabled``, where each particle has its own map: twice the most measured (1.1 MiB a
#: particle at the end of MIT CSAIL with 30 particles, tiles shared copy-on-write; 0.6 MiB at Intel's peak).
RBPF_BYTES_PER_PARTICLE = 2 * 2**20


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
    skips); with the RBPF ``rbpf`` (:meth:`pfslam.rbpf.Rbpf.summary`: ``N_eff`` statistics, resamples,
    tile statistics with the memory per particle, tiles shared and copied, and seconds per phase); with
    ``odometry_scale.enabled`` ``odometry_scale`` (:meth:`pfslam.frontend.odomscale.OdometryScale.summary`);
    with ground truth ``ate_rmse_m``,
    ``ate_rmse_aligned_m``, ``final_pose_error_m``, ``final_yaw_error_deg``, ``map_precision``,
    ``map_recall``, ``map_f1``, ``rpe_<d>m_trans_rmse_m`` / ``rpe_<d>m_rot_rmse_deg`` and the
    dead-reckoning ``dr_ate_rmse_m``, ``dr_ate_rmse_aligned_m``, ``dr_final_pose_error_m``; with
    relations ``relations_*`` (:meth:`RelationErrors.summary`) and the dead-reckoning
    ``dr_relations_trans_mean_m``, ``_trans_std_m``, ``_rot_mean_deg``, ``_rot_std_deg``; ``warnings``: the
    reader's (``log.info["warnings"]``) and the run's (:func:`run_warnings`). NaN is written as ``null``.

    The files are written into a temporary folder beside ``out_dir`` that then replaces it whole
    (:func:`pfslam.outdir.result_folder`): ``out_dir`` must be new, empty, or an earlier result.
    """
    from .outdir import result_folder

    with result_folder(out_dir) as tmp:
        return _write_report(result, log, tmp, truth, relations, profile)


def run_warnings(result: SlamResult, m: dict[str, Any]) -> list[str]:
    """Warnings about a finished run's answer: every update skipped, most relations not matched.

    >>> run_warnings(None, {"log": "x", "updates": 0, "skipped_updates": 5})  # doctest: +ELLIPSIS
    ['x: every update was skipped (5 scans had no valid hit): the trajectory is the odometry...']
    """
    out = []
    if m["updates"] == 0 and m["skipped_updates"] > 0:
        out.append(f"{m['log']}: every update was skipped ({m['skipped_updates']} scans had no valid hit): the "
                   "trajectory is the odometry and the map holds the first scan only")  # fmt: skip
    elif m["skipped_updates"] > m["updates"]:
        out.append(f"{m['log']}: {m['skipped_updates']} of {m['skipped_updates'] + m['updates']} updates were "
                   "skipped (scans without a valid hit)")  # fmt: skip
    if "relations_used" in m:
        used, total = m["relations_used"], m["relations_used"] + m["relations_missing"]
        if used < 0.5 * total:
            out.append(f"{m['log']}: the estimate matched only {used} of {total} relations (stamps off, or a "
                       "log cut short?); the relation scores describe that part only")  # fmt: skip
    return out


def run_metrics(
    result: SlamResult,
    log: ScanLog,
    truth: Truth | None = None,
    relations: Relations | None = None,
    profile: str | None = None,
) -> dict[str, Any]:
    """The metrics of a finished run, as :func:`write_report` writes them, without writing any file.

    Everything of ``metrics.json`` except the texture metrics (which need the texture map) and
    ``warnings``; for a chapter that draws its own figures and needs only the numbers.
    """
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
        "config": result.config.to_dict(),  # the whole configuration the run was made with
        **({} if getattr(result, "rbpf", None) is None else {"rbpf": _plain(result.rbpf)}),
        **({} if getattr(result, "odometry_scale", None) is None else {"odometry_scale": _plain(result.odometry_scale)}),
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
            occupied_threshold=float(result.config.map.occupied_threshold),
        )  # fmt: skip
        m["map_precision"], m["map_recall"], m["map_f1"] = scores["precision"], scores["recall"], scores["f1"]
        for d, r in rpe(est, true_pose, RPE_DISTANCES_M).items():
            m[f"rpe_{d:g}m_trans_rmse_m"] = r["trans_rmse_m"]
            m[f"rpe_{d:g}m_rot_rmse_deg"] = r["rot_rmse_deg"]
        m["dr_ate_rmse_m"] = ate_rmse(dr, true_pose)
        m["dr_ate_rmse_aligned_m"] = ate_rmse(dr, true_pose, align=True)
        m["dr_final_pose_error_m"] = final_pose_error(dr, true_pose)[0]

    if relations is not None:  # benchmark relations are motions of the laser: the base poses go there first
        mount = log.laser_mount()  # None for a head lidar: the body's poses
        m["relations_laser_mount"] = None if mount is None else [float(v) for v in mount]
        m.update(relation_errors(stamps, est, relations, mount=mount).summary())
        drs = relation_errors(stamps, dr, relations, mount=mount).summary()
        for key in ("trans_mean_m", "trans_std_m", "rot_mean_deg", "rot_std_deg"):
            m["dr_relations_" + key] = drs["relations_" + key]

    return m


def _write_report(
    result: SlamResult,
    log: ScanLog,
    out: Path,
    truth: Truth | None,
    relations: Relations | None,
    profile: str | None,
) -> dict[str, Any]:
    from .plotting import plot_error_over_time, plot_neff, plot_slam_map

    m = run_metrics(result, log, truth, relations, profile)
    est = np.asarray(result.pose)
    stamps = np.asarray(result.stamps_s)
    dr = dead_reckoning(log)
    true_pose = None if truth is None else truth_for_scans(truth, stamps)
    m["warnings"] = list(log.info.get("warnings", [])) + run_warnings(result, m)
    (out / "config.toml").write_text(to_toml(result.config))  # `pfslam run --config` reads it back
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
        snap = plot_slam_map(lo, g, track=est[: k + 1], title=f"{log.name}: map after scan {k}")
        snap.savefig(out / f"map_scan{k:06d}.png", dpi=snap.dpi)  # the resolution plot_slam_map chose (>= 1000 px)
    from .texture import write_texture_outputs  # texture.png and texture_* when the data set has RGB-D

    m.update(write_texture_outputs(log, stamps, est, out, truth=truth))
    if "texture_error" in m:  # RGB-D frames that could not be used: said once, the run's outputs kept
        m["warnings"].append(m["texture_error"])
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
    src.add_argument("--log", type=Path, help="a planar laser log: CARMEN .clf, ROS 1 .bag, ROS 2 .db3/.mcap (or bag folder)")
    src.add_argument("--scan-topic", help="the LaserScan topic of a bag with more than one")
    src.add_argument("--odom-topic", help="the Odometry topic of a bag with more than one")
    parser.add_argument("--relations", type=Path, help="benchmark relations to score the estimate with")
    conf = parser.add_mutually_exclusive_group()
    conf.add_argument(
        "--profile", default=None,
        help=f"named configuration (default: {PLANAR_PROFILE} for --log, {DEFAULT_PROFILE} for THOR data; `pfslam profiles` lists them)",
    )  # fmt: skip
    conf.add_argument("--config", type=Path, help="a TOML configuration (`pfslam profiles NAME` prints one to start from)")
    parser.add_argument("--particles", type=int, help="number of particles (overrides the configuration)")
    parser.add_argument("--seed", type=int, help="random seed (overrides the configuration)")
    parser.add_argument("--noise", type=float, help="prediction noise std, motion.noise.std (overrides the configuration)")
    parser.add_argument("--downsample", type=int, help="one update every N scans, gating.every_scans (overrides the configuration)")
    parser.add_argument("--max-scans", type=int, help="use only the first N scans (quick runs)")
    parser.add_argument("--snapshots", type=int, default=0, help="also draw the map at N evenly spaced scans")
    parser.add_argument("--out", type=Path, required=True,
                        help="output folder: new, empty, or an earlier result (replaced whole)")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def profile_for(args: argparse.Namespace) -> str:
    """``--profile``, else :data:`PLANAR_PROFILE` for ``--log`` and :data:`DEFAULT_PROFILE` for THOR data."""
    if args.profile is not None:
        return str(args.profile)
    return PLANAR_PROFILE if getattr(args, "log", None) is not None else DEFAULT_PROFILE


def available_memory_bytes() -> int | None:
    """Memory available to a new allocation (Linux ``MemAvailable``; else free pages), or ``None``."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


#: ``pfslam run`` options that override one setting of the configuration: option -> dotted path.
OVERRIDES = {"particles": "particles", "seed": "seed", "noise": "motion.noise.std", "downsample": "gating.every_scans"}


def config_from_args(args: argparse.Namespace) -> tuple[SlamConfig, str]:
    """The configuration (``--config`` file or ``--profile``) with the explicitly given options
    replaced, and its name for the report (the profile, or the file's name); bad values are
    :class:`~pfslam.errors.InputError`."""
    from .config import from_toml
    from .profiles import PROFILES

    if getattr(args, "config", None) is not None:
        try:
            config, name = from_toml(Path(args.config).read_text()), Path(args.config).name
        except OSError as e:
            raise InputError(f"--config {args.config}: {e.strerror or e}") from None
        except (KeyError, TypeError, ValueError) as e:
            raise InputError(f"--config {args.config}: {e}") from None
    else:
        name = profile_for(args)
        if name not in PROFILES:
            raise InputError(f"unknown --profile {name!r}; choose from {', '.join(sorted(PROFILES))}")
        config = PROFILES[name]
    changes = {path: getattr(args, opt) for opt, path in OVERRIDES.items() if getattr(args, opt, None) is not None}
    if changes.get("seed", 0) < 0:
        raise InputError(f"--seed must be a non-negative integer, got {changes['seed']}")
    for opt, path in OVERRIDES.items():  # each option alone first, so that an error names its option
        if path in changes:
            try:
                config.with_({path: changes[path]})
            except (ValueError, TypeError) as e:
                raise InputError(f"--{opt}: {e}") from None
    try:
        cfg = config.with_(changes)
    except (ValueError, TypeError) as e:
        raise InputError(f"{', '.join('--' + o for o, p in OVERRIDES.items() if p in changes)}: {e}") from None
    need = cfg.particles * (RBPF_BYTES_PER_PARTICLE if cfg.rbpf.enabled else BYTES_PER_PARTICLE)
    free = available_memory_bytes()
    if free is not None and need > free // 2:
        raise InputError(f"--particles {cfg.particles} needs about {need / 2**30:.3g} GiB; "
                         f"{free / 2**30:.3g} GiB of memory are available")  # fmt: skip
    return cfg, name


def load_inputs(args: argparse.Namespace) -> tuple[ScanLog, Truth | None]:
    """The log (and ground truth for a simulated data set) named by the options."""
    given = [name for name in ("dataset", "lidar", "log") if getattr(args, name) is not None]
    if len(given) != 1:
        raise InputError("give exactly one of --dataset, --lidar/--joint, --log")
    truth = None
    if args.log is None and (args.scan_topic is not None or args.odom_topic is not None):
        raise InputError("--scan-topic and --odom-topic go with --log")
    if args.dataset is not None:
        from .data import sim_dir
        from .sim.make import load_dataset

        log, truth = load_dataset(sim_dir(args.data_dir), args.dataset)
    elif args.lidar is not None:
        if args.joint is None:
            raise InputError("--lidar needs --joint")
        from .logs.thor import load_thor

        log = load_thor(args.lidar, args.joint)
    else:
        log = read_log(args.log, scan_topic=args.scan_topic, odom_topic=args.odom_topic)
    if args.max_scans is not None:
        if args.max_scans < 2:
            raise InputError(f"--max-scans must be at least 2, got {args.max_scans}")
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


def warn(message: str) -> None:
    """Print one warning line on stderr (``pfslam: warning: ...``)."""
    print(f"pfslam: warning: {message}", file=sys.stderr)


def main(args: argparse.Namespace) -> int:
    """Run ``pfslam run``: options and ``--out`` checked first, then the log read, run and reported."""
    from .outdir import check_out

    config, profile = config_from_args(args)
    check_out(args.out)
    if args.max_scans is not None and args.max_scans < 2:
        raise InputError(f"--max-scans must be at least 2, got {args.max_scans}")
    if args.snapshots < 0:
        raise InputError(f"--snapshots must be non-negative, got {args.snapshots}")
    relations = None if args.relations is None else read_relations(args.relations)
    log, truth = load_inputs(args)
    for w in log.info.get("warnings", []):
        warn(w)
    why = "planar logs" if args.log is not None else "THOR data"
    chosen = args.profile is not None or args.config is not None
    print(f"pfslam: {'configuration' if args.config is not None else 'profile'} {profile}"
          + ("" if chosen else f" (the default for {why}; --profile chooses)"), file=sys.stderr)  # fmt: skip
    snaps = None
    if args.snapshots > 0:
        snaps = np.unique(np.linspace(0, len(log) - 1, args.snapshots).round().astype(int)).tolist()
    m = run_and_report(
        log, config, args.out, truth=truth, relations=relations, progress=not args.no_progress,
        profile=profile, snapshot_scans=snaps,
    )  # fmt: skip
    for w in m["warnings"][len(log.info.get("warnings", [])) :]:
        warn(w)
    print(_summary(m))
    if "texture_error" not in m:
        print(f"pfslam: {m['texture']}", file=sys.stderr)  # where the RGB-D frames were looked for, or what was used
    extra = ", texture.png" if "texture_info" in m else ""
    print(f"wrote {args.out}/map.png, trajectory.tum, map.pgm, map.yaml, metrics.json, config.toml{extra}", file=sys.stderr)
    return 0
