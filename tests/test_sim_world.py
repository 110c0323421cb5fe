"""Worlds of the simulator: the JSON files, their expansion, the true occupancy grid, the walk's clearance."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from pfslam.sim.head import HEAD_STATS
from pfslam.sim.lidar import SegmentGrid, cast_scans, mark_wall_hits
from pfslam.sim.make import body_to_lidar_poses
from pfslam.sim.walk import WalkConfig, plan_walk, trapezoid_progress, walk_poses
from pfslam.sim.world import WORLD_NAMES, distance_to_segments, load_world, parse_world, rasterise, world_sha256
from pfslam.robot import ThorHead
from pfslam.logs.thor import THOR_BEAM_ANGLES_RAD

CLEARANCE_M = 0.3


@functools.lru_cache(maxsize=None)
def _walk(name: str, seed: int = 0, duration_s: float | None = None) -> np.ndarray:
    w = load_world(name)
    cfg = WalkConfig.from_dict(w.walk)
    dur = HEAD_STATS[name].duration_s if duration_s is None else duration_s
    plan = plan_walk(w.route_m, w.route_mode, dur, cfg, np.random.default_rng(seed))
    return walk_poses(plan, np.arange(0.0, dur, 0.025), cfg)


def test_room_doors_cut_gaps() -> None:
    w = parse_world({"rooms": [{"min": [0, 0], "max": [4, 2], "height_m": 2.0,
                                "doors": [{"side": "N", "at": 1.0, "width_m": 1.0}, {"side": "W", "at": 1.0, "width_m": 0.5}]}],
                     "route": {"waypoints": [[1, 1], [3, 1]]}})
    segs = {tuple(s) for s in w.segments_m.tolist()}
    assert (0.0, 2.0, 0.5, 2.0) in segs and (1.5, 2.0, 4.0, 2.0) in segs  # north side, door 0.5 … 1.5
    assert (0.0, 0.0, 0.0, 0.75) in segs and (0.0, 1.25, 0.0, 2.0) in segs  # west side, door 0.75 … 1.25
    assert len(segs) == 6


@pytest.mark.parametrize("doc, match", [
    ({"rooms": [{"min": [0, 0], "max": [4, 2]}], "route": {"waypoints": [[1, 1], [2, 1]]}}, "height_m"),
    ({"rooms": [{"min": [0, 0], "max": [4, 2], "height_m": 2, "doors": [{"side": "Q", "at": 1}]}],
      "route": {"waypoints": [[1, 1], [2, 1]]}}, "side"),
    ({"rooms": [{"min": [0, 0], "max": [4, 2], "height_m": 2}]}, "route"),
    ({"obstacles": [{"kind": "cone", "center": [0, 0], "height_m": 1}], "route": {"waypoints": [[1, 1], [2, 1]]}}, "kind"),
])
def test_bad_world_documents_name_the_field(doc: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        parse_world(doc, name="bad")


def test_five_distinct_buildings_of_the_right_size() -> None:
    shas = {world_sha256(n) for n in WORLD_NAMES}
    assert len(shas) == 5
    for n in WORLD_NAMES:
        w = load_world(n)
        lo, hi = w.bounds_m()
        assert 20.0 <= float(np.max(hi - lo)) <= 60.0, n
        assert len(w.solids) >= 10, n  # clutter
        assert np.any(w.heights_m < 1.41), n  # some low obstacles below the level scan plane
        assert np.all(w.heights_m >= 0.5)


def test_in_frame_round_trip() -> None:
    w = load_world("data_3")
    pose = np.array([2.0, -1.0, 0.7])
    back = w.in_frame(pose).in_frame(-np.array([0.0, 0.0, 0.0]) + _inverse(pose))
    np.testing.assert_allclose(back.segments_m, w.segments_m, atol=1e-12)


def _inverse(p: np.ndarray) -> np.ndarray:
    from pfslam.geometry import se2_inverse

    return se2_inverse(p)


def test_occupied_grid_holds_every_wall_point_and_fills_obstacles() -> None:
    w = load_world("data_0")
    spec, occ = rasterise(w, 0.05)
    rng = np.random.default_rng(0)
    seg = w.segments_m[rng.integers(0, len(w.segments_m), 5000)]
    u = rng.random((5000, 1))
    pts = seg[:, :2] + u * (seg[:, 2:] - seg[:, :2])
    cells = spec.world_to_cell(pts)
    assert occ[cells[:, 0], cells[:, 1]].all()
    centre = spec.world_to_cell(w.solids[0].mean(axis=0))
    assert occ[centre[0], centre[1]]
    free = spec.world_to_cell(w.route_m)
    assert not occ[free[:, 0], free[:, 1]].any()
    assert 0.02 < occ.mean() < 0.3


def test_observed_wall_hits_lie_in_occupied_cells() -> None:
    w = load_world("data_3")
    spec, occ = rasterise(w)
    pose = _walk("data_3", duration_s=20.0)[::20]
    joints = np.tile([0.3, 0.5], (len(pose), 1))
    T = body_to_lidar_poses(pose, joints, ThorHead())
    r, wall = cast_scans(T, THOR_BEAM_ANGLES_RAD, SegmentGrid.build(w.segments_m, w.heights_m))
    hits = mark_wall_hits(T, THOR_BEAM_ANGLES_RAD, r, wall, spec)
    assert hits.sum() > 100
    assert not np.any(hits & ~occ)


@pytest.mark.parametrize("name", WORLD_NAMES)
def test_walk_keeps_clear_of_every_wall_and_covers_the_route(name: str) -> None:
    pose = _walk(name)
    w = load_world(name)
    clearance = distance_to_segments(pose[::4, :2], w.segments_m)  # every 0.1 s
    assert clearance.min() >= CLEARANCE_M
    # the walk revisits places: it comes back within 0.5 m of its start after leaving it
    far = np.hypot(pose[:, 0] - pose[0, 0], pose[:, 1] - pose[0, 1])
    left = np.argmax(far > 5.0)
    assert left > 0 and far[left:].min() < 0.5, name


@pytest.mark.parametrize("name", WORLD_NAMES)
def test_walk_is_thor_like(name: str) -> None:
    dt = 0.025
    pose = _walk(name)
    speed = np.hypot(*(pose[40:, :2] - pose[:-40, :2]).T) / (40 * dt)  # over 1 s (without the sway)
    assert 0.15 < float(np.median(speed[speed > 0.05])) < 0.55
    assert float(speed.max()) < 0.6
    assert np.mean(speed < 0.05) > 0.03  # stops and turns in place
    yaw_rate = np.abs(np.diff(np.unwrap(pose[:, 2]))) / dt
    assert float(yaw_rate.max()) < 1.0
    # gait sway: the heading oscillates while walking, at about 1 Hz
    w = np.unwrap(pose[:, 2])
    seg = slice(int(np.argmax(speed > 0.2)), int(np.argmax(speed > 0.2)) + 200)
    wobble = w[seg] - np.convolve(w[seg], np.ones(41) / 41, mode="same")
    spectrum = np.abs(np.fft.rfft(wobble[30:-30]))
    freq = np.fft.rfftfreq(len(wobble[30:-30]), dt)
    assert 0.6 < float(freq[np.argmax(spectrum)]) < 2.2


def test_data_4_is_the_longest_walk_with_the_most_turns() -> None:
    length, turns = {}, {}
    for n in WORLD_NAMES:
        p = _walk(n)
        length[n] = float(np.sum(np.hypot(*np.diff(p[:, :2], axis=0).T)))
        yaw = np.convolve(np.unwrap(p[:, 2]), np.ones(80) / 80, mode="valid")  # without the sway
        turns[n] = float(np.sum(np.abs(np.diff(yaw))))
    assert max(length, key=length.__getitem__) == "data_4"
    assert max(turns, key=turns.__getitem__) == "data_4"


def test_trapezoid_ends_at_rest_at_the_distance() -> None:
    s, v = trapezoid_progress(np.linspace(0, 30, 3001), 3.0, 0.4, 0.25)
    assert s[-1] == pytest.approx(3.0) and v[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(s) >= -1e-12) and v.max() == pytest.approx(0.4)


def test_a_route_without_length_is_an_error() -> None:
    with pytest.raises(ValueError, match="no length"):
        plan_walk(np.array([[1.0, 1.0], [1.0, 1.0]]), "loop", 10.0, WalkConfig(), np.random.default_rng(0))
