"""The RBPF on per-particle tiled maps (pfslam.rbpf): configs, the sensor model's points, gating,
ancestry, and whole runs on a small synthetic room and a short Freiburg prefix."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pfslam.sim.room import synthetic_log
from pfslam.geometry import se2_compose
from pfslam.rbpf import (ProposalConfig, Rbpf, RbpfConfig, SensorModelConfig, decorrelated_points,
                         robust_motion_log_prior, run_log)


@pytest.fixture(scope="module")
def room():
    return synthetic_log(scans=240, seed=0, beams=361)


def _ate(pose: np.ndarray, true: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((pose[:, :2] - true[:, :2]) ** 2, axis=1))))


@pytest.mark.parametrize(
    ("cls", "kwargs"),
    [
        (SensorModelConfig, {"sigma_m": 0.0}),
        (SensorModelConfig, {"correlation_m": -1.0}),
        (ProposalConfig, {"mode": "temperature"}),
        (ProposalConfig, {"climb_xy_step_m": 0.0}),
        (ProposalConfig, {"odometry_outlier_rate": 0.0}),
        (RbpfConfig, {"min_hit_ratio": 0.0}),
        (RbpfConfig, {"particles": 0}),
        (RbpfConfig, {"resample_threshold": 1.5}),
        (RbpfConfig, {"tile_cells": 48}),
        (RbpfConfig, {"resampler": "wheel"}),
    ],
)
def test_configs_validate_themselves(cls, kwargs) -> None:
    with pytest.raises(ValueError):
        cls(**kwargs)


def test_configs_are_small() -> None:
    from dataclasses import fields

    for cls in (SensorModelConfig, ProposalConfig, RbpfConfig):
        assert len(fields(cls)) <= 20


def test_decorrelated_points_keep_one_per_box_in_beam_order() -> None:
    a = np.linspace(0, np.pi / 2, 91)
    pts = np.c_[2 * np.cos(a), 2 * np.sin(a)]  # a quarter circle of radius 2 m, ~3.5 cm apart
    out = decorrelated_points(pts, 0.3)
    assert 8 <= len(out) <= 25
    rows = [int(np.flatnonzero((pts == q).all(axis=1))[0]) for q in out]
    assert rows == sorted(rows) and rows[0] == 0  # a subset, in beam order, the first point kept
    keys = np.floor(out / 0.3)
    assert len(np.unique(keys, axis=0)) == len(out)
    assert np.array_equal(decorrelated_points(pts, 0.0), pts)


def test_gating_ancestry_and_the_first_map(room) -> None:
    log, _ = room
    cfg = RbpfConfig(particles=4, update_travel_m=0.3, update_turn_rad=0.15, refine_final=False)
    res = run_log(log.slice(0, 120), cfg, seed=0)
    inc = log.odom_increment_body()
    moved, want = np.zeros(3), []
    for k in range(1, 120):
        moved = se2_compose(moved, inc[k])
        if math.hypot(moved[0], moved[1]) >= 0.3 or abs(moved[2]) >= 0.15:
            want.append(k)
            moved = np.zeros(3)
    assert res.update_scans.tolist() == want
    f = res.filter
    assert f is not None and f.n_updates == len(want) + 1
    path = f.best_path()
    assert path.shape == (f.n_updates, 3) and np.array_equal(path[0], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(path[-1], f.poses[f.best])
    np.testing.assert_allclose(res.pose[want], path[1:], atol=1e-12)
    assert len(res.neff) == len(want) and (res.neff >= 1 - 1e-9).all() and (res.neff <= 4 + 1e-9).all()
    hits, spec = f.map("hits")
    assert hits.sum() > 0 and spec.resolution_m == cfg.resolution_m


@pytest.mark.parametrize("mode", ["optimum", "gaussian"])
def test_the_rbpf_tracks_a_drifting_room(room, mode) -> None:
    log, true = room
    dr = log.odom_pose - log.odom_pose[0]
    cfg = RbpfConfig(particles=8, proposal=ProposalConfig(mode=mode))
    res = run_log(log, cfg, seed=1)
    assert _ate(dr, true) > 0.1
    assert _ate(res.pose, true) < 0.03
    assert res.pose.shape == (len(log), 3)
    assert res.stats.tiles_live > 0 and res.stats.bytes_per_particle > 0


def test_the_final_refinement_moves_poses_a_little_and_not_the_wrong_way(room) -> None:
    log, true = room
    raw = run_log(log, RbpfConfig(particles=8, refine_final=False), seed=1)
    ref = run_log(log, RbpfConfig(particles=8), seed=1)
    assert np.array_equal(raw.neff, ref.neff)  # the filter itself is the same; only the output moves
    assert ref.filter is not None and ref.timings["refine_s"] > 0
    step = np.hypot(*(ref.pose[:, :2] - raw.pose[:, :2]).T)
    assert 0 < step.max() < 0.2 and np.median(step) < 0.02  # within the climb's reach, mostly millimetres
    assert _ate(ref.pose, true) <= _ate(raw.pose, true) + 1e-3
    with pytest.raises(ValueError, match="poses for"):
        ref.filter.refine_path(ref.pose[:-1])
    with pytest.raises(ValueError, match="refine_final"):
        assert raw.filter is not None
        raw.filter.refine_path(raw.pose)


def test_seeds_are_deterministic(room) -> None:
    log, _ = room
    log = log.slice(0, 80)
    a = run_log(log, RbpfConfig(particles=5), seed=0)
    b = run_log(log, RbpfConfig(particles=5), seed=0)
    assert np.array_equal(a.pose, b.pose) and np.array_equal(a.neff, b.neff)


def test_one_dominant_particle_is_what_resampling_keeps() -> None:
    f = Rbpf(RbpfConfig(particles=3, trace_misses=True), np.random.default_rng(0))
    wall = np.c_[np.full(41, 2.0), np.linspace(-2, 2, 41)]
    f.update(wall, np.zeros(2), np.zeros(3))
    step = f.update(wall, np.zeros(2), np.array([0.3, 0.0, 0.0]))
    assert step.updated and step.neff is not None and 1.0 <= step.neff <= 3.0
    np.testing.assert_allclose(step.pose, f.pose())
    misses, _ = f.map("misses")
    assert misses.sum() > 0  # trace_misses writes free space


@pytest.mark.realdata
def test_mit_csail_prefix(freiburg_dir: Path) -> None:
    from pfslam.eval.benchmark import load_log
    from pfslam.eval.metrics import read_relations, relation_errors

    log = load_log(freiburg_dir / "mit-csail.orig.bag").slice(0, 300)
    res = run_log(log, RbpfConfig(particles=5), seed=0)
    err = relation_errors(log.stamps_s, res.pose, read_relations(freiburg_dir / "mit-csail.relations")).summary()
    assert err["relations_used"] > 50
    assert err["relations_trans_mean_m"] < 0.08  # odometry alone: 1.68 m over the whole log


def test_motion_log_prior_wraps_the_yaw_and_pins_zero_sigma() -> None:
    from pfslam.rbpf import motion_log_prior

    e = np.array([[0.0, 0.0, 2 * np.pi - 0.01], [0.2, -0.1, 0.0]])
    np.testing.assert_allclose(motion_log_prior(e, [0.1, 0.1, 0.01]), [-0.5, -2.5], atol=1e-9)
    assert motion_log_prior([[1e-3, 0.0, 0.0]], [0.0, 0.1, 0.1])[0] < -1e10  # a zero sigma pins its axis
    assert motion_log_prior(np.zeros((2, 4, 3)), [0.1, 0.1, 0.1]).shape == (2, 4)


def test_the_window_takes_the_posterior_mode_not_the_likelihood_mode() -> None:
    # posts every 0.5 m along a corridor wall, mapped from -2 to 3 m and one at 3.35 m; the second scan
    # sees them from -1.5 to 3.5 m: at the true pose its post at 3.5 m is 0.15 m from the nearest (a
    # loss of 4.5), one period (0.5 m) back every post fits. The likelihood alone takes the jump; the
    # odometry (0.25 m, sigma ~ 0.05 m) rules it out: the prior's cap (~11) exceeds the gain.
    def posts(xs: np.ndarray) -> np.ndarray:
        return np.concatenate([np.c_[np.full(5, x), 1.0 + np.linspace(-0.04, 0.04, 5)] for x in xs])

    def second_pose(cfg: RbpfConfig) -> float:
        f = Rbpf(cfg, np.random.default_rng(0))
        f.update(posts(np.r_[np.arange(-2.0, 3.01, 0.5), 3.35]), np.zeros(2), np.zeros(3))
        step = f.update(posts(np.arange(-1.5, 3.51, 0.5)) - [0.25, 0.0], np.zeros(2), np.array([0.25, 0.0, 0.0]))
        assert step.updated
        return float(step.pose[0])

    pc = ProposalConfig(search_xy_m=0.5, search_yaw_rad=0.0, climb_max_iters=0)
    assert abs(second_pose(RbpfConfig(particles=1, proposal=pc)) - 0.25) < 0.06  # not -0.25
    # a near-certain outlier rate flattens the prior: the likelihood's jump
    pc = ProposalConfig(search_xy_m=0.5, search_yaw_rad=0.0, climb_max_iters=0, odometry_outlier_rate=0.999999)
    assert abs(second_pose(RbpfConfig(particles=1, proposal=pc)) + 0.25) < 0.06


def test_an_optimum_on_the_windows_edge_is_searched_again_around_it() -> None:
    # a room's corner, then the same walls seen from 0.95 m on while the odometry says 0.25 m (a slip): a
    # window of ±0.3 m stops on its edge at 0.55 m; searched again around each optimum on the edge it
    # reaches 0.85 m (edge again), then 0.95 m (inside: no further search)
    walls = [np.c_[np.full(41, 2.0), np.linspace(-2, 2, 41)], np.c_[np.linspace(-2, 2, 41), np.full(41, 2.0)],
             np.c_[np.linspace(-2, 2, 41), np.full(41, -2.0)]]
    scan = np.concatenate(walls)

    def second(recentres: int) -> tuple[float, int]:
        pc = ProposalConfig(search_xy_m=0.3, search_yaw_rad=0.04, climb_max_iters=0, window_recentres=recentres)
        f = Rbpf(RbpfConfig(particles=1, proposal=pc), np.random.default_rng(0))
        f.update(scan, np.zeros(2), np.zeros(3))
        step = f.update(scan - [0.95, 0.0], np.zeros(2), np.array([0.25, 0.0, 0.0]))
        assert step.updated
        return float(step.pose[0]), f.summary()["recentred"]

    assert second(0) == pytest.approx((0.55, 0))  # the prediction (0.25) + the window's edge (0.3)
    assert second(1) == pytest.approx((0.85, 1))
    assert second(2) == pytest.approx((0.95, 2))
    assert second(4) == pytest.approx((0.95, 2))


def test_with_min_fit_ratio_the_window_reaches_further_only_for_a_scan_that_fits_nowhere_in_it() -> None:
    # the corner of the test above: at the window's edge (0.55 m) the two side walls fit, the far wall
    # (41 of 123 points) is 0.4 m off; the window is searched again only while the edge's pose fits under
    # min_fit_ratio
    walls = [np.c_[np.full(41, 2.0), np.linspace(-2, 2, 41)], np.c_[np.linspace(-2, 2, 41), np.full(41, 2.0)],
             np.c_[np.linspace(-2, 2, 41), np.full(41, -2.0)]]
    scan = np.concatenate(walls)

    def second(min_fit_ratio: float) -> tuple[float, int]:
        pc = ProposalConfig(search_xy_m=0.3, search_yaw_rad=0.04, climb_max_iters=0, window_recentres=2)
        cfg = RbpfConfig(particles=1, proposal=pc, min_hit_ratio=0.3, min_fit_ratio=min_fit_ratio, max_skips=0)
        f = Rbpf(cfg, np.random.default_rng(0))
        f.update(scan, np.zeros(2), np.zeros(3))
        step = f.update(scan - [0.95, 0.0], np.zeros(2), np.array([0.25, 0.0, 0.0]))
        assert step.updated
        return float(step.pose[0]), f.summary()["recentred"]

    assert second(0.5) == pytest.approx((0.55, 0))  # two thirds of the points fit at the edge: taken there
    assert second(0.9) == pytest.approx((0.95, 2))  # under 0.9 at 0.55 and 0.85 m: on to the walls


def test_a_scan_that_fits_nowhere_is_taken_without_weighing_the_particles_when_asked() -> None:
    # the corner of the tests above, moved 0.95 m with a window of 0.3 m and no climb: no pose fits two
    # thirds of the points, max_skips 0 takes the update all the same
    walls = [np.c_[np.full(41, 2.0), np.linspace(-2, 2, 41)], np.c_[np.linspace(-2, 2, 41), np.full(41, 2.0)],
             np.c_[np.linspace(-2, 2, 41), np.full(41, -2.0)]]
    scan = np.concatenate(walls)

    def second(weigh: bool, min_fit_ratio: float | None) -> tuple[np.ndarray, int]:
        cfg = RbpfConfig(particles=8, proposal=ProposalConfig(search_xy_m=0.3, search_yaw_rad=0.04, climb_max_iters=0),
                         sensor=SensorModelConfig(weigh_unfit=weigh), min_hit_ratio=0.3,
                         min_fit_ratio=min_fit_ratio, max_skips=0, resample_threshold=0.0)
        f = Rbpf(cfg, np.random.default_rng(0))
        f.update(scan, np.zeros(2), np.zeros(3))
        step = f.update(scan - [0.95, 0.0], np.zeros(2), np.array([0.25, 0.0, 0.0]))
        assert step.updated
        return f.log_w.copy(), f.summary()["unweighed"]

    uniform = np.full(8, -np.log(8))
    weighed, n = second(True, 0.9)
    assert n == 0 and np.ptp(weighed) > 1.0  # the particles' noisy starts score apart
    lw, n = second(False, 0.9)
    assert n == 1 and lw == pytest.approx(uniform)
    lw, n = second(False, 0.5)  # two thirds fit at the window's edge: an ordinary update, weighed
    assert n == 0 and np.ptp(lw) > 1.0
    lw, n = second(False, None)  # without the gate every scan is weighed
    assert n == 0 and np.ptp(lw) > 1.0


def test_tiles_count_their_copies_and_fresh_allocations() -> None:
    from pfslam.maps import TiledMaps

    for parallel, copies in ((False, 1), (True, 2)):
        maps = TiledMaps(2, resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.2, half_width_m=1.0,
                         parallel_writes=parallel)
        pt = [[0.35, 0.35]]
        maps.write(np.zeros((2, 3)), [0.05, 0.05], pt, pt)  # one fresh tile each
        st = maps.stats()
        assert (st.tiles_fresh, st.tiles_copied) == (2, 0)
        maps.resample(np.array([1, 1]))  # both hold map 1's tile
        # one after the other, map 0 detaches a copy and map 1 then writes in place; written at once, each
        # copies it and the source is freed: the same tiles live in the end
        maps.write(np.zeros((2, 3)), [0.05, 0.05], pt, pt)
        st = maps.stats()
        assert (st.tiles_fresh, st.tiles_copied, st.tiles_live, st.tiles_shared) == (2, copies, 2, 0)


def test_known_points_are_where_beams_went_and_skip_unknown_needs_the_misses() -> None:
    from pfslam.maps import TiledMaps

    maps = TiledMaps(1, resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.2, half_width_m=2.0)
    maps.write(np.zeros((1, 3)), [0.0, 0.0], [[1.05, 0.05]], [[1.05, 0.05]])  # one beam along +x, hit at 1.05 m
    # on the beam, next to its hit, one cell off the beam (the 3 x 3 margin), two cells off, behind the robot
    pts = [[0.55, 0.05], [1.15, 0.05], [0.55, 0.15], [0.55, 0.35], [-0.55, 0.05]]
    assert maps.known([0.0, 0.0, 0.0], pts, 0).tolist() == [True, True, True, False, False]
    assert maps.known([0.0, 0.0, np.pi], pts, 0).tolist() == [False, False, False, False, True]  # turned round
    # without the margin only the cells a beam reached: on the beam and the hit itself (skip_unknown's rule)
    assert maps.known([0.0, 0.0, 0.0], [*pts, [1.05, 0.05]], 0, margin_cells=0).tolist() == [True, False, False, False, False, True]
    with pytest.raises(ValueError, match="margin_cells"):
        maps.probe([0.0, 0.0, 0.0], pts, 0, margin_cells=-1)
    known, field = maps.probe([0.0, 0.0, 0.0], pts, 0)  # one pass gives both, and the field in each point's cell
    assert known.tolist() == [True, True, True, False, False]
    assert field[1] == pytest.approx(-0.5 * (0.1 / 0.1) ** 2)  # one cell (0.1 m) from the hit, sigma 0.1 m
    assert field[0] == field[4] == maps.floor  # far from the hit, and where nothing was seen
    with pytest.raises(ValueError, match="trace_misses"):
        RbpfConfig(sensor=SensorModelConfig(skip_unknown=True))
    RbpfConfig(trace_misses=True, sensor=SensorModelConfig(skip_unknown=True))
    with pytest.raises(ValueError, match="unknown_by_height needs sensor.skip_unknown"):
        RbpfConfig(trace_misses=True, sensor=SensorModelConfig(unknown_by_height=True))


@pytest.mark.parametrize("stale_search_yaw_rad", [0.0, 1.05])
def test_a_scan_that_fits_no_pose_in_the_window_is_skipped_and_the_odometry_adds_up(stale_search_yaw_rad: float) -> None:
    # a room's corner seen from inside, then the same corner 45° off (a stale scan): skipped, not written,
    # whether by the fraction alone or by comparison with the poses out to ±60° (where the stale scan fits)
    walls = [np.c_[np.full(41, 2.0), np.linspace(-2, 2, 41)], np.c_[np.linspace(-2, 2, 41), np.full(41, 2.0)],
             np.c_[np.linspace(-2, 2, 41), np.full(41, -2.0)]]
    scan = np.concatenate(walls)
    c, s = math.cos(math.radians(45)), math.sin(math.radians(45))
    stale = scan @ np.array([[c, s], [-s, c]])
    cfg = RbpfConfig(particles=4, trace_misses=True, min_fit_ratio=0.5, max_skips=2,
                     stale_search_yaw_rad=stale_search_yaw_rad, proposal=ProposalConfig(climb_box=True))
    f = Rbpf(cfg, np.random.default_rng(0))
    assert f.update(scan, np.zeros(2), np.zeros(3)).updated
    step = f.update(stale, np.zeros(2), np.array([0.3, 0.0, 0.0]))
    assert not step.updated and f.skipped == [1] and f.summary()["skipped"] == 1
    np.testing.assert_allclose(f.pose(), [0.3, 0.0, 0.0])  # the odometry since the last update is kept
    moved_back = scan + np.array([-0.3, 0.0])  # the same walls seen from 0.3 m on
    assert f.update(moved_back, np.zeros(2), np.zeros(3)).updated  # fits: taken, with the motion added up
    assert abs(f.pose()[0] - 0.3) < 0.05
    g = Rbpf(cfg, np.random.default_rng(0))  # at most max_skips in a row
    g.update(scan, np.zeros(2), np.zeros(3))
    steps = [g.update(stale, np.zeros(2), np.array([0.3, 0.0, 0.0])).updated for _ in range(3)]
    assert steps == [False, False, True]
    with pytest.raises(ValueError, match="needs the misses"):
        RbpfConfig(min_fit_ratio=0.5)


def test_by_comparison_a_scan_that_fits_badly_everywhere_is_taken_not_skipped() -> None:
    # the room's corner, then a scan that fits no pose near or far (scattered points: a crowd, clutter):
    # the absolute rule skips it, the comparison takes it, as nothing fits better anywhere
    walls = [np.c_[np.full(41, 2.0), np.linspace(-2, 2, 41)], np.c_[np.linspace(-2, 2, 41), np.full(41, 2.0)],
             np.c_[np.linspace(-2, 2, 41), np.full(41, -2.0)]]
    scan = np.concatenate(walls)
    rng = np.random.default_rng(3)
    clutter = np.c_[rng.uniform(-1.9, 1.9, 120), rng.uniform(-1.9, 1.9, 120)]
    taken = {}
    for yaw in (0.0, 1.05):
        cfg = RbpfConfig(particles=4, trace_misses=True, min_fit_ratio=0.5, stale_search_yaw_rad=yaw,
                         proposal=ProposalConfig(climb_box=True))
        f = Rbpf(cfg, np.random.default_rng(0))
        f.update(scan, np.zeros(2), np.zeros(3))
        taken[yaw] = f.update(clutter, np.zeros(2), np.array([0.3, 0.0, 0.0])).updated
    assert taken == {0.0: False, 1.05: True}
    with pytest.raises(ValueError, match="stale_fit_gain"):
        RbpfConfig(stale_fit_gain=0.5)


@pytest.mark.realdata
@pytest.mark.slow
def test_the_profile_closes_intel_through_its_stale_scans(freiburg_dir: Path) -> None:
    # seed 1 broke (0.715 m) before the skipping of unfit scans (min_fit_ratio), at scans 9303-9305
    from pfslam.eval.benchmark import load_log
    from pfslam.eval.metrics import read_relations, relation_errors
    from pfslam.profiles import PROFILES
    from pfslam.slam import rbpf_config

    log = load_log(freiburg_dir / "intel.orig.bag")
    res = run_log(log, rbpf_config(PROFILES["rbpf"]), seed=1, odom_time_offset_s="auto")
    err = relation_errors(log.stamps_s, res.pose, read_relations(freiburg_dir / "intel.relations")).summary()
    assert err["relations_used"] == 2984
    assert err["relations_trans_mean_m"] < 0.035  # measured 0.0287; GMapping here 0.057, LaMa 0.046
    assert res.filter is not None and 0 < len(res.filter.skipped) < 100


def test_the_miss_margin_is_a_multiple_of_sigma_in_whole_cells() -> None:
    def cells(k: float, sigma: float) -> int:
        return Rbpf(RbpfConfig(particles=1, resolution_m=0.05, trace_misses=True,
                               sensor=SensorModelConfig(sigma_m=sigma, miss_margin_sigmas=k)), np.random.default_rng(0)).maps.miss_margin_cells
    assert (cells(1.0, 0.05), cells(2.0, 0.05), cells(0.5, 0.05), cells(0.0, 0.05), cells(2.0, 0.06)) == (1, 2, 1, 0, 3)
    with pytest.raises(ValueError):
        SensorModelConfig(miss_margin_sigmas=-1.0)


def test_with_weigh_prior_a_particle_pays_for_the_distance_its_proposal_moved_it() -> None:
    # the corner of the tests above, seen again after an odometry step of 0.25 m that was right; particle 1
    # is put 0.15 m off beforehand, and the climb takes both particles onto the walls. Weighed by the
    # likelihood at the optimum alone, the two weigh the same; weighed by the proposal's normaliser at
    # its peak (likelihood × motion prior), particle 1 pays for the ~0.12 m more that it moved (σ 0.045 m),
    # what the robust prior says, under its cap
    walls = [np.c_[np.full(41, 2.0), np.linspace(-2, 2, 41)], np.c_[np.linspace(-2, 2, 41), np.full(41, 2.0)],
             np.c_[np.linspace(-2, 2, 41), np.full(41, -2.0)]]
    scan = np.concatenate(walls)

    def second(weigh_prior: bool) -> tuple[np.ndarray, np.ndarray]:
        pc = ProposalConfig(search_xy_m=0.0, search_yaw_rad=0.0, noise_xy_m=0.02, noise_per_motion=0.1)
        cfg = RbpfConfig(particles=2, proposal=pc, sensor=SensorModelConfig(weigh_prior=weigh_prior), resample_threshold=0.0)
        f = Rbpf(cfg, np.random.default_rng(1))
        f.update(scan, np.zeros(2), np.zeros(3))
        f.poses = f.poses + np.array([[0.0, 0.0, 0.0], [0.15, 0.0, 0.0]])
        step = f.update(scan - [0.25, 0.0], np.zeros(2), np.array([0.25, 0.0, 0.0]))
        assert step.updated
        return f.poses.copy(), f.log_w.copy()

    poses, lw = second(False)
    assert poses[:, 0] == pytest.approx([0.25, 0.25], abs=0.04)  # both on the walls (a 0.05 m grid)
    assert abs(poses[0, 0] - poses[1, 0]) < 0.01
    assert abs(lw[0] - lw[1]) < 0.5
    poses_p, lw_p = second(True)
    assert poses_p == pytest.approx(poses)  # the same proposal: only the weights differ
    pred = np.array([[0.25, 0.0, 0.0], [0.40, 0.0, 0.0]])
    sig = np.array([0.02 + 0.1 * 0.25, 0.02 + 0.1 * 0.25, 0.01])
    _, volume = ProposalConfig(search_xy_m=0.0, search_yaw_rad=0.0).window()
    prior = robust_motion_log_prior(poses_p - pred, sig, 0.01, volume)
    assert lw_p[0] - lw_p[1] == pytest.approx(lw[0] - lw[1] + prior[0] - prior[1], abs=1e-6)
    assert lw_p[0] - lw_p[1] > 2.5
