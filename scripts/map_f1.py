"""Map F1 of simulated THOR data sets mapped along a path: the true one, or the one a run wrote.

    export PFSLAM_DATA_DIR=../shared/data
    python scripts/map_f1.py --sim 0=build/sim 1=SIM1 2=SIM2 --datasets data_4 data_0 \
        [--runs OUT] [--profile rbpf-thor | --config FILE.toml] [--every 1]

For each data set and simulator seed, the scans ``0, every, 2·every, …`` are placed at their poses and
mapped with the configuration's scan classification and map settings (:func:`pfslam.scans.map_from_poses`,
as :func:`pfslam.slam.run` makes the RBPF's output map), then scored against the data set's truth as
``pfslam run`` scores a run (:func:`pfslam.eval.metrics.map_scores`). The poses are the true ones, or with
``--runs OUT`` those of ``OUT/D_sS/trajectory.tum`` (the cells of ``scripts/rbpf_thor.py``): the same path
mapped by other map settings, without running the filter again (with the profile's own settings and
every scan this gives the run's own ``map_f1``). One line per cell on stdout.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pfslam.config import SlamConfig, from_toml
from pfslam.eval.metrics import map_scores
from pfslam.export import read_tum
from pfslam.profiles import PROFILES
from pfslam.runner import truth_for_scans
from pfslam.scans import map_from_poses
from pfslam.sim.make import load_dataset


def score(root: str, dataset: str, config: SlamConfig, every: int, tum: Path | None = None) -> dict[str, float]:
    """Precision, recall, F1 and cell counts of ``dataset`` under ``root`` mapped along the true poses
    (or those of the TUM file ``tum``, one per scan)."""
    log, truth = load_dataset(root, dataset)
    if tum is None:
        poses = truth_for_scans(truth, log.stamps_s)
    else:
        _, poses = read_tum(tum)
        if len(poses) != len(log):
            raise ValueError(f"{tum}: {len(poses)} poses for the {len(log)} scans of {dataset}")
    grid_map, _ = map_from_poses(log, poses, range(0, len(log), every), config)
    return map_scores(grid_map.logodds, grid_map.spec, truth.occupied, truth.grid, truth_observed=truth.observed,
                      occupied_threshold=float(config.map.occupied_threshold))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim", nargs="+", required=True, metavar="SEED=DIR",
                        help="folders written by `pfslam simulate --out`, by simulator seed")
    parser.add_argument("--datasets", nargs="+", default=["data_4"])
    parser.add_argument("--runs", type=Path, default=None, help="an output folder of scripts/rbpf_thor.py")
    chosen = parser.add_mutually_exclusive_group()
    chosen.add_argument("--profile", default="rbpf-thor", choices=sorted(PROFILES))
    chosen.add_argument("--config", type=Path, default=None, help="a TOML configuration (as pfslam run --config)")
    parser.add_argument("--every", type=int, default=1, help="map every N-th scan (default 1: all)")
    args = parser.parse_args(argv)
    config = PROFILES[args.profile] if args.config is None else from_toml(args.config.read_text())
    sims = dict(item.split("=", 1) for item in args.sim)
    for dataset in args.datasets:
        for seed, root in sims.items():
            tum = None if args.runs is None else args.runs / f"{dataset}_s{seed}" / "trajectory.tum"
            s = score(root, dataset, config, args.every, tum)
            print(f"{dataset} seed {seed} ({'true poses' if tum is None else tum}): F1 {s['f1']:.3f}, precision "
                  f"{s['precision']:.3f}, recall {s['recall']:.3f} ({s['estimated_cells']:.0f} cells estimated "
                  f"occupied, {s['true_cells']:.0f} true cells observed)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
