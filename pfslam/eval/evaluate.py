"""``pfslam evaluate``: score a TUM trajectory with benchmark relations (Kümmerle et al. 2009).

::

    pfslam evaluate --relations intel.relations --trajectory out/trajectory.tum [--json scores.json]

Prints the mean ± std of the translational (m) and rotational (deg) relation errors, their squared
forms, and how many relations were used and missing (stamps not in the trajectory).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from ..export import read_tum
from .metrics import read_relations, relation_errors


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pfslam evaluate``."""
    parser.add_argument("--relations", required=True, type=Path, help="benchmark relations file (t1 t2 x y z roll pitch yaw)")
    parser.add_argument("--trajectory", required=True, type=Path, help="estimated trajectory, TUM format")
    parser.add_argument("--json", type=Path, default=None, help="also write the scores to this JSON file")
    parser.add_argument(
        "--stamp-tol", type=float, default=1e-4, help="largest stamp difference (s) that counts as the same scan (default 1e-4)"
    )


def evaluate_files(relations: Path, trajectory: Path, stamp_tol_s: float = 1e-4) -> dict[str, float | int]:
    """Relation scores of a TUM trajectory file (the keys of :meth:`RelationErrors.summary`)."""
    stamps, poses = read_tum(trajectory)
    return relation_errors(stamps, poses, read_relations(relations), stamp_tol_s=stamp_tol_s).summary()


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
    """A copy with NaN and infinities replaced by ``None`` (strict JSON has no NaN)."""
    out: dict = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out[k] = json_safe(v)
        elif isinstance(v, float) and not math.isfinite(v):
            out[k] = None
        else:
            out[k] = v
    return out


def main(args: argparse.Namespace) -> int:
    """Run ``pfslam evaluate``; exit status 1 when no relation could be scored."""
    scores = evaluate_files(args.relations, args.trajectory, args.stamp_tol)
    print(format_scores(scores))
    if args.json is not None:
        args.json.write_text(json.dumps(json_safe(scores), indent=2, allow_nan=False) + "\n")
    if scores["relations_used"] == 0:
        print(f"no relation of {args.relations} matches a stamp of {args.trajectory}", file=sys.stderr)
        return 1
    return 0
