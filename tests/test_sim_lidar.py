"""3-D ray casting of the simulator: exact cases, the floor geometry of a pitched head, obstacle tops, kernel = reference."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.geometry import rot_z, transform
from pfslam.logs.thor import THOR_BEAM_ANGLES_RAD
from pfslam.robot import ThorHead
from pfslam.sim.lidar import (
    HIT_FLOOR,
    HIT_NONE,
    HIT_TOP,
    LidarNoise,
    ObstacleTops,
    SegmentGrid,
    beam_directions,
    cast_reference,
    cast_scans,
    measure,
)
from pfslam.sim.world import load_world

BOX = np.array([[-5.0, -5.0, 5.0, -5.0], [5.0, -5.0, 5.0, 5.0], [5.0, 5.0, -5.0, 5.0], [-5.0, 5.0, -5.0, -5.0]])


def _T(x: float, y: float, yaw: float, neck: float = 0.0, pitch: float = 0.0) -> np.ndarray:
    head = ThorHead()
    T_world_body = transform(rot_z(yaw), np.array([x, y, head.com_height_m]))
    return T_world_body @ head.T_body_lidar(neck, pitch)


def test_level_beam_to_wall_at_known_distance() -> None:
    T = _T(1.0, 0.0, 0.0)
    d = beam_directions(T[:3, :3], [0.0, np.pi / 2, np.pi])
    r, hit = cast_reference(T[:3, 3], d, BOX, np.full(4, 2.5))
    np.testing.assert_allclose(r, [4.0, 5.0, 6.0], atol=1e-12)
    assert hit.tolist() == [1, 2, 3]


def test_beam_passes_over_a_low_wall_and_hits_the_one_behind() -> None:
    segs = np.array([[2.0, -1.0, 2.0, 1.0], [4.0, -1.0, 4.0, 1.0]])
    origin, ahead = [0.0, 0.0, 1.41], [[1.0, 0.0, 0.0]]
    r, hit = cast_reference(origin, ahead, segs, [1.0, 2.5])
    assert r.tolist() == [4.0] and hit.tolist() == [1]
    r, hit = cast_reference(origin, ahead, segs, [1.5, 2.5])  # now taller than the lidar
    assert r.tolist() == [2.0] and hit.tolist() == [0]
    r, hit = cast_reference(origin, ahead, segs, [1.0, 1.0])  # nothing: no return
    assert np.isinf(r[0]) and hit[0] == HIT_NONE


@pytest.mark.parametrize("pitch", [0.2, 0.45, 0.711])
def test_pitched_forward_beam_meets_the_floor(pitch: float) -> None:
    head = ThorHead()
    T = _T(0.0, 0.0, 0.0, pitch=pitch)
    d = beam_directions(T[:3, :3], [0.0])
    far = BOX * 10.0  # walls 50 m away: the floor comes first
    r, hit = cast_reference(T[:3, 3], d, far, np.full(4, 3.0))
    assert hit[0] == HIT_FLOOR
    ahead = T[0, 3] + r[0] * d[0, 0]  # where the beam meets the floor, ahead of the body
    expected = (head.com_height_m + head.head_above_com_m + head.lidar_above_head_m * np.cos(pitch)) / np.tan(
        pitch
    ) + head.lidar_above_head_m * np.sin(pitch)
    assert ahead == pytest.approx(expected, abs=1e-9)
    if pitch == 0.711:
        assert 1.6 < ahead < 1.8  # the issue: "the floor is about 2 m ahead" (1.69 m exactly)
    grid = SegmentGrid.build(far, np.full(4, 3.0))
    fast, wall = cast_scans(T[None], [0.0], grid)
    assert fast[0, 0] == pytest.approx(r[0], rel=1e-6) and not wall[0, 0]


def test_beam_hits_a_wall_below_the_lidar_when_pitched() -> None:
    # a 1 m wall 2 m ahead: missed with a level head, hit with the head looking down
    segs = np.array([[2.0, -1.0, 2.0, 1.0]])
    for pitch, expect_wall in ((0.0, False), (0.3, True)):
        T = _T(0.0, 0.0, 0.0, pitch=pitch)
        r, hit = cast_reference(T[:3, 3], beam_directions(T[:3, :3], [0.0]), segs, [1.0])
        assert (hit[0] == 0) == expect_wall
        if expect_wall:
            assert T[2, 3] + r[0] * beam_directions(T[:3, :3], [0.0])[0, 2] <= 1.0


def test_kernel_matches_reference_in_a_world() -> None:
    world = load_world("data_4")
    grid = SegmentGrid.build(world.segments_m, world.heights_m)
    rng = np.random.default_rng(3)
    k = 40
    xy = world.route_m[rng.integers(0, len(world.route_m), k)] + rng.normal(0.0, 0.2, (k, 2))
    T = np.stack([_T(x, y, rng.uniform(-np.pi, np.pi), rng.uniform(-1.3, 1.3), rng.uniform(-0.3, 0.71))
                  for x, y in xy])
    fast, wall = cast_scans(T, THOR_BEAM_ANGLES_RAD, grid)
    for i in range(k):
        r, hit = cast_reference(T[i, :3, 3], beam_directions(T[i, :3, :3], THOR_BEAM_ANGLES_RAD),
                                world.segments_m, world.heights_m)
        assert np.array_equal(np.isfinite(r), np.isfinite(fast[i]))
        ok = np.isfinite(r)
        np.testing.assert_allclose(fast[i][ok], r[ok], rtol=1e-6, atol=1e-5)
        assert np.array_equal(hit >= 0, wall[i])
    assert wall.mean() > 0.5  # mostly walls, some floor


def test_cast_scans_rejects_an_origin_outside_the_world() -> None:
    grid = SegmentGrid.build(BOX, np.full(4, 2.5))
    with pytest.raises(ValueError, match="outside"):
        cast_scans(_T(100.0, 0.0, 0.0)[None], [0.0], grid)


def test_measure_encoding_and_noise() -> None:
    rng = np.random.default_rng(0)
    r = np.full((200, 1081), 5.0, dtype=np.float32)
    r[:, 0] = np.inf
    r[:, 1] = 0.05
    noise = LidarNoise(sigma_m=0.01, dropout=0.01)
    m = measure(r, noise, rng)
    assert m.dtype == np.float32
    assert np.all(m[:, 0] == np.float32(noise.range_max_m))  # no return: exactly range_max
    assert np.all(m[:, 1] == 0.0)  # too close: invalid
    body = m[:, 2:]
    dropped = body == 0.0
    assert 0.005 < dropped.mean() < 0.015
    assert abs(float(body[~dropped].std()) - 0.01) < 0.001
    assert abs(float(body[~dropped].mean()) - 5.0) < 0.001


def _box_world() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 2 × 2 m box, 1 m tall, at x 4 … 6, inside a room 20 m wide (walls at ±10 m): its outline, segments and heights."""
    box = np.array([[4.0, -1.0], [6.0, -1.0], [6.0, 1.0], [4.0, 1.0]])
    sides = np.array([[*box[i], *box[(i + 1) % 4]] for i in range(4)])
    return box, np.vstack([sides, BOX * 2.0]), np.array([1.0] * 4 + [3.0] * 4)


@pytest.mark.parametrize("clockwise", [False, True])
def test_a_beam_coming_down_over_a_box_ends_on_its_top_only_when_the_box_has_one(clockwise: bool) -> None:
    box, segs, heights = _box_world()
    tops = ObstacleTops.build([box[::-1] if clockwise else box], [1.0])
    origin, pitch = np.array([0.0, 0.0, 1.5]), 0.1  # the beam crosses z = 1 at x = 0.5 / tan(0.1) = 4.98 m
    d = np.array([[np.cos(pitch), 0.0, -np.sin(pitch)]])
    r, hit = cast_reference(origin, d, segs, heights, tops=tops)
    assert hit.tolist() == [HIT_TOP]
    assert r[0] == pytest.approx(0.5 / np.sin(pitch), rel=1e-12)
    r_open, hit_open = cast_reference(origin, d, segs, heights)  # no top: the inside of the far face
    assert hit_open.tolist() == [1] and r_open[0] == pytest.approx(6.0 / np.cos(pitch), rel=1e-12)
    T = np.eye(4)
    T[:3, 3] = origin
    T[:3, :3] = np.array([[np.cos(pitch), 0.0, np.sin(pitch)], [0.0, 1.0, 0.0], [-np.sin(pitch), 0.0, np.cos(pitch)]])
    grid = SegmentGrid.build(segs, heights)
    fast, wall = cast_scans(T[None], [0.0], grid, tops=tops)
    assert wall[0, 0] and fast[0, 0] == pytest.approx(r[0], rel=1e-6)
    fast_open, _ = cast_scans(T[None], [0.0], grid)
    assert fast_open[0, 0] == pytest.approx(r_open[0], rel=1e-6)
    # a level beam from above the box passes over it, top or not; one from below the top ignores it
    for z, expect in ((1.5, 10.0), (0.5, 4.0)):
        r, _ = cast_reference([0.0, 0.0, z], [[1.0, 0.0, 0.0]], segs, heights, tops=tops)
        assert r[0] == pytest.approx(expect)


def test_obstacle_tops_need_convex_outlines_and_one_height_each() -> None:
    notch = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]])
    with pytest.raises(ValueError, match="not convex"):
        ObstacleTops.build([notch], [1.0])
    with pytest.raises(ValueError, match="1 outlines but 2 heights"):
        ObstacleTops.build([notch[:2].tolist() + [[0.0, 2.0]]], [1.0, 2.0])
    assert len(ObstacleTops.none().heights_m) == 0


def test_kernel_matches_reference_with_obstacle_tops_in_a_world() -> None:
    world = load_world("data_4")
    tops = ObstacleTops.of_world(world)
    assert len(tops.heights_m) == len(world.solids) == 21
    grid = SegmentGrid.build(world.segments_m, world.heights_m)
    rng = np.random.default_rng(5)
    k = 40
    # beside the obstacles lower than the lidar, looking down at them
    low = [j for j, h in enumerate(tops.heights_m) if h < 1.3]
    centres = np.array([world.solids[j].mean(axis=0) for j in rng.choice(low, k)])
    xy = centres + rng.normal(0.0, 0.8, (k, 2)) + np.sign(rng.normal(size=(k, 2))) * 1.5
    T = np.stack([_T(x, y, rng.uniform(-np.pi, np.pi), rng.uniform(-1.3, 1.3), rng.uniform(0.1, 0.71))
                  for x, y in xy])
    fast, wall = cast_scans(T, THOR_BEAM_ANGLES_RAD, grid, tops=tops)
    on_top = 0
    for i in range(k):
        r, hit = cast_reference(T[i, :3, 3], beam_directions(T[i, :3, :3], THOR_BEAM_ANGLES_RAD),
                                world.segments_m, world.heights_m, tops=tops)
        assert np.array_equal(np.isfinite(r), np.isfinite(fast[i]))
        ok = np.isfinite(r)
        np.testing.assert_allclose(fast[i][ok], r[ok], rtol=1e-6, atol=1e-5)
        assert np.array_equal((hit >= 0) | (hit == HIT_TOP), wall[i])
        on_top += int(np.sum(hit == HIT_TOP))
    assert on_top > 100  # the case is exercised
    plain, _ = cast_scans(T, THOR_BEAM_ANGLES_RAD, grid)
    assert np.all(fast <= plain + 1e-6)  # a top only ever ends a beam earlier
    assert np.array_equal(cast_scans(T, THOR_BEAM_ANGLES_RAD, grid, tops=ObstacleTops.none())[0], plain)
