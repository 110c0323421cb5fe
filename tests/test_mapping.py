import math

import numpy as np
import pytest

from pfslam.grid import GridSpec
from pfslam.mapping import LOG4, LogOddsMap, chunks_needed, update_logodds


def test_one_scan_on_a_5x5_grid_exactly():
    # 1 m cells, origin at the centre cell (2, 2); hits two cells right and two cells up;
    # a no-return clearing point at the top-right corner
    spec = GridSpec(1.0, 0.0, 0.0, 5, 5)
    lo = np.zeros((5, 5), np.float32)
    verts = [[4.5, 2.5], [4.5, 4.5], [2.5, 4.5]]
    hits = [[4.5, 2.5], [2.5, 4.5]]
    box = update_logodds(lo, spec, [2.5, 2.5], verts, hits, step=1.0)
    expected = np.array(
        [
            [0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0],
            [0, 0, -1, -1, 1],
            [0, 0, -1, -1, -1],
            [0, 0, 1, -1, -1],
        ]
    )
    assert np.array_equal(lo, expected)
    assert box == (slice(2, 5), slice(2, 5))


def test_end_point_cells_get_net_plus_one_step_once_per_scan():
    spec = GridSpec(1.0, 0.0, 0.0, 5, 5)
    lo = np.zeros((5, 5), np.float32)
    # three end points in the same cell (4, 4)
    update_logodds(lo, spec, [0.5, 0.5], [[4.2, 4.2], [4.5, 4.5], [4.8, 4.8]], [[4.2, 4.2], [4.5, 4.5], [4.8, 4.8]], step=LOG4)
    assert lo[4, 4] == pytest.approx(LOG4)
    assert lo[0, 0] == pytest.approx(-LOG4)
    assert lo[2, 2] == pytest.approx(-LOG4)  # on the diagonal beam


def test_clipping_bounds():
    spec = GridSpec(1.0, 0.0, 0.0, 3, 3)
    lo = np.zeros((3, 3), np.float32)
    for _ in range(50):
        update_logodds(lo, spec, [0.5, 0.5], [[2.5, 0.5]], [[2.5, 0.5]], step=1.0, logodds_min=-3.0, logodds_max=5.0)
    assert lo[0, 2] == 5.0 and lo[0, 0] == -3.0 and lo[0, 1] == -3.0


def test_polygon_off_the_grid_changes_nothing():
    spec = GridSpec(1.0, 0.0, 0.0, 3, 3)
    lo = np.zeros((3, 3), np.float32)
    assert update_logodds(lo, spec, [10.5, 10.5], [[12.5, 10.5]], [[12.5, 10.5]]) is None
    assert not lo.any()


def test_chunks_needed_whole_chunks_on_the_right_sides():
    spec = GridSpec(0.5, 0.0, 0.0, 10, 10)  # 5 m x 5 m
    assert chunks_needed(spec, [1.0, 1.0], [4.0, 4.0], 0.5, 4) == (0, 0, 0, 0)
    assert chunks_needed(spec, [1.0, 1.0], [4.6, 4.0], 0.5, 4) == (0, 0, 0, 4)
    assert chunks_needed(spec, [-3.0, -0.1], [4.0, 4.0], 0.5, 4) == (4, 0, 8, 0)


def test_map_growth_keeps_old_cells_in_place_and_refreshes_occupancy():
    m = LogOddsMap(GridSpec.centred(0.05, 2.0), chunk_m=1.0, margin_m=0.5)
    assert m.spec.shape == (81, 81)
    m.update([0.0, 0.0], [[1.0, 0.0], [1.0, 0.5]], [[1.0, 0.0]])
    cell = m.spec.world_to_cell([1.0, 0.0])
    assert m.occupied[cell[0], cell[1]] == 1
    before = m.logodds.copy()
    # a scan reaching 3.2 m to the right: grows by whole 1 m chunks (20 cells) on the right only
    m.update([0.0, 0.0], [[3.2, 0.0], [3.2, 0.3]], [[3.2, 0.0]])
    assert m.grow_count == 1
    assert m.spec.shape == (81, 81 + 40)
    assert m.spec.x_min_m == pytest.approx(-2.025)
    new_cell = m.spec.world_to_cell([1.0, 0.0])
    assert tuple(new_cell) == tuple(cell)
    assert m.logodds[:81, :81][before != 0].size == np.count_nonzero(before)
    hit = m.spec.world_to_cell([3.2, 0.0])
    assert m.occupied[hit[0], hit[1]] == 1
    assert m.occupied_flat[-1] == 0 and m.occupied_flat.size == m.spec.rows * m.spec.cols + 1
    assert np.array_equal(m.occupied.astype(bool), m.logodds > 0)
    # growth to the lower left as well
    m.update([0.0, 0.0], [[-2.6, -2.6], [-2.6, -2.2]], [[-2.6, -2.6]])
    assert m.spec.x_min_m < -3.1 and m.spec.y_min_m < -3.1
    assert np.array_equal(m.occupied.astype(bool), m.logodds > 0)


def test_runaway_growth_is_refused():
    m = LogOddsMap(GridSpec.centred(0.05, 2.0), max_cells=200_000)
    with pytest.raises(RuntimeError, match="max_cells"):
        m.update([0.0, 0.0], [[500.0, 0.0]], [[500.0, 0.0]])


def test_bad_map_settings_are_refused():
    with pytest.raises(ValueError):
        LogOddsMap(GridSpec.centred(0.05, 1.0), step=0.0)
    with pytest.raises(ValueError):
        LogOddsMap(GridSpec.centred(0.05, 1.0), occupied_threshold=100.0)
    assert math.isclose(LOG4, math.log(4))


def test_fast_update_equals_the_reference_bit_for_bit():
    rng = np.random.default_rng(0)
    spec = GridSpec(0.05, -6.0, -6.0, 240, 240)
    m = LogOddsMap(spec, margin_m=0.0, logodds_min=-3 * LOG4, logodds_max=4 * LOG4)
    m2 = LogOddsMap(spec, margin_m=0.0, free_step=0.3, sticky=2.0)
    ref = np.zeros(spec.shape, np.float32)
    ref2 = np.zeros(spec.shape, np.float32)
    a = np.linspace(-2.3, 2.3, 300)
    for k in range(60):
        if k <= 50:
            origin = rng.uniform(-1.0, 1.0, 2)  # the last ten scans repeat the 51st: clipping is reached
            r = rng.uniform(0.5, 4.5, len(a))
            yaw = rng.uniform(-np.pi, np.pi)
            verts = origin + np.stack([r * np.cos(a + yaw), r * np.sin(a + yaw)], axis=-1)
            hits = verts[rng.random(len(a)) < 0.8]
        m.update(origin, verts, hits)
        update_logodds(ref, spec, origin, verts, hits, LOG4, -3 * LOG4, 4 * LOG4)
        m2.update(origin, verts, hits)
        update_logodds(ref2, spec, origin, verts, hits, free_step=0.3, sticky=2.0)
        assert np.array_equal(m2.logodds, ref2), k
        assert m.spec == spec  # no growth here
        assert np.array_equal(m.logodds, ref), k
    assert np.array_equal(m.occupied.astype(bool), ref > 0)
    assert ref.max() == np.float32(4 * LOG4) and ref.min() == np.float32(-3 * LOG4)


def test_free_step_and_sticky_cells():
    spec = GridSpec(1.0, 0.0, 0.0, 1, 4)
    lo = np.zeros((1, 4), np.float32)
    update_logodds(lo, spec, [0.5, 0.5], [[3.5, 0.5]], [[3.5, 0.5]], step=1.0, free_step=0.25)
    assert lo.tolist() == [[-0.25, -0.25, -0.25, 1.0]]
    lo[0, 1] = 2.0
    update_logodds(lo, spec, [0.5, 0.5], [[2.5, 0.5]], [], step=1.0, sticky=2.0)  # sweeps over 0..2
    assert lo.tolist() == [[-1.25, 2.0, -1.25, 1.0]]
