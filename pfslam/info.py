"""``pfslam info LOG``: what a planar log holds, what is wrong with it and what a run would do with it.

::

    pfslam info intel.orig.bag
    pfslam info mit-csail.clf --json info.json

Prints the scans (count, time span, rate, stamp gaps), the beams and their geometries (an interlaced
laser has several), the range limits and how many readings are "no return", the odometry (source,
messages, rate, coverage), the laser mount, every defect the reader found with the repair a run applies
(:mod:`pfslam.logs.repair`), and the profile ``pfslam run --log`` would choose.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .logs.log import ScanLog
from .logs.repair import MESSAGES
from .robot import PlanarLaser


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pfslam info``."""
    parser.add_argument("log", type=Path, help="a CARMEN .clf, ROS 1 .bag, ROS 2 .db3/.mcap file or bag folder")
    parser.add_argument("--scan-topic", help="the LaserScan topic of a bag with more than one")
    parser.add_argument("--odom-topic", help="the Odometry topic of a bag with more than one")
    parser.add_argument("--json", type=Path, default=None, help="also write the description to this JSON file")


def describe(log: ScanLog) -> dict[str, Any]:
    """The facts ``pfslam info`` prints, as plain JSON values."""
    from .runner import PLANAR_PROFILE, _plain

    r = log.robot
    dt = np.diff(log.stamps_s)
    finite = np.isfinite(log.ranges_m)
    info = dict(log.info)
    repairs = info.get("repairs", {})
    return {
        "log": log.name,
        "format": info.get("format"),
        "scans": len(log),
        "span_s": log.duration_s,
        "scan_rate_hz": float(1.0 / np.median(dt)) if len(dt) else 0.0,
        "beams": int(log.ranges_m.shape[1]),
        "per_scan_angles": log.per_scan_angles,
        "geometries": _plain(info.get("geometries", {})).get("kinds", []) if isinstance(info.get("geometries"), dict) else [],
        "range_min_m": log.range_min_m,
        "range_max_m": log.range_max_m,
        "readings": int(finite.sum()),
        "no_return": int(np.sum(log.ranges_m >= log.range_max_m)),
        "odometry_source": info.get("odometry_source"),
        "odom_messages": info.get("odom_messages"),
        "odom_rate_hz": info.get("odom_rate_hz"),
        "odom_coverage": info.get("odom_coverage"),
        "mount": {"x_m": r.mount_x_m, "y_m": r.mount_y_m, "yaw_rad": r.mount_yaw_rad} if isinstance(r, PlanarLaser) else None,
        "repairs": {k: v for k, v in _plain(repairs).items() if k in MESSAGES and v},
        "warnings": list(info.get("warnings", [])),
        "skipped": _plain(info.get("skipped_topics", info.get("skipped_messages", {}))),
        "profile": PLANAR_PROFILE,
    }  # fmt: skip


def format_description(d: dict[str, Any]) -> str:
    """The lines ``pfslam info`` prints."""
    def deg(rad: float) -> str:
        return f"{math.degrees(rad):.4g}°"

    lines = [
        f"{d['log']} ({d['format']}): {d['scans']} scans over {d['span_s']:.1f} s, {d['scan_rate_hz']:.3g} Hz",
        f"beams              {d['beams']}" + (" (per-scan angles)" if d["per_scan_angles"] else ""),
    ]
    for g in d["geometries"]:
        lines.append(f"  geometry         {g['beams']} beams from {deg(g['angle_min_rad'])} every "
                     f"{deg(g['angle_increment_rad'])}: {g['scans']} scans")  # fmt: skip
    lines += [
        f"range limits       [{d['range_min_m']:.4g}, {d['range_max_m']:.6g}) m; {d['no_return']} of {d['readings']} "
        "readings are no return",
        f"odometry           {d['odometry_source']}"
        + (f", {d['odom_messages']} messages at {d['odom_rate_hz']:.3g} Hz" if d.get("odom_messages") else "")
        + (f", covering {100 * d['odom_coverage']:.0f} % of the scans' span" if d.get("odom_coverage") is not None else ""),
    ]  # fmt: skip
    if d["mount"] is not None:
        m = d["mount"]
        lines.append(f"laser mount        x {m['x_m']:.4g} m, y {m['y_m']:.4g} m, yaw {deg(m['yaw_rad'])}")
    if d["skipped"]:
        lines.append(f"not read           {d['skipped']}")
    if d["warnings"]:
        lines.append("defects and the repairs a run applies:")
        lines += [f"  - {w}" for w in d["warnings"]]
    else:
        lines.append("defects            none found")
    lines.append(f"pfslam run --log uses the profile {d['profile']!r} (unless --profile is given)")
    return "\n".join(lines)


def main(args: argparse.Namespace) -> int:
    """Run ``pfslam info``."""
    from .eval.evaluate import json_safe
    from .logs import open_log

    log = open_log(args.log, scan_topic=args.scan_topic, odom_topic=args.odom_topic)
    d = describe(log)
    print(format_description(d))
    if args.json is not None:
        args.json.write_text(json.dumps(json_safe(d), indent=2, allow_nan=False) + "\n")
    return 0
