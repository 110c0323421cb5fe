"""Hit and miss counts: exact rays, once per scan, growth, and a passer-by fading from the matcher's map."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.sim.room import synthetic_log
from pfslam.grid import GridSpec
from pfslam.frontend.hitmiss import HitMissCounts, trace_misses
from pfslam.slam import PROFILES, SlamConfig, run


def test_a_diagonal_ray_crosses_the_bresenham_cells() -> None:
    spec = GridSpec(1.0, 0.0, 0.0, 5, 5)
    cells = sorted(map(tuple, trace_misses(spec, [0.5, 0.5], [[4.5, 2.5]]).tolist()))
    assert cells == [(0, 0), (0, 1), (1, 2), (1, 3)]  # (row, col); the end cell (2, 4) is not crossed
    assert len(trace_misses(spec, [0.5, 0.5], [[0.5, 0.5]])) == 0  # a zero-length beam crosses nothing
    off = trace_misses(spec, [2.5, 2.5], [[9.5, 2.5]])  # leaves the grid: only the cells on it
    assert sorted(map(tuple, off.tolist())) == [(2, 2), (2, 3), (2, 4)]


def test_each_scan_counts_a_cell_once_and_hits_win() -> None:
    spec = GridSpec(1.0, 0.0, 0.0, 3, 6)
    c = HitMissCounts(spec)
    # two beams through the same cells, one ending at (1, 3), the other at (1, 5)
    c.add_scan([0.5, 1.5], [[3.5, 1.5], [5.5, 1.5]], [[3.5, 1.5], [5.5, 1.5]])
    assert c.hits[1].tolist() == [0, 0, 0, 1, 0, 1]
    assert c.misses[1].tolist() == [1, 1, 1, 0, 1, 0]  # (1, 3) is hit, so the second beam does not miss it
    c.follow(spec.grown(1, 0, 2, 0))
    assert c.hits.shape == (4, 8) and c.hits[2, 5] == 1 and c.misses[2, 2] == 1 and c.stamp[0, 0] == -1
    c.add_scan([0.5, 1.5], [[5.5, 1.5]], [[5.5, 1.5]])  # the same row, now cells (2, 2) .. (2, 7)
    assert c.misses[2].tolist() == [0, 0, 2, 2, 2, 1, 2, 0] and c.hits[2, 7] == 2
    assert c.occupied(0.5)[2].tolist() == [False] * 5 + [True, False, True]
    assert c.occupied(0.6)[2, 5] == np.False_


def test_the_option_runs_and_checks() -> None:
    log, true = synthetic_log(scans=160, seed=0, beams=361)
    res = run(log, PROFILES["benchmark"].with_({"proposal.matcher.field.min_hit_ratio": 0.3}))
    err = np.hypot(*(res.pose[:, :2] - true[:, :2]).T)
    assert float(np.sqrt(np.mean(err**2))) < 0.03
    with pytest.raises(ValueError, match="min_hit_ratio"):
        SlamConfig().with_({"proposal.matcher.field.source": "hits", "proposal.matcher.field.min_hit_ratio": 0.0})
