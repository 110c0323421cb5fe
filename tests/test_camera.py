"""The simulated RGB-D camera: pinhole geometry, exact renders of small scenes, readings, files."""

import pickle

import numpy as np
import pytest
import scipy.io

from pfslam.geometry import transform
from pfslam.logs.rgbd import (FRAME_FIELDS, RGB_FRAMES_PER_FILE, Intrinsics, read_calib_pickle, read_rgbd,
                              write_camera_params, write_depth_mat, write_rgb_mats)
from pfslam.robot import R_HEAD_OPTICAL, ThorHead
from pfslam.sim.camera import (HIT_FLOOR_PX, HIT_NOTHING, HIT_TOP_PX, HIT_WALL_PX, KinectModel, build_scene,
                               camera_stamps, floor_textures, measure_depth, measure_rgb, render)
from pfslam.sim.world import parse_world

SMALL = Intrinsics(40.0, 40.0, 19.5, 15.5, 40, 32)  # 53° x 43° field of view, fast
DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])  # optical z = -world z


def _world(obstacles=(), rooms=None, wall_height=5.0):
    rooms = rooms or [{"min": [-3, -3], "max": [3, 3], "height_m": wall_height}]
    return parse_world({"rooms": rooms, "obstacles": list(obstacles),
                        "route": {"waypoints": [[0, 0], [1, 0]], "mode": "loop"}})


def test_pixel_rays_project_back_to_their_pixels():
    k = KinectModel.reduced().depth
    rays = k.pixel_rays()
    uv = k.project(rays * 2.5)
    v, u = np.mgrid[0:k.height_px, 0:k.width_px]
    np.testing.assert_allclose(uv, np.stack([u.ravel(), v.ravel()], axis=1), atol=1e-9)
    assert (k.width_px, k.height_px) == (128, 106) and KinectModel.reduced().rgb.width_px == 192
    assert Intrinsics.from_calib(k.as_calib()) == k


def test_the_kinect_looks_along_the_head_and_sits_above_it():
    head = ThorHead()
    T = head.T_head_kinect()
    np.testing.assert_allclose(T[:3, :3] @ [0, 0, 1], [1, 0, 0])  # optical z = head x (forward)
    np.testing.assert_allclose(T[:3, :3] @ [1, 0, 0], [0, -1, 0])  # image right = head -y
    np.testing.assert_allclose(T[:3, 3], [0, 0, 0.07])
    np.testing.assert_allclose(np.linalg.det(R_HEAD_OPTICAL), 1.0)


def test_looking_straight_down_every_pixel_sees_the_floor_at_the_camera_height():
    scene = build_scene(_world(), [0.0, 0.0, 0.0])
    z, cosi, hit, rgb = render(transform(DOWN, [0.0, 0.0, 1.33])[None], SMALL, scene)
    assert np.all(hit == HIT_FLOOR_PX)
    np.testing.assert_allclose(z, 1.33, atol=1e-5)  # depth along the optical axis, not the range
    assert cosi.min() > 0.7 and rgb.min() >= 0 and rgb.max() <= 255


def test_a_level_camera_sees_the_wall_at_its_distance_and_the_floor_below():
    scene = build_scene(_world(), [0.0, 0.0, 0.0])
    z, _, hit, _ = render(transform(R_HEAD_OPTICAL, [-1.0, 0.0, 1.33])[None], SMALL, scene)
    top = hit[0, :15]  # rows above the principal point look up at the 5 m wall 4 m ahead
    assert np.all(top == HIT_WALL_PX)
    np.testing.assert_allclose(z[0, :15], 4.0, atol=1e-5)
    assert np.all(hit[0, -1] == HIT_FLOOR_PX)  # 22° down: the floor 3.3 m ahead


def test_an_obstacle_below_shows_its_top_and_a_low_wall_lets_the_view_over():
    box = {"kind": "box", "center": [0.0, 0.0], "size": [0.5, 0.5], "height_m": 0.5}
    scene = build_scene(_world([box]), [0.0, 0.0, 0.0])
    z, _, hit, _ = render(transform(DOWN, [0.0, 0.0, 1.33])[None], SMALL, scene)
    assert hit[0, 16, 20] == HIT_TOP_PX and z[0, 16, 20] == pytest.approx(0.83, abs=1e-5)
    assert hit[0, 0, 0] == HIT_FLOOR_PX  # the corner pixel looks past the box
    assert z[0, 0, 0] == pytest.approx(1.33, abs=1e-5)
    low = build_scene(_world(wall_height=1.0), [0.0, 0.0, 0.0])
    _, _, hit2, _ = render(transform(R_HEAD_OPTICAL, [0.0, 0.0, 1.33])[None], SMALL, low)
    assert np.all(hit2[0, 0] == HIT_NOTHING)  # over a 1 m wall, no ceiling: nothing within range


def test_each_room_has_its_own_texture_and_a_room_may_set_it():
    rooms = [{"min": [0, 0], "max": [10, 10], "height_m": 3}, {"min": [2, 2], "max": [5, 5], "height_m": 3},
             {"min": [6, 6], "max": [9, 9], "height_m": 3,
              "floor": {"kind": "stripes", "colours": [[255, 0, 0], [0, 0, 255]], "period_m": 1.0}}]
    tex = floor_textures(_world(rooms=rooms))
    g = np.stack(np.meshgrid(np.linspace(0.2, 1.8, 30), np.linspace(0.2, 1.8, 30)), -1).reshape(-1, 2)
    a, b, c = tex.rgb(g).mean(0), tex.rgb(g + 2.5).mean(0), tex.rgb(g + 6.5)
    assert np.abs(a - b).max() > 30  # the corridor and the inner room differ
    assert np.all(c[:, 1] < 30) and np.all(c[:, 0] + c[:, 2] > 200)  # red/blue stripes as asked
    np.testing.assert_array_equal(tex.rgb([[-1.0, -1.0]]), [[128.0, 128.0, 128.0]])  # outside: grey
    np.testing.assert_array_equal(floor_textures(_world(rooms=rooms)).rgb(g), tex.rgb(g))  # deterministic


def test_depth_readings_are_millimetres_with_noise_and_holes():
    model = KinectModel.reduced()
    rng = np.random.default_rng(0)
    z = np.full((1, 200, 200), 2.0, dtype=np.float32)
    z[0, :10] = 0.3  # too close
    z[0, 10:20] = 5.0  # too far
    cosi = np.ones_like(z)
    cosi[0, 20:30] = 0.05  # grazing
    mm = measure_depth(z, cosi, model, rng)
    assert mm.dtype == np.uint16 and np.all(mm[0, :30] == 0)
    rest = mm[0, 30:].astype(float) / 1000.0
    valid = rest > 0
    assert abs(1.0 - valid.mean() - model.dropout) < 0.005
    assert rest[valid].std() == pytest.approx(float(model.depth_sigma_m(2.0)), rel=0.1)
    rgb = measure_rgb(np.full((2, 50, 60, 3), 100.0, dtype=np.float32), model, rng)
    assert rgb.dtype == np.uint8 and rgb.std() == pytest.approx(model.rgb_sigma, rel=0.1)
    assert not np.array_equal(rgb[0], rgb[1])


def test_the_camera_clock_is_its_own():
    lidar = 100.0 + np.arange(4000) / 40.0
    t = camera_stamps(lidar, 10.0, 0.002, np.random.default_rng(1))
    assert np.median(np.diff(t)) == pytest.approx(0.1, abs=0.003)
    assert len(t) == pytest.approx(100 * 10, abs=2)
    offset = (t - lidar[0]) % 0.025
    assert np.ptp(offset) > 0.01  # not locked to the scans


def _write(folder, k=0, n=3, bad_shape=False):
    rng = np.random.default_rng(0)
    t = 10.0 + 0.1 * np.arange(n)
    ids = np.arange(n)
    head = rng.normal(size=(n, 2))
    odom = rng.normal(size=(n, 3))
    depth = rng.integers(0, 5000, (n, 6, 8)).astype(np.uint16)
    rgb = rng.integers(0, 256, (n, 4, 5, 3)).astype(np.uint8)
    write_depth_mat(folder / f"DEPTH_{k}.mat", t, ids, head, odom, depth)
    files = write_rgb_mats(folder, k, t, ids, head, odom, rgb)
    d_cal = Intrinsics(5.0, 5.0, 3.5, 2.5, 8, 6).as_calib()
    r_cal = Intrinsics(3.0, 3.0, 2.0, 1.5, 5, 4).as_calib()
    write_camera_params(folder, d_cal, r_cal, np.eye(3), [0.05, 0.0, 0.0])
    return t, depth, rgb, head, files


def test_course_files_round_trip_and_read_like_the_student_loaders(tmp_path):
    t, depth, rgb, head, files = _write(tmp_path)
    r = read_rgbd(tmp_path, 0)
    np.testing.assert_array_equal(r.depth_stamps_s, t)
    np.testing.assert_allclose(r.depth_m, depth / 1000.0, rtol=1e-6)
    np.testing.assert_array_equal(r.rgb, rgb)
    np.testing.assert_array_equal(r.depth_head_angles_rad, head)
    np.testing.assert_allclose(r.calib["T_m"], [0.05, 0.0, 0.0])
    # positional access, as the public loaders do: data['RGB'][0][i][0][0][j]
    names = list(FRAME_FIELDS) + ["image"]
    m = scipy.io.loadmat(files[0])["RGB"][0][1]
    frame = {v: m[0][0][i] for i, v in enumerate(names)}
    assert frame["t"][0][0] == pytest.approx(t[1]) and frame["image"].shape == (4, 5, 3)
    assert frame["image"].dtype == np.uint8 and frame["head_angles"].shape == (1, 2)
    d = scipy.io.loadmat(tmp_path / "DEPTH_0.mat")["DEPTH"][0][2]
    assert d[0][0][len(FRAME_FIELDS)].dtype == np.uint16
    with open(tmp_path / "cameraParam" / "IRcam_Calib_result.pkl", "rb") as f:
        assert pickle.load(f)["fc"] == [5.0, 5.0]


def test_colour_frames_are_split_in_files_of_300(tmp_path):
    n = RGB_FRAMES_PER_FILE + 2
    _, _, _, _, files = _write(tmp_path, n=n)
    assert [f.name for f in files] == ["RGB_0_1.mat", "RGB_0_2.mat"]
    r = read_rgbd(tmp_path, 0)
    assert len(r.rgb_ids) == n and r.info["rgb_files"] == 2


def test_a_truncated_colour_file_is_skipped_and_counted(tmp_path):
    _write(tmp_path, n=RGB_FRAMES_PER_FILE + 2)
    p = tmp_path / "RGB_0_2.mat"
    p.write_bytes(p.read_bytes()[:300])
    r = read_rgbd(tmp_path, 0)
    assert len(r) == RGB_FRAMES_PER_FILE + 2 and len(r.rgb_ids) == RGB_FRAMES_PER_FILE
    assert r.info["rgb_files_unreadable"] and r.info["rgb_files_unreadable"][0].startswith("RGB_0_2.mat")


def test_missing_depth_or_calibration_is_one_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no RGB-D frames"):
        read_rgbd(tmp_path, 0)
    _write(tmp_path)
    (tmp_path / "cameraParam" / "exParams.pkl").unlink()
    with pytest.raises(FileNotFoundError, match="no calibration"):
        read_rgbd(tmp_path, 0)
    d = tmp_path / "DEPTH_0.mat"
    _write(tmp_path)
    d.write_bytes(d.read_bytes()[:200])
    with pytest.raises(ValueError, match="cannot read the depth frames"):
        read_rgbd(tmp_path, 0)


def test_calibration_pickles_may_hold_arrays_but_no_other_object(tmp_path):
    from fractions import Fraction

    ok = tmp_path / "course.pkl"
    ok.write_bytes(pickle.dumps({b"fc": np.array([1.0, 2.0]), "nx": np.int64(512)}, protocol=2))  # as in Python 2
    doc = read_calib_pickle(ok)
    np.testing.assert_array_equal(doc["fc"], [1.0, 2.0])
    assert doc["nx"] == 512
    evil = tmp_path / "evil.pkl"
    evil.write_bytes(pickle.dumps({"fc": Fraction(1, 3)}))
    with pytest.raises(pickle.UnpicklingError, match="refusing fractions.Fraction"):
        read_calib_pickle(evil)


@pytest.mark.slow
def test_a_data_set_made_again_keeps_no_old_frames(tmp_path, monkeypatch):
    from pfslam.sim.make import simulate

    monkeypatch.delenv("PFSLAM_DATA_DIR", raising=False)
    d = simulate("data_3", tmp_path, seed=0, max_scans=40, overview=False)
    (d / "RGB_3_7.mat").write_bytes(b"stale")
    assert (d / "DEPTH_3.mat").exists() and (d / "texture_truth.npz").exists()
    simulate("data_3", tmp_path, seed=0, max_scans=40, overview=False, force=True)
    assert not (d / "RGB_3_7.mat").exists() and sorted(p.name for p in d.glob("RGB_3_*.mat")) == ["RGB_3_1.mat"]
    simulate("data_3", tmp_path, seed=0, max_scans=40, overview=False, rgbd=False)
    assert not (d / "DEPTH_3.mat").exists() and not list(d.glob("RGB_3_*.mat"))


def test_frames_of_the_wrong_size_are_skipped_and_counted(tmp_path):
    from pfslam.logs.rgbd import _frames_cell

    t, depth, rgb, head, _ = _write(tmp_path, n=4)
    ids, odom = np.arange(4), np.zeros((4, 3))
    bad_depth = [depth[0], np.zeros((5, 8), np.uint16), depth[2], depth[3]]  # frame 1: a row short
    scipy.io.savemat(tmp_path / "DEPTH_0.mat", {"DEPTH": _frames_cell("depth", t, ids, head, odom, bad_depth, "depth")})
    bad_rgb = [rgb[0], rgb[1], rgb[2], rgb[3][:, :, :1].copy()]  # frame 3: one channel
    scipy.io.savemat(tmp_path / "RGB_0_1.mat", {"RGB": _frames_cell("rgb", t, ids, head, odom, bad_rgb, "image")})
    r = read_rgbd(tmp_path, 0)
    assert (r.info["depth_frames_bad_shape"], r.info["rgb_frames_bad_shape"]) == (1, 1)
    assert r.depth_ids.tolist() == [0, 2, 3] and r.rgb_ids.tolist() == [0, 1, 2]
    scipy.io.savemat(tmp_path / "DEPTH_0.mat", {"DEPTH": _frames_cell("depth", t[:1], ids[:1], head, odom, bad_depth[1:2], "depth")})
    with pytest.raises(ValueError, match="no depth frame of 6 x 8 pixels"):
        read_rgbd(tmp_path, 0)
