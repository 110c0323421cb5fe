"""The ``pfslam`` command line: one sub-command per module, each with ``add_arguments`` and ``main``.

Sub-commands::

    pfslam simulate --dataset data_K --out DIR [--seed S] [--joint-dir DIR]
    pfslam run      --dataset data_0 --data-dir DIR --particles 2000 --out OUT [--profile NAME | --config FILE]
    pfslam profiles [NAME [--against BASE]]
    pfslam bench    [--out DIR]
    pfslam evaluate --relations FILE --trajectory FILE.tum
    pfslam sweep    SPEC.toml [--out RESULTS] [--workers N | --scheduler ADDRESS] [--max-scans N]
    pfslam sweep    summary RESULTS [--baseline NAME] [--metrics ...]
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

# name -> (module holding add_arguments(parser) and main(args) -> int, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "simulate": ("pfslam.sim.make", "generate a simulated THOR data set in the course's .mat format"),
    "run": ("pfslam.runner", "run particle-filter SLAM on a data set or a log and write figures and metrics"),
    "profiles": ("pfslam.profiles", "list the named configurations, or print one as TOML"),
    "bench": ("pfslam.eval.bench", "measure the update kernel and end-to-end speed"),
    "evaluate": ("pfslam.eval.evaluate", "score a TUM trajectory against benchmark relations"),
    "sweep": ("pfslam.eval.sweep", "run configurations x seeds x data sets on Dask (SPEC.toml), or summarise one (summary RESULTS)"),
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command whose module is importable."""
    parser = argparse.ArgumentParser(prog="pfslam", description="Particle-filter SLAM (THOR head lidar, planar lidars).")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (module_name, help_text) in COMMANDS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(p)
        p.set_defaults(_main=module.main)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pfslam`` console script."""
    args = build_parser().parse_args(argv)
    return int(args._main(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
