"""Published results on the Freiburg benchmark relations: the only numbers in pfslam typed in by hand.

Everything else in the book is computed when it runs; these are quoted from the literature, as collected
in the data's README (``freiburg/README.md``), so that the benchmark chapter can set measured numbers
beside them. Sources:

* ``scan matching``, ``GMapping (50 particles)``, and ``graph mapping``: R. Kümmerle, B. Steder,
  C. Dornhege, M. Ruhnke, G. Grisetti, C. Stachniss, A. Kleiner, *On measuring the accuracy of SLAM
  algorithms*, Autonomous Robots 27(4):387–407, 2009, doi:10.1007/s10514-009-9155-6 (the first two as
  commonly quoted; graph mapping as quoted by Hess et al. 2016);
* ``Cartographer``: W. Hess, D. Kohler, H. Rapp, D. Andor, *Real-Time Loop Closure in 2D LIDAR SLAM*,
  ICRA 2016, Table II;
* ``Graph FLIRT``: Tipaldi, Braun, Arras 2014, as quoted by Hess et al. 2016, Table III.

All are "absolute" errors: the mean ± standard deviation of ``|error|`` over the relations, translation
in metres, rotation in degrees (``None`` where not published).
"""

from __future__ import annotations

from typing import NamedTuple

CITATION = (
    "R. Kümmerle et al., On measuring the accuracy of SLAM algorithms, Autonomous Robots 27(4):387-407, 2009; "
    "W. Hess et al., Real-Time Loop Closure in 2D LIDAR SLAM, ICRA 2016 (Tables II, III)"
)


class Published(NamedTuple):
    """One published score on one log: mean ± std of |error| (``None``: not published)."""

    trans_mean_m: float
    trans_std_m: float
    rot_mean_deg: float | None = None
    rot_std_deg: float | None = None


#: ``PUBLISHED[log][system]`` for the logs that pfslam scores (``pfslam.eval.benchmark.FREIBURG_LOGS``).
PUBLISHED: dict[str, dict[str, Published]] = {
    "intel": {
        "scan matching": Published(0.220, 0.296),
        "GMapping (50 particles)": Published(0.070, 0.083),
        "graph mapping": Published(0.031, 0.026, 1.3, 4.7),
        "Cartographer": Published(0.0229, 0.0239, 0.453, 1.335),
        "Graph FLIRT": Published(0.02, 0.02, 0.3, 0.3),
    },
    "fr079": {
        "scan matching": Published(0.258, 0.427),
        "GMapping (50 particles)": Published(0.061, 0.044),
        "graph mapping": Published(0.056, 0.042, 0.6, 0.6),
        "Cartographer": Published(0.0452, 0.0354, 0.538, 0.718),
        "Graph FLIRT": Published(0.06, 0.09, 0.8, 1.1),
    },
    "mit-csail": {
        "scan matching": Published(0.106, 0.325),
        "GMapping (50 particles)": Published(0.049, 0.049),
        "graph mapping": Published(0.004, 0.009, 0.05, 0.08),
        "Cartographer": Published(0.0319, 0.0363, 0.369, 0.365),
    },
}

#: Odometry alone on the same relations, as the data's README states it (translation, metres): the check
#: for an implementation of the metric.
ODOMETRY_CHECK: dict[str, Published] = {
    "intel": Published(7.38, 14.35),
    "fr079": Published(6.50, 13.66),
    "mit-csail": Published(1.68, 5.29),
}


def published_rows(log: str) -> list[tuple[str, Published]]:
    """``(system, score)`` pairs published for ``log``, in the README's column order.

    >>> [name for name, _ in published_rows("mit-csail")][:2]
    ['scan matching', 'GMapping (50 particles)']
    >>> published_rows("nowhere")
    Traceback (most recent call last):
    ...
    KeyError: "no published results for log 'nowhere'; known: ['intel', 'fr079', 'mit-csail']"
    """
    if log not in PUBLISHED:
        raise KeyError(f"no published results for log {log!r}; known: {list(PUBLISHED)}")
    return list(PUBLISHED[log].items())
