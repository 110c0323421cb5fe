"""Loop closure: the branch and bound equals the exhaustive search, a far-off scan is found, a wrong place scores low."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.geometry import se2_compose, se2_inverse
from pfslam.grid import GridSpec
from pfslam.backend.loopclosure import (
    candidate_submaps,
    compose_at_scans,
    correlative_search,
    correlative_search_reference,
    match_submap,
    max_pool,
    normalised_score,
    submap_field,
    submap_points,
)
from pfslam.frontend.scanmatch import field_floor

RES, SIGMA, DMAX = 0.05, 0.05, 0.3
FLOOR = field_floor(SIGMA, DMAX)
TRUE_POSE = np.array([2.3, 1.7, 0.3])


def _walls(spacing_m: float) -> np.ndarray:
    """An L-shaped room with a box and a stub (no symmetry), as points."""
    def seg(a, b):
        n = int(np.ceil(np.hypot(b[0] - a[0], b[1] - a[1]) / spacing_m)) + 1
        t = np.linspace(0.0, 1.0, n)[:, None]
        return (1 - t) * np.array(a, float) + t * np.array(b, float)

    outline = [(0, 0), (6, 0), (6, 2), (3, 2), (3, 4), (0, 4), (0, 0)]
    box = [(4, 0.6), (5, 0.6), (5, 1.1), (4, 1.1), (4, 0.6)]
    segs = [seg(p, q) for p, q in zip(outline[:-1], outline[1:])] + [seg(p, q) for p, q in zip(box[:-1], box[1:])]
    segs.append(seg((1.0, 0.0), (1.0, 1.2)))
    return np.concatenate(segs)


def _scan_from(pose: np.ndarray, world: np.ndarray) -> np.ndarray:
    inv = se2_inverse(pose)
    c, s = np.cos(inv[2]), np.sin(inv[2])
    return np.stack([inv[0] + c * world[:, 0] - s * world[:, 1], inv[1] + s * world[:, 0] + c * world[:, 1]], axis=-1)


@pytest.fixture(scope="module")
def submap():
    field, grid = submap_field(_walls(0.01), RES, SIGMA, DMAX, margin_m=1.0)
    return field, grid, _scan_from(TRUE_POSE, _walls(0.09))


def test_max_pool_bounds_every_block() -> None:
    rng = np.random.default_rng(0)
    f = rng.uniform(-5, 0, (7, 9)).astype(np.float32)
    b = 3
    m = max_pool(f, b, -9.0)
    assert m.shape == (9, 11)
    pad = np.full((7 + 4, 9 + 4), -9.0, np.float32)
    pad[2:9, 2:11] = f
    for r in range(-2, 7):
        for c in range(-2, 9):
            assert m[r + 2, c + 2] == pad[r + 2 : r + 5, c + 2 : c + 5].max()


def test_branch_and_bound_equals_the_exhaustive_search(submap) -> None:
    field, grid, pts = submap
    rng = np.random.default_rng(3)
    for k in range(4):
        guess = TRUE_POSE + rng.normal(0, [0.3, 0.3, 0.08])
        sub = pts[rng.choice(len(pts), 60, replace=False)] + rng.normal(0, 0.02, (60, 2))
        for block in (1, 3, 4):
            p, s = correlative_search(field, grid, FLOOR, sub, guess, 0.6, 0.15, 0.01, block)
            p_ref, s_ref = correlative_search_reference(field, grid, FLOOR, sub, guess, 0.6, 0.15, 0.01)
            assert s == pytest.approx(s_ref, rel=1e-6, abs=1e-6)
            assert np.allclose(p, p_ref)  # noisy points: no tie


def test_a_scan_far_from_its_guess_is_found(submap) -> None:
    field, grid, pts = submap
    guess = se2_compose(TRUE_POSE, [0.9, -0.7, np.radians(12)])  # 1.1 m and 12° off
    pose, ll, score = match_submap(field, grid, SIGMA, DMAX, pts, guess, 1.5, np.radians(20), 0.01)
    assert np.hypot(*(pose[:2] - TRUE_POSE[:2])) < RES and abs(pose[2] - TRUE_POSE[2]) < np.radians(0.5)
    assert score > 0.95
    assert ll == pytest.approx((1 - score) * len(pts) * FLOOR)


def test_a_scan_of_another_place_scores_low(submap) -> None:
    field, grid, _ = submap
    rng = np.random.default_rng(4)
    other = rng.uniform(-3, 3, (150, 2))  # a cloud of points that matches no wall
    _, _, score = match_submap(field, grid, SIGMA, DMAX, other, TRUE_POSE, 0.5, 0.1, 0.02)
    assert score < 0.5


def test_submap_points_and_field_frames() -> None:
    nodes = np.array([[1.0, 2.0, 0.5], [2.0, 2.0, 1.0]])
    body = [np.array([[1.0, 0.0]]), np.array([[0.0, 1.0], [2.0, 0.0]])]
    pts = submap_points(nodes, nodes[0], body)
    world = np.vstack([se2_compose(n, np.r_[b, 0.0])[:2] for n, bs in zip(nodes, body) for b in bs])
    back = np.array([se2_compose(nodes[0], np.r_[p, 0.0])[:2] for p in pts])
    assert np.allclose(back, world) and np.allclose(pts[0], [1.0, 0.0])
    f, g = submap_field(pts, 0.1, 0.1, 0.3, margin_m=0.5)
    cells = g.world_to_cell(pts)
    assert np.all(f[cells[:, 0], cells[:, 1]] == 0.0) and f.min() == pytest.approx(field_floor(0.1, 0.3))
    with pytest.raises(ValueError, match="at least one"):
        submap_field(np.zeros((0, 2)), 0.1, 0.1, 0.3, 0.5)


def test_helpers() -> None:
    assert normalised_score(0.0, 10, FLOOR) == 1.0 and normalised_score(10 * FLOOR, 10, FLOOR) == 0.0
    assert candidate_submaps([0, 0], np.zeros((0, 2)), [], 5, 1, 1.0, 3).tolist() == []
    out = compose_at_scans([[0, 0, 0], [1, 1, np.pi]], [0, 1, 1], [[0, 0, 0], [0, 0, 0], [1, 0, 0]])
    assert np.allclose(out, [[0, 0, 0], [1, 1, -np.pi], [0, 1, -np.pi]])
