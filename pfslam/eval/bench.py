"""``pfslam bench``: the update kernel and end-to-end speed, fast path beside the NumPy reference.

In one run:

* **kernel** — map correlation of 2000 particles × 1081 beams on an 801 × 801 map (0.05 m), with the
  numba kernel and with the pure-NumPy reference on the same inputs: particle·beam evaluations per
  second (median of ``--repeats`` runs after a warm-up that also compiles the kernel), and their ratio;
  the two results must be identical. Also with one thread, in wall and CPU time: on a shared machine
  the CPU-time figures are the ones that others' work does not distort, and when another process holds
  a core, one thread beats two (OpenMP waits for the preempted thread), so ``best_*`` reports the faster;
* **end to end** — :func:`pfslam.run` with the study's configuration on a short synthetic log (a room
  with pillars, a planar laser at 40 Hz, drifting odometry): scans per second and the real-time factor.

The inputs are realistic rather than random: the map is the occupied cells of a room, the scan is ray
cast in it, the particles are spread around the true pose as in a running filter.

Prints a table and writes ``bench.json`` (into the current folder unless ``--out``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
from numpy.typing import NDArray

from ..grid import GridSpec
from ..sim.room import ROOM_SEGMENTS, ray_cast_segments, synthetic_log

F64 = NDArray[np.float64]

def _median_time(fn: Callable[[], object], repeats: int, clock: Callable[[], float] = time.perf_counter) -> float:
    ts = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        ts.append(clock() - t0)
    return float(np.median(ts))


def kernel_inputs(particles: int = 2000, beams: int = 1081, seed: int = 0) -> tuple[F64, F64, NDArray[np.uint8], GridSpec]:
    """Realistic inputs for the kernel: ``(points_body (B,2), poses (N,3), occupied (801,801), spec)``."""
    from ..likelihood import padded_map

    rng = np.random.default_rng(seed)
    spec = GridSpec.centred(0.05, 20.0)
    true = np.array([1.0, 0.5, 0.3])
    angles = np.linspace(-3 * np.pi / 4, 3 * np.pi / 4, beams)
    # the map: every wall of the room drawn densely
    occ = np.zeros(spec.shape, dtype=bool)
    for x0, y0, x1, y1 in ROOM_SEGMENTS:
        n = int(np.hypot(x1 - x0, y1 - y0) / 0.01) + 2
        p = np.stack([np.linspace(x0, x1, n), np.linspace(y0, y1, n)], axis=-1)
        c = spec.world_to_cell(p)
        occ[c[:, 0], c[:, 1]] = True
    r = ray_cast_segments(true[:2], angles + true[2], ROOM_SEGMENTS, 30.0)
    r = np.where(np.isfinite(r), r, 10.0)
    pts = np.stack([r * np.cos(angles), r * np.sin(angles)], axis=-1)
    poses = true + rng.normal(0.0, 1.0, (particles, 3)) * np.array([0.1, 0.1, 0.05])
    return pts, poses, padded_map(occ, spec)[:-1].reshape(spec.shape), spec


def bench(repeats: int = 7, e2e_scans: int = 800, particles: int = 2000) -> dict:
    """Run the benchmarks and return the figures (see the module docstring)."""
    from ..likelihood import map_correlation, map_correlation_reference, padded_map
    from ..slam import SlamConfig, run

    pts, poses, occ, spec = kernel_inputs(particles)
    flat = padded_map(occ, spec)
    evals = len(pts) * len(poses)
    fast = map_correlation(pts, poses, flat, spec)  # warm-up (and JIT / cache load)
    ref = map_correlation_reference(pts, poses, flat, spec)
    load_before = os.getloadavg()[0]
    t_fast = _median_time(lambda: map_correlation(pts, poses, flat, spec), max(repeats, 3) * 3)
    t_ref = _median_time(lambda: map_correlation_reference(pts, poses, flat, spec), repeats)
    c_ref = _median_time(lambda: map_correlation_reference(pts, poses, flat, spec), repeats, time.process_time)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        t_one = _median_time(lambda: map_correlation(pts, poses, flat, spec), max(repeats, 3) * 3)
        c_one = _median_time(lambda: map_correlation(pts, poses, flat, spec), max(repeats, 3) * 3, time.process_time)
    finally:
        numba.set_num_threads(threads)

    log, _ = synthetic_log(scans=e2e_scans, seed=0)
    cfg = SlamConfig(particles=particles)
    run(log.slice(0, 20), cfg)  # warm-up
    walls = []
    res = None
    for _ in range(max(1, repeats // 2)):
        res = run(log, cfg)
        walls.append(res.timings["wall_s"])
    assert res is not None
    wall = float(np.median(walls))
    return {
        "kernel": {
            "particles": len(poses),
            "beams": len(pts),
            "map": list(spec.shape),
            "fast_s": t_fast,
            "reference_s": t_ref,
            "fast_evals_per_s": evals / t_fast,
            "reference_evals_per_s": evals / t_ref,
            "speedup": t_ref / t_fast,
            "best_s": min(t_fast, t_one),
            "best_evals_per_s": evals / min(t_fast, t_one),
            "best_speedup": t_ref / min(t_fast, t_one),
            "identical": bool(np.array_equal(fast, ref)),
            "threads": threads,
            "one_thread_s": t_one,
            "one_thread_evals_per_s": evals / t_one,
            "one_thread_cpu_s": c_one,
            "one_thread_evals_per_cpu_s": evals / max(c_one, 1e-12),
            "reference_cpu_s": c_ref,
            "cpu_speedup": c_ref / max(c_one, 1e-12),
        },
        "end_to_end": {
            "log": log.name,
            "scans": len(log),
            "particles": particles,
            "wall_s": wall,
            "scans_per_s": len(log) / wall,
            "realtime_factor": log.duration_s / wall,
            "timings_s": {k: float(v) for k, v in res.timings.items()},
        },
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "machine": {
            "cpus": os.cpu_count(),
            "numba_threads": threads,
            "threading_layer": numba.threading_layer(),
            "load_average_1min_before": load_before,
            "load_average_1min_after": os.getloadavg()[0],
            "python": platform.python_version(),
            "numba": numba.__version__,
            "numpy": np.__version__,
        },
        "repeats": repeats,
    }


def format_table(r: dict) -> str:
    """The benchmark figures as a small text table."""
    k, e = r["kernel"], r["end_to_end"]
    lines = [
        f"kernel: {k['particles']} particles x {k['beams']} beams, map {k['map'][0]} x {k['map'][1]}",
        f"  {'path':<12}{'median ms':>12}{'M evals/s':>14}",
        f"  {'numba':<12}{k['fast_s'] * 1e3:>12.3f}{k['fast_evals_per_s'] / 1e6:>14.1f}",
        f"  {'numpy ref':<12}{k['reference_s'] * 1e3:>12.3f}{k['reference_evals_per_s'] / 1e6:>14.1f}",
        f"  {'numba 1 thr':<12}{k['one_thread_s'] * 1e3:>12.3f}{k['one_thread_evals_per_s'] / 1e6:>14.1f}"
        f"   ({k['one_thread_evals_per_cpu_s'] / 1e6:.1f} M evals per CPU second)",
        f"  speed-up over the reference: {k['speedup']:.1f}x ({k['threads']} threads), "
        f"{k['best_speedup']:.1f}x (faster thread count), {k['cpu_speedup']:.1f}x in CPU time (1 thread)",
        f"  identical results: {k['identical']}",
        f"end to end: {e['log']}, {e['scans']} scans, {e['particles']} particles",
        f"  wall {e['wall_s']:.2f} s, {e['scans_per_s']:.0f} scans/s, {e['realtime_factor']:.1f}x real time",
        f"peak memory {r['peak_rss_mb']:.0f} MB; load average {r['machine']['load_average_1min_before']:.1f} "
        f"-> {r['machine']['load_average_1min_after']:.1f} on {r['machine']['cpus']} CPUs (others' work slows every figure)",
    ]
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pfslam bench``."""
    parser.add_argument("--out", type=Path, default=Path("."), help="folder for bench.json (default: current folder)")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats; medians are reported (default 7)")
    parser.add_argument("--scans", type=int, default=800, help="scans of the synthetic end-to-end log (default 800)")
    parser.add_argument("--particles", type=int, default=2000, help="particles (default 2000)")


def main(args: argparse.Namespace) -> int:
    """Run ``pfslam bench``: print the table and write ``bench.json``."""
    if args.repeats < 1:
        raise SystemExit("pfslam bench: --repeats must be at least 1")
    r = bench(repeats=args.repeats, e2e_scans=args.scans, particles=args.particles)
    print(format_table(r))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "bench.json"
    path.write_text(json.dumps(r, indent=2, allow_nan=False) + "\n")
    print(f"wrote {path}")
    return 0 if r["kernel"]["identical"] else 1


__all__ = ["kernel_inputs", "bench", "add_arguments", "main"]
