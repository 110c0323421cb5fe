"""Pose graph: analytic Jacobians, exact recovery, a known loop correction, and false closures."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.geometry import se2_compose, se2_relative
from pfslam.backend.posegraph import edge_errors, edge_jacobians, optimize, robust_weights


def _square(side_nodes: int = 5, step_m: float = 1.0) -> np.ndarray:
    """Poses around a square, turning 90° at each corner (4·side_nodes nodes)."""
    poses = [np.zeros(3)]
    for k in range(4 * side_nodes - 1):
        turn = np.pi / 2 if (k + 1) % side_nodes == 0 else 0.0
        poses.append(se2_compose(poses[-1], [step_m, 0.0, 0.0]) if turn == 0 else se2_compose(poses[-1], [step_m, 0.0, turn]))
    return np.array(poses)


def test_jacobians_match_finite_differences() -> None:
    rng = np.random.default_rng(1)
    p = rng.normal(0, 2, (6, 3))
    i, j = np.array([0, 1, 2, 4, 5]), np.array([1, 3, 5, 0, 2])
    z = rng.normal(0, 1, (5, 3))
    A, B = edge_jacobians(p, i, j, z)
    h = 1e-6
    for m in range(5):
        for a in range(3):
            for node, J in ((i[m], A), (j[m], B)):
                dp = p.copy(); dp[node, a] += h
                dm = p.copy(); dm[node, a] -= h
                num = (edge_errors(dp, i[m:m + 1], j[m:m + 1], z[m:m + 1]) - edge_errors(dm, i[m:m + 1], j[m:m + 1], z[m:m + 1]))[0] / (2 * h)
                assert np.allclose(num, J[m, :, a], atol=1e-6)


def test_consistent_edges_give_back_the_exact_poses() -> None:
    rng = np.random.default_rng(0)
    true = np.cumsum(rng.normal(0, [0.5, 0.5, 0.3], (30, 3)), axis=0)
    true[0] = 0.0
    i = np.concatenate([np.arange(29), rng.integers(0, 30, 20)])
    j = np.concatenate([np.arange(1, 30), rng.integers(0, 30, 20)])
    keep = i != j
    i, j = i[keep], j[keep]
    z = se2_relative(true[i], true[j])
    start = true + rng.normal(0, [0.2, 0.2, 0.1], true.shape)
    start[0] = true[0]
    sol = optimize(start, i, j, z, [10.0, 10.0, 50.0])
    assert np.allclose(sol.poses[:, :2], true[:, :2], atol=1e-9)
    assert np.allclose(np.angle(np.exp(1j * (sol.poses[:, 2] - true[:, 2]))), 0.0, atol=1e-9)
    assert sol.cost < 1e-15 < sol.cost_start and sol.iterations >= 1


def test_a_translation_drift_around_a_loop_is_spread_in_proportion_to_the_variances() -> None:
    # Out and back along x without turning: every error lies along x, so the problem is linear and its
    # answer known. N odometry edges of variance v_o each measure d too much in x; a loop edge of
    # variance v_l says node N is back at node 0. The loop error N·d splits in proportion to the variances.
    n, d, v_o, v_l = 8, 0.05, 0.01**2, 0.02**2
    true = np.zeros((n + 1, 3))
    true[:, 0] = [0, 1, 2, 3, 4, 3, 2, 1, 0]
    i = np.r_[np.arange(n), n]
    j = np.r_[np.arange(1, n + 1), 0]
    z = se2_relative(true[i], true[j])
    z[:n, 0] += d
    info = np.array([[1 / v_o, 1 / v_o, 1 / v_o]] * n + [[1 / v_l, 1 / v_l, 1 / v_l]])
    dead = np.zeros_like(true)
    for k in range(n):
        dead[k + 1] = se2_compose(dead[k], z[k])
    sol = optimize(dead, i, j, z, info, kernel="none")
    back = n * d * n * v_o / (n * v_o + v_l)  # what the n odometry edges give back in total, back / n each
    want = true.copy()
    want[:, 0] += np.arange(n + 1) * (d - back / n)
    assert np.allclose(sol.poses, want, atol=1e-12)
    assert dead[n, 0] == pytest.approx(n * d) and sol.poses[n, 0] == pytest.approx(n * d * v_l / (n * v_o + v_l))


def test_a_square_with_a_yaw_drift_closes() -> None:
    true = _square()
    n = len(true)
    i = np.r_[np.arange(n - 1), n - 1]
    j = np.r_[np.arange(1, n), 0]
    z = se2_relative(true[i], true[j])
    z[: n - 1, 2] += 0.01  # a yaw bias on every odometry edge
    dead = np.zeros_like(true)
    for k in range(n - 1):
        dead[k + 1] = se2_compose(dead[k], z[k])
    info = np.array([[400.0, 400.0, 1e4]] * (n - 1) + [[1e4, 1e4, 1e5]])
    sol = optimize(dead, i, j, z, info, kernel="none")
    before = np.hypot(*(dead[:, :2] - true[:, :2]).T).max()
    after = np.hypot(*(sol.poses[:, :2] - true[:, :2]).T).max()
    assert before > 0.5 and after < 0.1 * before
    assert np.allclose(se2_relative(sol.poses[-1], sol.poses[0]), z[-1], atol=0.01)


def test_a_false_closure_is_down_weighted_by_the_robust_kernel() -> None:
    true = _square()
    n = len(true)
    rng = np.random.default_rng(2)
    odo_i, odo_j = np.arange(n - 1), np.arange(1, n)
    z_odo = se2_relative(true[odo_i], true[odo_j]) + rng.normal(0, [0.01, 0.01, 0.002], (n - 1, 3))
    good_i, good_j = np.array([n - 1, n - 2, 10]), np.array([0, 1, 0])
    z_good = se2_relative(true[good_i], true[good_j])
    z_bad = se2_relative(true[12], true[2]) + np.array([1.5, -1.0, 0.3])  # wrong by 1.8 m
    i = np.r_[odo_i, good_i, 12]
    j = np.r_[odo_j, good_j, 2]
    z = np.vstack([z_odo, z_good, z_bad])
    info = np.array([[1e4, 1e4, 2.5e5]] * (n - 1) + [[400.0, 400.0, 1e4]] * 4)
    loop = np.r_[np.zeros(n - 1, bool), np.ones(4, bool)]
    start = np.zeros_like(true)
    for k in range(n - 1):
        start[k + 1] = se2_compose(start[k], z_odo[k])
    plain = optimize(start, i, j, z, info, robust=loop, kernel="none")
    robust = optimize(start, i, j, z, info, robust=loop, kernel="cauchy", scale=1.0)

    def err(p: np.ndarray) -> float:
        return float(np.hypot(*(p[:, :2] - true[:, :2]).T).max())

    assert err(plain.poses) > 0.3  # the false closure bends the square
    assert err(robust.poses) < 0.05
    assert robust.weights[-1] < 1e-3 < 0.3 < robust.weights[-4:-1].min()
    assert robust.mahalanobis[-1] > 20 > 3 > robust.mahalanobis[-4:-1].max()


def test_robust_weights_and_errors() -> None:
    assert robust_weights([1.0, 3.0], "none", 1.0).tolist() == [1.0, 1.0]
    with pytest.raises(ValueError, match="kernel"):
        robust_weights([1.0], "tukey", 1.0)
    with pytest.raises(ValueError, match="fixed"):
        optimize(np.zeros((2, 3)), [0], [1], [[1, 0, 0]], [1, 1, 1], fixed=[])
    with pytest.raises(ValueError, match="indices"):
        optimize(np.zeros((2, 3)), [0], [2], [[1, 0, 0]], [1, 1, 1])
    with pytest.raises(ValueError, match="info"):
        optimize(np.zeros((2, 3)), [0], [1], [[1, 0, 0]], [1, 1])
