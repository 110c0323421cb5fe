import numpy as np
import pytest

from pfslam.geometry import (
    apply_transform,
    body_to_map_xy,
    circular_mean,
    rot_y,
    rot_z,
    se2_compose,
    se2_inverse,
    se2_relative,
    transform,
    transform_inverse,
    wrap_angle,
)
from pfslam.robot import PlanarLaser, ThorHead


def test_wrap_angle_half_open():
    assert wrap_angle(np.pi) == pytest.approx(-np.pi)
    assert wrap_angle(-np.pi) == pytest.approx(-np.pi)
    a = np.linspace(-20, 20, 1001)
    w = wrap_angle(a)
    assert np.all((w >= -np.pi) & (w < np.pi))
    assert np.allclose(np.sin(w), np.sin(a)) and np.allclose(np.cos(w), np.cos(a))


def test_se2_inverse_and_relative_round_trip():
    rng = np.random.default_rng(0)
    a = rng.uniform(-5, 5, (50, 3))
    b = rng.uniform(-5, 5, (50, 3))
    assert np.allclose(se2_compose(a, se2_inverse(a)), 0, atol=1e-12)
    assert np.allclose(se2_compose(a, se2_relative(a, b))[:, :2], b[:, :2])
    assert np.allclose(wrap_angle(se2_compose(a, se2_relative(a, b))[:, 2] - b[:, 2]), 0, atol=1e-12)


def test_transform_inverse_round_trip():
    T = transform(rot_z(0.3) @ rot_y(0.4), [1.0, -2.0, 0.5])
    assert np.allclose(T @ transform_inverse(T), np.eye(4))
    p = np.array([[1.0, 2.0, 3.0]])
    assert np.allclose(apply_transform(transform_inverse(T), apply_transform(T, p)), p)


def test_circular_mean_across_the_seam():
    assert abs(wrap_angle(circular_mean([3.1, -3.1]) - np.pi)) < 1e-9


def test_positive_pitch_looks_down():
    assert (rot_y(0.5) @ [1.0, 0, 0])[2] < 0


@pytest.mark.parametrize("pitch", [0.2, 0.4, 0.711])
def test_forward_beam_meets_floor_where_the_issue_says(pitch):
    robot = ThorHead()
    T = robot.T_body_lidar(0.0, pitch)
    origin, direction = T[:3, 3], T[:3, 0]
    # Height above ground of the lidar, then the ray parameter at which z reaches the ground.
    h = origin[2] + robot.com_height_m
    s = h / -direction[2]
    ahead = origin[0] + s * direction[0]
    rough = (0.93 + 0.33 + 0.15 * np.cos(pitch)) / np.tan(pitch)  # the issue's estimate
    exact = 0.15 * np.sin(pitch) + rough  # the lidar itself sits 0.15 sin(p) ahead of the neck
    assert ahead == pytest.approx(exact, rel=1e-9)
    assert ahead == pytest.approx(rough, rel=0.1)


def test_thor_scan_to_body_level_head():
    robot = ThorHead()
    p = robot.scan_to_body([1.0, 2.0], [0.0, np.pi / 2], [0.0, 0.0])
    assert np.allclose(p, [[1.0, 0.0, 0.48], [0.0, 2.0, 0.48]])
    # neck yaw turns the scan about the body z axis
    p = robot.scan_to_body([1.0], [0.0], [np.pi / 2, 0.0])
    assert np.allclose(p, [[0.0, 1.0, 0.48]], atol=1e-12)


def test_planar_laser_mount():
    laser = PlanarLaser(mount_x_m=0.04)
    assert np.allclose(laser.scan_to_body([1.0], [0.0]), [[1.04, 0.0, 0.0]])


def test_body_to_map_xy_is_se2_compose_at_zero_heading_bit_for_bit():
    rng = np.random.default_rng(3)
    pose = np.array([1.5, -2.0, 2.7])
    xy = rng.uniform(-10, 10, (7, 2))
    ref = se2_compose(pose, np.column_stack([xy, np.zeros(len(xy))]))[:, :2]
    assert np.array_equal(body_to_map_xy(pose, xy), ref)
    assert np.array_equal(body_to_map_xy(pose, xy[0]), ref[0])  # one point, shape (2,)
    assert body_to_map_xy(pose, np.zeros((0, 2))).shape == (0, 2)
    # back to the body frame through the inverse pose
    assert np.allclose(body_to_map_xy(se2_inverse(pose), body_to_map_xy(pose, xy)), xy, atol=1e-12)


def test_body_to_map_xy_exact_small_case_and_bad_shapes():
    assert np.allclose(body_to_map_xy([2.0, 1.0, np.pi], [[1.0, 0.5]]), [[1.0, 0.5]])
    with pytest.raises(ValueError, match=r"pose must have shape \(3,\)"):
        body_to_map_xy([[0.0, 0.0, 0.0]], [[1.0, 0.0]])
    with pytest.raises(ValueError, match=r"xy_m must have shape \(\.\.\., 2\)"):
        body_to_map_xy([0.0, 0.0, 0.0], [[1.0, 0.0, 0.0]])
