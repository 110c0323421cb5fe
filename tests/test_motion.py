import numpy as np
import pytest

from pfslam.geometry import se2_compose, wrap_angle
from pfslam.motion import compose_particles, noise_vector, predict_additive, predict_se2, predict_sequence


def test_additive_without_noise_adds_the_delta_in_the_odometry_frame():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, np.pi / 2]])
    out = predict_additive(poses, [0.5, -0.1, 0.2], 0.0, np.random.default_rng(0))
    assert np.allclose(out, poses + [0.5, -0.1, 0.2])
    assert out is not poses


def test_additive_noise_statistics_per_axis():
    rng = np.random.default_rng(1)
    out = predict_additive(np.zeros((200_000, 3)), [0.0, 0.0, 0.0], [0.01, 0.02, 0.03], rng)
    assert np.allclose(out.std(axis=0), [0.01, 0.02, 0.03], rtol=0.02)
    assert np.allclose(out.mean(axis=0), 0.0, atol=3e-4)


def test_se2_moves_each_particle_along_its_own_heading():
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, np.pi / 2], [1.0, 1.0, np.pi]])
    inc = np.array([1.0, 0.0, 0.1])
    out = predict_se2(poses, inc, 0.0, np.random.default_rng(0))
    assert np.allclose(out, se2_compose(poses, inc))
    assert np.allclose(out[1, :2], [0.0, 1.0]) and np.allclose(out[2, :2], [0.0, 1.0])


def test_se2_noise_is_in_the_body_frame_and_grows_with_motion():
    rng = np.random.default_rng(2)
    n = 100_000
    poses = np.tile([0.0, 0.0, np.pi / 2], (n, 1))  # facing +y: body x is world y
    out = predict_se2(poses, [0.0, 0.0, 0.0], [0.01, 0.03, 0.0], rng)
    assert np.allclose(out[:, :2].std(axis=0), [0.03, 0.01], rtol=0.03)
    out = predict_se2(poses, [2.0, 0.0, 0.0], 0.0, rng, noise_per_motion=[0.05, 0.0, 0.0])
    assert out[:, 1].std() == pytest.approx(0.1, rel=0.03)


def test_yaw_is_wrapped():
    out = predict_additive([[0.0, 0.0, 3.1]], [0.0, 0.0, 0.1], 0.0, np.random.default_rng(0))
    assert out[0, 2] == pytest.approx(wrap_angle(3.2))


def test_same_seed_same_particles():
    a = predict_se2(np.zeros((10, 3)), [0.1, 0, 0], 0.03, np.random.default_rng(0))
    b = predict_se2(np.zeros((10, 3)), [0.1, 0, 0], 0.03, np.random.default_rng(0))
    assert np.array_equal(a, b)


def test_bad_noise_and_shapes_are_refused():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="non-negative"):
        predict_additive(np.zeros((2, 3)), [0, 0, 0], -0.1, rng)
    with pytest.raises(ValueError, match="3-vector"):
        noise_vector([0.1, 0.1])
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        predict_se2(np.zeros((2, 2)), [0, 0, 0], 0.1, rng)
    with pytest.raises(ValueError, match=r"\(3,\)"):
        predict_additive(np.zeros((2, 3)), [0, 0], 0.1, rng)


@pytest.mark.parametrize("motion, per_motion", [("additive", None), ("se2", None), ("se2", [0.05, 0.05, 0.1])])
def test_predict_sequence_is_predict_step_by_step_with_the_same_rng(motion, per_motion):
    rng = np.random.default_rng(4)
    increments = rng.normal(0.0, [0.05, 0.01, 0.02], (23, 3))
    start = rng.normal(0.0, 1.0, (6, 3))
    end, kept = predict_sequence(start, increments, [0.01, 0.02, 0.03], np.random.default_rng(0), motion,
                                 noise_per_motion=per_motion, keep_every=5)
    step_rng = np.random.default_rng(0)
    p, ref = start, [start]
    for i, u in enumerate(increments, start=1):
        if motion == "additive":
            p = predict_additive(p, u, [0.01, 0.02, 0.03], step_rng)
        else:
            p = predict_se2(p, u, [0.01, 0.02, 0.03], step_rng, per_motion)
        if i % 5 == 0:
            ref.append(p)
    assert np.array_equal(end, p)
    assert kept.shape == (1 + 23 // 5, 6, 3) and np.array_equal(kept, np.stack(ref))


def test_predict_sequence_keeps_only_the_start_by_default_and_handles_no_steps():
    start = np.zeros((3, 3))
    end, kept = predict_sequence(start, np.ones((4, 3)) * [0.1, 0.0, 0.0], 0.0, np.random.default_rng(0))
    assert kept.shape == (1, 3, 3) and np.array_equal(kept[0], start)
    assert np.allclose(end, [[0.4, 0.0, 0.0]] * 3)
    end, kept = predict_sequence(start, np.zeros((0, 3)), 0.1, np.random.default_rng(0), keep_every=1)
    assert np.array_equal(end, start) and kept.shape == (1, 3, 3)


def test_predict_sequence_refuses_bad_arguments():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="motion must be one of"):
        predict_sequence(np.zeros((2, 3)), np.zeros((1, 3)), 0.1, rng, motion="se3")
    with pytest.raises(ValueError, match="se2' only"):
        predict_sequence(np.zeros((2, 3)), np.zeros((1, 3)), 0.1, rng, noise_per_motion=0.1)
    with pytest.raises(ValueError, match="keep_every"):
        predict_sequence(np.zeros((2, 3)), np.zeros((1, 3)), 0.1, rng, keep_every=0)
    with pytest.raises(ValueError, match=r"\(S, 3\)"):
        predict_sequence(np.zeros((2, 3)), np.zeros(3), 0.1, rng)


def test_compose_particles_is_se2_compose_bit_for_bit():
    rng = np.random.default_rng(5)
    poses = np.c_[rng.normal(0.0, 50.0, (5000, 2)), rng.uniform(-np.pi, np.pi, 5000)]
    poses[::97, 2] = np.pi - 1e-15  # at the wrap
    poses[1::97, 2] = -np.pi
    per = np.c_[rng.normal(0.0, 0.2, (5000, 2)), rng.normal(0.0, 0.5, 5000)]
    per[::13, 2] = np.pi  # lands on the wrap from either side
    one = np.array([0.31, -0.02, 0.7])
    assert np.array_equal(compose_particles(poses, per), se2_compose(poses, per))
    assert np.array_equal(compose_particles(poses, one), se2_compose(poses, one))
    with pytest.raises(ValueError, match="increments"):
        compose_particles(poses, np.zeros((2, 3)))
