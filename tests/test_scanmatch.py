"""Scan matching: exact field values, kernel = reference, and a shifted known room recovered within a cell."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.geometry import se2_compose, se2_inverse
from pfslam.grid import GridSpec
from pfslam.robot import PlanarLaser
from pfslam.frontend.scanmatch import (
    field_floor,
    hit_points_body,
    likelihood_field,
    local_field,
    match_scan,
    refine_poses,
    refine_poses_reference,
    scan_log_likelihood,
    scan_log_likelihood_reference,
)

RES = 0.05
SIGMA, DMAX = 0.05, 0.3
FLOOR = field_floor(SIGMA, DMAX)
TRUE_POSE = np.array([2.3, 1.7, 0.3])


def _walls(spacing_m: float) -> np.ndarray:
    """Points on a 6 m × 4 m room with a 1 m × 0.5 m box and a short wall stub inside (no symmetry)."""
    def seg(a: tuple[float, float], b: tuple[float, float]) -> np.ndarray:
        n = int(np.ceil(np.hypot(b[0] - a[0], b[1] - a[1]) / spacing_m)) + 1
        t = np.linspace(0.0, 1.0, n)[:, None]
        return (1 - t) * np.array(a) + t * np.array(b)

    corners = [(0, 0), (6, 0), (6, 4), (0, 4), (0, 0)]
    box = [(4, 2.5), (5, 2.5), (5, 3), (4, 3), (4, 2.5)]
    segs = [seg(p, q) for p, q in zip(corners[:-1], corners[1:])] + [seg(p, q) for p, q in zip(box[:-1], box[1:])]
    segs.append(seg((1.0, 0.0), (1.0, 1.2)))
    return np.concatenate(segs)


@pytest.fixture(scope="module")
def room() -> tuple[GridSpec, np.ndarray, np.ndarray]:
    grid = GridSpec.covering(RES, [-1.0, -1.0], [7.0, 5.0])
    occ = np.zeros(grid.shape, bool)
    cells = grid.world_to_cell(_walls(0.005))
    occ[cells[:, 0], cells[:, 1]] = True
    field = likelihood_field(occ, RES, SIGMA, DMAX)
    # the scan: wall points seen from TRUE_POSE, in the body frame (spacing unrelated to the grid)
    world = _walls(0.07)
    inv = se2_inverse(TRUE_POSE)
    c, s = np.cos(inv[2]), np.sin(inv[2])
    pts = np.stack([inv[0] + c * world[:, 0] - s * world[:, 1], inv[1] + s * world[:, 0] + c * world[:, 1]], axis=-1)
    return grid, field, pts


def test_likelihood_field_exact_small_case() -> None:
    occ = np.zeros((3, 4), bool)
    occ[0, 0] = True
    f = likelihood_field(occ, resolution_m=0.5, sigma_m=0.5, max_dist_m=1.0)
    d_cells = np.hypot(*np.meshgrid(np.arange(3), np.arange(4), indexing="ij"))
    expected = -0.5 * (np.minimum(d_cells * 0.5, 1.0) / 0.5) ** 2
    assert f.dtype == np.float32
    assert np.allclose(f, expected, rtol=0.04, atol=1e-6)  # the 5 x 5 mask: distances within 2 %
    assert f[0, 0] == 0.0 and f[0, 1] == pytest.approx(-0.5) and f[0, 2] == pytest.approx(-2.0)  # exact along rows
    assert np.all(likelihood_field(np.zeros((2, 2), bool), 0.5, 0.5, 1.0) == -2.0)
    with pytest.raises(ValueError, match="positive"):
        likelihood_field(occ, 0.5, 0.0, 1.0)


def test_hit_points_body_drops_no_returns() -> None:
    pts = hit_points_body([0.05, 1.0, 80.0, np.nan, 2.0, 3.0], np.zeros(6), PlanarLaser(0.04), 0.1, 80.0,
                          max_usable_range_m=2.5)
    assert pts.tolist() == [[1.04, 0.0], [2.04, 0.0]]
    assert hit_points_body([1.0, 2.0, 3.0], np.zeros(3), PlanarLaser(), 0.1, 80.0, stride=2)[:, 0].tolist() == [1.0, 3.0]


def test_kernel_matches_reference(room: tuple[GridSpec, np.ndarray, np.ndarray]) -> None:
    grid, field, pts = room
    rng = np.random.default_rng(0)
    poses = TRUE_POSE + rng.normal(0.0, [0.3, 0.3, 0.1], size=(50, 3))
    poses[0] = [-5.0, -5.0, 0.0]  # the whole scan off the map: every point reads the floor
    fast = scan_log_likelihood(poses, pts, field, grid, FLOOR)
    ref = scan_log_likelihood_reference(poses, pts, field, grid, FLOOR)
    assert np.allclose(fast, ref, rtol=1e-12, atol=1e-9)
    assert fast[0] == pytest.approx(FLOOR * len(pts))
    assert np.argmax(scan_log_likelihood(np.vstack([poses, TRUE_POSE]), pts, field, grid, FLOOR)) == len(poses)


def test_shifted_room_is_recovered_within_a_cell(room: tuple[GridSpec, np.ndarray, np.ndarray]) -> None:
    grid, field, pts = room
    offsets = np.array([[0.15, 0.0, 0.0], [0.0, -0.12, 0.0], [0.1, 0.1, 0.05], [-0.12, 0.08, -0.06], [0.0, 0.0, 0.0]])
    start = TRUE_POSE + offsets
    refined, ll = refine_poses(start, pts, field, grid, FLOOR)
    assert np.all(np.hypot(*(refined[:, :2] - TRUE_POSE[:2]).T) < RES)
    assert np.all(np.abs(refined[:, 2] - TRUE_POSE[2]) < np.radians(0.5))
    assert np.all(ll >= scan_log_likelihood(start, pts, field, grid, FLOOR))
    assert np.allclose(ll, scan_log_likelihood(refined, pts, field, grid, FLOOR))
    again, ll2 = refine_poses(start, pts, field, grid, FLOOR)
    assert np.array_equal(again, refined) and np.array_equal(ll, ll2)  # deterministic
    ref, ll_ref = refine_poses_reference(start, pts, field, grid, FLOOR)
    assert np.allclose(ref, refined, atol=1e-12) and np.allclose(ll_ref, ll, rtol=1e-12)


def test_refine_steps_are_bounded(room: tuple[GridSpec, np.ndarray, np.ndarray]) -> None:
    grid, field, pts = room
    start = np.array([TRUE_POSE + [0.3, 0.0, 0.0]])
    one, _ = refine_poses(start, pts, field, grid, FLOOR, xy_step_m=0.05, yaw_step_rad=0.02, max_iters=1)
    moved = np.abs(one[0] - start[0])
    assert np.count_nonzero(moved > 1e-12) == 1 and moved[0] == pytest.approx(0.05)
    none, ll = refine_poses(start, pts, field, grid, FLOOR, max_iters=0)
    assert np.array_equal(none, start) and ll[0] == scan_log_likelihood(start, pts, field, grid, FLOOR)[0]
    empty, ll0 = refine_poses(start, np.zeros((0, 2)), field, grid, FLOOR)
    assert np.array_equal(empty, start) and ll0[0] == 0.0
    with pytest.raises(ValueError, match="positive"):
        refine_poses(start, pts, field, grid, FLOOR, xy_step_m=0.0)


def test_match_scan_with_a_search_window(room: tuple[GridSpec, np.ndarray, np.ndarray]) -> None:
    grid, field, pts = room
    guess = se2_compose(TRUE_POSE, [0.35, -0.3, np.radians(8.0)])
    climbed, _ = match_scan(guess, pts, field, grid, FLOOR)
    found, ll = match_scan(guess, pts, field, grid, FLOOR, search_xy_m=0.5, search_yaw_rad=np.radians(12), search_yaw_step_rad=0.02)
    assert np.hypot(*(found[:2] - TRUE_POSE[:2])) < RES and abs(found[2] - TRUE_POSE[2]) < np.radians(0.5)
    assert ll >= scan_log_likelihood(climbed[None], pts, field, grid, FLOOR)[0]


def test_local_field_is_a_window_of_the_full_field(room: tuple[GridSpec, np.ndarray, np.ndarray]) -> None:
    grid, field, pts = room
    occ = field == 0.0
    local, win = local_field(occ, grid, TRUE_POSE[:2], 2.0, SIGMA, DMAX)
    r0 = int(round((win.y_min_m - grid.y_min_m) / RES))
    c0 = int(round((win.x_min_m - grid.x_min_m) / RES))
    assert win.rows == win.cols == 81 and win.resolution_m == RES
    m = int(np.ceil(DMAX / RES)) + 1  # cells nearer the window edge may miss obstacles outside it
    assert np.array_equal(local[m:-m, m:-m], field[r0 + m : r0 + win.rows - m, c0 + m : c0 + win.cols - m])
    # the same scan scores the same on the window as on the whole map, near the pose
    near = TRUE_POSE + [[0.0, 0.0, 0.0], [0.05, -0.03, 0.01]]
    short = pts[np.hypot(pts[:, 0], pts[:, 1]) < 1.5]
    assert np.allclose(scan_log_likelihood(near, short, local, win, FLOOR), scan_log_likelihood(near, short, field, grid, FLOOR))
    clipped, w2 = local_field(occ, grid, [-0.9, -0.9], 1.0, SIGMA, DMAX)
    assert (w2.x_min_m, w2.y_min_m) == (grid.x_min_m, grid.y_min_m) and clipped.shape == (w2.rows, w2.cols)
    with pytest.raises(ValueError, match="outside the map"):
        local_field(occ, grid, [50.0, 50.0], 1.0)


def test_serial_and_parallel_kernels_agree(room: tuple[GridSpec, np.ndarray, np.ndarray]) -> None:
    from pfslam.frontend import scanmatch

    grid, field, pts = room
    rng = np.random.default_rng(1)
    start = TRUE_POSE + rng.normal(0.0, [0.1, 0.1, 0.03], size=(scanmatch.PARALLEL_MIN_POSES + 1, 3))
    many, ll_many = refine_poses(start, pts, field, grid, FLOOR)  # parallel
    few = np.array([refine_poses(p[None], pts, field, grid, FLOOR)[0][0] for p in start[:3]])  # serial
    assert np.array_equal(many[:3], few)
    assert np.array_equal(scan_log_likelihood(start, pts, field, grid, FLOOR)[:3], scan_log_likelihood(start[:3], pts, field, grid, FLOOR))
