"""A sweep of the rbpf profile as a markdown table (:func:`pfslam.eval.sweep_summary.seed_table`): per
configuration and log, the median relation error over the seeds (each seed's in brackets) and its ratio to
the baseline's on the same seeds; ratios above 2 in bold.

    python scripts/rbpf_sensitivity_table.py sweeps/rbpf_sensitivity.toml sweeps/results/rbpf_sensitivity
    python scripts/rbpf_sensitivity_table.py sweeps/rbpf_particles.toml sweeps/results/rbpf_particles
"""

from __future__ import annotations

import sys

from pfslam.eval.sweep import load_spec, read_results
from pfslam.eval.sweep_summary import markdown_table, seed_table

LOGS = ("intel", "fr079", "mit-csail")


def main(spec: str, results: str) -> int:
    sp = load_spec(spec)
    baseline = sp.baseline or sp.configurations[0].name
    head, body = seed_table(read_results(results), baseline, LOGS, order=[c.name for c in sp.configurations])
    print(markdown_table(head, body))
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
