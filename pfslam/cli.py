"""The ``pfslam`` command line: one sub-command per module, each with ``add_arguments`` and ``main``.

Sub-commands::

    pfslam simulate --dataset data_K --out DIR [--seed S] [--joint-dir DIR]
    pfslam run      --dataset data_0 --data-dir DIR --particles 2000 --out OUT [--profile NAME | --config FILE]
    pfslam run      --log intel.orig.bag --relations intel.relations --out OUT
    pfslam profiles [NAME [--against BASE]]
    pfslam info     LOG
    pfslam bench    [--out DIR]
    pfslam evaluate --relations FILE --trajectory FILE.tum
    pfslam data     check DIR | fetch DIR
    pfslam sweep    SPEC.toml [--out RESULTS] [--workers N | --scheduler ADDRESS] [--max-scans N]
    pfslam sweep    summary RESULTS [--baseline NAME] [--metrics ...]

Errors for people: an input or usage error (:class:`pfslam.errors.InputError`, a file that is missing
or unreadable) is one line on stderr, ``pfslam: error: ...``, with exit status 2 (as argparse's own
usage errors); ``--debug`` shows its traceback. Any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from .errors import InputError

# name -> (module holding add_arguments(parser) and main(args) -> int, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "simulate": ("pfslam.sim.make", "generate a simulated THOR data set in the course's .mat format"),
    "run": ("pfslam.runner", "run particle-filter SLAM on a data set or a log and write figures and metrics"),
    "profiles": ("pfslam.profiles", "list the named configurations, or print one as TOML"),
    "info": ("pfslam.info", "describe a log: scans, beams, span, rates, defects and their repairs, the profile run picks"),
    "bench": ("pfslam.eval.bench", "measure the update kernel and end-to-end speed"),
    "evaluate": ("pfslam.eval.evaluate", "score a TUM trajectory against benchmark relations"),
    "data": ("pfslam.registry", "check or fetch the real data files pfslam uses (registry with sha256, origin, citation)"),
    "sweep": ("pfslam.eval.sweep", "run configurations x seeds x data sets on Dask (SPEC.toml), or summarise one (summary RESULTS)"),
}

#: Exceptions that are the user's input, not a bug: printed as one line, exit status 2.
INPUT_ERRORS: tuple[type[BaseException], ...] = (InputError, FileNotFoundError, IsADirectoryError,
                                                 NotADirectoryError, PermissionError)  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command whose module is importable."""
    parser = argparse.ArgumentParser(prog="pfslam", description="Particle-filter SLAM (THOR head lidar, planar lidars).")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an input error")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (module_name, help_text) in COMMANDS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(p)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show the traceback of an input error")
        p.set_defaults(_main=module.main)
    return parser


def one_line(error: BaseException) -> str:
    """The message of an input error on one line (a ``FileNotFoundError`` as ``path: no such file``).

    >>> one_line(FileNotFoundError(2, "No such file or directory", "x.bag"))
    'x.bag: No such file or directory'
    >>> one_line(InputError("a\\nb"))
    'a b'
    """
    if isinstance(error, OSError) and error.filename is not None and error.strerror:
        text = f"{error.filename}: {error.strerror}"
    else:
        text = str(error) or type(error).__name__
    return " ".join(text.split())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pfslam`` console script; exit status 2 for input errors."""
    args = build_parser().parse_args(argv)
    try:
        return int(args._main(args) or 0)
    except BrokenPipeError:  # the output went to a pipe that closed (pfslam info LOG | head): not an error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except INPUT_ERRORS as e:
        if args.debug:
            raise
        print(f"pfslam: error: {one_line(e)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
