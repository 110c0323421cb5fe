"""pfslam's RBPF and IRIS LaMa's PF-SLAM on the same Freiburg logs, back to back, one process after the other.

LaMa is a measuring instrument built outside the repository (``../shared/peers/lama/README.md``: its
``lama_pf`` driver and the text logs of its ``bag2txt.py``). For each log and seed this runs LaMa, then
pfslam (``pfslam.rbpf.run_log`` with the ``rbpf`` profile, same particle count, one thread), and prints one
JSON line per run: relation error (translational mean, m), wall and CPU seconds, real-time factors::

    PFSLAM_DATA_DIR=../shared/data NUMBA_NUM_THREADS=1 python scripts/lama_side_by_side.py \
        --lama build/lama/lama_pf --texts build/lama --logs intel fr079 mit-csail --seeds 1 2 3

The two are timed alike: from the log in memory to the pose at every scan (LaMa's own ``slam_wall_s``
excludes reading its text log; pfslam's excludes reading the bag). CPU time is the process's (LaMa's from
``resource.getrusage(RUSAGE_CHILDREN)``), so a busy machine shows in the wall time, not in the CPU time.
"""

from __future__ import annotations

import argparse
import json
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

from pfslam.eval.benchmark import FREIBURG_LOGS, _freiburg_paths, load_log
from pfslam.eval.evaluate import evaluate_files
from pfslam.eval.metrics import read_relations, relation_errors
from pfslam.profiles import PROFILES
from pfslam.rbpf import run_log
from pfslam.slam import rbpf_config


def run_lama(lama: Path, text: Path, out_prefix: Path, seed: int, particles: int, laser_x_m: float = 0.0) -> dict[str, float]:
    """One LaMa run (the laser ``laser_x_m`` ahead of the base, as pfslam has it): its stdout's timings and
    the CPU seconds of the child."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run([str(lama), str(text), str(out_prefix), "--particles", str(particles), "--seed", str(seed),
                           "--threads", "1", "--laser_x", repr(laser_x_m)], capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    found = dict(re.findall(r"(\w+) ([-+0-9.eE]+)", done.stdout.strip().splitlines()[-1]))
    return dict(process_wall_s=wall, cpu_s=(after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
                slam_wall_s=float(found["slam_wall_s"]), span_s=float(found["log_span_s"]))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--lama", type=Path, required=True, help="the lama_pf driver")
    p.add_argument("--texts", type=Path, required=True, help="folder of LOG.txt written by bag2txt.py")
    p.add_argument("--logs", nargs="+", default=list(FREIBURG_LOGS), choices=list(FREIBURG_LOGS))
    p.add_argument("--seeds", nargs="+", type=int, default=[1])
    p.add_argument("--particles", type=int, default=30)
    p.add_argument("--out", type=Path, default=Path("build/lama"), help="where LaMa's TUM files go")
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    cfg = rbpf_config(PROFILES["rbpf"].with_(particles=a.particles))
    for name in a.logs:
        log_path, rel_path = _freiburg_paths(name, None)
        log = load_log(log_path)
        rel = read_relations(rel_path)
        mount = log.laser_mount()
        assert mount is not None  # a planar log
        if mount[1] != 0.0 or mount[2] != 0.0:
            raise SystemExit(f"{name}: the LaMa driver takes a mount ahead of the base only, got {mount}")
        for seed in a.seeds:
            prefix = a.out / f"{name}-s{seed}"
            lm = run_lama(a.lama, a.texts / f"{name}.txt", prefix, seed, a.particles, float(mount[0]))
            # both systems give the base's poses; both are scored as the laser's (the relations' frame)
            lama_err = evaluate_files(rel_path, Path(f"{prefix}.final.tum"), mount=tuple(mount))["relations_trans_mean_m"]
            print(json.dumps({"log": name, "seed": seed, "system": "LaMa PF-SLAM", "particles": a.particles,
                              "trans_mean_m": round(float(lama_err), 4), "wall_s": round(lm["slam_wall_s"], 1),
                              "cpu_s": round(lm["cpu_s"], 1), "realtime": round(lm["span_s"] / lm["slam_wall_s"], 1),
                              "realtime_cpu": round(lm["span_s"] / lm["cpu_s"], 1)}), flush=True)
            t0, c0 = time.perf_counter(), time.process_time()
            res = run_log(log, cfg, seed=seed, odom_time_offset_s="auto")
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            err = relation_errors(log.stamps_s, res.pose, rel, mount=mount).summary()["relations_trans_mean_m"]
            print(json.dumps({"log": name, "seed": seed, "system": "pfslam rbpf", "particles": a.particles,
                              "trans_mean_m": round(float(err), 4), "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
                              "realtime": round(log.duration_s / wall, 1), "realtime_cpu": round(log.duration_s / cpu, 1)}),
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
