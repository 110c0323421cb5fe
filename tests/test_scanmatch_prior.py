"""The motion prior of match_scan: off is the plain match, a strong prior holds the guess, a weak one lets go."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.geometry import se2_compose, se2_inverse
from pfslam.grid import GridSpec
from pfslam.frontend.scanmatch import field_floor, likelihood_field, match_scan

RES, SIGMA, DMAX = 0.05, 0.05, 0.3
FLOOR = field_floor(SIGMA, DMAX)
TRUE_POSE = np.array([2.3, 1.7, 0.3])


@pytest.fixture(scope="module")
def room():
    def seg(a, b, step):
        n = int(np.ceil(np.hypot(b[0] - a[0], b[1] - a[1]) / step)) + 1
        t = np.linspace(0.0, 1.0, n)[:, None]
        return (1 - t) * np.array(a, float) + t * np.array(b, float)

    corners = [(0, 0), (6, 0), (6, 4), (0, 4), (0, 0)]

    def walls(step):
        return np.concatenate([seg(p, q, step) for p, q in zip(corners[:-1], corners[1:])] + [seg((1, 0), (1, 1.2), step)])

    grid = GridSpec.covering(RES, [-1.0, -1.0], [7.0, 5.0])
    occ = np.zeros(grid.shape, bool)
    c = grid.world_to_cell(walls(0.005))
    occ[c[:, 0], c[:, 1]] = True
    inv = se2_inverse(TRUE_POSE)
    w = walls(0.07)
    ca, sa = np.cos(inv[2]), np.sin(inv[2])
    pts = np.stack([inv[0] + ca * w[:, 0] - sa * w[:, 1], inv[1] + sa * w[:, 0] + ca * w[:, 1]], axis=-1)
    return likelihood_field(occ, RES, SIGMA, DMAX), grid, pts


def test_a_strong_prior_holds_the_guess_and_a_weak_one_lets_go(room) -> None:
    field, grid, pts = room
    guess = se2_compose(TRUE_POSE, [0.2, -0.15, 0.04])
    plain, ll_plain = match_scan(guess, pts, field, grid, FLOOR, 0.3, 0.1, 0.05, 0.01)
    weak, ll_weak = match_scan(guess, pts, field, grid, FLOOR, 0.3, 0.1, 0.05, 0.01, prior_xy_m=10.0, prior_yaw_rad=10.0)
    strong, ll_strong = match_scan(guess, pts, field, grid, FLOOR, 0.3, 0.1, 0.05, 0.01, prior_xy_m=1e-4, prior_yaw_rad=1e-4)
    assert np.hypot(*(plain[:2] - TRUE_POSE[:2])) < RES
    assert np.allclose(weak, plain, atol=0.01) and ll_weak == pytest.approx(ll_plain, rel=0.01)
    assert np.allclose(strong, guess, atol=1e-3) and ll_strong < ll_plain
    # the returned log-likelihood is the scan's alone, without the prior
    from pfslam.frontend.scanmatch import scan_log_likelihood

    assert ll_strong == pytest.approx(scan_log_likelihood(strong[None], pts, field, grid, FLOOR)[0])


def test_a_prior_on_one_axis_only_and_bad_values(room) -> None:
    field, grid, pts = room
    guess = se2_compose(TRUE_POSE, [0.1, 0.1, 0.03])
    held, _ = match_scan(guess, pts, field, grid, FLOOR, prior_yaw_rad=1e-5)  # yaw held, translation free
    assert abs(held[2] - guess[2]) < 1e-3 and np.hypot(*(held[:2] - guess[:2])) > 0.02
    with pytest.raises(ValueError, match="prior_xy_m"):
        match_scan(guess, pts, field, grid, FLOOR, prior_xy_m=0.0)
