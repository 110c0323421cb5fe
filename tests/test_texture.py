"""The texture mapper: geometry on a camera looking straight down, the whole chain on rendered frames,
the metrics, bad input, and `pfslam run`'s outputs."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from pfslam.grid import GridSpec
from pfslam.logs.rgbd import Intrinsics, RgbdLog
from pfslam.sim.camera import build_scene, floor_cells, measure_depth, render, true_floor_texture, KinectModel
from pfslam.sim.world import parse_world, rasterise
from pfslam.texture import (TextureConfig, TextureMap, camera_poses, interpolate_poses, srgb_to_lab, texture_map,
                            texture_maps, texture_metrics, write_texture_outputs)

K = Intrinsics(30.0, 30.0, 19.5, 14.5, 40, 30)
GRID = GridSpec.covering(0.05, (-3.0, -3.0), (5.0, 3.0))
LOOK_DOWN = [0.0, np.pi / 2]  # neck yaw, head pitch: the Kinect looks at the floor 1.26 m below


def _calib(R=np.eye(3), T=np.zeros(3), rgb=K):
    return {"depth": K.as_calib(), "rgb": rgb.as_calib(), "R": np.asarray(R, float), "T_m": np.asarray(T, float)}


def _log(images, stamps, depth=1.26, ids=None, rgb_ids=None):
    n = len(stamps)
    ids = np.arange(n) if ids is None else np.asarray(ids)
    return RgbdLog(
        depth_stamps_s=np.asarray(stamps, float), depth_ids=ids,
        depth_m=np.full((n, K.height_px, K.width_px), depth, dtype=np.float32),
        depth_head_angles_rad=np.tile(LOOK_DOWN, (n, 1)),
        rgb_stamps_s=np.asarray(stamps, float), rgb_ids=ids if rgb_ids is None else np.asarray(rgb_ids),
        rgb=np.asarray(images, dtype=np.uint8), calib=_calib())


def _uniform(colour, n=1):
    return np.tile(np.asarray(colour, np.uint8), (n, K.height_px, K.width_px, 1))


def test_the_camera_chain_puts_a_downward_camera_above_the_body_and_looks_at_the_floor():
    T = camera_poses([[1.0, 2.0, 0.0]], [LOOK_DOWN])[0]
    np.testing.assert_allclose(T[:3, 3], [1.07, 2.0, 1.26], atol=1e-12)  # head pitch swings the 7 cm mount forward
    np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, -1.0], atol=1e-12)  # optical axis down


def test_poses_are_interpolated_on_the_circle_and_stamps_outside_are_flagged():
    p, inside = interpolate_poses([0.0, 1.0, 2.0], [[0, 0, 3.1], [1, 0, -3.1], [2, 0, -3.0]], [0.25, 1.5, -0.1, 2.1])
    assert p[0, 2] == pytest.approx(3.1 + 0.25 * (2 * np.pi - 6.2))
    np.testing.assert_allclose(p[1, :2], [1.5, 0.0])
    assert inside.tolist() == [True, True, False, False]


def test_a_uniform_floor_comes_out_uniform_and_scores_perfectly():
    log = _log(_uniform([200, 100, 50]), [0.5])
    tm = texture_map(log, [0.0, 1.0], [[0, 0, 0], [0, 0, 0]], GRID)
    assert tm.info["frames_used"] == 1 and tm.info["floor_points"] == K.width_px * K.height_px
    np.testing.assert_allclose(tm.rgb[tm.observed], [[200, 100, 50]] * int(tm.observed.sum()), atol=1e-4)
    # the footprint under the camera at x = 0.07 m: the image's width (40 px, 1.26 m · 40 / 30 = 1.68 m)
    # along -y, its height (30 px, 1.26 m) along -x
    xy = GRID.cell_to_world(np.argwhere(tm.observed))
    assert xy[:, 0].mean() == pytest.approx(0.07, abs=0.03) and xy[:, 1].mean() == pytest.approx(0.0, abs=0.03)
    assert np.ptp(xy[:, 1]) == pytest.approx(1.68, abs=0.1) and np.ptp(xy[:, 0]) == pytest.approx(1.26, abs=0.1)
    truth = np.zeros(GRID.shape + (3,), np.uint8)
    truth[:] = [200, 100, 50]
    m = texture_metrics(tm, truth, np.ones(GRID.shape, bool))
    assert m["psnr_db"] == float("inf") and m["delta_e_mean"] == pytest.approx(0.0, abs=1e-4)
    assert m["coverage"] == pytest.approx(tm.observed.sum() / GRID.rows / GRID.cols)


def test_the_map_moves_with_the_pose():
    log = _log(_uniform([10, 20, 30]), [0.5])
    a = texture_map(log, [0.0, 1.0], [[0, 0, 0], [0, 0, 0]], GRID)
    b = texture_map(log, [0.0, 1.0], [[1, 0, np.pi / 2], [1, 0, np.pi / 2]], GRID)
    ca = GRID.cell_to_world(np.argwhere(a.observed)).mean(0)
    cb = GRID.cell_to_world(np.argwhere(b.observed)).mean(0)
    np.testing.assert_allclose(cb - ca, [1.0 - 0.07, 0.07], atol=0.03)  # turned a quarter: the mount now points along +y


def test_points_off_the_floor_are_not_floor():
    log = _log(_uniform([10, 20, 30]), [0.5], depth=1.0)  # 26 cm above the floor: a table
    none = texture_map(log, [0.0, 1.0], [[0, 0, 0], [0, 0, 0]], GRID)
    assert none.info["floor_points"] == 0 and not none.observed.any()
    tm = texture_map(log, [0.0, 1.0], [[0, 0, 0], [0, 0, 0]], GRID, TextureConfig(floor_height_m=0.3))
    assert tm.observed.any()


def test_texture_maps_at_several_heights_are_the_texture_maps_at_each_bit_for_bit():
    rng = np.random.default_rng(0)
    n = 4
    log = _log(rng.integers(0, 256, (n, K.height_px, K.width_px, 3)), [0.2, 0.4, 0.6, 0.8])
    # each pixel a little above or below the floor, at its own depth (so the 1/Z² weights differ)
    depth = (1.26 - rng.uniform(-0.3, 0.3, log.depth_m.shape)).astype(np.float32)
    depth[:, :3] = 0.0  # no reading
    log = RgbdLog(**{**vars(log), "depth_m": depth})
    pose = [[0.0, 0.0, 0.0], [0.3, 0.1, 0.2]]
    heights = [0.3, 0.02, 0.1, 0.06, 0.1]  # any order, repeats allowed
    many = texture_maps(log, [0.0, 1.0], pose, GRID, heights, TextureConfig(depth_power=1.5))
    counts = []
    for h, m in zip(heights, many):
        one = texture_map(log, [0.0, 1.0], pose, GRID, TextureConfig(floor_height_m=h, depth_power=1.5))
        assert np.array_equal(m.rgb, one.rgb) and np.array_equal(m.weight, one.weight) and np.array_equal(m.count, one.count)
        assert m.info["floor_points"] == one.info["floor_points"] == int(m.count.sum())
        counts.append(m.info["floor_points"])
    assert counts[1] < counts[3] < counts[2] == counts[4] < counts[0]  # a higher bound takes more of the points
    with pytest.raises(ValueError, match="no floor height"):
        texture_maps(log, [0.0, 1.0], pose, GRID, [])
    with pytest.raises(ValueError, match="floor_height_m must be positive"):
        texture_maps(log, [0.0, 1.0], pose, GRID, [0.1, 0.0])


def test_bad_frames_are_skipped_with_a_count_and_none_left_is_an_error():
    log = _log(_uniform([1, 2, 3], 3), [-1.0, 0.5, 0.7], rgb_ids=[0, 1, 7])  # frame 2 has no colour frame
    tm = texture_map(log, [0.0, 1.0], [[0, 0, 0], [0, 0, 0]], GRID)
    assert (tm.info["skipped_outside_trajectory"], tm.info["skipped_without_colour"], tm.info["frames_used"]) == (1, 1, 1)
    with pytest.raises(ValueError, match="no usable RGB-D frame.*1 outside.*1 without"):
        texture_map(_log(_uniform([1, 2, 3], 2), [-1.0, 0.5], rgb_ids=[0, 9]), [0.0, 1.0], [[0, 0, 0]] * 2, GRID)
    with pytest.raises(ValueError, match="depth_min_m"):
        TextureConfig(depth_min_m=0.0)


def test_metrics_on_known_errors():
    tm = TextureMap(GRID, np.full(GRID.shape + (3,), 110.0, np.float32), np.ones(GRID.shape), np.ones(GRID.shape, np.int64))
    truth = np.full(GRID.shape + (3,), 100, np.uint8)
    floor = np.zeros(GRID.shape, bool)
    floor[:10] = True
    m = texture_metrics(tm, truth, floor)
    assert m["psnr_db"] == pytest.approx(10 * np.log10(255**2 / 100.0))
    assert m["cells_observed_floor"] == 10 * GRID.cols and m["cells_observed_not_floor"] == (GRID.rows - 10) * GRID.cols
    lab = srgb_to_lab([[110, 110, 110], [100, 100, 100]])
    assert m["delta_e_mean"] == pytest.approx(float(lab[0, 0] - lab[1, 0]), rel=1e-4)
    empty = texture_metrics(TextureMap(GRID, tm.rgb, tm.weight, np.zeros(GRID.shape, np.int64)), truth, floor)
    assert np.isnan(empty["psnr_db"]) and empty["coverage"] == 0.0


def test_rendered_frames_map_back_onto_the_true_texture_and_a_wrong_pose_shows():
    world = parse_world({"rooms": [{"min": [-4, -3], "max": [6, 3], "height_m": 2.5},
                                   {"min": [1, -3], "max": [6, 3], "height_m": 2.5,
                                    "doors": [{"side": "W", "at": 0.0, "width_m": 2.0}]}],
                         "route": {"waypoints": [[0, 0], [1, 0]], "mode": "loop"}})
    scene = build_scene(world, [0.0, 0.0, 0.0])
    model = KinectModel.reduced()
    stamps = np.arange(12) * 0.1
    pose = np.stack([-2.0 + 0.25 * np.arange(12), np.zeros(12), np.linspace(-0.4, 0.4, 12)], axis=1)
    joints = np.tile([0.0, 0.35], (12, 1))
    T = camera_poses(pose, joints)
    z, cosi, _, _ = render(T, model.depth, scene, want_colour=False)
    _, _, _, rgb = render(T @ model.T_depth_rgb, model.rgb, scene)
    depth = measure_depth(z, cosi, model, np.random.default_rng(0)).astype(np.float32) / 1000.0
    log = RgbdLog(stamps, np.arange(12), depth, joints, stamps, np.arange(12), np.rint(rgb).astype(np.uint8),
                  {"depth": model.depth.as_calib(), "rgb": model.rgb.as_calib(), "R": model.R_rgb_depth,
                   "T_m": model.t_rgb_depth_m})
    grid, occupied = rasterise(world, 0.05)
    floor = floor_cells(world, [0.0, 0.0, 0.0], grid, occupied)
    truth = true_floor_texture(scene.textures, [0.0, 0.0, 0.0], grid, floor)
    good = texture_metrics(texture_map(log, stamps, pose, grid), truth, floor)
    assert good["psnr_db"] > 27.0 and good["delta_e_mean"] < 3.0 and good["cells_observed_floor"] > 2000
    turned = pose + [0.0, 0.0, np.deg2rad(4.0)]
    bad = texture_metrics(texture_map(log, stamps, turned, grid), truth, floor)
    assert bad["psnr_db"] < good["psnr_db"] - 5.0


def test_run_outputs_say_when_there_is_no_rgbd(tmp_path):
    log = SimpleNamespace(name="data_1", info={"dataset_dir": str(tmp_path)})
    m = write_texture_outputs(log, [0.0], [[0, 0, 0]], tmp_path)
    assert list(m) == ["texture"] and "no RGB-D frames" in m["texture"]
    assert not (tmp_path / "texture.png").exists()


@pytest.mark.slow
def test_pfslam_run_writes_the_texture_map_of_a_simulated_set(tmp_path, monkeypatch):
    from pfslam.runner import run_and_report
    from pfslam.sim.make import load_dataset, simulate
    from pfslam.slam import SlamConfig

    monkeypatch.delenv("PFSLAM_DATA_DIR", raising=False)  # the synthetic head motion: no real data needed
    simulate("data_0", tmp_path / "sim", seed=0, max_scans=160, overview=False)
    log, truth = load_dataset(tmp_path / "sim", "data_0")
    config = SlamConfig(particles=20, seed=0).with_({"motion.noise.std": 1e-3, "map.half_width_m": 20.0})
    m = run_and_report(log, config, tmp_path / "out", truth=truth)
    saved = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert (tmp_path / "out" / "texture.png").exists()
    for key in ("texture_psnr_db", "texture_delta_e", "texture_coverage", "texture_true_pose_psnr_db"):
        assert isinstance(saved[key], float), key
    assert m["texture_true_pose_psnr_db"] > 20.0 and saved["texture_info"]["frames_used"] >= 10


def test_a_missing_colour_file_leaves_its_depth_frames_without_colour(tmp_path):
    from pfslam.logs.rgbd import RGB_FRAMES_PER_FILE, read_rgbd, write_camera_params, write_depth_mat, write_rgb_mats

    n = RGB_FRAMES_PER_FILE + 5
    t = np.arange(n) * 0.1
    head = np.tile(LOOK_DOWN, (n, 1))
    write_depth_mat(tmp_path / "DEPTH_0.mat", t, np.arange(n), head, np.zeros((n, 3)),
                    np.full((n, K.height_px, K.width_px), 1260, np.uint16))
    write_rgb_mats(tmp_path, 0, t, np.arange(n), head, np.zeros((n, 3)), _uniform([9, 9, 9], n))
    write_camera_params(tmp_path, K.as_calib(), K.as_calib(), np.eye(3), np.zeros(3))
    (tmp_path / "RGB_0_1.mat").unlink()
    tm = texture_map(read_rgbd(tmp_path, 0), [0.0, 100.0], [[0, 0, 0], [0, 0, 0]], GRID)
    assert tm.info["skipped_without_colour"] == RGB_FRAMES_PER_FILE and tm.info["frames_used"] == 5


def test_floor_samples_are_what_the_map_averages_and_frames_choose_a_subset():
    from pfslam.texture import floor_samples

    images = np.concatenate([_uniform([200, 0, 0]), _uniform([0, 0, 100])])
    log = _log(images, [0.2, 0.6], depth=np.float32(1.26))
    pose = [[0, 0, 0], [0.5, 0, 0]]
    s = floor_samples(log, [0.0, 1.0], pose, GRID)
    tm = texture_map(log, [0.0, 1.0], pose, GRID)
    assert len(s.cell) == tm.info["floor_points"] == 2 * K.width_px * K.height_px
    assert sorted(set(s.frame.tolist())) == [0, 1] and np.all(s.depth_m == np.float32(1.26))
    np.testing.assert_array_equal(np.bincount(s.cell, minlength=GRID.rows * GRID.cols), tm.count.ravel())
    only_second = texture_map(log, [0.0, 1.0], pose, GRID, frames=[1])
    assert only_second.info["frames_used"] == 1
    np.testing.assert_allclose(only_second.rgb[only_second.observed], [[0, 0, 100]] * int(only_second.observed.sum()))
