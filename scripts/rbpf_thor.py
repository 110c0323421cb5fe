"""Score the ``rbpf-thor`` profile (or ``--profile``) on the simulated THOR data sets: data set × simulator seed, one ``pfslam run`` each.

    export PFSLAM_DATA_DIR=../shared/data NUMBA_NUM_THREADS=1
    pfslam simulate --dataset data_4 --seed 1 --out /work/sim_s1 --no-rgbd      # each seed's data sets first
    nice -n 10 python scripts/rbpf_thor.py --sim 0=/work/sim 1=/work/sim_s1 2=/work/sim_s2 \
        --datasets data_4 data_0 data_1 data_2 data_3 --out build/rbpf_thor [--jobs 2] [--max-scans N]

Each cell runs ``pfslam run --dataset D --data-dir DIR --profile rbpf-thor --no-progress --out OUT/D_sS``
(the same command a user types; printed before it starts); a cell whose ``metrics.json`` is there is not
run again (``--config FILE``: that configuration instead of the profile). The table (ATE, map F1, wall
time, N_eff and tiles) goes to ``OUT/table.md`` and stdout, the metrics of every cell to ``OUT/table.json``;
``--table-only`` only rewrites them.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

#: The targets of issue 10 (THOR simulation): ATE (m) per data set, and data_4's map F1.
ATE_TARGET_M = {"data_0": 0.05, "data_1": 0.05, "data_2": 0.05, "data_3": 0.05, "data_4": 0.15}
F1_TARGET = {"data_4": 0.85}


def command(dataset: str, data_dir: str, out: Path, profile: str, max_scans: int | None,
            config: Path | None = None) -> list[str]:
    """The ``pfslam run`` command of one cell (``config``: a TOML file instead of the profile)."""
    chosen = ["--config", str(config)] if config is not None else ["--profile", profile]
    cmd = [str(Path(sys.executable).with_name("pfslam")), "run", "--dataset", dataset, "--data-dir", data_dir, *chosen,
           "--no-progress", "--out", str(out)]
    return cmd + ([] if max_scans is None else ["--max-scans", str(max_scans)])


def run_cell(cmd: list[str], out: Path) -> int:
    """Run one cell, its output into ``out``.log; the exit status."""
    print("$ " + shlex.join(cmd), flush=True)
    with open(out.with_suffix(".log"), "w") as fh:
        rc = subprocess.call(cmd, stdout=fh, stderr=subprocess.STDOUT)
    print(f"{out.name}: exit {rc}", flush=True)
    return rc


def _f(v: Any, fmt: str) -> str:
    return "–" if v is None else format(v, fmt)


def row(m: dict[str, Any]) -> dict[str, Any]:
    """The table's columns from one ``metrics.json``."""
    rb = m.get("rbpf", {})
    return dict(ate_m=m.get("ate_rmse_m"), f1=m.get("map_f1"), wall_s=m.get("wall_s"), scans=m.get("scans"),
                dr_ate_m=m.get("dr_ate_rmse_m"), neff_median=rb.get("neff", {}).get("median"),
                resamples=m.get("resampled"), updates=m.get("updates"),
                bytes_per_particle=rb.get("tiles", {}).get("bytes_per_particle"))


def table(out: Path, cells: list[tuple[str, int]]) -> str:
    """The Markdown table of every finished cell (missing ones marked)."""
    lines = ["| data set | sim seed | ATE (m) | target | map F1 | wall (s) | scans | dead reckoning ATE (m) | "
             "N_eff median | resamples / updates | MiB / particle |", "|" + "---|" * 11]
    rows = {}
    for d, s in cells:
        f = out / f"{d}_s{s}" / "metrics.json"
        if not f.exists():
            lines.append(f"| {d} | {s} | (not run) |" + " |" * 8)
            continue
        r = rows[f"{d}_s{s}"] = row(json.loads(f.read_text()))
        ok = r["ate_m"] <= ATE_TARGET_M[d] and (d not in F1_TARGET or r["f1"] >= F1_TARGET[d])
        tgt = f"≤ {ATE_TARGET_M[d]}" + (f", F1 ≥ {F1_TARGET[d]}" if d in F1_TARGET else "") + (" ✓" if ok else " ✗")
        mib = None if r["bytes_per_particle"] is None else r["bytes_per_particle"] / 2**20
        lines.append(f"| {d} | {s} | {r['ate_m']:.3f} | {tgt} | {r['f1']:.3f} | {r['wall_s']:.0f} | {r['scans']} | "
                     f"{r['dr_ate_m']:.2f} | {_f(r['neff_median'], '.1f')} | {r['resamples']} / {r['updates']} | "
                     f"{_f(mib, '.2f')} |")
    (out / "table.json").write_text(json.dumps(rows, indent=1) + "\n")
    text = "\n".join(lines) + "\n"
    (out / "table.md").write_text(text)
    return text


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--sim", nargs="+", required=True, help="SEED=DIR: the folder of each simulator seed's data sets")
    p.add_argument("--datasets", nargs="+", default=["data_4", "data_0", "data_1", "data_2", "data_3"])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--profile", default="rbpf-thor")
    p.add_argument("--config", type=Path, default=None,
                   help="a configuration TOML instead of --profile (e.g. base = \"rbpf-thor\" and one change)")
    p.add_argument("--jobs", type=int, default=1, help="cells run at once (each one process, one thread)")
    p.add_argument("--max-scans", type=int, default=None)
    p.add_argument("--table-only", action="store_true")
    a = p.parse_args()
    sims = {int(k): v for k, v in (item.split("=", 1) for item in a.sim)}
    cells = [(d, s) for d in a.datasets for s in sorted(sims)]  # data set-major: the hard one first
    a.out.mkdir(parents=True, exist_ok=True)
    todo = [] if a.table_only else [(d, s) for d, s in cells if not (a.out / f"{d}_s{s}" / "metrics.json").exists()]
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        list(pool.map(lambda c: run_cell(command(c[0], sims[c[1]], a.out / f"{c[0]}_s{c[1]}", a.profile, a.max_scans, a.config),
                                         a.out / f"{c[0]}_s{c[1]}"), todo))
    print(table(a.out, cells), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
