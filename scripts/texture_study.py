"""The texture map's cell rule against pose error, from cached filter trajectories (issue 13).

The filter is the expensive part, so it runs once per data set (``pfslam run ... --out RUNS/data_K``
writes ``trajectory.tum``); this script then maps the texture again and again from that trajectory and
from the true poses::

    for d in data_0 data_3 data_4; do
        pfslam run --dataset $d --data-dir SIM --profile best --particles 2000 --out RUNS/$d --no-progress
    done
    python scripts/texture_study.py --data-dir SIM --runs RUNS data_0 data_3 data_4

It prints, per data set:

* the filter's pose error at the image stamps (translation and heading), over time;
* PSNR of the cell rules (weighted means ``Z^-p``, the weighted median per channel, the nearest view)
  from the true and from the filter's poses;
* PSNR of the map (the default rule) over the cells seen only from frames whose pose error is under a
  threshold, from both pose sources: what the mapper does where the filter is right.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from pfslam.export import read_tum
from pfslam.grid import GridSpec
from pfslam.logs.rgbd import read_rgbd
from pfslam.sim.make import load_dataset, load_texture_truth
from pfslam.texture import FloorSamples, floor_samples, interpolate_poses, texture_map, texture_metrics


def _psnr(est: np.ndarray, ref: np.ndarray) -> float:
    return float(10 * np.log10(255.0**2 / np.mean((est - ref) ** 2)))


def rule_colours(s: FloorSamples, grid: GridSpec, body_xy: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Observed cells and their colour under each cell rule (``(C, 3)`` arrays); ``body_xy`` ``(F, 2)`` per frame."""
    o = np.argsort(s.cell, kind="stable")
    cell, col, z, frame = s.cell[o], s.rgb[o].astype(np.float64), s.depth_m[o].astype(np.float64), s.frame[o]
    starts = np.flatnonzero(np.r_[True, cell[1:] != cell[:-1]])
    counts = np.diff(np.r_[starts, len(cell)])
    out = {}
    for p in (0, 2, 4, 8):
        w = z**-p
        out[f"mean, weight Z^-{p}"] = np.add.reduceat(col * w[:, None], starts) / np.add.reduceat(w, starts)[:, None]
    cid = np.repeat(np.arange(len(starts)), counts)
    w = z**-2
    med = np.empty((len(starts), 3))
    base_total = np.add.reduceat(w, starts)
    for ch in range(3):
        o2 = np.lexsort((col[:, ch], cid))
        cw = np.cumsum(w[o2])
        before = np.r_[0.0, cw[starts[1:] - 1]]
        med[:, ch] = col[o2][np.searchsorted(cw, before + base_total / 2), ch]
    out["weighted median (Z^-2)"] = med
    # the nearest view: the samples within one cell of the cell's smallest distance to the body
    # (the cell centre stands for the sample: the distance to the body to within half a cell)
    r, c = np.divmod(cell, grid.cols)
    xy = np.stack([grid.x_min_m + (c + 0.5) * grid.resolution_m, grid.y_min_m + (r + 0.5) * grid.resolution_m], axis=1)
    rho = np.linalg.norm(xy - body_xy[frame], axis=1)
    rmin = np.minimum.reduceat(rho, starts)
    keep = rho <= np.repeat(rmin, counts) + grid.resolution_m
    wk = np.where(keep, w, 0.0)
    out["nearest view (+1 cell), Z^-2"] = np.add.reduceat(col * wk[:, None], starts) / np.add.reduceat(wk, starts)[:, None]
    return cell[starts], out


def truth_for(stamps_s: np.ndarray, truth: object) -> np.ndarray:
    """``(K, 3)`` true poses at the trajectory's stamps (interpolated)."""
    return interpolate_poses(truth.stamps_s, truth.pose, stamps_s)[0]  # type: ignore[attr-defined]


def oracle(s: FloorSamples, e_xy: np.ndarray, truth_flat: np.ndarray, floor_flat: np.ndarray) -> None:
    """The bound of any rule that weights frames by their pose error: weights from the *true* error ``e``
    of each frame, ``Z⁻² / (e² + s²)``; and how many cells seen from a bad frame a good one also sees."""
    z = s.depth_m.astype(np.float64)
    e = e_xy[s.frame]
    n = len(truth_flat)
    for s0 in (0.005, 0.01, 0.02):
        w = z**-2 / (e**2 + s0**2)
        ws = np.bincount(s.cell, w, minlength=n)
        col = np.stack([np.bincount(s.cell, w * s.rgb[:, c], minlength=n) for c in range(3)], axis=1)
        sel = (ws > 0) & floor_flat
        print(f"   filter poses, oracle weight Z^-2 / (e² + {s0}²): {_psnr(col[sel] / ws[sel, None], truth_flat[sel]):.2f} dB")
    bad = np.bincount(s.cell, (e >= 0.025).astype(np.float64), minlength=n) > 0
    good = np.bincount(s.cell, (e < 0.01).astype(np.float64), minlength=n) > 0
    print(f"   floor cells seen from a frame with error >= 2.5 cm: {np.sum(bad & floor_flat)}, of which also from one "
          f"under 1 cm: {np.sum(bad & good & floor_flat)}")


def study(dataset: str, data_dir: Path, runs: Path, thresholds_m: tuple[float, ...]) -> None:
    folder = data_dir / dataset
    rgbd = read_rgbd(folder, int(dataset.split("_")[1]))
    _, truth = load_dataset(data_dir, dataset)
    grid, true_rgb, floor = load_texture_truth(folder)
    st, est = read_tum(runs / dataset / "trajectory.tum")
    tq = rgbd.depth_stamps_s
    pt, _ = interpolate_poses(truth.stamps_s, truth.pose, tq)
    pe, _ = interpolate_poses(st, est, tq)
    e_xy = np.linalg.norm(pe[:, :2] - pt[:, :2], axis=1)
    e_yaw = np.rad2deg(np.abs((pe[:, 2] - pt[:, 2] + np.pi) % (2 * np.pi) - np.pi))
    print(f"\n== {dataset}: {len(rgbd)} frames; filter pose error at the image stamps: translation rms "
          f"{np.sqrt(np.mean(e_xy**2)):.4f} m (p90 {np.percentile(e_xy, 90):.4f}, max {e_xy.max():.4f}), heading rms "
          f"{np.sqrt(np.mean(e_yaw**2)):.3f} deg (max {e_yaw.max():.3f})")
    for i in range(0, len(tq), max(len(tq) // 10, 1)):
        seg = slice(i, i + max(len(tq) // 10, 1))
        print(f"   t = {tq[i] - tq[0]:6.1f} s: translation rms {np.sqrt(np.mean(e_xy[seg] ** 2)):.3f} m, "
              f"heading rms {np.sqrt(np.mean(e_yaw[seg] ** 2)):.3f} deg")
    truth_flat = true_rgb.reshape(-1, 3).astype(np.float64)
    floor_flat = floor.ravel()
    for label, (stamps, pose, body) in {"true": (truth.stamps_s, truth.pose, pt), "filter": (st, est, pe)}.items():
        s = floor_samples(rgbd, stamps, pose, grid)
        cells, rules = rule_colours(s, grid, body[:, :2])
        sel = floor_flat[cells]
        for name, colour in rules.items():
            print(f"   {label:>6} poses, {name:>30}: {_psnr(colour[sel], truth_flat[cells[sel]]):.2f} dB")
        if label == "filter":
            oracle(s, e_xy, truth_flat, floor_flat)
    maps = {"true": texture_map(rgbd, truth.stamps_s, truth.pose, grid), "filter": texture_map(rgbd, st, est, grid)}
    for name, m in maps.items():
        sc = texture_metrics(m, true_rgb, floor)
        print(f"   default rule, {name:>6} poses: PSNR {sc['psnr_db']:.2f} dB, ΔE {sc['delta_e_mean']:.2f}, "
              f"coverage {100 * sc['coverage']:.1f} %")
    # which part of the pose error costs the PSNR: the filter's heading on the true x, y, and the reverse
    est_on_truth = truth_for(st, truth)
    for name, mixed in {"filter heading, true x, y": np.c_[est_on_truth[:, :2], est[:, 2]],
                        "true heading, filter x, y": np.c_[est[:, :2], est_on_truth[:, 2]]}.items():
        sc = texture_metrics(texture_map(rgbd, st, mixed, grid), true_rgb, floor)
        print(f"   {name}: PSNR {sc['psnr_db']:.2f} dB")
    for thr in thresholds_m:
        good = np.flatnonzero(e_xy < thr)
        bad = np.flatnonzero(e_xy >= thr)
        if len(good) == 0:
            print(f"   no frame with a pose error under {thr} m")
            continue
        # cells that no frame with a larger error sees (on either pose source)
        clean = np.ones(grid.shape, dtype=bool)
        for stamps, pose in ((truth.stamps_s, truth.pose), (st, est)):
            if len(bad):
                clean &= ~texture_map(rgbd, stamps, pose, grid, frames=bad).observed
        f_clean = floor & clean
        row = []
        for name, m in maps.items():
            sc = texture_metrics(m, true_rgb, f_clean)
            row.append(f"{name} {sc['psnr_db']:.2f} dB")
        share = np.sum(maps["filter"].observed & f_clean) / max(np.sum(maps["filter"].observed & floor), 1)
        print(f"   cells seen only from frames with pose error < {thr:.3f} m ({len(good)} of {len(tq)} frames; "
              f"{100 * share:.1f} % of the observed floor): " + ", ".join(row))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("datasets", nargs="+")
    p.add_argument("--data-dir", type=Path, required=True, help="the simulated data sets (pfslam simulate --out)")
    p.add_argument("--runs", type=Path, required=True, help="folder of pfslam run outputs, one per data set")
    p.add_argument("--thresholds-m", type=float, nargs="+", default=[0.01, 0.025, 0.05, 0.1])
    a = p.parse_args(argv)
    for d in a.datasets:
        study(d, a.data_dir, a.runs, tuple(a.thresholds_m))
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
