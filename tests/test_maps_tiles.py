"""Per-particle maps on copy-on-write tiles (pfslam.maps.tiles): exact small cases, COW semantics, growth."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.frontend.hitmiss import HitCounts, HitMissCounts, trace_misses
from pfslam.maps.tiles import TiledMaps, splat_offsets
from pfslam.frontend.scanmatch import scan_log_likelihood


def exact_field(hits: np.ndarray, resolution_m: float, sigma_m: float, max_dist_m: float) -> np.ndarray:
    """Brute force: −½ (min(d, d_max)/σ)², d the Euclidean distance between cell centres to the nearest hit."""
    floor = -0.5 * (max_dist_m / sigma_m) ** 2
    occ = np.argwhere(hits > 0)
    out = np.full(hits.shape, floor)
    if len(occ) == 0:
        return out
    r, c = np.indices(hits.shape)
    d = np.full(hits.shape, np.inf)
    for rr, cc in occ:
        d = np.minimum(d, np.hypot(r - rr, c - cc) * resolution_m)
    near = d < max_dist_m
    out[near] = -0.5 * (d[near] / sigma_m) ** 2
    return out


def check_refcounts(m: TiledMaps) -> None:
    high = int(m._state[1])
    counts = np.bincount(m.tables[m.tables >= 0], minlength=high)
    assert np.array_equal(m.refcount[:high], counts)
    n_free = int(m._state[0])
    assert sorted(m.free[:n_free].tolist()) == np.flatnonzero(counts == 0).tolist()


def test_one_ray_equals_the_flat_counts() -> None:
    m = TiledMaps(1, resolution_m=1.0, tile_cells=4, sigma_m=1.0, max_dist_m=1.5, half_width_m=8.0)
    spec = m.grid
    assert spec.shape == (16, 16)
    origin, end = np.array([-3.5, -2.5]), np.array([[2.5, 0.5]])
    m.write(np.zeros((1, 3)), origin, end, end)
    misses, s2 = m.dense(0, "misses", crop=False)
    hits, _ = m.dense(0, "hits", crop=False)
    assert s2 == spec
    want = np.zeros(spec.shape, dtype=np.int64)
    for r, c in trace_misses(spec, origin, end):
        want[r, c] = 1
    assert np.array_equal(misses, want)
    ref = HitCounts(spec)
    ref.add(end)
    assert np.array_equal(hits, ref.counts)
    field, _ = m.dense(0, "field", crop=False)
    np.testing.assert_allclose(field, exact_field(hits, 1.0, 1.0, 1.5), atol=1e-6)


def test_splat_offsets_disc() -> None:
    dr, dc, v = splat_offsets(0.05, 0.05, 0.3)
    d = 0.05 * np.hypot(dr, dc)
    assert (d < 0.3).all() and dr[0] == 0 and dc[0] == 0 and v[0] == 0.0
    assert len(dr) == np.count_nonzero(np.hypot(*np.indices((13, 13)) - 6) * 0.05 < 0.3)


def test_field_and_score_equal_the_dense_field() -> None:
    rng = np.random.default_rng(3)
    m = TiledMaps(1, resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.35, half_width_m=2.0)
    pts = rng.uniform(-1.5, 1.5, size=(40, 2))
    m.write(np.zeros((1, 3)), [0.0, 0.0], pts, pts)
    hits, spec = m.dense(0, "hits", crop=False)
    field, _ = m.dense(0, "field", crop=False)
    np.testing.assert_allclose(field, exact_field(hits, 0.1, 0.1, 0.35), atol=1e-5)
    poses = np.c_[rng.uniform(-0.3, 0.3, (5, 2)), rng.uniform(-0.5, 0.5, 5)]
    scan = rng.uniform(-1.0, 1.0, size=(30, 2))
    got = m.score(poses, scan, owner=np.zeros(5, dtype=int))
    want = scan_log_likelihood(poses, scan, field, spec, m.floor)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


def test_climb_and_score_give_the_same_numbers_on_one_thread_or_all() -> None:
    import numba

    rng = np.random.default_rng(5)
    n = 12
    m = TiledMaps(n, resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.35, half_width_m=2.0)
    for i in range(n):
        pts = rng.uniform(-1.5, 1.5, size=(40, 2))
        m.write(np.zeros((1, 3)), [0.0, 0.0], pts, pts, owner=[i])
    poses = np.c_[rng.uniform(-0.3, 0.3, (n, 2)), rng.uniform(-0.5, 0.5, n)]
    scan = rng.uniform(-1.0, 1.0, size=(30, 2))
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = m.climb(poses, scan), m.score(poses, scan)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        every = m.climb(poses, scan), m.score(poses, scan)
    finally:
        numba.set_num_threads(threads)
    assert np.array_equal(one[0][0], every[0][0]) and np.array_equal(one[0][1], every[0][1])
    assert np.array_equal(one[1], every[1])


def test_write_into_one_map_never_changes_another() -> None:
    m = TiledMaps(2, resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.2, half_width_m=2.0)
    wall = np.c_[np.full(20, 1.0), np.linspace(-1, 1, 20)]
    m.write(np.zeros((2, 3)), [0.0, 0.0], wall, wall)
    m.resample(np.array([0, 0]))
    assert m.stats().tiles_shared == m.stats().tiles_live  # every tile held by both tables
    before = [m.dense(1, layer, crop=False)[0].copy() for layer in ("hits", "misses", "field")]
    m.write(np.array([[0.2, 0.1, 0.3]]), [0.0, 0.0], wall, wall, owner=[0])
    after = [m.dense(1, layer, crop=False)[0] for layer in ("hits", "misses", "field")]
    for b, a in zip(before, after):
        assert np.array_equal(a, b)
    assert not np.array_equal(m.dense(0, "hits", crop=False)[0], before[0])
    check_refcounts(m)
    assert 0 < m.stats().tiles_shared < m.stats().tiles_live


def test_random_resample_and_write_sequences_match_flat_maps() -> None:
    rng = np.random.default_rng(7)
    n = 5
    m = TiledMaps(n, resolution_m=0.1, tile_cells=4, sigma_m=0.1, max_dist_m=0.25, half_width_m=1.0, grow_m=0.5)
    flat_hits: list[np.ndarray] = []
    flat_miss: list[np.ndarray] = []
    spec0 = None
    for step in range(30):
        if rng.random() < 0.4:
            idx = rng.integers(0, n, n)
            m.resample(idx)
            flat_hits = [flat_hits[i].copy() for i in idx] if flat_hits else flat_hits
            flat_miss = [flat_miss[i].copy() for i in idx] if flat_miss else flat_miss
        else:
            owner = rng.choice(n, size=rng.integers(1, n + 1), replace=False)
            poses = np.c_[rng.uniform(-1.0, 1.0, (len(owner), 2)), rng.uniform(-3, 3, len(owner))]
            pts = rng.uniform(-1.2, 1.2, size=(6, 2))
            m.write(poses, [0.05, 0.0], pts, pts[:4], owner=owner)
            # the flat reference: dense arrays on the (possibly grown) grid
            spec = m.grid
            if spec0 is None:
                flat_hits = [np.zeros(spec.shape, np.int64) for _ in range(n)]
                flat_miss = [np.zeros(spec.shape, np.int64) for _ in range(n)]
            elif spec != spec0:
                r0 = int(round((spec0.y_min_m - spec.y_min_m) / spec.resolution_m))
                c0 = int(round((spec0.x_min_m - spec.x_min_m) / spec.resolution_m))
                for lst in (flat_hits, flat_miss):
                    for i in range(n):
                        g = np.zeros(spec.shape, np.int64)
                        g[r0 : r0 + spec0.rows, c0 : c0 + spec0.cols] = lst[i]
                        lst[i] = g
            spec0 = spec
            for k, i in enumerate(owner):
                c, s = np.cos(poses[k, 2]), np.sin(poses[k, 2])
                w = poses[k, :2] + pts @ np.array([[c, s], [-s, c]])
                o = poses[k, :2] + np.array([0.05 * c, 0.05 * s])
                for j in range(len(w)):
                    for r, cc in trace_misses(spec, o, w[j : j + 1]):
                        flat_miss[i][r, cc] += 1
                for r, cc in spec.world_to_cell(w[:4]):
                    flat_hits[i][r, cc] += 1
        check_refcounts(m)
        if spec0 is not None:
            for i in range(n):
                assert np.array_equal(m.dense(i, "hits", crop=False)[0], flat_hits[i]), step
                assert np.array_equal(m.dense(i, "misses", crop=False)[0], flat_miss[i]), step
                np.testing.assert_allclose(m.dense(i, "field", crop=False)[0],
                                           exact_field(flat_hits[i], 0.1, 0.1, 0.25), atol=1e-5)


def test_growth_keeps_every_cell_in_place() -> None:
    m = TiledMaps(2, resolution_m=0.5, tile_cells=4, sigma_m=0.5, max_dist_m=0.6, half_width_m=2.0, grow_m=2.0)
    p = np.array([[1.2, 1.3]])
    m.write(np.zeros((2, 3)), [0.0, 0.0], p, p)
    spec = m.grid
    cell = spec.world_to_cell(p[0])
    far = np.array([[30.0, -25.0]])
    m.write(np.zeros((1, 3)), [0.0, 0.0], far, far, owner=[1])
    grown = m.grid
    assert grown.x_min_m + grown.cols * grown.resolution_m > 30.0 and grown.y_min_m < -25.0
    for i in range(2):
        hits, g = m.dense(i, "hits", crop=False)
        r, c = g.world_to_cell(p[0])
        assert hits[r, c] == 1
    assert m.dense(0, "hits", crop=False)[0].sum() == 1  # map 0 did not get the far point
    assert tuple(cell) != tuple(grown.world_to_cell(p[0]))  # the table did re-embed
    check_refcounts(m)


def test_free_tiles_are_recycled_and_stats() -> None:
    # one map after the other: the last holder of a shared tile writes it in place (written at once, every
    # holder copies it, and the pool grows by the tiles shared; the test below checks that path)
    m = TiledMaps(3, resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.2, half_width_m=2.0,
                  parallel_writes=False)
    pts = np.array([[0.3, 0.3], [-0.5, 0.4]])
    m.write(np.zeros((3, 3)), [0.05, 0.05], pts, pts)
    high = m.stats().tiles_high
    m.resample(np.array([2, 2, 2]))
    st = m.stats()
    assert st.tiles_free == high - st.tiles_live and st.tiles_shared == st.tiles_live
    m.write(np.full((3, 3), 0.01), [0.05, 0.05], pts, pts)  # detaches: reuses the freed slots first
    assert m.stats().tiles_high == high
    assert m.stats().bytes_per_particle == pytest.approx(
        (m.stats().tiles_live * 8 * 8 * 12 + m.tables.nbytes) / 3)


def test_the_climb_with_a_motion_prior_holds_the_odometry_where_the_scan_says_nothing() -> None:
    # a corridor, walls at y = ±1 m for x in [-4, 4] (on cell centres): the scan pins y and the heading, not x
    m = TiledMaps(1, resolution_m=0.05, tile_cells=16, sigma_m=0.05, max_dist_m=0.3, half_width_m=6.0)
    xs = np.arange(-4.0, 4.0, 0.05) + 0.025
    walls = np.r_[np.c_[xs, np.full_like(xs, 1.025)], np.c_[xs, np.full_like(xs, -0.975)]]
    m.write(np.zeros((1, 3)), [0.0, 0.0], walls, walls)
    scan = walls[np.abs(walls[:, 0]) < 2.5]  # seen from anywhere near x = 0, the same walls
    start = np.array([[0.12, 0.04, 0.03]])  # 12 cm ahead of the odometry, 4 cm and 0.03 rad off the walls
    pred = np.zeros((1, 3))
    plain, ll_plain = m.climb(start, scan)
    held, ll_held = m.climb(start, scan, prior=pred, prior_sigma=[0.04, 0.04, 0.02], prior_weight=1.0,
                            outlier_rate=0.01, volume=0.5)
    assert abs(plain[0, 1]) < 0.01 and abs(plain[0, 2]) < 0.005  # the likelihood alone finds the walls ...
    assert plain[0, 0] == pytest.approx(0.12, abs=0.01)  # ... and leaves x wherever it started
    assert abs(held[0, 1]) < 0.01 and abs(held[0, 2]) < 0.005
    assert abs(held[0, 0]) < 0.02  # the prior brings x back to the odometry's
    assert ll_held[0] == pytest.approx(ll_plain[0], abs=1.0)  # the score alone, the same on the walls
    with pytest.raises(ValueError, match="prior_sigma"):
        m.climb(start, scan, prior=pred)


def test_a_boxed_climb_never_leaves_its_box() -> None:
    # one wall at x = 1 m; a climb that starts 0.2 m and 0.15 rad off it goes all the way unbounded, and
    # stops at the box's edge when the box is smaller than the way
    m = TiledMaps(1, resolution_m=0.05, tile_cells=16, sigma_m=0.05, max_dist_m=0.3, half_width_m=4.0)
    ys = np.arange(-2.0, 2.0, 0.05) + 0.025
    wall = np.c_[np.full_like(ys, 1.025), ys]
    m.write(np.zeros((1, 3)), [0.0, 0.0], wall, wall)
    start = np.array([[-0.2, 0.0, 0.15]])
    free, _ = m.climb(start, wall[np.abs(ys) < 1.0])
    assert abs(free[0, 0]) < 0.01 and abs(free[0, 2]) < 0.01
    boxed, _ = m.climb(start, wall[np.abs(ys) < 1.0], box_xy_m=0.1, box_yaw_rad=0.05)
    assert np.all(np.abs(boxed[0] - start[0]) <= [0.1 + 1e-9, 0.1 + 1e-9, 0.05 + 1e-9])
    assert boxed[0, 0] == pytest.approx(-0.1, abs=0.01) and boxed[0, 2] == pytest.approx(0.1, abs=0.01)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError):
        TiledMaps(2, tile_cells=24)
    m = TiledMaps(2, resolution_m=0.1, tile_cells=8)
    with pytest.raises(ValueError):
        m.resample(np.array([0, 2]))
    with pytest.raises(ValueError):
        m.write(np.zeros((2, 3)), [0, 0], [[1.0, 0.0]], [[1.0, 0.0]], owner=[1, 1])


def occupied_cells(hits: np.ndarray, misses: np.ndarray, ratio: float) -> np.ndarray:
    return ((hits >= 1) & (hits >= ratio * (hits + misses))).astype(np.int64)


def test_a_cell_seen_through_leaves_the_field_and_comes_back() -> None:
    m = TiledMaps(1, resolution_m=1.0, tile_cells=4, sigma_m=1.0, max_dist_m=2.5, half_width_m=8.0,
                  min_hit_ratio=0.5)
    origin, person, wall = np.array([0.5, 0.5]), np.array([[3.5, 0.5]]), np.array([[6.5, 0.5]])
    m.write(np.zeros((1, 3)), origin, person, person)  # the person, once
    m.write(np.zeros((1, 3)), origin, wall, wall)  # seen through once: 1 hit, 1 miss, still occupied
    field, spec = m.dense(0, "field", crop=False)
    hits, _ = m.dense(0, "hits", crop=False)
    r, c = spec.world_to_cell(person[0])
    assert field[r, c] == 0.0
    m.write(np.zeros((1, 3)), origin, wall, wall)  # twice: 1 hit in 3, forgotten
    hits, _ = m.dense(0, "hits", crop=False)
    misses, _ = m.dense(0, "misses", crop=False)
    field, _ = m.dense(0, "field", crop=False)
    assert hits[r, c] == 1 and misses[r, c] == 2 and field[r, c] < 0
    np.testing.assert_allclose(field, exact_field(occupied_cells(hits, misses, 0.5), 1.0, 1.0, 2.5), atol=1e-6)
    for _ in range(2):  # back again
        m.write(np.zeros((1, 3)), origin, person, person)
    field, _ = m.dense(0, "field", crop=False)
    assert field[r, c] == 0.0


@pytest.mark.parametrize("per_scan", [False, True])
def test_random_writes_with_a_hit_ratio_keep_the_exact_field(per_scan: bool) -> None:
    rng = np.random.default_rng(11)
    n = 3
    m = TiledMaps(n, resolution_m=0.1, tile_cells=4, sigma_m=0.1, max_dist_m=0.25, half_width_m=1.0, grow_m=0.5,
                  min_hit_ratio=0.4, per_scan=per_scan)
    walls = rng.uniform(-1.0, 1.0, size=(12, 2))
    for step in range(40):
        if rng.random() < 0.3:
            m.resample(rng.integers(0, n, n))
        else:
            owner = rng.choice(n, size=rng.integers(1, n + 1), replace=False)
            poses = np.c_[rng.normal(0.0, 0.05, (len(owner), 2)), rng.normal(0.0, 0.05, len(owner))]
            pts = np.r_[walls[rng.choice(len(walls), 6)], rng.uniform(-0.8, 0.8, size=(2, 2))]  # walls and movers
            m.write(poses, [0.0, 0.0], pts, pts, owner=owner)
        check_refcounts(m)
        for i in range(n):
            hits = m.dense(i, "hits", crop=False)[0].astype(np.int64)
            misses = m.dense(i, "misses", crop=False)[0].astype(np.int64)
            field = m.dense(i, "field", crop=False)[0]
            np.testing.assert_allclose(field, exact_field(occupied_cells(hits, misses, 0.4), 0.1, 0.1, 0.25),
                                       atol=1e-5, err_msg=str(step))


def test_the_miss_margin_spares_the_cells_next_to_a_beams_end() -> None:
    kw = dict(resolution_m=1.0, tile_cells=4, sigma_m=1.0, max_dist_m=1.5, half_width_m=8.0)
    origin, end = np.array([-3.5, -2.5]), np.array([[2.5, 0.5]])
    spec = TiledMaps(1, **kw).grid
    want = trace_misses(spec, origin, end, end_margin_cells=1)
    m = TiledMaps(1, **kw, miss_margin_cells=1)
    m.write(np.zeros((1, 3)), origin, end, end)
    misses, _ = m.dense(0, "misses", crop=False)
    assert sorted(map(tuple, np.argwhere(misses > 0).tolist())) == sorted(map(tuple, want.tolist()))
    assert len(want) < len(trace_misses(spec, origin, end))


def test_per_scan_counts_are_those_of_hitmisscounts() -> None:
    # one hit or one miss per cell and scan, no miss where the scan hit: the one-particle counts
    rng = np.random.default_rng(5)
    kw = dict(resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.2, half_width_m=3.0)
    m = TiledMaps(2, **kw, miss_margin_cells=1, per_scan=True)
    per_beam = TiledMaps(2, **kw, miss_margin_cells=1)
    ref = HitMissCounts(m.grid, end_margin_cells=1)
    wall = np.c_[np.full(40, 1.5), np.linspace(-1.0, 1.0, 40)]
    for _ in range(6):
        pose = np.r_[rng.normal(0.0, 0.1, 2), rng.normal(0.0, 0.05)]
        mover = rng.uniform(-0.5, 0.5, size=(3, 2)) + [0.8, 0.0]
        pts = np.r_[wall, mover]
        c, s = np.cos(pose[2]), np.sin(pose[2])
        world = pose[:2] + pts @ np.array([[c, s], [-s, c]])
        m.write(np.tile(pose, (2, 1)), [0.0, 0.0], pts, pts)
        per_beam.write(np.tile(pose, (2, 1)), [0.0, 0.0], pts, pts)
        ref.add_scan(pose[:2], world, world)
    assert m.grid == ref.spec
    for i in range(2):
        assert np.array_equal(m.dense(i, "hits", crop=False)[0], ref.hits)
        assert np.array_equal(m.dense(i, "misses", crop=False)[0], ref.misses)
    assert per_beam.dense(0, "misses", crop=False)[0].sum() > ref.misses.sum()  # per beam counts more


@pytest.mark.parametrize("per_scan, heights", [(False, False), (True, False), (False, True)])
def test_parallel_writes_give_the_cells_of_one_map_after_the_other(per_scan: bool, heights: bool) -> None:
    # the maps of a scan written at once (each from its own slots, shared tiles copied by every writer)
    # hold the same cells as written one after the other, on one thread or all; only tile ids differ
    import numba

    def run(parallel: bool, threads: int) -> TiledMaps:
        rng = np.random.default_rng(11)
        n = 6
        m = TiledMaps(n, resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.3, half_width_m=2.0, grow_m=1.0,
                      min_hit_ratio=0.3, miss_margin_cells=1, per_scan=per_scan, parallel_writes=parallel,
                      heights=heights)
        ang = np.linspace(-np.pi, np.pi, 90, endpoint=False)
        poses = np.zeros((n, 3))
        old = numba.get_num_threads()
        numba.set_num_threads(threads)
        try:
            for step in range(25):
                r = 1.0 + 2.5 * rng.random(90)
                pts = np.c_[r * np.cos(ang), r * np.sin(ang)]
                poses = poses + rng.normal(0.0, [0.05, 0.05, 0.05], size=(n, 3)) + [0.1, 0.0, 0.0]
                z = dict(origin_height_m=1.2, ends_height_m=rng.uniform(0.0, 1.0, 90)) if heights else {}
                m.write(poses, [0.05, 0.0], pts, pts[r < 3.0], **z)
                if step % 4 == 1:
                    m.resample(rng.integers(0, n, n))
                check_refcounts(m)
        finally:
            numba.set_num_threads(old)
        return m

    serial = run(False, 1)
    for parallel in (run(True, 1), run(True, numba.config.NUMBA_NUM_THREADS)):
        assert parallel.grid == serial.grid
        for i in range(serial.n):
            for layer in ("hits", "misses", "field") + (("low",) if heights else ()):
                assert np.array_equal(parallel.dense(i, layer, crop=False)[0], serial.dense(i, layer, crop=False)[0])
        assert parallel.stats().tiles_live == serial.stats().tiles_live


def lowest_crossings(spec, origin_rc, ends_rc, z0_m: float, ends_z_m: np.ndarray, margin: int = 0) -> np.ndarray:
    """Reference of the ``low`` layer: each crossed cell's lowest beam height (mm), the beam's height
    linear in the Chebyshev distance of the cell from the lidar's (one Bresenham step per cell)."""
    low = np.full(spec.shape, 65535, dtype=np.int64)
    r0, c0 = origin_rc
    for (r1, c1), z1 in zip(ends_rc, ends_z_m):
        n = max(abs(r1 - r0), abs(c1 - c0))
        cells = trace_misses(spec, spec.cell_to_world([r0, c0]), spec.cell_to_world([[r1, c1]]), end_margin_cells=margin)
        for r, c in cells:
            z = 1000.0 * (z0_m + (z1 - z0_m) * max(abs(r - r0), abs(c - c0)) / n)
            low[r, c] = min(low[r, c], int(z + 0.5))
    return low


def test_the_low_layer_keeps_each_cells_lowest_beam_height() -> None:
    # a tilted lidar's beams come down from 1.2 m to where they end; every crossed cell keeps the lowest
    # height a beam had there, as the reference computes it cell by cell (to the millimetre's rounding)
    rng = np.random.default_rng(3)
    kw = dict(resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.2, half_width_m=2.0)
    m = TiledMaps(1, **kw, miss_margin_cells=1, heights=True)
    spec = m.grid
    origin = np.array([0.05, 0.05])
    ang = rng.uniform(-np.pi, np.pi, 60)
    r = rng.uniform(0.5, 1.8, 60)
    ends = np.c_[r * np.cos(ang), r * np.sin(ang)]
    z_end = rng.uniform(0.0, 1.0, 60)
    m.write(np.zeros((1, 3)), origin, ends, ends, origin_height_m=1.2, ends_height_m=z_end)
    low, _ = m.dense(0, "low", crop=False)
    want = lowest_crossings(spec, tuple(spec.world_to_cell(origin)), [tuple(e) for e in spec.world_to_cell(ends)],
                            1.2, z_end, margin=1)
    assert np.abs(low.astype(np.int64) - want).max() <= 1
    misses, _ = m.dense(0, "misses", crop=False)
    assert np.array_equal(misses > 0, want < 65535)  # crossed cells are exactly those with misses
    assert m.stats().tile_bytes == TiledMaps(1, **kw).stats().tile_bytes + 2 * 8 * 8


def test_a_cell_crossed_only_above_a_point_is_unknown_to_it() -> None:
    # one beam from the lidar at 1.0 m down to the ground 2 m ahead crosses the cell 1 m ahead at 0.5 m:
    # a point there at 0.9 m is known (a beam went through below it), one at 0.3 m is not (the beam
    # passed over whatever stands there); a hit cell is known at any height; without heights both are
    kw = dict(resolution_m=0.1, tile_cells=8, sigma_m=0.1, max_dist_m=0.2, half_width_m=3.0)
    m = TiledMaps(2, **kw, heights=True)
    m.write(np.zeros((2, 3)), [0.05, 0.05], [[2.05, 0.05]], [[2.05, 0.05]], origin_height_m=1.0, ends_height_m=[0.0])
    pts = np.array([[1.05, 0.05], [1.05, 0.05], [2.05, 0.05], [2.55, 0.05]])
    z = np.array([0.9, 0.3, 1.5, 0.5])
    assert m.known([0, 0, 0], pts, 0, margin_cells=0, heights_m=z).tolist() == [True, False, True, False]
    assert m.known([0, 0, 0], pts, 0, margin_cells=0).tolist() == [True, True, True, False]
    # a lower beam into map 1 only: map 1 learns the cell at 0.3 m is free, map 0 (copy-on-write) does not
    m.write(np.zeros((1, 3)), [0.05, 0.05], [[1.55, 0.05]], [[1.55, 0.05]], owner=[1], origin_height_m=0.4,
            ends_height_m=[0.2])
    assert m.known([0, 0, 0], pts[1:2], 1, margin_cells=0, heights_m=z[1:2]).tolist() == [True]
    assert m.known([0, 0, 0], pts[1:2], 0, margin_cells=0, heights_m=z[1:2]).tolist() == [False]
    with pytest.raises(ValueError, match="heights"):
        m.write(np.zeros((2, 3)), [0.05, 0.05], [[2.05, 0.05]], [[2.05, 0.05]])
    with pytest.raises(ValueError, match="keep no heights"):
        TiledMaps(1, **kw).known([0, 0, 0], pts, 0, heights_m=z)
