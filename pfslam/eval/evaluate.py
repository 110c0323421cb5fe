"""``pfslam evaluate``: score a TUM trajectory with benchmark relations (Kümmerle et al. 2009).

::

    pfslam evaluate --relations intel.relations --trajectory out/trajectory.tum [--json scores.json]
    pfslam evaluate --relations fr079.relations --trajectory out/trajectory.tum --mount 0.04 0 0

The relations are motions of the laser; ``pfslam run`` writes the base's poses, so a laser mounted off
the base needs ``--mount`` (the laser's ``x y yaw`` in the base frame, as ``pfslam info LOG`` prints it;
:func:`pfslam.eval.metrics.relation_errors`). ``pfslam run --relations`` applies the log's own mount.

Prints the mean ± std of the translational (m) and rotational (deg) relation errors, their squared
forms, and how many relations were used and missing (stamps not in the trajectory).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..export import read_tum
from .metrics import read_relations, relation_errors


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pfslam evaluate``."""
    parser.add_argument("--relations", required=True, type=Path, help="benchmark relations file (t1 t2 x y z roll pitch yaw)")
    parser.add_argument("--trajectory", required=True, type=Path, help="estimated trajectory, TUM format")
    parser.add_argument("--json", type=Path, default=None, help="also write the scores to this JSON file")
    parser.add_argument("--mount", type=float, nargs=3, default=None, metavar=("X_M", "Y_M", "YAW_RAD"),
                        help="the laser's pose in the trajectory's frame (the relations are the laser's motions); "
                             "default: the trajectory is the laser's")
    parser.add_argument(
        "--stamp-tol", type=float, default=1e-4, help="largest stamp difference (s) that counts as the same scan (default 1e-4)"
    )


def evaluate_files(
    relations: Path, trajectory: Path, stamp_tol_s: float = 1e-4, report: dict | None = None,
    mount: tuple[float, float, float] | None = None,
) -> dict[str, float | int]:
    """Relation scores of a TUM trajectory file (the keys of :meth:`RelationErrors.summary`).

    ``mount``: the laser's pose ``(x_m, y_m, yaw_rad)`` in the trajectory's frame
    (:func:`~pfslam.eval.metrics.relation_errors`); ``None``: the trajectory is the laser's.

    ``report``, when given, receives ``non_unit_quaternions`` (:func:`pfslam.export.read_tum`) and
    ``median_stamp_offset_s``: the median distance from a relation stamp to the nearest trajectory stamp
    (about 0 when the stamps are the same clock; a constant when they are all off).
    """
    if not (stamp_tol_s >= 0) or not math.isfinite(stamp_tol_s):
        raise InputError(f"--stamp-tol must be a non-negative number of seconds, got {stamp_tol_s!r}")
    stamps, poses = read_tum(trajectory, report)
    rel = read_relations(relations)
    if report is not None:
        order = np.sort(stamps)
        q = np.concatenate([rel.t1_s, rel.t2_s])
        i = np.clip(np.searchsorted(order, q), 1, len(order) - 1) if len(order) > 1 else np.zeros(len(q), int)
        near = np.minimum(np.abs(order[i] - q), np.abs(order[np.maximum(i - 1, 0)] - q))
        report["median_stamp_offset_s"] = float(np.median(near))
    if mount is not None and not all(math.isfinite(v) for v in mount):
        raise InputError(f"--mount must be three finite numbers (x_m y_m yaw_rad), got {mount!r}")
    return relation_errors(stamps, poses, rel, stamp_tol_s=stamp_tol_s, mount=mount).summary()


def evaluation_warnings(scores: dict[str, float | int], report: dict, what: str, stamp_tol_s: float) -> list[str]:
    """Warnings of ``pfslam evaluate``: non-unit quaternions, under half of the relations matched."""
    out = []
    if report.get("non_unit_quaternions"):
        out.append(f"{what}: {report['non_unit_quaternions']} quaternions are not unit length; normalised")
    used, total = int(scores["relations_used"]), int(scores["relations_used"]) + int(scores["relations_missing"])
    if 0 < used < 0.5 * total:
        out.append(f"{what}: only {used} of {total} relations match a trajectory stamp (within --stamp-tol "
                   f"{stamp_tol_s:g} s; the median distance to the nearest stamp is "
                   f"{report.get('median_stamp_offset_s', float('nan')):.3g} s): the scores describe that part only")  # fmt: skip
    return out


def format_scores(s: dict[str, float | int]) -> str:
    """The human-readable lines that ``pfslam evaluate`` prints."""
    return "\n".join(
        [
            f"relations used     {s['relations_used']} (missing: {s['relations_missing']})",
            f"translational      {s['relations_trans_mean_m']:.4f} ± {s['relations_trans_std_m']:.4f} m",
            f"rotational         {s['relations_rot_mean_deg']:.3f} ± {s['relations_rot_std_deg']:.3f} deg",
            f"translational²     {s['relations_trans_sq_mean_m2']:.5f} ± {s['relations_trans_sq_std_m2']:.5f} m²",
            f"rotational²        {s['relations_rot_sq_mean_deg2']:.4f} ± {s['relations_rot_sq_std_deg2']:.4f} deg²",
        ]
    )


def json_safe(d: dict) -> dict:
    """A copy with NaN and infinities replaced by ``None`` (strict JSON has no NaN), in nested dicts and lists.

    >>> json_safe({"a": float("nan"), "b": [1.0, float("inf"), {"c": float("-inf")}], "d": (2.0, float("nan"))})
    {'a': None, 'b': [1.0, None, {'c': None}], 'd': [2.0, None]}
    """
    return {k: _json_value(v) for k, v in d.items()}


def _json_value(v: object) -> object:
    if isinstance(v, dict):
        return json_safe(v)
    if isinstance(v, (list, tuple)):
        return [_json_value(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def main(args: argparse.Namespace) -> int:
    """Run ``pfslam evaluate``; exit status 1 when no relation could be scored."""
    report: dict = {}
    scores = evaluate_files(args.relations, args.trajectory, args.stamp_tol, report, mount=args.mount)
    warnings = evaluation_warnings(scores, report, str(args.trajectory), args.stamp_tol)
    for w in warnings:
        print(f"pfslam: warning: {w}", file=sys.stderr)
    print(format_scores(scores))
    if args.json is not None:
        data = dict(scores, warnings=warnings, **report)
        args.json.write_text(json.dumps(json_safe(data), indent=2, allow_nan=False) + "\n")
    if scores["relations_used"] == 0:
        print(f"pfslam: no relation of {args.relations} matches a stamp of {args.trajectory} (within --stamp-tol "
              f"{args.stamp_tol:g} s; the median distance to the nearest stamp is "
              f"{report.get('median_stamp_offset_s', float('nan')):.3g} s)", file=sys.stderr)  # fmt: skip
        return 1
    return 0
