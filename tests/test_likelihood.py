import numpy as np
import pytest

from pfslam.grid import GridSpec
from pfslam.likelihood import (
    map_correlation,
    map_correlation_reference,
    normalise_log_weights,
    offset_grid,
    padded_map,
    search_correlation,
    update_log_weights,
    weights_from_log,
)


def test_exact_small_case():
    # 4 x 5 grid of 1 m cells at the origin; occupied cells (1, 3) and (2, 0)
    spec = GridSpec(1.0, 0.0, 0.0, 4, 5)
    occ = np.zeros((4, 5), bool)
    occ[1, 3] = True
    occ[2, 0] = True
    pts = np.array([[2.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [100.0, 0.0]])
    poses = np.array(
        [
            [1.5, 1.5, 0.0],  # -> (1,3) hit, (2,1) miss, (1,0) miss, off the map
            [0.5, 1.5, np.pi / 2],  # -> (3,0) miss, (1,-1) off, (0,0) miss... rotated points
            [3.5, 2.5, np.pi],  # -> (2,1) miss, (1,3) hit, (2,4) miss, off
        ]
    )
    for fn in (map_correlation, map_correlation_reference):
        assert fn(pts, poses, occ, spec).tolist() == [1, 0, 1]


def test_cell_borders_are_half_open_in_both_paths():
    spec = GridSpec(1.0, 0.0, 0.0, 3, 3)
    occ = np.zeros((3, 3), np.uint8)
    occ[1, 1] = 1
    # points exactly on the lower borders of cell (1, 1) count; on its upper borders they do not
    pts = np.array([[1.0, 1.0], [2.0, 1.5], [1.5, 2.0], [0.999999, 1.5], [3.0, 0.5], [1.5, 3.0], [-0.0, 0.0]])
    poses = np.zeros((1, 3))
    per_point = [int(map_correlation(p[None], poses, occ, spec)[0]) for p in pts]
    assert per_point == [1, 0, 0, 0, 0, 0, 0]
    occ_all = np.ones((3, 3), np.uint8)
    # x = 3.0 and y = 3.0 are off the half-open map; -0.0 is on it
    for fn in (map_correlation, map_correlation_reference):
        assert [int(fn(p[None], poses, occ_all, spec)[0]) for p in pts] == [1, 1, 1, 1, 0, 0, 1]


def test_fast_path_equals_reference_on_random_inputs_including_off_map_points():
    rng = np.random.default_rng(0)
    spec = GridSpec(0.05, -3.0, -2.0, 97, 131)
    for trial in range(6):
        occ = rng.random(spec.shape) < rng.uniform(0.05, 0.6)
        pts = rng.normal(0.0, 4.0, (rng.integers(1, 400), 2))
        # some points exactly on cell borders in the body frame
        pts[::7] = np.round(pts[::7] / 0.05) * 0.05
        poses = np.c_[rng.normal(0.0, 1.0, (300, 2)), rng.uniform(-4, 4, 300)]
        poses[::5, 2] = 0.0
        poses[::11, :2] = np.round(poses[::11, :2] / 0.05) * 0.05
        a = map_correlation(pts, poses, occ, spec)
        b = map_correlation_reference(pts, poses, occ, spec)
        assert np.array_equal(a, b), trial


def test_nan_points_never_count():
    spec = GridSpec(1.0, 0.0, 0.0, 3, 3)
    occ = np.ones((3, 3), bool)
    pts = np.array([[np.nan, 0.0], [0.0, np.inf], [0.2, 0.2]])
    for fn in (map_correlation, map_correlation_reference):
        assert fn(pts, np.array([[1.5, 1.5, 0.0]]), occ, spec).tolist() == [1]


def test_padded_map_is_used_as_is_and_checked():
    spec = GridSpec(1.0, 0.0, 0.0, 2, 2)
    flat = padded_map(np.eye(2, dtype=bool), spec)
    assert flat.tolist() == [1, 0, 0, 1, 0]
    assert padded_map(flat, spec) is flat
    flat[-1] = 1
    with pytest.raises(ValueError, match="extra last cell"):
        map_correlation(np.zeros((1, 2)), np.zeros((1, 3)), flat, spec)
    with pytest.raises(ValueError, match="shape"):
        map_correlation(np.zeros((1, 2)), np.zeros((1, 3)), np.zeros((3, 3), bool), spec)
    with pytest.raises(ValueError, match="bool or uint8"):
        map_correlation(np.zeros((1, 2)), np.zeros((1, 3)), np.zeros((2, 2)), spec)


def test_search_finds_the_offset_that_puts_the_scan_on_the_wall():
    spec = GridSpec(0.05, -2.0, -2.0, 80, 80)
    occ = np.zeros(spec.shape, bool)
    occ[:, spec.world_to_cell([1.0, 0.0])[1]] = True  # a wall at x = 1.0 .. 1.05
    pts = np.stack([np.full(20, 1.02), np.linspace(-1.0, 1.0, 20)], axis=-1)
    poses = np.array([[-0.05, 0.0, 0.0], [0.0, 0.0, 0.0]])
    offsets = offset_grid(0.05, 1, 0.0, 0)
    for ref in (False, True):
        best, off = search_correlation(pts, poses, occ, spec, offsets, reference=ref)
        assert best.tolist() == [20, 20]
        assert off[0, 0] == 0.05  # moved onto the wall (any y offset ties along an infinite wall)
        assert off[1].tolist() == [0.0, 0.0, 0.0]  # the zero offset wins ties


def test_offset_grid_puts_zero_first():
    g = offset_grid(0.1, 2, 0.02, 1)
    assert g.shape == (75, 3)
    assert g[0].tolist() == [0.0, 0.0, 0.0]
    assert len(np.unique(g, axis=0)) == 75


def test_weights_survive_huge_correlations():
    for corr in ([1000.0, 1.0], [5000.0, 4000.0, 4999.0, 0.0], [1e6, 1e6 - 1, 1e6 - 2]):
        c = np.array(corr)
        lw = update_log_weights(np.full(len(c), -np.log(len(c))), c)
        w = weights_from_log(lw)
        assert np.all(np.isfinite(lw)) and np.all(np.isfinite(w))
        assert w.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.argmax(w) == 0
    w = weights_from_log(update_log_weights(np.log([0.5, 0.5]), [1000.0, 1.0]))
    assert w.tolist() == [1.0, 0.0] or (w[0] == 1.0 and w[1] < 1e-300)


def test_update_is_alpha_times_softmax_normalised():
    rng = np.random.default_rng(1)
    alpha = rng.dirichlet(np.ones(6))
    corr = rng.normal(0, 2, 6)
    for t in (1.0, 3.0):
        p = np.exp(corr / t) / np.exp(corr / t).sum()
        expected = alpha * p / np.sum(alpha * p)
        assert np.allclose(np.exp(update_log_weights(np.log(alpha), corr, t)), expected)


def test_repeated_updates_keep_log_weights_finite():
    lw = np.zeros(4)
    for _ in range(1000):
        lw = update_log_weights(lw, [3000.0, 0.0, 10.0, 2999.0])
    assert np.all(np.isfinite(lw))
    assert np.exp(lw[0]) == pytest.approx(1.0)


def test_bad_weight_inputs_are_refused():
    with pytest.raises(ValueError, match="temperature"):
        update_log_weights([0.0], [1.0], temperature=0.0)
    with pytest.raises(ValueError, match="NaN"):
        update_log_weights([0.0, 0.0], [np.nan, 1.0])
    with pytest.raises(ValueError, match="shape"):
        update_log_weights([0.0, 0.0], [1.0])
    with pytest.raises(ValueError, match="NaN or infinite"):
        normalise_log_weights([-np.inf, 0.0])
