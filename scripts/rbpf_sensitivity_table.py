"""The sensitivity table of the rbpf profile (sweeps/rbpf_sensitivity.toml) as markdown: per setting and
log, the relation error and its ratio to the profile's on the same seed; ratios above 2 in bold.

    python scripts/rbpf_sensitivity_table.py sweeps/rbpf_sensitivity.toml sweeps/results/rbpf_sensitivity
"""

from __future__ import annotations

import sys
from collections import defaultdict

from pfslam.eval.sweep import load_spec, read_results

LOGS = ("intel", "fr079", "mit-csail")
METRIC = "relations_trans_mean_m"


def main(spec: str, results: str) -> int:
    sp = load_spec(spec)
    baseline = sp.baseline or sp.configurations[0].name
    rows = read_results(results).to_pylist()
    err: dict[tuple[str, str, int], float] = {}
    order = [c.name for c in sp.configurations]
    for r in rows:
        if r["status"] != "ok":
            continue
        err[(r["config_name"], r["dataset"], r["seed"])] = float(r[METRIC])
    seeds: dict[str, set[int]] = defaultdict(set)
    for name, log, seed in err:
        seeds[name].add(seed)
    print("| setting | " + " | ".join(f"{lg} (m) | ×" for lg in LOGS) + " |")
    print("|---|" + "---|---|" * len(LOGS))
    for name in order:
        cells = []
        for lg in LOGS:
            pairs = [(err[(name, lg, s)], err[(baseline, lg, s)]) for s in sorted(seeds[name])
                     if (name, lg, s) in err and (baseline, lg, s) in err]
            if not pairs:
                cells += ["not run", ""]
                continue
            e = sum(p[0] for p in pairs) / len(pairs)
            ratio = sum(p[0] / p[1] for p in pairs) / len(pairs)
            mark = f"**{ratio:.2f}**" if ratio > 2 else f"{ratio:.2f}"
            cells += [f"{e:.4f}", mark]
        print(f"| {name} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
